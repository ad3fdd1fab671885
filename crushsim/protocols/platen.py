"""Placing a loading wall on a settled sample."""

from crushsim.engine import Simulation


def place_above(sim: Simulation, body: str, gap: float) -> float:
    """Move ``body`` straight up or down so that its lowest point is ``gap`` (m) above the highest
    disk, and rebuild the neighbour lists; returns that height, m."""
    height = sim.disks.highest_point() + gap
    lowest = float(sim.walls.segments(body)[:, [1, 3]].min())
    sim.walls.translate_body(body, 0.0, height - lowest)
    sim.rebuild()
    return height
