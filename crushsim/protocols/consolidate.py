"""Consolidation: run a servo-controlled body until it holds its target force."""

from crushsim.engine import Simulation
from crushsim.errors import PreparationFailure
from crushsim.stages import Stage, Tally


class NotConsolidated(PreparationFailure):
    """The servo could not bring the force to its target."""


def consolidate(body: str, force: float, tolerance: float, checks: int = 10,
                max_steps: int = 2_000_000, begin=None) -> Stage:
    """The stage that runs until the servo force on ``body`` stays within ``tolerance`` of
    ``force`` for ``checks`` successive history samples; ``begin(sim)`` places and sets the
    servo."""
    held = Tally()

    def start(s: Simulation) -> int:
        if begin is not None:
            begin(s)
        return max_steps

    def steady(s: Simulation) -> bool:
        ok = abs(s.servo_force(body) / force - 1.0) < tolerance
        held.value = held.value + 1 if ok else 0
        return held.value >= checks

    def end(s: Simulation, reached: bool) -> None:
        if not reached:
            raise NotConsolidated(
                f"the servo did not hold {force:g} N within {tolerance:g} in {max_steps} steps "
                f"(it reached {s.servo_force(body):.4g} N); raise the servo_max_speed or lower "
                "the target")

    return Stage(f"consolidate to {force:g} N", start, until=steady, end=end, state=(held,))
