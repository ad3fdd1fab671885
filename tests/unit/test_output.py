"""Tests of crushsim.output: HDF5 writer and readers, XDMF sidecar, figures."""

import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from crushsim import __version__
from crushsim.output.hdf5 import (RunFileBusy, RunWriter, in_progress, read_attrs, read_history,
                                  read_snapshot, snapshot_count)
from crushsim.output.plots import plot_run, save_figure, snapshot_figure, study_figures
from crushsim.study import registry
from crushsim.output.xdmf import write_xdmf

TOML = '[run]\nname = "tiny"\nprotocol = "oedometer"\nseed = 3\n'


def three_disk_snapshot(shift=0.0):
    """Three disks in a row on a floor, two loaded contacts, one wall contact."""
    return {
        "x": np.array([0.0, 2.0, 4.0]) + shift,
        "y": np.array([1.0, 1.0, 1.0]),
        "r": np.array([1.0, 1.0, 1.0]),
        "vx": np.zeros(3), "vy": np.array([0.0, -0.1, 0.0]), "spin": np.zeros(3),
        "id": np.array([0, 1, 2], dtype=np.int64),
        "generation": np.array([0, 1, 3], dtype=np.int64),
        "parent": np.array([-1, -1, -1], dtype=np.int64),
        "pair_i": np.array([0, 1], dtype=np.int64), "pair_j": np.array([1, 2], dtype=np.int64),
        "fn": np.array([10.0, 2.5]), "fs": np.array([0.1, 0.0]),
        "wall_i": np.array([1], dtype=np.int64), "wall_w": np.array([0], dtype=np.int64),
        "wall_fn": np.array([4.0]), "wall_fs": np.array([0.0]),
        "walls": np.array([[-1.0, 0.0, 5.0, 0.0], [-1.0, 0.0, -1.0, 3.0]]),
    }


def synthetic_history(n=50):
    force = np.linspace(0.0, 1e4, n)
    e = 0.3 - 0.05 * force / 1e4
    return {"t": np.linspace(0, 1, n), "top_force": force, "void_ratio": e,
            "void_ratio_upper": e + 0.01, "void_ratio_lower": e - 0.01}


@pytest.fixture
def run_file(tmp_path):
    path = tmp_path / "runs" / "tiny.h5"
    with RunWriter(path, TOML, {"seed": 3, "name": "tiny", "protocol": "oedometer"}) as w:
        for k in range(5):
            w.append_history({"t": 0.1 * k, "top_force": 100.0 * k, "void_ratio": 0.3 - 0.01 * k})
        w.write_snapshot(0, 0.0, three_disk_snapshot())
        w.write_snapshot(400, 0.4, three_disk_snapshot(shift=0.5))
    return path


def test_round_trip(run_file):
    history = read_history(run_file)
    assert set(history) == {"t", "top_force", "void_ratio"}
    np.testing.assert_allclose(history["top_force"], [0, 100, 200, 300, 400])
    assert history["t"].dtype == np.float64
    assert snapshot_count(run_file) == 2
    last = read_snapshot(run_file)
    assert last["step"] == 400.0 and last["t"] == pytest.approx(0.4)
    np.testing.assert_array_equal(last["x"], three_disk_snapshot(0.5)["x"])
    first = read_snapshot(run_file, 0)
    assert first["generation"].dtype == np.int64 and first["walls"].shape == (2, 4)
    with pytest.raises(IndexError):
        read_snapshot(run_file, 2)
    attrs = read_attrs(run_file, "scenario")
    assert attrs == {"toml": TOML, "crushsim_version": __version__, "seed": 3, "name": "tiny", "protocol": "oedometer"}


def test_snapshot_names_and_compression(tmp_path):
    path = tmp_path / "big.h5"
    with RunWriter(path, TOML, {}) as w:
        w.write_snapshot(7, 1e-3, {"x": np.arange(5000.0), "y": np.arange(5000.0),
                                   "r": np.arange(10.0)})
        with pytest.raises(ValueError, match="x and y of one length"):
            w.write_snapshot(8, 2e-3, {"x": np.arange(5.0), "y": np.arange(4.0)})
        with pytest.raises(ValueError, match="not in the file schema"):
            w.write_snapshot(8, 2e-3, {"colour": np.arange(5.0)})
    with h5py.File(path, "r") as f:
        assert list(f["snapshots"]) == ["000000"]
        assert f["snapshots/000000/disks/pos"].shape == (5000, 2)
        assert f["snapshots/000000/disks/pos"].compression == "gzip"
        assert f["snapshots/000000/disks/radius"].compression is None
        assert f["snapshots/000000"].attrs["step"] == 7


def test_tables_append_and_attrs(tmp_path):
    path = tmp_path / "t.h5"
    with RunWriter(path, TOML, {"seed": 1}) as w:
        w.write_table("events/breakage", {"step": np.array([10, 20]), "r": np.array([1e-3, 2e-3])})
        w.write_table("events/breakage", {"step": np.array([30]), "r": np.array([5e-4])})
        with pytest.raises(ValueError):
            w.write_table("events/breakage", {"step": np.array([40])})
        w.set_attrs("results", peak_friction=0.61, label="dense")
        w.set_attrs("scenario", note="added later")
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f["events/breakage/step"][()], [10, 20, 30])
        np.testing.assert_allclose(f["events/breakage/r"][()], [1e-3, 2e-3, 5e-4])
        assert f["events/breakage/step"].dtype.kind == "i"
    assert read_attrs(path, "results") == {"peak_friction": 0.61, "label": "dense"}
    assert read_attrs(path, "scenario")["note"] == "added later"


def test_overwrite_refused(run_file):
    with pytest.raises(FileExistsError, match="--overwrite"):
        RunWriter(run_file, TOML, {})
    with RunWriter(run_file, TOML, {"seed": 9}, overwrite=True) as w:
        w.append_history({"t": 0.0})
    assert read_attrs(run_file, "scenario")["seed"] == 9
    assert snapshot_count(run_file) == 0


def test_a_lock_taken_on_a_lock_file_its_holder_just_removed_is_taken_again(tmp_path,
                                                                          monkeypatch):
    # the holder lets go (removes the lock file, then closes it) between this run's open and
    # its flock: that flock succeeds on a file no other run can see, so it must not be kept
    import fcntl

    from crushsim.output import hdf5

    original = fcntl.flock

    path = tmp_path / "race.h5"
    lock_path = tmp_path / "race.h5.lock"
    taken = []

    def flock(f, how):
        if not taken:
            lock_path.unlink()  # the holder's release, at the worst moment
        taken.append(os.fstat(f.fileno()).st_ino)
        return original(f, how)

    monkeypatch.setattr(hdf5.fcntl, "flock", flock)
    lock = hdf5._take_lock(path)
    try:
        assert len(taken) == 2  # the first lock, on the removed file, was given up
        assert os.stat(lock_path).st_ino == os.fstat(lock.fileno()).st_ino == taken[1]
    finally:
        monkeypatch.undo()
        hdf5._release_lock(lock)
    assert not lock_path.exists()


def test_a_run_file_being_written_is_not_touched_by_a_second_writer(tmp_path):
    """HDF5 empties a file opened for writing before it takes its own lock (and takes none where
    file locking is off): the writer's own lock refuses the second run before that."""
    path = tmp_path / "busy.h5"
    with RunWriter(path, TOML, {"seed": 1}) as first:
        first.append_history({"t": 1.0})
        first.flush()
        for again in (lambda: RunWriter(path, TOML, {}, overwrite=True),
                      lambda: RunWriter.reopen(path)):
            with pytest.raises(RunFileBusy, match="another crushsim run"):
                again()
        first.append_history({"t": 2.0})
    assert list(read_history(path)["t"]) == [1.0, 2.0]
    assert read_attrs(path, "scenario")["seed"] == 1
    assert not (tmp_path / "busy.h5.lock").exists()  # released and removed with the file
    second = RunWriter(path, TOML, {"seed": 2}, overwrite=True)  # free again
    second.close()  # not over: the run it began stays under its partial name
    assert read_attrs(path, "scenario")["seed"] == 1
    assert read_attrs(in_progress(path), "scenario")["seed"] == 2
    RunWriter.reopen(path).close(final=True)  # over: into place
    assert read_attrs(path, "scenario")["seed"] == 2 and not in_progress(path).exists()


def test_history_keys_fixed_by_first_row(tmp_path):
    with RunWriter(tmp_path / "k.h5", TOML, {}) as w:
        w.append_history({"t": 0.0, "top_force": 1.0})
        with pytest.raises(ValueError, match="missing"):
            w.append_history({"t": 0.1})
        with pytest.raises(ValueError, match="extra"):
            w.append_history({"t": 0.1, "top_force": 2.0, "void_ratio": 0.3})
        w.append_history({"top_force": 2.0, "t": 0.1})  # order does not matter
    np.testing.assert_allclose(read_history(tmp_path / "k.h5")["top_force"], [1.0, 2.0])


def test_killed_run_leaves_readable_file(tmp_path):
    path = tmp_path / "killed.h5"
    script = textwrap.dedent(f"""
        import os
        import numpy as np
        from crushsim.output.hdf5 import RunWriter
        w = RunWriter({str(path)!r}, "seed = 1", {{"seed": 1}})
        for k in range(7):
            w.append_history({{"t": 0.1 * k, "top_force": float(k)}})
        w.write_snapshot(3, 0.3, {{"x": np.arange(3.0), "y": np.zeros(3), "r": np.ones(3)}})
        os._exit(0)  # no close, no flush at exit
    """)
    subprocess.run([sys.executable, "-c", script], check=True, cwd=Path(__file__).parents[2])
    assert not path.exists()  # a killed run is left under its partial name
    path = in_progress(path)
    history = read_history(path)
    np.testing.assert_allclose(history["top_force"], np.arange(7.0))
    assert snapshot_count(path) == 1
    assert read_snapshot(path)["step"] == 3.0


def test_xdmf_references_existing_datasets(run_file):
    xdmf = write_xdmf(run_file)
    assert xdmf == run_file.with_suffix(".xdmf") and xdmf.exists()
    root = ET.parse(xdmf).getroot()
    grids = root.findall("./Domain/Grid/Grid")  # one spatial collection per snapshot
    assert len(grids) == snapshot_count(run_file) == 2
    assert [float(g.find("Time").get("Value")) for g in grids] == [0.0, 0.4]
    items = root.iter("DataItem")
    with h5py.File(run_file, "r") as f:
        for grid in grids:
            disks, contacts, walls = grid.findall("Grid")
            assert [g.get("Name") for g in (disks, contacts, walls)] == ["disks", "contacts",
                                                                         "walls"]
            assert disks.find("Topology").get("NumberOfElements") == "3"
            assert contacts.find("Topology").get("NumberOfElements") == "2"
            assert walls.find("Topology").get("NumberOfElements") == "2"
            assert {a.get("Name") for a in disks.findall("Attribute")} >= {
                "radius", "generation", "id", "velocity"}
        for item in items:
            file_name, dataset = item.text.split(":")
            assert file_name == run_file.name
            assert dataset in f
            shape = [int(n) for n in item.get("Dimensions").split()]
            assert np.prod(shape) == f[dataset].size  # walls/seg (W, 4) is read as (2W, 2)
            if not dataset.endswith("walls/seg"):
                assert tuple(shape) == f[dataset].shape


def test_figures_written(tmp_path):
    from helpers import tiny_text

    from crushsim.scenario import loads

    sc = loads(tiny_text())
    assert study_figures(registry()["oedometer"], synthetic_history()) == []  # no box width
    ((suffix, fig),) = study_figures(registry()["oedometer"], synthetic_history(), sc)
    assert suffix == "compression"
    ax = fig.axes[0]
    assert ax.get_xlabel() == "vertical stress [kPa]" and ax.get_xscale() == "log"
    curves = ax.get_lines()[:3]  # the platen's first row carries no load: not on a log axis
    np.testing.assert_allclose(curves[0].get_xdata(),
                               synthetic_history()["top_force"][1:] / sc.box.width / 1e3)
    assert [t.get_text() for t in ax.texts] == ["unbreakable: no crushing yield"]
    p1 = save_figure(fig, tmp_path / "figs" / "fv.png")
    p2 = save_figure(snapshot_figure(three_disk_snapshot(), title="three disks"), tmp_path / "figs" / "snap.png")
    for p in (p1, p2):
        assert p.exists() and p.stat().st_size > 1000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_snapshot_figure_without_contacts():
    snap = {k: v for k, v in three_disk_snapshot().items() if k in ("x", "y", "r")}
    fig = snapshot_figure(snap)
    assert fig.axes[0].get_aspect() == 1.0


def test_plot_run(run_file, tmp_path):
    paths = plot_run(run_file, tmp_path / "plots")  # a scenario without its box: no stress
    assert [p.name for p in paths] == ["tiny_snapshot.png", "tiny_velocity.png"]
    assert all(p.stat().st_size > 0 for p in paths)
    from helpers import tiny_text

    path = tmp_path / "whole.h5"
    with RunWriter(path, tiny_text(), {"name": "whole"}) as w:
        for k in range(5):
            w.append_history({"t": 0.1 * k, "top_force": 100.0 * k, "void_ratio": 0.3 - 0.01 * k})
    paths = plot_run(path, tmp_path / "plots")
    assert [p.name for p in paths] == ["whole_compression.png"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_plot_run_without_force_history(tmp_path):
    path = tmp_path / "nf.h5"
    with RunWriter(path, TOML, {}) as w:
        w.append_history({"t": 0.0})
        w.write_snapshot(0, 0.0, three_disk_snapshot())
    assert [p.name for p in plot_run(path, tmp_path)] == ["nf_snapshot.png", "nf_velocity.png"]


@pytest.mark.parametrize("status, label", [
    ("unstable", "unstable at step 400: the run stopped there, and its curves end early"),
    ("step limit reached", "step limit reached at step 400: a partial run"),
    ("completed", None)])
def test_the_figures_of_a_run_that_stopped_early_say_so(tmp_path, monkeypatch, status, label):
    from helpers import tiny_text

    from crushsim.output import plots

    path = tmp_path / "early.h5"
    with RunWriter(path, tiny_text(), {"name": "early"}) as w:
        for k in range(5):
            w.append_history({"t": 0.1 * k, "step": 100 * k, "top_force": 100.0 * k,
                              "void_ratio": 0.3 - 0.01 * k})
        w.write_snapshot(400, 0.4, three_disk_snapshot())
        w.set_attrs("run", status=status)
    feet = {}

    def keep(fig, where):
        feet[where.name] = [t.get_text() for t in fig.texts]
        return where

    monkeypatch.setattr(plots, "save_figure", keep)
    names = [p.name for p in plots.plot_run(path, tmp_path)]
    assert names == ["early_compression.png", "early_snapshot.png", "early_velocity.png"]
    for name in names:
        marks = [t for t in feet[name] if "partial run" in t or "stopped there" in t]
        assert marks == ([label] if label else [])


def test_the_size_distribution_is_the_crushable_materials():
    # a pavement's wheel (radius 10, "crushable" 0) would hold 96 % of the mass: the curve
    # is the grains' alone, mass finer than d from the grading's own rule
    from crushsim.measures import grading
    from crushsim.output.plots import size_distribution_figure

    snap = three_disk_snapshot()
    snap["r"] = np.array([1.0, 0.5, 10.0])
    snap["crushable"] = np.array([1, 1, 0], dtype=np.int8)
    fig = size_distribution_figure([snap], ["last"])
    line = fig.axes[0].get_lines()[0]
    d, finer = grading.size_distribution(np.array([1.0, 0.5]), by="mass")
    np.testing.assert_allclose(line.get_xdata(), np.concatenate(([d[0]], d)) * 1e3)
    np.testing.assert_allclose(line.get_ydata(), [0.0, 20.0, 100.0])  # 0.25 of 1.25 is 20 %
    assert max(line.get_xdata()) == 2000.0  # mm: the largest grain, not the wheel
