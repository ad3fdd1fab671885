"""Every scenario file builds and runs its first steps through the command line (make test runs
this too: a scenario file that no longer runs is found at once)."""

import h5py
import pytest
from typer.testing import CliRunner

from crushsim.books import ENGINE_COLUMNS
from crushsim.cli import app
from crushsim.output.hdf5 import read_attrs, read_history
from crushsim.scenario import load, loads
from crushsim.study import registry
from helpers import SCENARIOS

runner = CliRunner()


@pytest.mark.smoke
@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.name)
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
    # the history holds the engine's columns and those the study declares, no other
    declared = set(registry()[load(path).run.protocol].columns)
    columns = set(read_history(out))
    assert declared <= columns and columns - declared <= set(ENGINE_COLUMNS)
