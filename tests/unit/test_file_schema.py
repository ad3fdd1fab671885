"""Self-describing files (crushsim.output.schema) and their reader, crushsim.open_run.

The run files are the session's tiny twins (conftest.py); the checkpoint is written once per
module by a run from their sample stopped shortly after it began.
"""

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

import crushsim
from crushsim.books import ENGINE_COLUMNS
from crushsim.breakage import EVENT_COLUMNS, INT_COLUMNS
from crushsim.cli import app
from crushsim.errors import InputError
from crushsim.output import schema
from crushsim.output.hdf5 import RunWriter, read_history
from crushsim.runfile import RunFileRefused, open_run
from crushsim.runner import RunInterrupted, run_scenario
from crushsim.scenario import load, with_settings
from crushsim.study import registry
from helpers import stop_at


@pytest.fixture(scope="module")
def checkpoint(tiny, tmp_path_factory) -> Path:
    """A checkpoint of the crushable twin, taken 1000 steps into its loading."""
    folder = tmp_path_factory.mktemp("checkpoint")
    sc = with_settings(load(tiny.scenario), ["output.checkpoint_every=500"])
    start = int(h5py.File(tiny.sample, "r")["state"].attrs["step"])
    with pytest.raises(RunInterrupted):
        run_scenario(sc, folder / "stopped.h5", plots=False, sample=tiny.sample,
                     progress=stop_at(start + 1000))
    path = folder / "stopped.checkpoints" / "latest.h5"
    assert path.is_file()
    return path


def datasets(path: Path) -> dict[str, h5py.Dataset]:
    found = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: found.__setitem__(name, dict(obj.attrs) | {
            "ndim": obj.ndim}) if isinstance(obj, h5py.Dataset) else None)
    return found


@pytest.mark.parametrize("which, fmt", [("crushable", "crushsim-run"),
                                        ("unbreakable", "crushsim-run"),
                                        ("sample", "crushsim-sample"),
                                        ("checkpoint", "crushsim-checkpoint")])
def test_every_dataset_has_units_and_a_description(tiny, checkpoint, which, fmt):
    path = checkpoint if which == "checkpoint" else getattr(tiny, which)
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == fmt
        assert f.attrs["format_version"] == schema.FORMAT_VERSION
    found = datasets(path)
    assert len(found) > 30
    for name, attrs in found.items():
        assert isinstance(attrs.get("units"), str), name
        assert attrs.get("description") and attrs["description"] != schema.UNDESCRIBED, name
    # the arrays whose columns are quantities of their own name them
    named = {name: list(attrs["columns"]) for name, attrs in found.items() if "columns" in attrs}
    if which == "sample":
        assert named["state/disks/pos"] == ["x", "y"]
        assert named["state/walls/seg"] == ["x0", "y0", "x1", "y1"]
    elif which == "checkpoint":
        assert named["disks/vel"] == ["vx", "vy"] and named["walls/cycle"][-1] == "direction"
    else:
        assert named["snapshots/000000/walls/seg"] == ["x0", "y0", "x1", "y1"]
        assert named["snapshots/000000/contacts/pairs"] == ["i", "j"]
        assert found["history/top_force"]["units"] == "N"


def test_the_schema_describes_every_column_a_study_or_the_engine_writes():
    columns = set(ENGINE_COLUMNS)
    for study in registry().values():
        columns |= set(study.columns)
    assert columns - set(schema.HISTORY) == set()
    assert set(EVENT_COLUMNS) == set(schema.TABLES["events/breakage"])
    assert INT_COLUMNS <= set(EVENT_COLUMNS)


def test_counts_are_integers_and_stages_are_named(tiny):
    rf = open_run(tiny.crushable)
    h = rf.history
    for column in ("step", "n_disks", "n_broken", "n_gen0", "stage"):
        assert h[column].dtype == np.int64, column
    for column in ("t", "top_force", "void_ratio", "energy_error"):
        assert h[column].dtype == np.float64, column
    assert rf.stage_names == {1: "compression"}  # a twin starts from the sample: the loading
    assert set(np.unique(h["stage"])) <= set(rf.stage_names)
    with h5py.File(tiny.crushable, "r") as f:
        assert list(f["history/stage"].attrs["stage_names"]) == ["compression"]
        assert f["snapshots/000000/disks/ids"].dtype == np.int64
        assert f["snapshots/000000/contacts/pairs"].dtype == np.int64


def test_a_plain_run_names_its_preparation_stages_too(tmp_path):
    sc = with_settings(load(Path(__file__).parents[2] / "scenarios" / "oedometer.toml"),
                       ["disks.count=40", "box.width=0.03", "output.history_every=500"])
    run_scenario(sc, tmp_path / "plain.h5", plots=False, max_steps=3000)
    rf = open_run(tmp_path / "plain.h5")
    assert rf.stage_names[0].startswith("settle")
    assert rf.stages[0][0] == 0


def test_samples_snapshots_and_checkpoints_share_the_disks_names(tiny, checkpoint):
    with h5py.File(tiny.crushable, "r") as run, h5py.File(tiny.sample, "r") as sample, \
            h5py.File(checkpoint, "r") as cp:
        snapshot = set(run["snapshots/000000/disks"])
        assert snapshot == {"pos", "vel", "spin", "radius", "ids", "generation", "parent",
                            "marked", "crushable"}
        assert snapshot <= set(sample["state/disks"]) and snapshot <= set(cp["disks"])
        assert set(run["snapshots/000000/walls"]) <= set(sample["state/walls"]) == set(cp["walls"])
        n = sample["state"].attrs["n"]
        np.testing.assert_array_equal(run["snapshots/000000/disks/radius"],
                                      sample["state/disks/radius"][:n])


def test_the_first_snapshot_of_each_twin_holds_the_samples_loaded_contacts(tiny):
    with h5py.File(tiny.sample, "r") as f:
        c, n = f["state/contacts"], int(f["state"].attrs["n"])
        loaded = int((c["fn"][: c["rowptr"][n]] != 0).sum())
        wall_loaded = int((c["wp_fn"][: c["wp_count"][0]] > 0).sum())
    assert loaded > 20
    for path in (tiny.crushable, tiny.unbreakable):
        snap = open_run(path).snapshot(0)
        assert len(snap["fn"]) == len(snap["pairs"]) == loaded
        assert len(snap["wp_fn"]) == wall_loaded


def test_open_run_reads_history_snapshots_events_and_attrs(tiny):
    rf = crushsim.open_run(tiny.crushable)
    assert isinstance(rf, crushsim.RunFile) and rf.format_version == schema.FORMAT_VERSION
    table = rf.history_table()
    assert table.dtype.names == tuple(rf.history) and len(table) == len(rf.history["t"]) > 10
    np.testing.assert_array_equal(table["top_force"], rf.history["top_force"])
    assert table["step"].dtype == np.int64
    assert rf.units("history/top_force") == "N" and "top wall" in rf.description(
        "history/top_force")
    assert rf.attrs["seed"] == rf.scenario.run.seed and rf.run["status"] == "completed"
    snaps = list(rf.iter_snapshots())
    assert len(snaps) == rf.snapshots >= 3
    last = snaps[-1]
    assert last["pos"].shape == (len(last["radius"]), 2) and last["pairs"].shape[1] == 2
    np.testing.assert_array_equal(last["x"], last["pos"][:, 0])  # format 1's names, kept
    np.testing.assert_array_equal(last["pair_j"], last["pairs"][:, 1])
    assert last["walls"] is last["seg"]
    events = rf.events
    assert len(events["id"]) == rf.run["n_broken"] > 0 and events["generation"].dtype.kind == "i"
    assert rf.history["n_broken"][-1] == len(events["id"])
    assert open_run(tiny.unbreakable).events == {}


def test_a_moved_folder_still_finds_the_sample(tiny, tmp_path):
    moved = tmp_path / "elsewhere" / "deeper"
    moved.mkdir(parents=True)
    for path in (tiny.crushable, tiny.sample):
        shutil.copy(path, moved / path.name)
    rf = open_run(moved / tiny.crushable.name)
    assert rf.run["sample"] == tiny.sample.name  # relative to the run file's folder
    assert rf.sample_path == (moved / tiny.sample.name).resolve() and rf.sample_path.is_file()
    assert open_run(tiny.crushable).sample_path == tiny.sample.resolve()


def write_format_1(path: Path, toml: str) -> None:
    """A run file as crushsim wrote them before the format was kept: flat snapshot names,
    float64 counts, the sample path as given, no units."""
    with h5py.File(path, "w") as f:
        f.create_group("scenario").attrs.update(
            toml=toml, crushsim_version="0.0.9")
        f.create_group("run").attrs.update(status="completed", sample="results/old_sample.h5")
        f["history/step"] = np.array([0.0, 10.0])
        f["history/stage"] = np.array([0.0, 1.0])
        g = f.create_group("snapshots/000000")
        g.attrs.update(step=10, t=0.5)
        g["x"], g["y"], g["r"] = np.array([0.0, 1.0]), np.array([2.0, 3.0]), np.array([0.5, 0.5])
        g["vx"], g["vy"] = np.zeros(2), np.ones(2)
        g["id"] = np.array([0, 1])
        g["pair_i"], g["pair_j"], g["fn"] = np.array([0]), np.array([1]), np.array([4.0])
        g["walls"] = np.array([[0.0, 0.0, 1.0, 0.0]])


def test_files_of_format_1_read_in_the_names_of_now(tiny, tmp_path):
    path = tmp_path / "old.h5"
    write_format_1(path, tiny.scenario.read_text())
    rf = open_run(path)
    assert rf.format_version == 1 and rf.stage_names == {}
    snap = rf.snapshot(0)
    np.testing.assert_array_equal(snap["pos"], [[0.0, 2.0], [1.0, 3.0]])
    np.testing.assert_array_equal(snap["vel"], [[0.0, 1.0], [0.0, 1.0]])
    np.testing.assert_array_equal(snap["pairs"], [[0, 1]])
    assert snap["radius"].tolist() == [0.5, 0.5] and snap["seg"].shape == (1, 4)
    assert snap["step"] == 10.0
    assert rf.sample_path == Path("results/old_sample.h5")  # as given: where the run began
    assert read_history(path)["step"].dtype == np.float64


@pytest.mark.parametrize("what, message", [
    ("missing", "no such run file"), ("text", "not a readable HDF5 file"),
    ("sample", "is a recorded sample"), ("checkpoint", "is a checkpoint"),
    ("foreign", "not a run file of crushsim run"), ("newer", "written by a newer crushsim")])
def test_open_run_refuses_what_it_cannot_read_and_says_why(tiny, checkpoint, tmp_path, what,
                                                          message):
    path = {"sample": tiny.sample, "checkpoint": checkpoint}.get(what, tmp_path / "x.h5")
    if what == "text":
        path.write_text("not hdf5\n")
    elif what == "foreign":
        with h5py.File(path, "w") as f:
            f["data"] = np.arange(3)
    elif what == "newer":
        shutil.copy(tiny.crushable, path)
        with h5py.File(path, "r+") as f:
            f.attrs["format_version"] = schema.FORMAT_VERSION + 1
    with pytest.raises(RunFileRefused, match=message):
        open_run(path)


def test_analyze_reads_through_open_run_and_refuses_a_sample_plainly(tiny, tmp_path):
    from crushsim.analysis import report

    assert report.open_run is crushsim.open_run and report.RunFile is crushsim.RunFile
    result = CliRunner().invoke(app, ["analyze", str(tiny.sample), "-o", str(tmp_path)])
    assert result.exit_code == 2
    assert "is a recorded sample" in result.output and "Traceback" not in result.output


def test_a_history_count_that_is_not_whole_is_refused(tmp_path):
    with RunWriter(tmp_path / "c.h5", "seed = 1", {}) as w:
        w.append_history({"t": 0.0, "n_disks": 3.0})
        w.append_history({"t": 0.1, "n_disks": 2.5})
        with pytest.raises(ValueError, match="'n_disks' is a count"):
            w.flush()
        w._pending.clear()  # so that closing does not try again


def test_a_resumed_run_keeps_its_stage_names_and_counts(tiny, checkpoint, tmp_path):
    folder = tmp_path / "resumed"
    shutil.copytree(checkpoint.parents[1], folder)  # the stopped run and its checkpoint
    sc = with_settings(load(tiny.scenario), ["output.checkpoint_every=500"])
    run_scenario(sc, folder / "stopped.h5", plots=False, sample=tiny.sample, resume=True,
                 max_steps=4000)  # a few rows on: the stage names and dtypes carried
    resumed, whole = open_run(folder / "stopped.h5"), open_run(tiny.crushable)
    assert resumed.run["resumed_at_step"] > 0
    assert resumed.stage_names == whole.stage_names == {1: "compression"}
    n = len(resumed.history["step"]) - 1  # the last row is the step limit's, off the interval
    assert n >= 20
    for column in ("step", "n_disks", "n_broken", "top_force"):
        assert resumed.history[column].dtype == whole.history[column].dtype
        np.testing.assert_array_equal(resumed.history[column][:n], whole.history[column][:n])


def test_a_run_file_of_another_format_is_not_written_on(tiny, tmp_path):
    path = tmp_path / "old.h5"
    write_format_1(path, tiny.scenario.read_text())
    with pytest.raises(InputError, match="format version 1.*--overwrite"):
        RunWriter.reopen(path)
    RunWriter.reopen(shutil.copy(tiny.crushable, tmp_path / "now.h5")).close()  # this one's
    assert not (tmp_path / "old.h5.lock").exists()


def test_a_damaged_history_is_refused(tiny, tmp_path):
    from crushsim.runfile import RunFileDamaged

    path = shutil.copy(tiny.crushable, tmp_path / "damaged.h5")
    with h5py.File(path, "r+") as f:
        f["history/step"][3] = 0
    with pytest.raises(RunFileDamaged, match="steps /history/step go back"):
        open_run(path)
