"""Long physics checks for `make validate` (marked slow, left out of `make test`)."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from crushsim.output.hdf5 import read_attrs, read_history
from crushsim.runner import run_twins
from crushsim.scenario import load

ROOT = Path(__file__).parents[2]


@pytest.mark.slow
def test_oedometer_twins(tmp_path):
    out = tmp_path / "oedometer.h5"
    run_twins(load(ROOT / "scenarios" / "oedometer.toml"), out, plots=False)
    crush, plain = read_history(out), read_history(tmp_path / "oedometer_unbreakable.h5")
    for h in (crush, plain):
        loading = h["stage"] == 1
        assert h["top_force"][loading][-1] >= 5e4
        assert h["void_ratio"][loading][-1] < h["void_ratio"][loading][0]
        assert np.abs(h["energy_error"]).max() < 0.01
    with h5py.File(out) as f:
        ev = {k: v[()] for k, v in f["events/breakage"].items()}
    top = np.interp(ev["step"], crush["step"], crush["top_y"])
    assert np.mean(ev["y"] > 0.5 * top) > 0.5  # crushing concentrates in the upper part
    assert np.all(ev["coordination"] <= 3) and np.all(ev["sigma_t"] >= ev["sigma_max"])
    assert crush["void_ratio"][-1] < plain["void_ratio"][-1]  # crushing compresses more
    assert read_attrs(out, "run")["sample_sha256"] == read_attrs(
        tmp_path / "oedometer_unbreakable.h5", "run")["sample_sha256"]
