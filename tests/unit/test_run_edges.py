"""The edges of a run (issue 20): a crash is recorded as failed and no command takes it for a
finished run; an output that would collide with a file of the run's or the user's is refused up
front, without a log; a sample is checked against the scenario. File handling on the session's
tiny twins (conftest.py) and runs of a few hundred steps from their sample."""

import dataclasses
import shutil

import h5py
import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.output.hdf5 import read_attrs
from crushsim.runner import finished_run, run_scenario
from crushsim.scenario import load
from crushsim.stages import Stage
from crushsim.study import registry
from helpers import SCENARIOS, tmpfs

runner = CliRunner()


def one_line_error(result, code: int) -> str:
    """The single 'error: ...' line of a command that ended with exit status ``code``."""
    assert result.exit_code == code, result.output
    assert "Traceback" not in result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    return lines[0]


@pytest.fixture
def broken_protocol(monkeypatch):
    """The oedometer with a loading stage that dies of a bug after 300 steps."""
    def broken(sim, finished):
        raise ValueError("a bug in a protocol")

    monkeypatch.setitem(registry(), "oedometer", dataclasses.replace(
        registry()["oedometer"], load=lambda sc: [Stage("broken", lambda sim: 300, end=broken)]))


def test_a_crash_is_one_line_a_failed_file_and_a_traceback_in_the_log(tiny, tmp_path,
                                                                       broken_protocol):
    out = tmp_path / "crash.h5"
    args = ["run", str(tiny.scenario), "--sample", str(tiny.sample), "-o", str(out), "--quiet",
            "--no-plots"]
    line = one_line_error(runner.invoke(app, args), 1)
    assert "unexpected ValueError: a bug in a protocol" in line and "crash.log" in line
    run = read_attrs(out, "run")
    assert run["status"] == "failed" and run["message"] == "ValueError: a bug in a protocol"
    assert finished_run(out) is None
    assert "Traceback" in out.with_suffix(".log").read_text()
    # --resume does not take it for finished ("completed: 0 steps") but says it failed
    again = one_line_error(runner.invoke(app, [*args, "--resume"]), 2)
    assert "failed (ValueError: a bug in a protocol)" in again and "--overwrite" in again
    # analyze refuses it
    refused = one_line_error(runner.invoke(app, ["analyze", str(out), "--out",
                                                 str(tmp_path / "a")]), 2)
    assert "the run failed" in refused and not (tmp_path / "a").exists()


def test_a_sweep_runs_a_failed_variant_again_and_a_bug_is_its_row(tiny, tmp_path,
                                                                  broken_protocol):
    from crushsim.sweep import run_to_end

    sc = load(tiny.scenario)
    path = tmp_path / "variant.h5"
    with pytest.raises(ValueError):
        run_scenario(sc, path, sample=tiny.sample, plots=False)
    done = run_to_end(sc, path, sample=tiny.sample)  # not skipped: run again, and failed again
    assert done == {"skipped": False, "failed": "ValueError: a bug in a protocol"}
    assert read_attrs(path, "run")["status"] == "failed"


def test_a_sample_of_another_protocol_is_refused_before_anything_is_written(tiny, tmp_path):
    scenario = tmp_path / "shear.toml"
    shutil.copy(SCENARIOS / "direct_shear.toml", scenario)
    out = tmp_path / "shear.h5"
    line = one_line_error(runner.invoke(app, ["run", str(scenario), "--sample", str(tiny.sample),
                                              "-o", str(out), "--quiet"]), 2)
    assert "run.protocol = 'oedometer'" in line and "'direct_shear'" in line
    assert "crushsim sample" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shear.toml"]  # no file, no log


def run_args(tiny, out, *extra):
    return ["run", str(tiny.scenario), "--sample", str(tiny.sample), "-o", str(out), "--quiet",
            "--max-steps", "200", *extra]


@pytest.mark.parametrize("name, content", [("run.xdmf", "<my own notes/>"),
                                           ("run_snapshot.png", "my own picture"),
                                           ("run.log", "my own log")])
def test_a_users_file_named_like_a_sidecar_is_not_replaced_unasked(tiny, tmp_path, name,
                                                                   content):
    mine = tmp_path / name
    mine.write_text(content)
    out = tmp_path / "run.h5"
    line = one_line_error(runner.invoke(app, run_args(tiny, out)), 2)
    assert str(mine) in line and "crushsim did not write it" in line and "--overwrite" in line
    assert mine.read_text() == content and not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no log either
    done = runner.invoke(app, run_args(tiny, out, "--overwrite"))  # asked: replaced
    assert done.exit_code == 0, done.output
    assert name == "run.log" or mine.read_bytes() != content.encode()


def test_sidecars_crushsim_wrote_are_replaced_without_asking(tiny, tmp_path):
    out = tmp_path / "run.h5"
    assert runner.invoke(app, run_args(tiny, out)).exit_code == 0
    out.unlink()  # the run file gone, its log, XDMF and figures left
    again = runner.invoke(app, run_args(tiny, out))
    assert again.exit_code == 0, again.output
    assert out.with_suffix(".log").read_text().count(" crushsim ") == 2  # appended


@pytest.mark.parametrize("make, where", [
    (lambda d: (d / "run.checkpoints").write_text("a file"), "run.checkpoints is a file"),
    (lambda d: (d / "run.log").mkdir(), "run.log is a folder"),
    (lambda d: (d / "run.xdmf").mkdir(), "run.xdmf is a folder"),
    (lambda d: (d / "run.hdf5").write_text("x"), "run.hdf5 is beside it"),
    (lambda d: (d / "run.h5").mkdir(), "run.h5: is a folder"),
])
def test_an_output_that_collides_with_its_own_sidecars_is_refused_up_front(tiny, tmp_path, make,
                                                                           where):
    make(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    for extra in ((), ("--overwrite",)):
        line = one_line_error(runner.invoke(app, run_args(tiny, tmp_path / "run.h5", *extra)),
                              2)
        assert where in line and "--output" in line
        assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_an_output_under_a_file_or_over_its_own_sample_is_refused(tiny, tmp_path):
    (tmp_path / "plain").write_text("a file")
    line = one_line_error(runner.invoke(app, run_args(tiny, tmp_path / "plain" / "run.h5")), 2)
    assert "plain is a file, not a folder" in line
    sample = tmp_path / "s.h5"
    shutil.copy(tiny.sample, sample)
    line = one_line_error(runner.invoke(app, ["run", str(tiny.scenario), "--sample", str(sample),
                                              "-o", str(sample), "--overwrite", "--quiet"]), 2)
    assert "is the --sample the run starts from" in line
    assert sample.read_bytes() == tiny.sample.read_bytes()


def test_a_refused_run_neither_creates_nor_appends_its_log(tiny, tmp_path):
    out = tmp_path / "run.h5"
    shutil.copy(tiny.crushable, out)
    log = out.with_suffix(".log")
    log.write_text("2024-01-01 00:00:00 crushsim 0.1.0: an earlier run\n")
    before = log.read_text()
    one_line_error(runner.invoke(app, run_args(tiny, out)), 2)  # exists, no --overwrite
    bad = tmp_path / "bad_sample.h5"
    bad.write_text("not HDF5")
    one_line_error(runner.invoke(app, ["run", str(tiny.scenario), "--sample", str(bad), "-o",
                                       str(tmp_path / "new.h5"), "--quiet"]), 2)
    assert log.read_text() == before and not (tmp_path / "new.log").exists()


def samples(tiny, tmp_path) -> dict:
    """Files that are not a sample of the tiny scenario, by what they are."""
    text, empty, cut, foreign = (tmp_path / n for n in ("text.h5", "empty.h5", "cut.h5",
                                                        "foreign.h5"))
    text.write_text("disks = 40\n")
    empty.write_bytes(b"")
    cut.write_bytes(tiny.sample.read_bytes()[:4000])
    with h5py.File(foreign, "w") as f:
        f["data"] = [1.0, 2.0]
    return {"a run file": (tiny.crushable, "is a run file of `crushsim run`"),
            "a foreign HDF5 file": (foreign, "not a recorded sample (it has no /state)"),
            "text": (text, "not a readable HDF5 file"), "empty": (empty, "is empty"),
            "truncated": (cut, "not a readable HDF5 file")}


def test_a_file_that_is_not_a_sample_is_blamed_as_the_sample(tiny, tmp_path):
    out = tmp_path / "out" / "run.h5"
    for what, (path, message) in samples(tiny, tmp_path).items():
        line = one_line_error(runner.invoke(app, ["run", str(tiny.scenario), "--sample",
                                                  str(path), "-o", str(out), "--quiet"]), 2)
        assert f"--sample {path}" in line and message in line, what
        assert "crushsim sample" in line and f"cannot write {out}" not in line, what
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("setting, message", [
    ("disks.count=30", "[disks] count = 40, and the scenario has [disks] count = 30"),
    ("box.width=0.04", "[box] width = 0.03, and the scenario has [box] width = 0.04"),
    ("disks.kn=2e8", "[disks] kn = 100000000.0"),
])
def test_a_sample_of_another_scenario_is_refused(tiny, tmp_path, setting, message):
    out = tmp_path / "run.h5"
    line = one_line_error(runner.invoke(app, [*run_args(tiny, out), "--set", setting]), 2)
    assert message in line and "record a sample of this scenario" in line
    assert list(tmp_path.iterdir()) == []


def test_twins_from_a_given_sample_use_it(tiny, tmp_path):
    out = tmp_path / "run.h5"
    done = runner.invoke(app, run_args(tiny, out, "--twins", "--no-plots"))
    assert done.exit_code == 0, done.output
    for path in (out, tmp_path / "run_unbreakable.h5"):
        sample = read_attrs(path, "run")["sample"]  # relative to the run file's folder
        assert (path.parent / sample).resolve() == tiny.sample.resolve()
    assert not (tmp_path / "run_sample.h5").exists()  # none recorded


HOLDER = """
import sys
from crushsim.output.hdf5 import RunWriter
w = RunWriter(sys.argv[1], "[run]", {"seed": 1})
w.append_history({"t": 1.0})
w.flush()
print("writing", flush=True)
sys.stdin.readline()
w.append_history({"t": 2.0})
w.close(final=True)  # the run is over: its file goes into place
"""


def test_a_second_process_on_the_output_of_a_first_leaves_it_whole(tiny, tmp_path):
    """Two processes, one output, HDF5's own file locking off (as on many cluster file
    systems): the second run, even with --overwrite, is refused and the first's file survives."""
    import os
    import subprocess
    import sys

    from crushsim.output.hdf5 import read_history

    out = tmp_path / "run.h5"
    env = {**os.environ, "HDF5_USE_FILE_LOCKING": "FALSE", "NUMBA_NUM_THREADS": "1"}
    first = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert first.stdout.readline().strip() == "writing"
        second = subprocess.run([sys.executable, "-m", "crushsim", "run", str(tiny.scenario),
                                 "--sample", str(tiny.sample), "-o", str(out), "--overwrite",
                                 "--quiet", "--max-steps", "100"],
                                capture_output=True, text=True, env=env, timeout=300)
        assert second.returncode == 2, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and "being written by another crushsim run" in lines[0]
        assert not out.with_suffix(".log").exists()
        first.communicate("go on\n", timeout=60)
    finally:
        first.kill()
    assert first.returncode == 0
    assert list(read_history(out)["t"]) == [1.0, 2.0]
    assert read_attrs(out, "scenario")["seed"] == 1


@pytest.fixture
def small_device(tmp_path):
    """A folder on a tmpfs of 3 MB (mounted for the test; skipped where it cannot be)."""
    import os

    folder = tmp_path / "small"
    folder.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    with tmpfs(folder, "size=3m"):
        yield folder


def test_a_full_disk_stops_the_run_whole_and_resumable(tiny, small_device):
    """The device fills up while the run writes (a snapshot and a history row every 20 steps):
    one line, exit 2, no crash; the file closes whole, says why, and resumes once there is
    room."""
    import subprocess

    from crushsim.output.hdf5 import in_progress, read_history

    out = small_device / "run.h5"
    args = ["run", str(tiny.scenario), "--sample", str(tiny.sample), "-o", str(out), "--quiet",
            "--no-plots", "--set", "output.snapshot_every=20", "--set", "output.history_every=20",
            "--set", "output.checkpoint_every=500"]
    line = one_line_error(runner.invoke(app, args), 2)
    assert "is full" in line and "--resume" in line
    assert not out.exists()  # it can go on: it stays under its partial name
    run = read_attrs(in_progress(out), "run")
    assert run["status"] == "failed" and "is full" in run["message"]
    steps = read_history(in_progress(out))["step"]
    assert len(steps) > 10 and (steps[1:] > steps[:-1]).all()
    subprocess.run(["mount", "-o", "remount,size=16m", str(small_device)], check=True)
    again = runner.invoke(app, [*args, "--resume", "--max-steps", "200"])
    assert again.exit_code == 0, again.output
    run = read_attrs(out, "run")
    assert run["status"] == "step limit reached" and run["resumed_at_step"] > 0
    assert not in_progress(out).exists()


def test_a_device_too_full_to_begin_on_is_refused_up_front(tiny, small_device):
    (small_device / "filler").write_bytes(b"x" * (2 << 20))
    out = small_device / "run.h5"
    line = one_line_error(runner.invoke(app, run_args(tiny, out)), 2)
    assert "MB free, less than" in line and not out.exists()


def test_a_run_that_would_need_more_memory_than_the_machine_has_is_refused(tiny, tmp_path,
                                                                           monkeypatch):
    from crushsim import guards

    assert guards.machine_memory() > guards.memory_estimate(load(tiny.scenario))
    monkeypatch.setattr(guards, "machine_memory", lambda: 100 << 20)
    for args in (run_args(tiny, tmp_path / "run.h5"),
                 ["run", str(tiny.scenario), "-o", str(tmp_path / "run.h5"), "--quiet"],
                 ["sample", str(tiny.scenario), "-o", str(tmp_path / "s.h5"), "--quiet"]):
        line = one_line_error(runner.invoke(app, args), 2)
        assert "[disks] count = 40: the run would need about 0.3" in line
        assert "more than the 0.105 GB" in line
    assert list(tmp_path.iterdir()) == []


def test_overwrite_replaces_files_of_its_own_kind_only(tiny, tmp_path):
    sample, run_file = tmp_path / "s.h5", tmp_path / "r.h5"
    shutil.copy(tiny.sample, sample)
    shutil.copy(tiny.crushable, run_file)
    line = one_line_error(runner.invoke(app, ["run", str(tiny.scenario), "--sample",
                                              str(tiny.sample), "-o", str(sample), "--overwrite",
                                              "--quiet"]), 2)
    assert "is a recorded sample" in line
    line = one_line_error(runner.invoke(app, ["sample", str(tiny.scenario), "-o", str(run_file),
                                              "--overwrite", "--quiet"]), 2)
    assert "is a run file" in line
    assert sample.read_bytes() == tiny.sample.read_bytes()
    assert run_file.read_bytes() == tiny.crushable.read_bytes()


def test_a_new_run_beside_an_interrupted_one_is_refused_naming_it(tiny, tmp_path):
    from crushsim.output.hdf5 import in_progress

    out = tmp_path / "run.h5"
    shutil.copy(tiny.crushable, in_progress(out))  # what an interrupted run leaves
    line = one_line_error(runner.invoke(app, run_args(tiny, out)), 2)
    assert str(in_progress(out)) in line and "--resume" in line and "--overwrite" in line
    assert not out.exists() and in_progress(out).read_bytes() == tiny.crushable.read_bytes()
