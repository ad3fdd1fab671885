"""The loading stage most studies end in: bodies moved at a constant speed until one of them has
travelled a set distance (a shear box's upper half, a ring shear's or simple shear's top wall,
a footing)."""

from dataclasses import dataclass

import numpy as np

from crushsim.engine import Simulation
from crushsim.protocols.budget import travel_steps
from crushsim.scenario import Speed
from crushsim.stages import Stage


@dataclass
class Travel:
    """Where the leading body was when the stage began (m, x and y) and how far it goes (m)."""

    start: np.ndarray
    distance: float = 0.0


def travel(name: str, bodies: tuple[str, ...], direction: tuple[float, float], speed: Speed,
           distance: float = 0.0, setup=None) -> Stage:
    """Move ``bodies`` at ``speed`` along the unit ``direction`` (a component that is 0 is left
    as it is: a servo may drive it) until the first has travelled ``distance`` (m) along it.
    ``setup(sim, travel)`` runs first (servos, marks; it may set ``travel.distance``); a
    snapshot then records the state the loading starts from."""
    t = Travel(start=np.zeros(2), distance=distance)
    ex, ey = direction
    unit = np.array(direction, np.float64)

    def begin(sim: Simulation) -> int:
        if setup is not None:
            setup(sim, t)
        v = speed.per_second(sim.dt0)
        for body in bodies:
            sim.move_body(body, v * ex if ex else None, v * ey if ey else None)
        t.start = sim.walls.disp[sim.walls.body_index(bodies[0])].copy()
        sim.snapshot()
        return travel_steps(t.distance, v, sim.dt0)

    def travelled(s: Simulation) -> float:
        return float((s.walls.disp[s.walls.body_index(bodies[0])] - t.start) @ unit)

    return Stage(name, begin, until=lambda s: travelled(s) >= t.distance,
                 fraction=lambda s: travelled(s) / t.distance, state=(t,))
