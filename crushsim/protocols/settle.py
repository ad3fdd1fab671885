"""Settling: let the sample come to rest under gravity.

Quiescence criterion (PFC's "mean ratio"): the mean unbalanced force on the disks (contact
forces plus weight) divided by the mean contact force falls below ``[settle] ratio``, checked
every ``[settle] check_every`` steps. With no contact at all the ratio is infinite.
"""

from crushsim.engine import Simulation


class NotSettled(RuntimeError):
    """The sample did not come to rest within the allowed steps."""


def settle(sim: Simulation) -> int:
    """Run until quiescent; returns the number of steps taken."""
    cfg = sim.sc.settle
    start = sim.step
    quiet = sim.run(cfg.max_steps, until=lambda s: s.unbalanced_ratio() < cfg.ratio,
                    check_every=cfg.check_every)
    if not quiet:
        raise NotSettled(
            f"the sample did not settle in [settle] max_steps = {cfg.max_steps} steps (unbalanced "
            f"force ratio {sim.unbalanced_ratio():.3g} > [settle] ratio = {cfg.ratio:g}); raise "
            "max_steps or ratio, or add a [damping] table")
    return sim.step - start
