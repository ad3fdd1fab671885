"""The four field studies end to end, shrunk to seconds: every stage of each procedure runs,
both twins, and the histories, tables and notes say what the full runs report."""

import h5py
import numpy as np
import pytest

from crushsim.output.hdf5 import read_attrs, read_history
from crushsim.runner import run_scenario, run_twins
from helpers import SHRINK, shrunk


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """name -> (scenario, crushable file, unbreakable file), each study run once, on demand."""
    done = {}

    def get(name):
        if name not in done:
            sc = shrunk(name)
            out = tmp_path_factory.mktemp(name) / f"{name}.h5"
            crushable, unbreakable = run_twins(sc, out, plots=False)
            done[name] = sc, crushable.path, unbreakable.path
        return done[name]

    return get


@pytest.fixture(params=sorted(SHRINK))
def study(request, studies):
    return (request.param, *studies(request.param))


def test_both_twins_complete_from_one_sample(study):
    name, sc, crushable, unbreakable = study
    a, b = read_attrs(crushable, "run"), read_attrs(unbreakable, "run")
    assert a["status"] == b["status"] == "completed"
    assert a["sample_sha256"] == b["sample_sha256"]
    assert b["n_broken"] == 0
    for path in (crushable, unbreakable):
        error = read_history(path)["energy_error"]
        assert np.abs(error).max() < 1e-2


def test_construction_notes(study):
    name, sc, crushable, _ = study
    run = read_attrs(crushable, "run")
    thickness, weight = run["layer_thickness"], run["unit_weight"]
    solid = sc.disks.density * sc.gravity.g
    assert 0.02 < thickness < sc.box.height
    assert 0.6 * solid < weight < 0.95 * solid  # a packing of disks, porosity 5-40 %
    if name in ("footing", "ballast"):
        assert run["embedding_deleted"] > 0
    if name == "pile":  # compacted with friction, then again without: it went further down
        assert run["first_compaction_travel"] > 0 and run["second_compaction_travel"] > 0


def stage(history, k=1):
    return {key: v[history["stage"] == k] for key, v in history.items()}


def test_pile_resistance(studies):
    sc, crushable, unbreakable = studies("pile")
    for path in (crushable, unbreakable):
        h = stage(read_history(path))
        assert h["penetration"][-1] >= sc.pile.penetration
        assert h["tip_force"][-1] > 0 and h["shaft_force"][-1] >= 0
        np.testing.assert_allclose(h["pile_force"], h["tip_force"] + h["shaft_force"])


def test_footing_settlement_and_grid(studies):
    sc, crushable, unbreakable = studies("footing")
    for path in (crushable, unbreakable):
        h = stage(read_history(path))
        assert h["settlement"][-1] >= sc.footing.settlement
        assert h["footing_pressure"].max() > 0
        np.testing.assert_allclose(h["footing_pressure"], h["footing_force"] / sc.footing.width)
        with h5py.File(path) as f:
            marked = f["snapshots"][sorted(f["snapshots"])[-1]]["disks/marked"][()]
        assert set(np.unique(marked)) == {1, 2}  # the checkerboard


def test_ballast_cycles(studies):
    sc, crushable, unbreakable = studies("ballast")
    for path in (crushable, unbreakable):
        with h5py.File(path) as f:
            cycles = {k: v[()] for k, v in f["events/cycles"].items()}
        assert list(cycles["cycle"]) == list(range(1, sc.ballast.cycles + 1))
        assert np.all(cycles["max_disp"] >= cycles["permanent_deformation"])
        assert np.all(cycles["permanent_deformation"] > 0)  # below the seated level
        h = stage(read_history(path))
        assert h["sleeper_force"].max() <= 1.2 * sc.ballast.cycle_force


def test_pavement_passes(studies):
    sc, crushable, unbreakable = studies("pavement")
    cfg = sc.pavement
    for path in (crushable, unbreakable):
        with h5py.File(path) as f:
            passes = {k: v[()] for k, v in f["events/passes"].items()}
        assert list(passes["pass"]) == list(range(cfg.passes + 1))
        assert list(passes["force"]) == [cfg.seating_force] + [cfg.wheel_force] * cfg.passes
        h = stage(read_history(path))
        assert h["n_bonds"][-1] == read_attrs(path, "run")["n_bonds"]  # strong enough: none broke
        assert h["wheel_x"].min() < cfg.wheel_margin + cfg.wheel_radius + 1e-3
        assert h["wheel_x"].max() >= sc.box.width - cfg.wheel_margin - cfg.wheel_radius
        rolling = h["wheel_load"] > 0.9 * cfg.wheel_force
        assert rolling.any()  # the asphalt carries the wheel's force


@pytest.mark.parametrize("name", sorted(SHRINK))
def test_a_single_crushable_run_goes_through_every_stage(name, tmp_path):
    """Without --twins the construction stages write history too: its columns stay the same
    from the first row to the last."""
    sc = shrunk(name)
    summary = run_scenario(sc, tmp_path / f"{name}.h5", plots=False)
    assert summary.status == "completed"
    history = read_history(summary.path)
    assert len({len(v) for v in history.values()}) == 1
    assert set(history["stage"]) == {0.0, 1.0}
