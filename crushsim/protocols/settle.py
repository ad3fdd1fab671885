"""Settling: let the sample come to rest under gravity.

Quiescence criterion (PFC's "mean ratio"): the mean unbalanced force on the disks (contact
forces plus weight) divided by the mean contact force stays below ``[settle] ratio`` at
``QUIET_CHECKS`` successive checks, ``[settle] check_every`` steps apart (a single check can
catch a creeping pile in a quiet moment). With no contact at all the ratio is infinite.

``[settle] beta_n`` adds a normal contact dashpot and ``[settle] alpha`` sets the local damping
for the stage's duration only (the stages after it keep the scenario's damping): the
preparation's inertia is not a result, and together they cut the steps to quiescence, a falling
disk's acceleration being (1 - alpha) g under local damping (docs/performance.md).
"""

from crushsim.engine import Simulation
from crushsim.errors import PreparationFailure
from crushsim.stages import Stage, Tally


class NotSettled(PreparationFailure):
    """The sample did not come to rest within the allowed steps."""


QUIET_CHECKS = 3


def settle(sc) -> Stage:
    """The stage that runs until the sample is quiescent."""
    cfg = sc.settle
    streak = Tally()

    def quiet_now(s: Simulation) -> bool:
        streak.value = streak.value + 1 if s.unbalanced_ratio() < cfg.ratio else 0
        return streak.value >= QUIET_CHECKS

    def begin(s: Simulation) -> int:
        if cfg.beta_n > 0.0:
            s.set_dashpot(cfg.beta_n)
        if cfg.alpha is not None:
            s.set_local_damping(cfg.alpha)
        return cfg.max_steps

    def end(s: Simulation, quiet: bool) -> None:
        if cfg.beta_n > 0.0:
            s.set_dashpot(None)
        if cfg.alpha is not None:
            s.set_local_damping(None)
        if not quiet:
            raise NotSettled(
                f"the sample did not settle in [settle] max_steps = {cfg.max_steps} steps "
                f"(unbalanced force ratio {s.unbalanced_ratio():.3g} > [settle] ratio = "
                f"{cfg.ratio:g}); raise max_steps or ratio, or add a [damping] table")

    return Stage("settle", begin, until=quiet_now,
                 check_every=cfg.check_every, end=end, state=(streak,))
