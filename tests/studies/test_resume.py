"""Checkpoints and --resume: a run stopped anywhere and resumed gives the file an uninterrupted
run gives, dataset for dataset, bit for bit (crushsim.checkpoints).

The stops fall in every kind of place: inside the first stage, inside a later one after
construction edits (compaction wall removed, sleepers embedded, bonds made), inside a stage
whose functions change its state (the ballast's cycle counter, the servo stages' steadiness
counters), between and inside the wheel passes of the pavement, in a run from a recorded
sample; and, through the command line, at random moments by SIGKILL and at one by SIGTERM.
"""

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crushsim.output.hdf5 import in_progress, read_attrs
from crushsim.runner import RunInterrupted, record_sample, run_scenario
from crushsim.scenario import load, with_settings
from helpers import ROOT, assert_same_datasets, shrunk, shrunk_text, stop_at

EVERY = 20_000  # steps between checkpoints in these tests


def interrupted_then_resumed(sc, path: Path, step: int, sample: Path | None = None) -> Path:
    with pytest.raises(RunInterrupted, match="--resume"):
        run_scenario(sc, path, plots=False, sample=sample, progress=stop_at(step))
    # an interrupted run stays under its partial name; nothing is in place yet
    assert read_attrs(in_progress(path), "run")["status"] == "interrupted"
    assert not path.exists()
    summary = run_scenario(sc, path, plots=False, sample=sample, resume=True)
    assert not in_progress(path).exists()
    assert summary.status == "completed"
    assert read_attrs(path, "run")["resumed_at_step"] >= step
    return path


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """name -> (scenario, the file of its uninterrupted run), each run once, on demand."""
    done = {}

    def get(name):
        if name not in done:
            sc = with_settings(shrunk(name), [f"output.checkpoint_every={EVERY}"])
            path = tmp_path_factory.mktemp(name) / "whole.h5"
            run_scenario(sc, path, plots=False)
            assert not (path.parent / "whole.checkpoints").exists()  # removed when it ended
            done[name] = sc, path
        return done[name]

    return get


@pytest.mark.parametrize("name, step", [
    ("ballast", 25_000),  # in the first settling (to step 29,000)
    ("ballast", 130_000),  # in the load cycles (steps 125,100-133,000), after embedding, seating
    ("pile", 130_000),  # driving (steps 119,000-144,000), after two compaction layers
    ("pavement", 388_000),  # in the second wheel pass (passes: 379,200-392,650), bonded asphalt
])
def test_a_resumed_run_equals_an_uninterrupted_one(uninterrupted, tmp_path, name, step):
    sc, whole = uninterrupted(name)
    assert_same_datasets(whole, interrupted_then_resumed(sc, tmp_path / "part.h5", step))


LAB = {  # shortened: the stages all run, the loading is cut short
    "direct_shear": (["settle.ratio=0.3", "direct_shear.shear_distance=0.0005"], 60_000),
    "ring_shear": (["settle.ratio=0.3", "ring_shear.shear_distance=0.003"], 120_000),
    "biaxial_500kPa": (["settle.ratio=0.3", "biaxial.axial_strain=0.03"], 250_000),
}


@pytest.mark.parametrize("name", [  # make test runs the direct shear's, the smallest (smoke)
    pytest.param(name, marks=[pytest.mark.smoke] if name == "direct_shear" else [])
    for name in sorted(LAB)])
def test_a_resumed_lab_test_equals_an_uninterrupted_one(tmp_path, name):
    """The servo stages (their steadiness counters are stage state), the periodic strip with its
    breaks, the biaxial's stress levels."""
    settings, step = LAB[name]
    sc = with_settings(load(ROOT / "scenarios" / f"{name}.toml"),
                       settings + [f"output.checkpoint_every={EVERY}"])
    whole = run_scenario(sc, tmp_path / "whole.h5", plots=False).path
    assert_same_datasets(whole, interrupted_then_resumed(sc, tmp_path / "part.h5", step))


def test_a_twin_resumed_from_its_sample_equals_an_uninterrupted_one(tmp_path):
    sc = with_settings(shrunk("pile"), [f"output.checkpoint_every={EVERY}"])
    sample = record_sample(sc, tmp_path / "sample.h5")
    whole = run_scenario(sc, tmp_path / "whole.h5", plots=False, sample=sample).path
    part = interrupted_then_resumed(sc, tmp_path / "part.h5", 130_000, sample=sample)  # driving
    assert_same_datasets(whole, part)
    assert read_attrs(part, "run")["sample_sha256"] == read_attrs(whole, "run")["sample_sha256"]


# --- the command line: kills at random moments ---------------------------------------------------

def cli(*args: str, **kw) -> subprocess.Popen:
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "crushsim", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@pytest.fixture(scope="module")
def pile_cli(tmp_path_factory):
    """A shrunk pile scenario file and the file of its uninterrupted run through the CLI."""
    folder = tmp_path_factory.mktemp("cli")
    scenario = folder / "pile.toml"
    scenario.write_text(shrunk_text("pile"))
    whole = folder / "whole.h5"
    # deposited under g, as the file did before its 4 g deposit: a run long enough (its settling
    # alone 186,000 steps) for the kills below, up to 3 s after the first checkpoint, to fall in it
    args = ["run", str(scenario), "-o", str(whole), "--no-plots", "--quiet",
            "--set", f"output.checkpoint_every={EVERY}", "--set", "settle.gravity_factor=1"]
    out, err = cli(*args).communicate(timeout=600)
    assert "completed" in out, err
    return scenario, whole, args[-4:]


def kill_and_resume(pile_cli, path: Path, sig: int, after: float) -> subprocess.CompletedProcess:
    scenario, _, settings = pile_cli
    args = ["run", str(scenario), "-o", str(path), "--no-plots", "--quiet", *settings]
    proc = cli(*args)
    latest = path.with_name(f"{path.stem}.checkpoints") / "latest.h5"
    deadline = time.monotonic() + 300
    while not latest.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(after)
    proc.send_signal(sig)
    proc.communicate(timeout=120)
    assert not path.exists()  # stopped midway: nothing is in place yet
    try:
        status = read_attrs(in_progress(path), "run").get("status")
    except KeyError:  # killed: the file has no /run attrs yet
        status = None
    assert status in (None, "interrupted")  # the signal came while it ran
    again = cli(*args, "--resume")
    out, err = again.communicate(timeout=600)
    assert again.returncode == 0, err
    return out


@pytest.mark.parametrize("trial", range(2))
def test_sigkill_at_a_random_moment_then_resume_equals_uninterrupted(pile_cli, tmp_path, trial):
    after = random.Random(trial).uniform(0.0, 3.0)  # after the first checkpoint exists
    kill_and_resume(pile_cli, tmp_path / "killed.h5", signal.SIGKILL, after)
    assert_same_datasets(pile_cli[1], tmp_path / "killed.h5")


def test_sigterm_then_resume_equals_uninterrupted(pile_cli, tmp_path):
    kill_and_resume(pile_cli, tmp_path / "stopped.h5", signal.SIGTERM, 1.0)
    assert_same_datasets(pile_cli[1], tmp_path / "stopped.h5")
