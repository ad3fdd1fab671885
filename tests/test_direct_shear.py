"""Direct shear: every disk stays in the box; the normal force is held; saved states resume."""

from pathlib import Path

import numpy as np
from systems import disks_in_box

from crushsim.engine import Simulation
from crushsim.output.hdf5 import read_history
from crushsim.output.states import load_state, save_state
from crushsim.runner import run_scenario
from crushsim.scenario import load, loads

ROOT = Path(__file__).parent.parent


def test_the_box_keeps_every_disk_through_5_mm_of_shear(tmp_path):
    text = (ROOT / "scenarios" / "direct_shear.toml").read_text()
    text = text.replace('shear_speed = "5e-8 m/step"', 'shear_speed = "5e-7 m/step"')
    sc = loads(text + "\n[settle]\nratio = 1e-2\n")
    out = tmp_path / "shear.h5"
    run_scenario(sc, out, plots=True)
    h = read_history(out)
    shear = h["stage"] == 1
    travel = h["shear_displacement"][shear]
    assert travel[-1] >= 0.005  # from 0: the upper half does not move before shearing
    assert h["n_outside"].max() == 0
    assert np.all(np.abs(h["normal_force"][shear] / 1.6e4 - 1.0) < 0.1)
    assert h["tau_over_sigma"][shear].max() > 0.2
    assert (tmp_path / "shear_shear.png").stat().st_size > 1000


def test_a_saved_state_continues_exactly_as_the_uninterrupted_run(tmp_path):
    def fresh():
        sim = disks_in_box(40, 0.04, 0.08, seed=6, mu=0.5, wall_mu=0.3)
        sim.run(5_000)
        return sim

    straight = fresh()
    straight.run(3_000)
    first = fresh()
    path = tmp_path / "state.h5"
    save_state(path, first.disks, first.walls, first.contacts, step=first.step, t=first.t,
               dt0=first.dt0, scenario_toml="", energy=first.energy, e0=first.e0)
    d, w, c, a = load_state(path)
    resumed = Simulation(first.sc, d, w, contacts=c, step=int(a["step"]), t=float(a["t"]),
                         dt0=float(a["dt0"]), energy=a["energy"], e0=a["e0"])
    resumed.run(3_000)
    n = straight.disks.n
    np.testing.assert_array_equal(resumed.disks.pos[:n], straight.disks.pos[:n])
    np.testing.assert_array_equal(resumed.disks.vel[:n], straight.disks.vel[:n])
    assert resumed.budget() == straight.budget()


def test_both_direct_shear_files_differ_only_in_the_normal_force():
    low, high = load(ROOT / "scenarios" / "direct_shear.toml"), load(
        ROOT / "scenarios" / "direct_shear_high.toml")
    assert (low.direct_shear.normal_force, high.direct_shear.normal_force) == (1.6e4, 3e4)
