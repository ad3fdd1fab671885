"""The command line through typer's CliRunner: check, run, bad input, unstable runs; a run's
files and figures from the session's tiny twins."""


import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.output.hdf5 import read_attrs, read_history
from crushsim.scenario import load, loads
from helpers import ROOT, small_oedometer

SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
BAD = sorted((ROOT / "tests" / "data" / "bad_scenarios").glob("*.toml"))
runner = CliRunner()


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_check_prints_the_resolved_scenario(path):
    result = runner.invoke(app, ["check", str(path)])
    assert result.exit_code == 0, result.output
    assert loads(result.output) == load(path)  # the printed text is the whole scenario


@pytest.mark.parametrize("path", BAD, ids=lambda p: p.name)
def test_bad_scenarios_give_one_line_and_exit_status_2(path, tmp_path):
    for command in (["check", str(path)], ["run", str(path), "-o", str(tmp_path / "x.h5")]):
        result = runner.invoke(app, command)
        assert result.exit_code == 2
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), result.output
        assert "Traceback" not in result.output
        assert not (tmp_path / "x.h5").exists()


def test_run_writes_history_snapshots_and_figures(tiny):
    assert "completed" in tiny.output and "particle-steps/s" in tiny.output
    h = read_history(tiny.crushable)
    load_stage = h["stage"] == 1
    force, e = h["top_force"][load_stage], h["void_ratio"][load_stage]
    assert force[-1] >= 2.5e4 and force.max() > 10 * max(force[:5].max(), 1.0)
    assert e[-1] < e[0]  # the sample is compressed
    assert np.all(np.abs(h["energy_error"]) < 0.01)
    for name in ("tiny_compression.png", "tiny_snapshot.png"):
        assert (tiny.crushable.parent / name).stat().st_size > 1000
        assert f"wrote {tiny.crushable.parent / name}" in tiny.output
    # the platen moves at the file's 1e-7 m/step, converted with the initial timestep (a break
    # shortens the step, and the platen keeps its speed in m/s)
    before = load_stage & (h["dt"] == h["dt"][0])
    assert before.sum() > 10 and h["dt"][-1] < h["dt"][0]
    dy, steps = np.diff(h["top_y"][before]), np.diff(h["step"][before])
    np.testing.assert_allclose(-dy / steps, 1e-7, rtol=1e-6)


def test_an_existing_output_is_not_overwritten_unasked(tiny, tmp_path):
    out = tmp_path / "run.h5"
    out.write_bytes(tiny.crushable.read_bytes())
    again = runner.invoke(app, ["run", str(tiny.scenario), "-o", str(out)])
    assert again.exit_code == 2 and "--overwrite" in again.output  # nothing is lost
    assert out.read_bytes() == tiny.crushable.read_bytes()
    twins = runner.invoke(app, ["run", str(tiny.scenario), "-o", str(out), "--twins"])
    assert twins.exit_code == 2 and "--overwrite" in twins.output
    assert out.read_bytes() == tiny.crushable.read_bytes()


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
    flag = runner.invoke(app, ["--version"])
    assert flag.exit_code == 0 and flag.output == result.output


def test_an_output_file_held_open_elsewhere_is_replaced_whole_at_the_end(tmp_path):
    # the run writes <output>.partial and renames it into place when it is over: a program
    # holding the old file keeps the file it opened, and never sees half a run
    scenario = small_oedometer(tmp_path)
    out = tmp_path / "held.h5"
    with h5py.File(out, "w") as held:  # another program holds it (HDF5 locks the file)
        held.attrs["mine"] = 1
        result = runner.invoke(app, ["run", str(scenario), "-o", str(out), "--overwrite",
                                     "--max-steps", "10", "--no-plots"])
        assert held.attrs["mine"] == 1
    assert result.exit_code == 0, result.output
    assert read_attrs(out, "run")["status"] == "step limit reached"
