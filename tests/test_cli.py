"""The command line through typer's CliRunner: check, run, bad input, unstable runs."""

from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.output.hdf5 import read_attrs, read_history
from crushsim.protocols import PROTOCOLS
from crushsim.scenario import PROTOCOL_NAMES, load, loads

ROOT = Path(__file__).parent.parent
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
BAD = sorted((ROOT / "tests" / "data" / "bad_scenarios").glob("*.toml"))
runner = CliRunner()


def test_protocol_names_match_the_protocol_table():
    assert set(PROTOCOL_NAMES) == set(PROTOCOLS)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_check_prints_the_resolved_scenario(path):
    result = runner.invoke(app, ["check", str(path)])
    assert result.exit_code == 0, result.output
    assert loads(result.output) == load(path)  # the printed text is the whole scenario


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_scenario_runs_a_few_steps(path, tmp_path):
    out = tmp_path / "run.h5"
    result = runner.invoke(app, ["run", str(path), "-o", str(out), "--max-steps", "400",
                                 "--no-plots"])
    assert result.exit_code == 0, result.output
    assert "step limit reached: 400 steps" in result.output
    with h5py.File(out) as f:
        assert loads(f["scenario"].attrs["toml"]) == load(path)
        assert f["history/step"][-1] == 400
    assert read_attrs(out, "run")["status"] == "step limit reached"


@pytest.mark.parametrize("path", BAD, ids=lambda p: p.name)
def test_bad_scenarios_give_one_line_and_exit_status_2(path, tmp_path):
    for command in (["check", str(path)], ["run", str(path), "-o", str(tmp_path / "x.h5")]):
        result = runner.invoke(app, command)
        assert result.exit_code == 2
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), result.output
        assert "Traceback" not in result.output
        assert not (tmp_path / "x.h5").exists()


def small_oedometer(tmp_path, extra=""):
    text = (ROOT / "scenarios" / "oedometer.toml").read_text()
    text = text.replace("count = 120", "count = 30").replace("width = 0.05", "width = 0.03")
    text = text.replace("stop_force = 5e4", "stop_force = 2e3")
    path = tmp_path / "small.toml"
    path.write_text(text.replace("[settle]", "") + "\n[settle]\nratio = 1e-2\n" + extra)
    return path


def test_run_writes_history_snapshots_and_figures(tmp_path):
    scenario = small_oedometer(tmp_path)
    out = tmp_path / "out" / "small.h5"
    result = runner.invoke(app, ["run", str(scenario), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "completed" in result.output and "particle-steps/s" in result.output
    h = read_history(out)
    load_stage = h["stage"] == 1
    force, e = h["top_force"][load_stage], h["void_ratio"][load_stage]
    assert force[-1] >= 2e3 and force.max() > 10 * max(force[:5].max(), 1.0)
    assert e[-1] < e[0]  # the sample is compressed
    assert np.all(np.abs(h["energy_error"]) < 0.01)
    for name in ("small_force_void_ratio.png", "small_snapshot.png"):
        assert (out.parent / name).stat().st_size > 1000
    # the platen moves at the file's 1e-7 m/step, converted with the initial timestep
    dy = np.diff(h["top_y"][load_stage])
    steps = np.diff(h["step"][load_stage])
    np.testing.assert_allclose(-dy / steps, 1e-7, rtol=1e-6)

    again = runner.invoke(app, ["run", str(scenario), "-o", str(out)])
    assert again.exit_code == 2 and "--overwrite" in again.output  # nothing is lost


def test_unstable_run_stops_with_a_message_and_keeps_the_file(tmp_path):
    scenario = small_oedometer(tmp_path, "\n[numerics]\ndt = 1e-4\n")  # 5 x dt_crit
    out = tmp_path / "unstable.h5"
    result = runner.invoke(app, ["run", str(scenario), "-o", str(out), "--no-plots"])
    assert result.exit_code == 3
    assert "unstable run" in result.output and "dt" in result.output
    assert "Traceback" not in result.output
    attrs = read_attrs(out, "run")
    assert attrs["status"] == "unstable" and "unstable run" in attrs["message"]
    assert len(read_history(out)["step"]) >= 1


def test_version():
    result = runner.invoke(app, ["version"])
    assert result.exit_code == 0 and result.output.strip()


def test_an_output_file_held_open_elsewhere_gives_a_message_not_a_traceback(tmp_path):
    scenario = small_oedometer(tmp_path)
    out = tmp_path / "held.h5"
    with h5py.File(out, "w"):  # another writer holds it (HDF5 locks the file)
        result = runner.invoke(app, ["run", str(scenario), "-o", str(out), "--overwrite",
                                     "--max-steps", "10"])
    assert result.exit_code == 2, result.output
    assert "cannot write" in result.output and "Traceback" not in result.output
