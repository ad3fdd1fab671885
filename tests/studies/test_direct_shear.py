"""Direct shear: every disk stays in the box; the normal force is held."""

import numpy as np

from crushsim.output.hdf5 import read_history
from crushsim.runner import run_scenario
from crushsim.scenario import loads
from helpers import ROOT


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
