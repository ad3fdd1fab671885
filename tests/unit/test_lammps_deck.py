"""The LAMMPS deck maps crushsim's model: pair stiffness in series, disc inertia, walls."""

import numpy as np

from crushsim import lammps


def test_deck_maps_the_model(tmp_path):
    r = np.array([0.003, 0.0029, 0.0031])
    text = lammps.deck(tmp_path / "bed.data", steps=100, dt=4e-6, skin=0.0015, width=0.6, radii=r)
    assert "pair_style gran/hooke/history 50000000.0 50000000.0 0.0 0.0 0.7 0" in text
    kn_wall = 1e8 * 1e9 / 1.1e9
    assert f"wall/gran hooke/history {kn_wall} {kn_wall}" in text
    assert "nve/sphere disc" in text and "set group all density/disc 2500.0" in text
    assert "neighbor 0.0015 bin" in text and "timestep 4e-06" in text
    crushed = lammps.deck(tmp_path / "bed.data", steps=100, dt=1e-7, skin=0.0015, width=0.6,
                          radii=np.array([0.003, 0.003 / 36]))
    assert "neighbor 0.0015 multi" in crushed and "collection/interval 3" in crushed


def test_data_file_holds_diameters_and_spins(tmp_path):
    path = tmp_path / "bed.data"
    lammps.write_data(path, np.array([0.1]), np.array([0.2]), np.array([0.003]), np.array([0.5]),
                      np.array([-0.5]), np.array([7.0]), 0.6, 2500.0)
    text = path.read_text()
    assert "1 atoms" in text and "1 1 0.006 2500.0 0.1 0.2 0.0" in text
    assert "1 0.5 -0.5 0.0 0.0 0.0 7.0" in text


def test_loop_time_is_read_from_the_log():
    m = lammps.LOOP.search("Loop time of 2.67548 on 1 procs for 2000 steps with 15000 atoms")
    assert m and float(m[1]) == 2.67548 and int(m[4]) == 15000
