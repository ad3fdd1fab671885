"""Biaxial: the servos reach and hold sigma3; the deviator and friction angle come out."""

import dataclasses
from pathlib import Path

import numpy as np

from crushsim.output.hdf5 import read_history
from crushsim.runner import run_scenario
from crushsim.scenario import loads

ROOT = Path(__file__).parents[2]


def test_isotropic_compression_then_shear_holding_sigma3(tmp_path):
    text = (ROOT / "scenarios" / "biaxial_500kPa.toml").read_text()
    text = text.replace("count = 165", "count = 60").replace("height = 0.13", "height = 0.06")
    text = text.replace("axial_strain = 0.4", "axial_strain = 0.03")
    text = text.replace('axial_speed = "1e-7 m/step"', 'axial_speed = "5e-7 m/step"')
    out = tmp_path / "biax.h5"
    sc = dataclasses.replace(loads(text + "\n[settle]\nratio = 1e-2\n"), breakage=None)
    run_scenario(sc, out, plots=True)  # the mechanics alone: the unbreakable twin
    h = read_history(out)
    iso, shear = h["stage"] == 1, h["stage"] == 2
    assert h["sigma_target"][iso].max() == 5e5  # passed 1e5 on the way
    assert np.any(np.isclose(h["sigma_target"][iso], 1e5))
    end_iso = np.flatnonzero(iso)[-1]
    assert abs(h["sigma_xx"][end_iso] / 5e5 - 1) < 0.01 and abs(h["sigma_yy"][end_iso] / 5e5 - 1) < 0.01
    assert h["void_ratio"][iso][-1] < h["void_ratio"][iso][0]
    assert h["axial_strain"][shear][-1] >= 0.03
    off = np.abs(h["sigma_xx"][shear] / 5e5 - 1)  # the sides hold sigma3 (breaks jolt them)
    assert np.median(off) < 0.01 and np.mean(off < 0.05) > 0.9
    assert h["deviator"][shear].max() > 1e5 and 0 < np.nanmax(h["sin_phi"][shear]) < 1
    assert (tmp_path / "biax_biaxial.png").stat().st_size > 1000


def test_the_isotropic_test_compresses_after_its_twins_sample(tmp_path):
    """With axial_strain = 0 the compression is the study: the twins' sample is the settled one
    and each twin compresses it itself (the crushable one with breakage on)."""
    from crushsim.output.states import load_state
    from crushsim.runner import run_twins

    text = (ROOT / "scenarios" / "biaxial_isotropic.toml").read_text()
    text = text.replace("count = 165", "count = 60").replace("height = 0.13", "height = 0.06")
    text = text.replace("confining_stress = 1.8e6", "confining_stress = 5e5")
    crushable, unbreakable = run_twins(loads(text + "\n[settle]\nratio = 1e-2\n"),
                                       tmp_path / "iso.h5", plots=False)
    _, walls, _, _ = load_state(tmp_path / "iso_sample.h5")
    assert not walls.servo_force.any()  # servos armed, nothing compressed yet
    for summary in (crushable, unbreakable):
        h = read_history(summary.path)
        assert h["sigma_target"].max() == 5e5 and np.any(np.isclose(h["sigma_target"], 1e5))
        assert h["void_ratio"][-1] < h["void_ratio"][0]
