"""What --resume and --sample refuse, and what they leave alone: file handling on the session's
tiny twins (conftest.py) and runs stopped after a few thousand steps of a 40-disk sample."""

import shutil

import h5py
import pytest
from typer.testing import CliRunner

from crushsim.checkpoints import ResumeError
from crushsim.output.hdf5 import in_progress
from crushsim.cli import app
from crushsim.runner import RunInterrupted, run_scenario
from crushsim.scenario import load, with_settings
from helpers import stop_at

runner = CliRunner()


def test_resume_of_a_finished_run_leaves_it_as_it_is(tiny, tmp_path):
    path = tmp_path / "done.h5"
    shutil.copy(tiny.crushable, path)
    before = path.read_bytes()
    again = runner.invoke(app, ["run", str(tiny.scenario), "-o", str(path), "--resume", "--quiet"])
    assert again.exit_code == 0 and "completed" in again.output
    assert path.read_bytes() == before


def test_resume_without_a_checkpoint_or_with_another_scenario_says_what_to_do(tiny, tmp_path):
    sc = with_settings(load(tiny.scenario), ["output.checkpoint_every=0"])
    path = tmp_path / "part.h5"
    with pytest.raises(RunInterrupted):
        run_scenario(sc, path, plots=False, progress=stop_at(2000))
    args = ["run", str(tiny.scenario), "-o", str(path), "--quiet", "--resume"]
    none = runner.invoke(app, [*args, "--set", "output.checkpoint_every=0"])
    assert none.exit_code == 2 and "no checkpoint" in none.output and "--overwrite" in none.output
    sc = with_settings(load(tiny.scenario), ["output.checkpoint_every=1000"])
    with pytest.raises(RunInterrupted):
        run_scenario(sc, path, overwrite=True, plots=False, progress=stop_at(3000))
    other = runner.invoke(app, [*args, "--set", "oedometer.stop_force=2e4"])
    assert other.exit_code == 2 and "another scenario" in other.output
    both = runner.invoke(app, [*args, "--overwrite"])
    assert both.exit_code == 2 and "contradict" in both.output
    assert "Traceback" not in none.output + other.output + both.output


def test_a_finished_run_of_another_scenario_is_not_resumed(tiny, tmp_path):
    path = tmp_path / "done.h5"
    shutil.copy(tiny.crushable, path)
    other = runner.invoke(app, ["run", str(tiny.scenario), "-o", str(path), "--resume", "--quiet",
                                "--set", "oedometer.stop_force=2e4"])
    assert other.exit_code == 2 and "another scenario" in other.output
    assert path.read_bytes() == tiny.crushable.read_bytes()


def test_resume_from_a_sample_recorded_again_is_refused(tiny, tmp_path):
    sc = with_settings(load(tiny.scenario), ["output.checkpoint_every=1000"])
    sample = tmp_path / "sample.h5"
    shutil.copy(tiny.sample, sample)
    path = tmp_path / "part.h5"
    with pytest.raises(RunInterrupted):
        run_scenario(sc, path, plots=False, sample=sample,
                     progress=stop_at(sc.output.history_every * 10 + 1))
    with h5py.File(sample, "r+") as f:  # the same state, but not the same file any more
        f["state"].attrs["crushsim_version"] = "another"
    with pytest.raises(ResumeError, match="another sample"):
        run_scenario(sc, path, plots=False, sample=sample, resume=True)


def test_a_run_from_a_sample_does_not_overwrite_unless_asked(tiny, tmp_path):
    path = tmp_path / "run.h5"
    path.write_bytes(b"a result of some other run")
    again = runner.invoke(app, ["run", str(tiny.scenario), "--sample", str(tiny.sample), "-o",
                                str(path), "--quiet", "--max-steps", "100"])
    assert again.exit_code == 2 and "--overwrite" in again.output
    assert path.read_bytes() == b"a result of some other run"
    before = tiny.sample.read_bytes()
    twice = runner.invoke(app, ["sample", str(tiny.scenario), "-o", str(tiny.sample), "--quiet"])
    assert twice.exit_code == 2 and "--overwrite" in twice.output
    assert tiny.sample.read_bytes() == before


def test_a_run_killed_by_an_unexpected_error_is_recorded_as_failed_not_completed(
        tiny, tmp_path, monkeypatch):
    import dataclasses

    from crushsim.output.hdf5 import read_attrs
    from crushsim.runner import finished_run
    from crushsim.stages import Stage
    from crushsim.study import registry

    def broken(sim, finished):
        raise ValueError("a bug in a protocol")

    def broken_load(sc):
        return [Stage("broken", lambda sim: 500, end=broken)]

    monkeypatch.setitem(registry(), "oedometer",
                        dataclasses.replace(registry()["oedometer"], load=broken_load))
    path = tmp_path / "broken.h5"
    with pytest.raises(ValueError, match="a bug in a protocol"):
        run_scenario(load(tiny.scenario), path, sample=tiny.sample, plots=False)
    run = read_attrs(path, "run")
    assert run["status"] == "failed" and run["steps"] == 500
    assert run["message"] == "ValueError: a bug in a protocol"
    assert finished_run(path) is None  # a sweep, an ensemble or --resume does not skip it


def test_a_checkpoint_of_other_stages_is_refused_and_the_file_left_as_it_was(tiny, tmp_path,
                                                                             monkeypatch):
    import dataclasses

    from crushsim.study import registry

    sc = with_settings(load(tiny.scenario), ["output.checkpoint_every=1000"])
    path = tmp_path / "part.h5"
    with pytest.raises(RunInterrupted):
        run_scenario(sc, path, plots=False, sample=tiny.sample, progress=stop_at(3000))

    def rows():
        with h5py.File(in_progress(path), "r") as f:  # interrupted: under its partial name
            return f["history/step"].shape[0], f["run"].attrs["status"]

    before = rows()
    study = registry()["oedometer"]
    monkeypatch.setitem(registry(), "oedometer",
                        dataclasses.replace(study, load=lambda s: study.load(s) * 2))
    with pytest.raises(ResumeError, match="other stages"):
        run_scenario(sc, path, plots=False, sample=tiny.sample, resume=True)
    assert rows() == before and before[1] == "interrupted"


@pytest.mark.parametrize("name", ["run.xdmf", "run.log", "run.checkpoints", "run"])
def test_an_output_that_is_not_an_hdf5_name_is_refused_before_anything_is_written(tiny, tmp_path,
                                                                                  name):
    out = tmp_path / name
    refused = runner.invoke(app, ["run", str(tiny.scenario), "-o", str(out), "--quiet",
                                  "--max-steps", "10"])
    assert refused.exit_code == 2 and "must end in .h5" in refused.output
    assert "Traceback" not in refused.output
    assert list(tmp_path.iterdir()) == []  # no file, no log


def test_a_users_folder_named_like_the_checkpoints_keeps_what_it_holds(tiny, tmp_path):
    path = tmp_path / "run.h5"
    mine = tmp_path / "run.checkpoints"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    sc = with_settings(load(tiny.scenario), ["output.checkpoint_every=1000"])
    run_scenario(sc, path, plots=False, sample=tiny.sample, max_steps=5000)
    assert (mine / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]  # its checkpoints removed


def test_twins_do_not_record_over_an_existing_sample_unless_asked(tiny, tmp_path):
    sample = tmp_path / "run_sample.h5"
    sample.write_bytes(b"a sample recorded by hand")
    refused = runner.invoke(app, ["run", str(tiny.scenario), "-o", str(tmp_path / "run.h5"),
                                  "--twins", "--quiet", "--max-steps", "10"])
    assert refused.exit_code == 2 and "run_sample.h5 already exists" in refused.output
    assert sample.read_bytes() == b"a sample recorded by hand"


def test_a_resume_on_another_thread_count_says_so_and_the_file_records_both(tiny, tmp_path):
    import json

    sc = with_settings(load(tiny.scenario), ["output.checkpoint_every=1000"])
    path = tmp_path / "part.h5"
    with pytest.raises(RunInterrupted):
        run_scenario(sc, path, plots=False, progress=stop_at(3000))
    latest = path.with_suffix(".checkpoints") / "latest.h5"
    with h5py.File(latest, "r+") as f:  # as if written on a machine with 7 threads
        meta = json.loads(f.attrs["meta"])
        assert meta["threads"] >= 1
        meta["threads"] = 7
        f.attrs["meta"] = json.dumps(meta)
    again = runner.invoke(app, ["run", str(tiny.scenario), "-o", str(path), "--quiet", "--resume",
                                "--no-plots", "--set", "output.checkpoint_every=1000"])
    assert again.exit_code == 0, again.output
    assert "the run began on 7: the results are the same bit for bit" in again.output
    with h5py.File(path, "r") as f:
        assert f["run"].attrs["threads_at_checkpoint"] == 7
        assert f["run"].attrs["threads"] != 7


def test_an_older_checkpoint_with_fewer_step_loop_switches_restores_them_off():
    """A checkpoint written before the thread trials (16 ``iparams``) restores to the full
    layout, the slots it lacks zero (no trial), the rest as written."""
    import numpy as np
    from systems import disks_in_box

    from crushsim.checkpoints import restore, state_dict
    from crushsim.kernels import layout as L

    sim = disks_in_box(12, 0.03, 0.03, seed=2)
    sim.iparams[L.TRIAL_STEPS] = 9
    state = state_dict(sim)
    written = state["arrays"]["iparams"].copy()
    state["arrays"]["iparams"] = written[:16]
    restore(sim, state)
    assert len(sim.iparams) == L.N_IPARAMS and sim.iparams.dtype == np.int64
    assert np.array_equal(sim.iparams[:16], written[:16]) and not sim.iparams[16:].any()
