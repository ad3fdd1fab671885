"""Simple shear (the study added as one plug-in): a periodic layer between finned walls."""

import numpy as np
import pytest

from crushsim.output.hdf5 import read_attrs, read_history, read_snapshot
from crushsim.runner import run_scenario
from crushsim.scenario import loads
from helpers import ROOT


@pytest.mark.smoke
def test_a_periodic_layer_sheared_under_a_held_normal_stress(tmp_path):
    text = (ROOT / "scenarios" / "simple_shear.toml").read_text()
    text = text.replace("count = 150", "count = 60").replace("shear_strain = 0.3",
                                                            "shear_strain = 0.15")
    sc = loads(text.replace('shear_speed = "1e-7 m/step"', 'shear_speed = "2e-7 m/step"')
               + "\n[settle]\nratio = 1e-2\n")
    sc = sc.with_table("breakage", None)
    out = tmp_path / "simple.h5"
    run_scenario(sc, out, plots=True)
    assert read_attrs(out, "run")["status"] == "completed"
    h = read_history(out)
    shear = h["stage"] == 1
    target = 1e6 * 0.06  # normal_stress x width x 1 m
    assert np.abs(h["normal_force"][shear] / target - 1.0).max() < 0.1  # the servo holds it
    assert h["shear_strain"][shear][-1] >= 0.15
    height0 = h["top_y"][shear][0]  # the layer between the bases when shearing begins
    np.testing.assert_allclose(h["shear_strain"][shear], h["shear_displacement"][shear] / height0,
                               rtol=1e-2)
    # the fins carry the shear into the layer: friction as a granular layer mobilises it
    assert 0.15 < np.nanmax(h["tau_over_sigma"][shear]) < 0.9
    assert np.abs(h["energy_error"][shear]).max() < 1e-3
    last = read_snapshot(out, -1)
    assert np.all((last["x"] >= 0.0) & (last["x"] < 0.06))  # periodic: none leaves the strip
    assert (tmp_path / "simple_shear.png").stat().st_size > 1000
