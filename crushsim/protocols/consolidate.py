"""Consolidation: run a servo-controlled body until it holds its target force."""

from crushsim.engine import Simulation
from crushsim.study import Tally
from crushsim.errors import PreparationFailure


class NotConsolidated(PreparationFailure):
    """The servo could not bring the force to its target."""


def consolidate(sim: Simulation, body: str, force: float, tolerance: float,
                checks: int = 10, max_steps: int = 2_000_000) -> None:
    """Run until the servo force on ``body`` stays within ``tolerance`` of ``force`` for
    ``checks`` successive history samples."""
    held = sim.keep("consolidate", Tally())
    sim.begin_stage(f"consolidate to {force:g} N")

    def steady(s: Simulation) -> bool:
        ok = abs(s.servo_force(body) / force - 1.0) < tolerance
        held.value = held.value + 1 if ok else 0
        return held.value >= checks

    if not sim.run(max_steps, until=steady):
        raise NotConsolidated(
            f"the servo did not hold {force:g} N within {tolerance:g} in {max_steps} steps "
            f"(it reached {sim.servo_force(body):.4g} N); raise the servo_max_speed or lower the "
            "target")
