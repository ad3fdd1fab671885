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

import math
from dataclasses import dataclass

import numpy as np

from crushsim.assembly.walls import rectangle
from crushsim.engine import Simulation
from crushsim.protocols.construct import (compact_to_force, container, embed, layer_report,
                                          surface_height)
from crushsim.protocols.settle import deposit, settle
from crushsim.protocols.travel import travel
from crushsim.stages import Stage, edit, observed
from crushsim.scenario import Scenario, Speed, key
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register
from crushsim.measures import strength

FOOTING = "footing"


_COMPACT_TO = "compact until the largest contact force is this fraction of the break force"


@dataclass(frozen=True)
class FootingTable:
    """[footing]: a layer compacted without friction by a temporary top wall; a rigid footing
    embedded at mid width and pushed down at constant speed."""
    compact_speed: Speed = key("temporary top wall speed, m/step or m/s", Speed(1e-6, "m/step"))
    compact_to: float = key(_COMPACT_TO, 0.9, gt=0.0, le=1.0)
    width: float = key("footing width B, m", 0.2, gt=0.0)
    embedment: float = key("depth of the footing base below the surface, m", 0.05, ge=0.0)
    height: float = key("footing height, m", 0.15, gt=0.0)
    speed: Speed = key("footing speed, m/step or m/s", Speed(5e-7, "m/step"))
    settlement: float = key("settlement at the end, m", 0.05, gt=0.0)
    grid: float = key("cell size of the coloured grid of disks, m", 0.1, gt=0.0)

    def check(self, sc) -> None:
        if self.width >= sc.box.width:
            raise ValueError(f"[footing] width = {self.width!r}: the footing must be narrower "
                             f"than [box] width = {sc.box.width:g} m")
        if self.embedment >= sc.box.height:
            raise ValueError(f"[footing] embedment = {self.embedment!r}: must be less than [box] "
                             f"height = {sc.box.height:g} m")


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


def prepare(sc: Scenario) -> list[Stage]:
    cfg = sc.study

    def embed_footing(sim: Simulation) -> None:
        sim.notes.update(layer_report(sim, sc.box.width, sc.gravity.g if sc.gravity else 0.0))
        middle = 0.5 * sc.box.width
        surface = surface_height(sim, middle - cfg.width, middle + cfg.width)
        base = surface - cfg.embedment
        segments = rectangle(middle - 0.5 * cfg.width, base, middle + 0.5 * cfg.width,
                             base + cfg.height)
        sim.notes["embedding_deleted"] = embed(sim, FOOTING, segments)
        sim.notes["footing_base"] = base
        sim.set_friction(sc.disks.mu)

    stages = [*deposit(sc), edit("frictionless", lambda s: s.set_friction(0.0)),
              *compact_to_force(sc), edit("embed the footing", embed_footing), settle(sc)]
    return observed(observe, Loading(width=cfg.width), stages)


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study

    def mark(sim: Simulation, _) -> None:
        d = sim.disks
        sim.mark(grid_colours(d.pos[: d.n, 0], d.pos[: d.n, 1], cfg.grid))

    return observed(observe, Loading(width=cfg.width, stage=1), [travel(
        "loading", (FOOTING,), (0.0, -1.0), cfg.speed, cfg.settlement, setup=mark)])


# --- how the study is read ----------------------------------------------------------------
def summary(run) -> dict:
    h, width = run.last_stage, run.scenario.footing.width
    cap = strength.bearing_capacity(h["settlement"], h["footing_pressure"], width)
    gamma = run.run.get("unit_weight", math.nan)
    return {"bearing_capacity": cap, "unit_weight": gamma,
            "n_gamma": strength.n_gamma(cap["q_ult"], gamma, width)}


STUDY = register(Study(
    "footing", FootingTable, "footing geometry and loading", build, prepare, load,
    "Strip footing", Axis("settlement", "settlement [mm]", 1e3),
    Axis("footing_pressure", "footing pressure [kPa]", 1e-3), "speed", summary,
    lambda run, s: {"bearing_capacity": s["bearing_capacity"]["q_ult"]},
    (("bearing capacity q_ult [kPa]", ("study", "bearing_capacity", "q_ult"), 1e-3),
     ("settlement at q_ult [mm]", ("study", "bearing_capacity", "settlement"), 1e3),
     ("N_gamma", ("study", "n_gamma"), 1.0)),
    columns=("stage", "footing_force", "footing_pressure", "settlement"),
    figures=(FigureSpec("footing", (Panel(
        Axis("settlement", "settlement [mm]", 1e3),
        (Curve("footing_pressure", "footing pressure", 1e-3),), "footing pressure [kPa]",
        mark_peak="peak {y:.4g} kPa at {x:.3g} mm"),), needs=("footing_pressure", "settlement")),),
    findings_figures=lambda run: {"bearing_force": summary(run)["bearing_capacity"]["q_ult"]
                                  * run.scenario.footing.width}))
