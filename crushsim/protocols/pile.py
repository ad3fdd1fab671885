"""Driven pile.

``prepare``: settle the sample in the container; compact it with a temporary top wall until the
largest contact force is ``compact_to`` of the break force and unload (construct.compact); set
the disk friction to zero, compact and unload again the same way; restore the friction. The
state after it is the recorded sample twins share; the notes give the layer thickness and unit
weight.
``load``: a closed-ended pile (``width``, two tip planes at ``tip_angle`` to the vertical) is
placed with its tip just above the surface at mid width and driven down at ``speed`` until the
tip is ``penetration`` below the surface it started from.

History columns: stage, penetration (m), tip_force and shaft_force (the upward force of the
disks on the tip planes and on the shaft, N: the tip and shaft resistance), pile_force (their
sum, N), pile_side_force (the horizontal pressure of the disks on the shaft, N, summed over
both sides as magnitudes), and the inertial number of the driving, I = (v / B) d_mean /
sqrt(q / rho) with v / B the pile's speed over its width, q the tip force over the width and rho
the density of the inertial mass (``measures.inertia``).
"""

from dataclasses import dataclass

import numpy as np

from crushsim.assembly.walls import pile as pile_segments
from crushsim.engine import Simulation
from crushsim.measures.inertia import inertial_density, inertial_number
from crushsim.protocols.budget import travel_steps
from crushsim.protocols.construct import (compact_to_force, container, layer_report,
                                          surface_height)
from crushsim.protocols.settle import deposit, settle
from crushsim.stages import Stage, edit, observed
from crushsim.scenario import Scenario, Speed, key
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register

PILE = "pile"
TIP, SHAFT = (0, 1), (2, 3, 4)  # segment numbers within the pile body (build.walls.pile)


_COMPACT_TO = "compact until the largest contact force is this fraction of the break force"


@dataclass(frozen=True)
class PileTable:
    """[pile]: a container compacted twice (with friction, then without) by a temporary top
    wall; a closed-ended pile driven down at constant speed."""
    compact_speed: Speed = key("temporary top wall speed, m/step or m/s", Speed(1e-6, "m/step"))
    compact_to: float = key(_COMPACT_TO, 0.9, gt=0.0, le=1.0)
    width: float = key("pile width, m", 0.03, gt=0.0)
    tip_angle: float = key("angle of the two tip planes to the vertical, deg", 45.0, gt=0.0,
                            lt=90.0)
    speed: Speed = key("driving speed, m/step or m/s", Speed(1e-6, "m/step"))
    penetration: float = key("depth of the tip below the surface at the end, m", 0.45, gt=0.0)

    def check(self, sc) -> None:
        if self.width >= sc.box.width:
            raise ValueError(f"[pile] width = {self.width!r}: the pile must be narrower than "
                             f"[box] width = {sc.box.width:g} m")


@dataclass
class Driving:
    stage: int = 0
    surface: float = np.nan  # the surface level under the pile before driving, m
    tip0: float = np.nan  # tip height at the start, m
    rate: float = 0.0  # the pile's speed over its width, 1/s


def build(sc: Scenario) -> tuple:
    return container(sc)


def pile_forces(sim: Simulation) -> dict[str, float]:
    """Forces of the disks on the pile's tip and shaft, N."""
    w = sim.walls
    segs = np.flatnonzero(w.body == w.body_index(PILE))
    tip = w.force[segs[list(TIP)]]
    shaft = w.force[segs[list(SHAFT)]]
    return {"tip_force": float(tip[:, 1].sum()), "shaft_force": float(shaft[:, 1].sum()),
            "pile_side_force": float(np.abs(shaft[:, 0]).sum())}


def observe(test: Driving, sim: Simulation) -> dict[str, float]:
    row = {"stage": float(test.stage), "penetration": np.nan, "tip_force": np.nan,
           "shaft_force": np.nan, "pile_force": np.nan, "pile_side_force": np.nan,
           "inertial_number": np.nan}
    if test.stage == 1:
        tip_y = float(sim.walls.segments(PILE)[0, 1])
        row.update(pile_forces(sim))
        row["penetration"] = test.surface - tip_y
        row["pile_force"] = row["tip_force"] + row["shaft_force"]
        d, width = sim.disks, sim.sc.study.width
        density = inertial_density(sim.sc.disks.density, d.mass[: d.n], d.inertial_mass[: d.n])
        row["inertial_number"] = inertial_number(test.rate, 2 * float(d.radius[: d.n].mean()),
                                                 row["tip_force"] / width, density)
    return row


def prepare(sc: Scenario) -> list[Stage]:
    def report(sim: Simulation) -> None:
        sim.notes.update(layer_report(sim, sc.box.width, sc.gravity.g if sc.gravity else 0.0))

    stages = [*deposit(sc), *compact_to_force(sc, "first_"),
              edit("frictionless", lambda s: s.set_friction(0.0)),
              *compact_to_force(sc, "second_"),
              edit("friction back", lambda s: s.set_friction(sc.disks.mu)),
              settle(sc), edit("layer report", report)]
    return observed(observe, Driving(), stages)


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    test = Driving(stage=1)

    def begin(sim: Simulation) -> int:
        middle = 0.5 * sc.box.width
        half = 0.5 * cfg.width
        test.surface = surface_height(sim, middle - 4 * cfg.width, middle + 4 * cfg.width)
        d = sim.disks
        under = np.abs(d.pos[: d.n, 0] - middle) < half + d.radius[: d.n]
        test.tip0 = float((d.pos[: d.n, 1] + d.radius[: d.n])[under].max()) + 0.5 * sc.disks.radius
        length = (test.tip0 - test.surface) + cfg.penetration + 0.1 * sc.box.height + half
        sim.add_body(PILE, pile_segments(middle, test.tip0, cfg.width, cfg.tip_angle, length),
                     sc.walls.kn, sc.walls.ks, sc.walls.mu)
        speed = cfg.speed.per_second(sim.dt0)
        sim.move_body(PILE, 0.0, -speed)
        test.rate = speed / cfg.width
        sim.snapshot()
        return travel_steps(test.tip0 - test.surface + cfg.penetration, speed, sim.dt0)

    def tip(s: Simulation) -> float:
        return float(s.walls.segments(PILE)[0, 1])

    return observed(observe, test, [Stage(
        "driving", begin, until=lambda s: test.surface - tip(s) >= cfg.penetration,
        fraction=lambda s: (test.tip0 - tip(s)) / (test.tip0 - test.surface + cfg.penetration))])


# --- how the study is read ----------------------------------------------------------------
PILE_FORCES = ("tip_force", "shaft_force", "pile_force")


def summary(run) -> dict:
    h = run.last_stage
    return {name: {"peak": float(np.nanmax(h[name])), "mean": float(np.nanmean(h[name])),
                   "final": float(h[name][-1])} for name in PILE_FORCES} | {
            "penetration": float(h["penetration"][-1])}


STUDY = register(Study(
    "pile", PileTable, "pile geometry and driving", build, prepare, load, "Driven pile",
    Axis("penetration", "penetration [cm]", 1e2), Axis("pile_force", "pile resistance [kN]", 1e-3),
    "speed", summary,
    lambda run, s: {"peak_tip_force": s["tip_force"]["peak"],
                    "mean_tip_force": s["tip_force"]["mean"]},
    (("tip force, peak [kN]", ("study", "tip_force", "peak"), 1e-3),
     ("tip force, mean [kN]", ("study", "tip_force", "mean"), 1e-3),
     ("shaft force, peak [kN]", ("study", "shaft_force", "peak"), 1e-3),
     ("shaft force, mean [kN]", ("study", "shaft_force", "mean"), 1e-3),
     ("penetration [m]", ("study", "penetration"), 1.0)),
    columns=("stage", "inertial_number", "penetration", "pile_force", "pile_side_force",
             "shaft_force", "tip_force"),
    figures=(FigureSpec("pile", (Panel(
        Axis("penetration", "penetration [cm]", 1e2),
        (Curve("tip_force", "tip", 1e-3), Curve("shaft_force", "shaft", 1e-3),
         Curve("pile_force", "total", 1e-3)), "force [kN]"),),
        needs=("pile_force", "penetration", "tip_force", "shaft_force")),),
    findings_figures=lambda run: {"mean_shaft_force": summary(run)["shaft_force"]["mean"]}))
