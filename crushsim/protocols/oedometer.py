"""Oedometer (confined uniaxial compression).

``prepare`` (stage 0): settle the random sample under gravity in an open box, cut the side
walls to the box height. The state after it is the recorded sample twins start from.
``load`` (stage 1): place the top platen just above the highest disk (``gap_over_radius``
mean radii) and move it down at ``wall_speed`` until the top-wall force reaches
``stop_force`` or the axial strain reaches ``stop_strain`` (platen travel over the sample
height at the start of loading).

History columns added: stage, top_force and bottom_force (N, compressive positive), top_y (m),
strain, void_ratio of the whole sample and of its upper and lower halves (from the exact disk
areas inside the region between the bottom wall and the platen, split at mid height), and the
inertial number I = (strain rate) d_mean / sqrt(p / rho) of the loading, p the platen stress and
rho the density of the inertial mass (the material's, unless density scaling raised it).
"""

from dataclasses import dataclass

import numpy as np

from crushsim.measures import geometry
from crushsim.measures.inertia import inertial_density, inertial_number
from crushsim.assembly.packing import random_sample
from crushsim.assembly.walls import open_box, platen
from crushsim.engine import Simulation
from crushsim.protocols.budget import travel_steps
from crushsim.protocols.platen import place_above
from crushsim.protocols.settle import deposit
from crushsim.measures import strength
from crushsim.protocols.readings import breaks_in_loading, first_break_steps
from crushsim.scenario import Scenario, Speed, key
from crushsim.stages import Stage, edit, observed
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register
from crushsim.state import make_disks, make_walls


@dataclass(frozen=True)
class OedometerTable:
    """[oedometer]: confined uniaxial compression by a top wall moving down at constant speed."""
    wall_speed: Speed = key("top wall speed, m/step or m/s", Speed(1e-7, "m/step"))
    stop_force: float | None = key("stop when the top wall force reaches this, N", None, gt=0.0)
    stop_strain: float | None = key("stop at this axial strain of the sample", None, gt=0.0, lt=1.0)
    gap_over_radius: float = key(
        "initial clearance of the top wall above the highest disk, mean radii", 0.5, ge=0.0)

    def check(self, sc) -> None:
        if self.stop_force is None and self.stop_strain is None:
            raise ValueError("[oedometer] has no stop condition: give stop_force (N) or "
                             "stop_strain (axial strain in (0, 1)), or both")


@dataclass
class Oedometer:
    """What the observer needs to know of the test in progress."""

    width: float
    stage: int = 0
    height0: float = np.nan  # sample height at the start of loading, m
    strain_rate: float = 0.0  # 1/s


def build(sc: Scenario) -> tuple:
    d, w = sc.disks, sc.box
    x, y, r, top = random_sample(sc)
    disks = make_disks(x, y, r, d.density, d.kn, d.ks, d.mu, spare=1.0)
    bodies = open_box(w.width, top + 2.0 * r.max())
    bodies["top"] = platen(0.0, w.width, top + 2.0 * r.max())
    walls = make_walls(bodies, sc.walls.kn, sc.walls.ks, sc.walls.mu)
    return disks, walls


def observe(test: Oedometer, sim: Simulation) -> dict[str, float]:
    d, walls = sim.disks, sim.walls
    top_y = float(walls.segments("top")[0, 1])
    top_force = float(walls.body_force("top")[1])
    row = {
        "stage": float(test.stage),
        "top_force": top_force,
        "bottom_force": float(-walls.body_force("bottom")[1]),
        "top_y": top_y,
        "strain": (test.height0 - top_y) / test.height0 if test.stage == 1 else 0.0,
        "void_ratio": np.nan, "void_ratio_upper": np.nan, "void_ratio_lower": np.nan,
        "inertial_number": np.nan,
    }
    if test.stage == 1:
        yc, r = d.pos[: d.n, 1], d.radius[: d.n]
        mid = 0.5 * top_y
        for column, (y0, y1) in (("void_ratio", (0.0, top_y)), ("void_ratio_lower", (0.0, mid)),
                                 ("void_ratio_upper", (mid, top_y))):
            solid = geometry.disk_area_in_band(yc, r, y0, y1).sum()
            row[column] = float(geometry.void_ratio(solid, test.width * (y1 - y0)))
        density = inertial_density(sim.sc.disks.density, d.mass[: d.n], d.inertial_mass[: d.n])
        row["inertial_number"] = inertial_number(test.strain_rate, 2 * r.mean(),
                                                 top_force / test.width, density)
    return row


def prepare(sc: Scenario) -> list[Stage]:
    def cut_sides(sim: Simulation) -> None:
        # the sides were as tall as the generation region: cut them to the box, or just above
        # a loose sample that stands higher until the platen compresses it
        surface = sim.disks.highest_point()
        for side in ("left", "right"):
            sim.cut_body(side, max(sc.box.height, surface + 2 * sc.disks.radius))

    return observed(observe, Oedometer(width=sc.box.width),
                    [*deposit(sc), edit("cut the side walls", cut_sides)])


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    test = Oedometer(width=sc.box.width, stage=1)

    def begin(sim: Simulation) -> int:
        test.height0 = place_above(sim, "top", cfg.gap_over_radius * sc.disks.radius)
        speed = cfg.wall_speed.per_second(sim.dt0)
        test.strain_rate = speed / test.height0
        sim.move_body("top", 0.0, -speed)
        sim.snapshot()
        # at most the steps to travel the stop strain (or 90 % of the height) at dt0, with
        # room for breakage to shrink dt (budget.DT_ROOM); the stop condition ends it sooner
        return travel_steps((cfg.stop_strain or 0.9) * test.height0, speed, sim.dt0)

    def done(s: Simulation) -> bool:
        row = observe(test, s)
        return ((cfg.stop_force is not None and row["top_force"] >= cfg.stop_force)
                or (cfg.stop_strain is not None and row["strain"] >= cfg.stop_strain))

    def fraction(s: Simulation) -> float:
        return max(s.walls.body_force("top")[1] / cfg.stop_force if cfg.stop_force else 0.0,
                   (test.height0 - s.walls.segments("top")[0, 1]) / test.height0
                   / cfg.stop_strain if cfg.stop_strain else 0.0)

    return observed(observe, test, [Stage("compression", begin, until=done, fraction=fraction)])


# --- how the study is read ----------------------------------------------------------------
#: the oedometer's halves are compared once the top force passes this share of its largest
LOADED = 0.1


def summary(run) -> dict:
    """The largest top force, and the yield of e against log stress where crushing gives it
    one (``measures.strength.crushing_yield``: a disk broke in the loading and the curve
    steepens at the two-segment fit's break), else a yield of none saying why."""
    h = run.last_stage
    stress = h["top_force"] / run.scenario.box.width
    ok = stress > 0
    out = {"max_top_force": float(h["top_force"].max())}
    if ok.sum() >= 6:
        out["yield"] = strength.crushing_yield(stress[ok], h["void_ratio"][ok],
                                               breaks_in_loading(run))
    return out


def headlines(run, summary: dict) -> dict:
    out = {}
    steps = first_break_steps(run)
    if len(steps):
        out["first_break_top_force"] = float(np.interp(steps.min(), run.history["step"],
                                                       run.history["top_force"]))
    if summary.get("yield", {}).get("stress") is not None:  # none: no crushing yield
        out["yield_stress"] = summary["yield"]["stress"]
    return out


def findings(run) -> dict:
    h, out = run.history, {}
    # once the platen carries load: at first the upper band holds the platen's gap
    gap = np.asarray(h["void_ratio_upper"]) - np.asarray(h["void_ratio_lower"])
    force = np.nan_to_num(np.asarray(h["top_force"]))
    loaded = np.isfinite(gap) & (force >= LOADED * force.max()) & (force > 0)
    if loaded.any():
        out["upper_minus_lower_void_ratio"] = float(gap[loaded].max())
        out["final_upper_minus_lower_void_ratio"] = float(gap[loaded][-1])
    events = run.table("events/breakage")
    steps = np.asarray(events.get("step", np.zeros(0)))
    if len(steps):
        first = np.argsort(steps, kind="stable")[:5]
        mid = 0.5 * np.interp(steps[first], h["step"], h["top_y"])
        out["upper_share_first_breaks"] = float(np.mean(np.asarray(events["y"])[first] > mid))
    return out


def compression(run) -> tuple[np.ndarray, np.ndarray]:
    h = run.last_stage
    return np.asarray(h["top_force"]) / run.scenario.box.width, h["void_ratio"]


def vertical_stress(h: dict, sc) -> np.ndarray:
    """The platen's stress, top_force over the box width (unit thickness), Pa."""
    return np.asarray(h["top_force"]) / sc.box.width


VOID_RATIOS = (Curve("void_ratio", "whole sample"), Curve("void_ratio_upper", "upper half"),
               Curve("void_ratio_lower", "lower half"))

STUDY = register(Study(
    "oedometer", OedometerTable, "wall_speed, and stop_force and/or stop_strain",
    build, prepare, load, "Oedometer (confined compression)",
    Axis("strain", "axial strain [-]"), Axis("top_force", "top wall force [kN]", 1e-3),
    "wall_speed", summary, headlines,
    (("largest top force [kN]", ("study", "max_top_force"), 1e-3),
     ("yield stress [kPa]", ("study", "yield", "stress"), 1e-3),
     ("first break: contact force P [N]", ("breakage", "first_break", "P"), 1.0),
     ("first break: axial strain", ("breakage", "first_break", "strain"), 1.0)),
    columns=("stage", "bottom_force", "inertial_number", "strain", "top_force", "top_y",
             "void_ratio", "void_ratio_lower", "void_ratio_upper"),
    figures=(FigureSpec("compression", (Panel(
        Axis("vertical_stress", "vertical stress [kPa]", 1e-3), VOID_RATIOS, "void ratio e [-]",
        xscale="log", mark="yield"),), needs=("vertical_stress", "void_ratio")),),
    derived={"vertical_stress": vertical_stress},
    findings_figures=findings, compression=compression,
    compression_label="vertical stress [kPa]"))
