"""Strip footing.

``prepare``: settle the sample in the box; set the disk friction to zero and compact it with a
temporary top wall until the largest contact force is ``compact_to`` of the break force, unload
and delete the wall (construct.compact); note the layer thickness and bulk unit weight; embed a
rigid footing ``width`` wide with its base ``embedment`` below the surface at mid width, deleting
the disks it overlaps; restore the friction. The state after it is the recorded sample.
``load``: colour the disks in a checkerboard of ``grid`` cells (``marked`` 1 and 2: the
deformed grid shows the failure mechanism) and push the footing down at ``speed`` to
``settlement``.

History columns: stage, settlement (m), footing_force (the upward force of the disks on the
footing, N), footing_pressure (that force over the width, Pa). The bearing capacity is the
peak pressure (analyze).
"""

from dataclasses import dataclass

import numpy as np

from crushsim.assembly.walls import rectangle
from crushsim.engine import Simulation
from crushsim.protocols.budget import travel_steps
from crushsim.protocols.construct import (compact_to_force, container, embed, layer_report,
                                          surface_height)
from crushsim.protocols.settle import settle
from crushsim.scenario import Scenario

FOOTING = "footing"


@dataclass
class Loading:
    width: float
    stage: int = 0


def build(sc: Scenario) -> tuple:
    return container(sc)


def observe(test: Loading, sim: Simulation) -> dict[str, float]:
    row = {"stage": float(test.stage), "settlement": np.nan, "footing_force": np.nan,
           "footing_pressure": np.nan}
    if FOOTING in sim.walls.body_names:
        w = sim.walls
        force = float(w.body_force(FOOTING)[1])
        row.update(settlement=float(-w.disp[w.body_index(FOOTING), 1]), footing_force=force,
                   footing_pressure=force / test.width)
    return row


def grid_colours(x: np.ndarray, y: np.ndarray, cell: float) -> np.ndarray:
    """Checkerboard colours 1 and 2 of square cells ``cell`` wide with a corner at the origin."""
    return 1 + (np.floor(x / cell).astype(np.int64) + np.floor(y / cell).astype(np.int64)) % 2


def prepare(sim: Simulation) -> None:
    sc, cfg = sim.sc, sim.sc.footing
    test = Loading(width=cfg.width)
    sim.observe = lambda s: observe(test, s)
    settle(sim)
    sim.set_friction(0.0)
    sim.notes.update(compact_to_force(sim, cfg.compact_speed.per_second(sim.dt0), cfg.compact_to))
    sim.notes.update(layer_report(sim, sc.box.width, sc.gravity.g if sc.gravity else 0.0))
    middle = 0.5 * sc.box.width
    surface = surface_height(sim, middle - cfg.width, middle + cfg.width)
    base = surface - cfg.embedment
    segments = rectangle(middle - 0.5 * cfg.width, base, middle + 0.5 * cfg.width,
                         base + cfg.height)
    sim.notes["embedding_deleted"] = embed(sim, FOOTING, segments)
    sim.notes["footing_base"] = base
    sim.set_friction(sc.disks.mu)
    settle(sim)


def load(sim: Simulation) -> None:
    cfg = sim.sc.footing
    test = Loading(width=cfg.width, stage=1)
    sim.observe = lambda s: observe(test, s)
    d = sim.disks
    d.marked[: d.n] = grid_colours(d.pos[: d.n, 0], d.pos[: d.n, 1], cfg.grid)
    w = sim.walls
    b = w.body_index(FOOTING)
    start = float(w.disp[b, 1])
    speed = cfg.speed.per_second(sim.dt0)
    w.vel[b] = (0.0, -speed)
    sim.snapshot()
    sim.begin_stage("loading", lambda s: (start - s.walls.disp[b, 1]) / cfg.settlement)
    steps = travel_steps(cfg.settlement, speed, sim.dt0)
    sim.run(steps, until=lambda s: start - s.walls.disp[b, 1] >= cfg.settlement)


def run(sim: Simulation) -> None:
    prepare(sim)
    load(sim)
