"""Every failure a user can meet is one of three kinds, each with one exit status."""

import pytest

from crushsim.assembly.packing import PackingError
from crushsim.checkpoints import ResumeError
from crushsim.engine import UnstableRun
from crushsim.ensemble import EnsembleError
from crushsim.errors import PreparationFailure, exit_status
from crushsim.protocols.consolidate import NotConsolidated
from crushsim.protocols.construct import ConstructionError
from crushsim.protocols.settle import NotSettled
from crushsim.runner import RunInterrupted
from crushsim.scenario import ScenarioError
from crushsim.sweep import SweepError


@pytest.mark.parametrize("kind, status", [
    (ScenarioError, 2), (ResumeError, 2), (SweepError, 2), (EnsembleError, 2),
    (PackingError, 2), (NotSettled, 2), (NotConsolidated, 2), (ConstructionError, 2),
    (UnstableRun, 3), (RunInterrupted, 130), (KeyError, 1)])
def test_every_failure_has_the_exit_status_of_its_kind(kind, status):
    assert exit_status(kind("why, and the fix")) == status


def test_a_sample_that_cannot_be_prepared_is_a_preparation_failure_a_batch_goes_on_after():
    for kind in (PackingError, NotSettled, NotConsolidated, ConstructionError):
        assert issubclass(kind, PreparationFailure)
    for kind in (ScenarioError, ResumeError, SweepError, EnsembleError, UnstableRun):
        assert not issubclass(kind, PreparationFailure)
    assert issubclass(ScenarioError, ValueError)  # as library callers caught it before


def test_the_command_line_names_the_kinds_not_the_classes():
    from pathlib import Path

    text = (Path(__file__).parents[2] / "crushsim" / "cli.py").read_text()
    for name in ("PackingError", "NotSettled", "NotConsolidated", "ConstructionError",
                 "UnstableRun", "SweepError", "EnsembleError", "ResumeError"):
        assert name not in text, name
