"""Direct shear: a split box, a constant normal force, a sideways
displacement of the upper half.

Geometry: the lower half (body ``lower``: bottom, the lower parts of the side walls) is fixed;
the upper half (body ``upper``: the upper parts of the side walls) and the top platen (body
``top``) move sideways together. Two lips close the gap the shear opens between the halves: one
on the upper half's left wall, pointing left, one on the lower half's right wall, pointing right,
each ``flange_over_radius`` mean radii long at the split height. Walls do not touch each other,
so the lips may overlap the other half's walls.

``prepare``: settle under gravity in the open box, cut the upper walls to the box height (or
just above the settled sample, when that stands higher before consolidation), place
the top platen half a radius above the highest disk and servo it to ``normal_force`` until the
force stays within ``tolerance`` of it (consolidation): the recorded sample.
``load``: keep the servo; move the upper half and the platen at ``shear_speed`` until the shear
displacement reaches ``shear_distance``.

History columns: stage, shear_displacement (m), shear_force (the force the disks put on the
upper half against its motion, N), normal_force (on the platen, N), tau and sigma (over the box
length x L, Pa), tau_over_sigma, top_y (m, its rise is the dilation), porosity_left and
porosity_right (the halves of the sample, each the lower quarter box and the upper quarter box
above it, shifted with the upper half: exact disk areas), n_outside (disks that left the box:
must stay 0).
"""

from dataclasses import dataclass

import numpy as np

from crushsim.measures import geometry
from crushsim.assembly.packing import random_sample
from crushsim.engine import Simulation
from crushsim.protocols.consolidate import consolidate
from crushsim.protocols.platen import place_above
from crushsim.protocols.settle import deposit
from crushsim.protocols.travel import travel
from crushsim.stages import Stage, observed
from crushsim.scenario import Scenario, Speed, key
from crushsim.protocols.readings import friction_figures, friction_headlines, friction_summary
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register
from crushsim.state import make_disks, make_walls


@dataclass(frozen=True)
class DirectShearTable:
    """[direct_shear]: a split box; the top platen servoed to a normal force, then the upper half
    (and the platen with it) moved sideways at constant speed."""
    normal_force: float = key("normal force held on the top platen by its servo, N", gt=0.0)
    shear_speed: Speed = key("speed of the upper half, m/step or m/s", Speed(5e-8, "m/step"))
    shear_distance: float = key("shear displacement at the end, m", 0.005, gt=0.0)
    split_over_height: float = key("height of the split over [box] height", 0.5, gt=0.0, lt=1.0)
    flange_over_radius: float = key(
        "length of the lips that close the gap between the halves, in mean radii", 2.0, ge=0.0)
    servo_gain: float = key("servo gain (PFC style)", 0.8, gt=0.0, le=1.0)
    servo_max_speed: Speed = key("top platen speed cap, m/step or m/s", Speed(1e-6, "m/step"))
    tolerance: float = key(
        "consolidated when the normal force is within this fraction of its target", 0.01,
        gt=0.0, lt=1.0)
    gap_over_radius: float = key(
        "initial clearance of the top platen above the highest disk, mean radii", 0.5, ge=0.0)


@dataclass
class Box:
    width: float
    split: float
    stage: int = 0


def build(sc: Scenario) -> tuple:
    d, cfg = sc.disks, sc.study
    width, split = sc.box.width, sc.study.split_over_height * sc.box.height
    x, y, r, top = random_sample(sc)
    disks = make_disks(x, y, r, d.density, d.kn, d.ks, d.mu, spare=1.0)
    tall = top + 2.0 * r.max()
    lip = cfg.flange_over_radius * d.radius
    bodies = {
        "lower": [(0.0, 0.0, width, 0.0), (0.0, 0.0, 0.0, split), (width, 0.0, width, split),
                  (width, split, width + lip, split)],
        "upper": [(0.0, split, 0.0, tall), (width, split, width, tall), (-lip, split, 0.0, split)],
        "top": [(0.0, tall, width, tall)],
    }
    return disks, make_walls(bodies, sc.walls.kn, sc.walls.ks, sc.walls.mu)


def observe(box: Box, sim: Simulation) -> dict[str, float]:
    d, walls = sim.disks, sim.walls
    n = d.n
    area = box.width * 1.0
    shift = float(walls.disp[walls.body_index("upper"), 0])
    top_y = float(walls.segments("top")[0, 1])
    normal = float(walls.body_force("top")[1])
    shear = float(-walls.body_force("upper")[0] - walls.body_force("top")[0])
    x, y, r = d.pos[:n, 0], d.pos[:n, 1], d.radius[:n]
    half = 0.5 * box.width
    row = {"stage": float(box.stage), "shear_displacement": shift, "shear_force": shear,
           "normal_force": normal, "tau": shear / area, "sigma": normal / area,
           "tau_over_sigma": shear / normal if normal > 0 else np.nan, "top_y": top_y}
    for side, x0 in (("left", 0.0), ("right", half)):
        solid = (geometry.disk_area_in_rect(x, y, r, x0, x0 + half, 0.0, box.split).sum()
                 + geometry.disk_area_in_rect(x, y, r, x0 + shift, x0 + shift + half, box.split,
                                             top_y).sum())
        room = half * box.split + half * (top_y - box.split)
        row[f"porosity_{side}"] = float(geometry.porosity(solid, room))
    inside_lower = (y < box.split) & (x > -r) & (x < box.width + r)
    inside_upper = (y >= box.split) & (x > shift - r) & (x < box.width + shift + r)
    row["n_outside"] = float(n - np.count_nonzero(inside_lower | inside_upper))
    return row


def prepare(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    box = Box(width=sc.box.width, split=cfg.split_over_height * sc.box.height)

    def place(sim: Simulation) -> None:
        surface = sim.disks.highest_point()
        # a loose settled sample may stand above the box until the platen consolidates it (the
        # lips, at the split, stay as they are)
        sim.cut_body("upper", max(sc.box.height, surface + 2 * sc.disks.radius), above=box.split)
        place_above(sim, "top", cfg.gap_over_radius * sc.disks.radius)
        servo(sim)

    def servo(sim: Simulation) -> None:
        sim.set_servo("top", (0.0, -1.0), cfg.normal_force,
                      cfg.servo_max_speed.per_second(sim.dt0), cfg.servo_gain)

    stages = [*deposit(sc), consolidate("top", cfg.normal_force, cfg.tolerance, begin=place)]
    return observed(observe, box, stages)


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    box = Box(width=sc.box.width, split=cfg.split_over_height * sc.box.height, stage=1)

    def servo(sim: Simulation, _) -> None:
        sim.set_servo("top", (0.0, -1.0), cfg.normal_force,
                      cfg.servo_max_speed.per_second(sim.dt0), cfg.servo_gain)

    return observed(observe, box, [travel("shear", ("upper", "top"), (1.0, 0.0), cfg.shear_speed,
                                          cfg.shear_distance, setup=servo)])


# --- how the study is read ----------------------------------------------------------------
STUDY = register(Study(
    "direct_shear", DirectShearTable, "normal_force (N) and the shear", build, prepare, load,
    "Direct shear", Axis("shear_displacement", "shear displacement [mm]", 1e3),
    Axis("tau_over_sigma", "tau / sigma [-]"), "shear_speed",
    friction_summary("tau_over_sigma"), friction_headlines, friction_figures("tau / sigma"),
    columns=("stage", "n_outside", "normal_force", "porosity_left", "porosity_right",
             "shear_displacement", "shear_force", "sigma", "tau", "tau_over_sigma", "top_y"),
    figures=(FigureSpec("shear", (
        Panel(Axis("shear_displacement", "shear displacement [mm]", 1e3),
              (Curve("tau_over_sigma"),), "tau / sigma [-]", rows=1, relative=True,
              mark="peak_residual"),
        Panel(Axis("shear_displacement", "shear displacement [mm]", 1e3),
              (Curve("top_y", scale=1e3, relative=True),), "dilation: platen rise [mm]", rows=1,
              relative=True)),
        needs=("tau_over_sigma", "top_y"), stacked=True),)))
