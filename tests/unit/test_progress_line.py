"""The progress line of a real run: its percent never falls within a stage and the loading ends
at 100 %; it shows the study's physical state; every command takes --quiet; the compile time is
kept out of the kernel time a run reports."""

import math
from types import SimpleNamespace

import h5py
import pytest
import typer
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.progress import Reporter, state_text

COMMAND = typer.main.get_command(app)


class Recorder(Reporter):
    """A Reporter without a terminal that keeps what the bar would show at every call."""

    def __init__(self):
        super().__init__(None, quiet=True)
        self.shown: list[tuple[str, float | None, str]] = []

    def __call__(self, sim) -> None:
        super().__call__(sim)
        self.shown.append((sim.stage, self.shown_fraction(sim), state_text(sim)))


@pytest.fixture(scope="module")
def recorded(tiny, tmp_path_factory):
    from crushsim.runner import run_scenario
    from crushsim.scenario import load

    out = tmp_path_factory.mktemp("progress") / "run.h5"
    report = Recorder()
    summary = run_scenario(load(tiny.scenario), out, plots=False, progress=report)
    return report.shown, summary, out


def test_the_shown_percent_never_falls_within_a_stage_of_a_real_run(recorded):
    shown, summary, _ = recorded
    assert summary.n_broken > 0  # a force fraction falls at every break: the case that matters
    stages = {}
    for stage, percent, _ in shown:
        if percent is not None:
            stages.setdefault(stage, []).append(percent)
    assert "compression" in stages
    for stage, percents in stages.items():
        assert all(0.0 <= p <= 100.0 for p in percents), stage
        assert percents == sorted(percents), stage
    assert stages["compression"][-1] == 100.0  # it stopped at its stop force


def test_the_line_shows_the_studys_state_while_loading(recorded):
    shown, _, _ = recorded
    loading = [text for stage, _, text in shown if stage == "compression" and text]
    assert loading and all(t.startswith("axial strain ") and " kN" in t for t in loading)


def test_state_text_leaves_out_what_the_row_lacks():
    sim = SimpleNamespace(sc=SimpleNamespace(run=SimpleNamespace(protocol="oedometer")),
                          last_row={"strain": 0.0123, "top_force": math.nan})
    assert state_text(sim) == "axial strain 0.0123"
    sim.last_row = {"strain": 0.5, "top_force": 12345.0}
    assert state_text(sim) == "axial strain 0.5, top wall force 12.35 kN"
    sim.last_row = {}
    assert state_text(sim) == ""


def test_compile_time_is_recorded_apart_from_the_kernel_time(recorded):
    _, summary, out = recorded
    with h5py.File(out, "r") as f:
        run = dict(f["run"].attrs)
    assert run["compile_seconds"] >= 0.0 and run["kernel_seconds"] > 0.0
    assert summary.kernel_seconds == pytest.approx(run["kernel_seconds"], rel=1e-9)


@pytest.mark.parametrize("name", sorted(set(COMMAND.commands) - {"version"}))
def test_every_command_takes_quiet(name):
    opts = {o for p in COMMAND.commands[name].params for o in getattr(p, "opts", ())}
    assert "--quiet" in opts and "-q" in opts, name


def test_quiet_analyze_and_check_print_nothing(tiny, tmp_path):
    result = CliRunner().invoke(app, ["analyze", str(tiny.crushable), "-o", str(tmp_path / "a"),
                                      "--quiet"])
    assert result.exit_code == 0, result.output
    assert result.output == "" and any((tmp_path / "a").rglob("*.json"))
    loud = CliRunner().invoke(app, ["analyze", str(tiny.crushable), "-o", str(tmp_path / "b")])
    assert "wrote" in loud.output
    checked = CliRunner().invoke(app, ["check", str(tiny.scenario), "-q"])
    assert checked.exit_code == 0 and checked.output == ""
