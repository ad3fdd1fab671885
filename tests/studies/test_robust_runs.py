"""Robust runs: a signal ends a run cleanly with a readable file; one scenario and seed give
identical files."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from crushsim.output.hdf5 import in_progress, read_attrs, read_history

ROOT = Path(__file__).parents[2]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_ends_the_run_with_a_readable_file(sig, tmp_path):
    out = tmp_path / "oedo.h5"
    command = [sys.executable, "-m", "crushsim", "run", str(ROOT / "scenarios" / "oedometer.toml"),
               "-o", str(out), "--no-plots"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    deadline = time.time() + 120
    while not in_progress(out).exists() and time.time() < deadline:  # the run has begun writing
        time.sleep(0.1)
    time.sleep(2.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"interrupted by {sig.name}" in lines[0]
    assert "at step" in lines[0] and str(in_progress(out)) in lines[0]
    run = read_attrs(in_progress(out), "run")
    assert run["status"] == "interrupted" and not out.exists()
    steps = read_history(in_progress(out))["step"]
    assert len(steps) > 1 and np.all(np.diff(steps) > 0)


def datasets(path):
    """Every dataset of a file by name."""
    import h5py

    out = {}
    with h5py.File(path) as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)
    return out


def test_the_same_scenario_and_seed_give_identical_datasets(tmp_path):
    from crushsim.runner import run_scenario
    from crushsim.scenario import loads

    text = (ROOT / "scenarios" / "oedometer.toml").read_text()
    text = text.replace("count = 120", "count = 30").replace("width = 0.05", "width = 0.03")
    sc = loads(text.replace("stop_force = 5e4", "stop_force = 2e4") + "\n[settle]\nratio = 1e-2\n")
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    for path in (a, b):
        run_scenario(sc, path, plots=False)
    da, db = datasets(a), datasets(b)
    assert da.keys() == db.keys() and len(da) > 20
    for name in da:
        assert np.array_equal(da[name], db[name], equal_nan=da[name].dtype.kind == "f"), name
    ra, rb = read_attrs(a, "run"), read_attrs(b, "run")
    timing = {"wall_seconds", "kernel_seconds", "compile_seconds"}
    assert {k: v for k, v in ra.items() if k not in timing} == {
        k: v for k, v in rb.items() if k not in timing}
    assert read_attrs(a, "scenario")["seed"] == sc.run.seed
    assert "crushsim_version" in read_attrs(a, "scenario")


@pytest.mark.parametrize("after", [1.3, 3.7])
def test_a_killed_run_leaves_a_readable_consistent_file(after, tmp_path):
    """SIGKILL gives no chance to clean up: the file must still open, its history columns of one
    length with the steps increasing, up to its last flush (at most about a second back)."""
    out = tmp_path / "oedo.h5"
    command = [sys.executable, "-m", "crushsim", "run", str(ROOT / "scenarios" / "oedometer.toml"),
               "-o", str(out), "--no-plots"]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    deadline = time.time() + 120
    while not in_progress(out).exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(after)
    proc.kill()
    proc.wait(timeout=60)
    history = read_history(in_progress(out))
    lengths = {len(v) for v in history.values()}
    assert len(lengths) == 1 and lengths.pop() > 0
    assert np.all(np.diff(history["step"]) > 0)


def test_a_run_logs_its_stages_beside_the_output(tmp_path):
    from typer.testing import CliRunner

    from crushsim.cli import app

    text = (ROOT / "scenarios" / "oedometer.toml").read_text()
    text = text.replace("count = 120", "count = 30").replace("width = 0.05", "width = 0.03")
    scenario = tmp_path / "small.toml"
    scenario.write_text(text.replace("stop_force = 5e4", "stop_force = 2e3")
                        + "\n[settle]\nratio = 1e-2\n")
    out = tmp_path / "small.h5"
    result = CliRunner().invoke(app, ["run", str(scenario), "-o", str(out), "--no-plots"])
    assert result.exit_code == 0, result.output
    log = out.with_suffix(".log").read_text().splitlines()
    assert "crushsim" in log[0] and str(out) in log[0] and "seed 1" in log[0]
    stages = [line.split("stage ")[1].split(" begins")[0] for line in log if " stage " in line]
    assert stages == ["settle", "compression"]
    assert log[-1].endswith("s") and f"{out}: completed" in log[-1]


LIBRARY_RUN = """
import sys
from pathlib import Path
from crushsim.runner import run_scenario
from crushsim.scenario import load

def progress(sim):
    print("running", flush=True)

run_scenario(load(sys.argv[1]), Path(sys.argv[2]), plots=False, progress=progress)
"""


def test_sigterm_ends_a_program_that_calls_the_runner_at_once(tmp_path):
    """A library caller keeps the default SIGTERM action (a Dask worker, `timeout pytest`): the
    run does not swallow it."""
    proc = subprocess.Popen([sys.executable, "-c", LIBRARY_RUN,
                             str(ROOT / "scenarios" / "oedometer.toml"), str(tmp_path / "o.h5")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    assert proc.stdout.readline().strip() == "running"
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGTERM


@pytest.mark.smoke
@pytest.mark.parametrize("gap", [0.05, 0.4])
def test_a_second_sigterm_soon_after_the_first_still_ends_with_130(gap, tmp_path):
    """The first SIGTERM stops the run; a second, ``gap`` s later, may land while the process
    ends (after the handlers of the run are gone): the exit status is still 130, not -15."""
    out = tmp_path / "oedo.h5"
    proc = subprocess.Popen([sys.executable, "-m", "crushsim", "run",
                             str(ROOT / "scenarios" / "oedometer.toml"), "-o", str(out),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    deadline = time.time() + 120
    while not in_progress(out).exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    time.sleep(gap)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted by SIGTERM" in lines[0], err
    assert read_attrs(in_progress(out), "run")["status"] == "interrupted"
