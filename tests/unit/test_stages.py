"""The stage runner (crushsim.stages, Simulation.run_stages) on a disk falling in a box: each
stage's begin once, its stop condition, its end told whether it held, edits of no steps, and a
stage resumed from its saved state without its begin."""

from dataclasses import dataclass

import pytest

from crushsim.stages import Stage, Tally, edit, observed, saved, set_saved
from systems import disks_in_box


@dataclass
class Log:
    begun: int = 0
    ended: str = ""


def falling(log: Log, target: float, budget: int = 50_000):
    """A stage that runs until the lowest disk is below ``target`` (m), at most ``budget``."""
    checks = Tally()

    def begin(sim) -> int:
        log.begun += 1
        return budget

    def low(sim) -> bool:
        checks.value += 1
        return float(sim.disks.pos[: sim.disks.n, 1].min()) < target

    def end(sim, finished: bool) -> None:
        log.ended += "y" if finished else "n"

    return Stage("fall", begin, until=low, check_every=100, end=end, state=(checks, log))


def test_stages_run_in_turn_each_begun_once_and_ended_with_whether_its_condition_held():
    sim = disks_in_box(5, 0.05, 0.05, seed=1)
    log, marks = Log(), []
    y0 = float(sim.disks.pos[:5, 1].min())
    stages = [falling(log, y0 - 1e-3), edit("mark", lambda s: marks.append(s.step)),
              falling(log, -1.0, budget=2_000)]  # below the floor: never
    sim.run_stages(stages)
    assert log.begun == 2 and log.ended == "yn"
    first = marks[0]
    assert first % 100 == 0 and 0 < first < 50_000  # stopped at a check, well before its budget
    assert sim.step == first + 2_000  # the edit took no steps; the last ran its whole budget


def test_the_observer_of_each_stage_writes_its_columns_and_keeps_its_test_with_the_state():
    sim = disks_in_box(5, 0.05, 0.05, seed=1)
    test = Log()
    rows = []
    sim.writer = type("W", (), {"append_history": lambda self, row, **kw: rows.append(row)})()

    def observe(t: Log, s) -> dict:
        t.begun += 1
        return {"seen": float(t.begun)}

    (stage,) = observed(observe, test, [Stage("run", lambda s: 3 * s.history_every.interval)])
    assert stage.state == (test,)
    sim.run_stages([stage])
    assert [r["seen"] for r in rows] == [1.0, 2.0, 3.0]


def test_a_stage_resumed_from_its_saved_state_goes_on_without_its_begin():
    def run(stop_at: int | None):
        sim = disks_in_box(5, 0.05, 0.05, seed=1)
        log = Log()
        stages = [falling(log, -1.0, budget=3_000)]
        if stop_at is None:
            sim.run_stages(stages)
            return sim, log, stages
        sim.run_stages([falling(Log(), -1.0, budget=stop_at)])  # the same run, cut short
        return sim, log, stages

    whole, log, stages = run(None)
    part, log2, stages2 = run(1_000)
    fields = saved([falling(Log(begun=1), -1.0, budget=3_000)])
    set_saved(stages2, fields)
    part.run_stages(stages2, first=0, target=3_000)
    assert log2.begun == 1  # from the saved state: begin was not called again
    assert part.step == whole.step == 3_000
    assert (part.disks.pos == whole.disks.pos).all()


def test_saved_state_of_other_stages_is_refused():
    fields = saved([falling(Log(), 0.0)])
    with pytest.raises(ValueError, match="other stages"):
        set_saved([falling(Log(), 0.0), falling(Log(), 0.0)], fields)
