"""Settling: let the sample come to rest under gravity.

Quiescence criterion (PFC's "mean ratio"): the mean unbalanced force on the disks (contact
forces plus weight) divided by the mean contact force stays below ``[settle] ratio`` at
``QUIET_CHECKS`` successive checks, ``[settle] check_every`` steps apart (a single check can
catch a creeping pile in a quiet moment). With no contact at all the ratio is infinite.

``[settle] beta_n`` adds a normal contact dashpot and ``[settle] alpha`` sets the local damping
for the stage's duration only (the stages after it keep the scenario's damping): the
preparation's inertia is not a result, and together they cut the steps to quiescence, a falling
disk's acceleration being (1 - alpha) g under local damping (docs/performance.md).

``deposit`` is a protocol's first settling, where the sample forms from disks placed at random.
With ``[settle] gravity_factor = s > 1`` the disks fall and pack under s g and then settle again
under g. Gravity, Coulomb friction and local damping are all rate-independent, so for rigid
disks a deposit under s g would be the deposit under g played sqrt(s) times as fast, in sqrt(s)
times fewer steps, the step being held by the contact stiffness. What s changes is how hard the
disks press and strike against their finite stiffness: s times the weight's overlaps, sqrt(s)
times the impact speeds. Measured on ensembles of the shrunk pile (docs/performance.md), the
samples deposited under 4 g are the material deposited under g within the intervals; those
under 16 g are not (the unbreakable pile denser, its shaft force higher).
"""

from crushsim.engine import Simulation
from crushsim.errors import PreparationFailure
from crushsim.stages import Stage, Tally


class NotSettled(PreparationFailure):
    """The sample did not come to rest within the allowed steps."""


QUIET_CHECKS = 3


def settle(sc, gravity: float = 1.0, name: str = "settle") -> Stage:
    """The stage that runs until the sample is quiescent, under ``gravity`` times [gravity] g."""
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
        if gravity != 1.0:
            s.set_gravity(gravity)
        return cfg.max_steps

    def end(s: Simulation, quiet: bool) -> None:
        if cfg.beta_n > 0.0:
            s.set_dashpot(None)
        if cfg.alpha is not None:
            s.set_local_damping(None)
        if gravity != 1.0:
            s.set_gravity(None)
        if not quiet:
            under = f" under {gravity:g} g" if gravity != 1.0 else ""
            raise NotSettled(
                f"the sample did not settle{under} in [settle] max_steps = {cfg.max_steps} steps "
                f"(unbalanced force ratio {s.unbalanced_ratio():.3g} > [settle] ratio = "
                f"{cfg.ratio:g}); raise max_steps or ratio, or add a [damping] table")

    return Stage(name, begin, until=quiet_now,
                 check_every=cfg.check_every, end=end, state=(streak,))


def deposit(sc) -> list[Stage]:
    """A protocol's first settling, where the disks placed at random fall and pack: under
    ``[settle] gravity_factor`` times g and then settled again under g (one plain ``settle``
    at a factor of 1)."""
    factor = sc.settle.gravity_factor
    if factor == 1.0:
        return [settle(sc)]
    return [settle(sc, factor, name="deposit"), settle(sc)]
