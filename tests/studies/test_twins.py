"""Crushable and unbreakable twins from one recorded sample; reproducible event tables."""

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.output.hdf5 import read_attrs, read_history, read_snapshot

runner = CliRunner()


def events(path):
    with h5py.File(path) as f:
        return {k: v[()] for k, v in f["events/breakage"].items()}


@pytest.fixture
def twins(tiny):
    """The session's tiny twins (conftest.py): scenario, crushable, unbreakable, sample."""
    return tiny.scenario, tiny.crushable, tiny.unbreakable, tiny.sample


def test_twins_start_from_the_identical_sample(twins):
    _, crush, plain, sample = twins
    a, b = read_attrs(crush, "run"), read_attrs(plain, "run")
    assert (a["twin"], b["twin"]) == ("crushable", "unbreakable")
    assert a["sample"] == b["sample"] == sample.name  # beside them: relative to their folder
    assert a["sample_sha256"] == b["sample_sha256"]
    first_a, first_b = read_snapshot(crush, 0), read_snapshot(plain, 0)
    for key in ("x", "y", "r", "vx", "vy", "spin", "fs"):
        np.testing.assert_array_equal(first_a[key], first_b[key])
    with h5py.File(crush) as f, h5py.File(plain) as g:
        assert "breakage = " not in g["scenario"].attrs["toml"].replace("[breakage]", "breakage = ")
        assert "[breakage]" in f["scenario"].attrs["toml"]


def test_crushable_twin_breaks_as_the_criterion_says(twins):
    _, crush, plain, _ = twins
    ev = events(crush)
    assert len(ev["id"]) >= 1
    assert np.all(ev["coordination"] <= 3)
    assert np.all(ev["sigma_t"] >= ev["sigma_max"])
    h, u = read_history(crush), read_history(plain)
    assert h["n_broken"][-1] == len(ev["id"])
    m0 = h["n_gen0"][0]
    assert m0 == 40 and h["n_gen0"][-1] == 40 - np.sum(ev["generation"] == 0)
    assert h["dt"][-1] < h["dt"][0]
    assert "n_broken" not in u  # the unbreakable twin carries no breakage columns
    assert np.all(np.abs(h["energy_error"]) < 0.01)


def test_same_sample_and_seed_give_the_same_event_table(twins, tmp_path):
    scenario, crush, _, sample = twins
    again = tmp_path / "again.h5"
    result = runner.invoke(app, ["run", str(scenario), "-o", str(again), "--sample", str(sample),
                                 "--no-plots"])
    assert result.exit_code == 0, result.output
    first, second = events(crush), events(again)
    assert first.keys() == second.keys()
    for key in first:
        np.testing.assert_array_equal(first[key], second[key])
