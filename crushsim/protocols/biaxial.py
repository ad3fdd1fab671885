"""Biaxial test.

Geometry: a box ``[box] width`` x ``height`` (5 cm x 13 cm) of frictionless walls; the bottom
(fixed) and top walls are ``platen_length`` (7 cm) long, centred, so the box can widen; the side
walls reach from below the bottom wall to above the sample. Walls do not touch each other.

``prepare``: settle under gravity; place the top wall just above the sample; then isotropic
compression by servos on the left, right and top walls: each of ``STRESS_LEVELS`` below
``confining_stress`` is held in turn, then ``confining_stress`` itself, a level being reached when
every servo holds it within ``tolerance`` for ten history samples. The servo targets follow the
loaded lengths: sigma times the sample height for a side wall, times the sample width for the top
wall (unit thickness). The state at sigma3 is the recorded sample of the twins; for the
isotropic test itself (``axial_strain = 0``) the compression is what is studied, so its twins'
sample is the settled one and the compression belongs to ``load``.

The source study's one isotropic compression to 18e5 Pa with copies saved at 1e5, 5e5 and
10e5 Pa is run as one file per sigma3 (``biaxial_100kPa.toml`` ...): each passes the same
levels from the same seed, so it reaches exactly the state the copy would hold;
``biaxial_isotropic.toml`` (sigma3 = 18e5 Pa, ``axial_strain = 0``) records the whole isotropic
curve.

``load``: the top wall moves down at ``axial_speed`` while the side walls hold sigma3, to
``axial_strain`` (with ``axial_strain = 0``: the isotropic compression).

History columns: stage, sigma_target, sigma_xx (mean of the side walls), sigma_yy (top wall),
deviator = sigma_yy - sigma_xx, sin_phi = deviator / (sigma_yy + sigma_xx) (the mobilised
friction angle phi = asin of it), width, top_y, axial_strain, volumetric_strain (area change
over the area at the start of the shear, compression positive), void_ratio of the sample and
of its upper and lower halves (exact disk areas in the box).
"""

import math
from dataclasses import dataclass

import numpy as np

from crushsim.measures import geometry
from crushsim.assembly.packing import random_sample
from crushsim.engine import Simulation
from crushsim.protocols.budget import travel_steps
from crushsim.protocols.consolidate import NotConsolidated
from crushsim.protocols.platen import place_above
from crushsim.protocols.settle import deposit
from crushsim.scenario import Scenario, Speed, key
from crushsim.measures import strength
from crushsim.protocols.readings import breaks_in_loading, first_break_steps
from crushsim.stages import Stage, Tally, edit, observed
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register
from crushsim.state import make_disks, make_walls

STRESS_LEVELS = (1e5, 5e5, 1e6, 1.8e6)  # Pa, the isotropic stresses held on the way to sigma3
SERVOS = {"left": (1.0, 0.0), "right": (-1.0, 0.0), "top": (0.0, -1.0)}


@dataclass(frozen=True)
class BiaxialTable:
    """[biaxial]: isotropic compression by servos on the side walls and the top wall through the
    stress levels up to the confining stress, then the top wall down at constant speed while the
    side walls hold the confining stress."""
    confining_stress: float = key("sigma3 of the test, Pa", gt=0.0)
    axial_speed: Speed = key("top wall speed in the shear stage, m/step or m/s",
                              Speed(1e-7, "m/step"))
    axial_strain: float = key("axial strain at the end (0: isotropic compression only)", 0.4,
                               ge=0.0, lt=1.0)
    platen_length: float = key("length of the top and bottom walls, m", 0.07, gt=0.0)
    servo_gain: float = key("servo gain (PFC style)", 0.8, gt=0.0, le=1.0)
    servo_max_speed: Speed = key("side and top wall speed cap, m/step or m/s",
                                  Speed(1e-6, "m/step"))
    tolerance: float = key("a stress is reached when every servo holds it within this fraction",
                            0.01, gt=0.0, lt=1.0)


@dataclass
class Test:
    stage: int = 0
    sigma: float = 0.0  # the isotropic target, Pa
    height0: float = np.nan  # at the start of the shear, m
    area0: float = np.nan


def build(sc: Scenario) -> tuple:
    d, cfg = sc.disks, sc.study
    width = sc.box.width
    x, y, r, top = random_sample(sc)
    disks = make_disks(x, y, r, d.density, d.kn, d.ks, d.mu, spare=1.0)
    tall = top + 2.0 * r.max()
    x0 = 0.5 * (width - cfg.platen_length)
    x1 = x0 + cfg.platen_length
    below = -d.radius
    bodies = {"bottom": [(x0, 0.0, x1, 0.0)], "left": [(0.0, below, 0.0, tall)],
              "right": [(width, below, width, tall)], "top": [(x0, tall, x1, tall)]}
    return disks, make_walls(bodies, sc.walls.kn, sc.walls.ks, sc.walls.mu)


def box_extent(sim: Simulation) -> tuple[float, float, float]:
    """(left x, right x, top y) of the sample's box, m."""
    w = sim.walls
    return (float(w.segments("left")[0, 0]), float(w.segments("right")[0, 0]),
            float(w.segments("top")[0, 1]))


def hold(sim: Simulation, sigma: float, bodies=tuple(SERVOS)) -> None:
    """Servo targets for the stress ``sigma`` on the current loaded lengths."""
    left, right, top = box_extent(sim)
    for body in bodies:
        length = top if body in ("left", "right") else right - left
        sim.retarget_servo(body, sigma * length)


def observe(test: Test, sim: Simulation) -> dict[str, float]:
    left, right, top = box_extent(sim)
    width, height = right - left, top
    sxx = 0.5 * (sim.servo_force("left") + sim.servo_force("right")) / height
    syy = float(sim.walls.body_force("top")[1]) / width
    row = {"stage": float(test.stage), "sigma_target": test.sigma, "sigma_xx": sxx,
           "sigma_yy": syy, "deviator": syy - sxx,
           "sin_phi": (syy - sxx) / (syy + sxx) if syy + sxx > 0 else np.nan,
           "width": width, "top_y": top, "axial_strain": 0.0, "volumetric_strain": 0.0}
    if test.stage == 2:
        row["axial_strain"] = (test.height0 - height) / test.height0
        row["volumetric_strain"] = (test.area0 - width * height) / test.area0
    d = sim.disks
    x, y, r = d.pos[: d.n, 0], d.pos[: d.n, 1], d.radius[: d.n]
    for column, (y0, y1) in (("void_ratio", (0.0, top)), ("void_ratio_lower", (0.0, 0.5 * top)),
                             ("void_ratio_upper", (0.5 * top, top))):
        solid = geometry.disk_area_in_rect(x, y, r, left, right, y0, y1).sum()
        row[column] = float(geometry.void_ratio(solid, width * (y1 - y0)))
    return row


def reach(test: Test, sigma: float, tolerance: float, checks: int = 10,
          max_steps: int = 3_000_000) -> Stage:
    """The stage that holds the isotropic stress ``sigma`` until every servo is within
    ``tolerance`` of it for ``checks`` successive checks."""
    held = Tally()

    def begin(sim: Simulation) -> int:
        test.stage, test.sigma = 1, sigma
        hold(sim, sigma)
        return max_steps

    def steady(s: Simulation) -> bool:
        hold(s, sigma)
        ok = all(abs(s.servo_force(b) / s.servo_target(b) - 1.0) < tolerance for b in SERVOS)
        held.value = held.value + 1 if ok else 0
        return held.value >= checks

    def end(s: Simulation, reached: bool) -> None:
        if not reached:
            raise NotConsolidated(f"the servos did not reach {sigma:g} Pa within {tolerance:g} "
                                  f"in {max_steps} steps; raise [biaxial] servo_max_speed")

    return Stage(f"isotropic {sigma:g} Pa", begin, until=steady, end=end, state=(held,))


def compress(sc: Scenario, test: Test) -> list[Stage]:
    """Isotropic compression: each of STRESS_LEVELS below sigma3 in turn, then sigma3."""
    cfg = sc.study
    levels = [s for s in STRESS_LEVELS if s < cfg.confining_stress] + [cfg.confining_stress]
    return [reach(test, sigma, cfg.tolerance) for sigma in levels]


def servos(sc: Scenario):
    """The edit that puts the left, right and top walls under servo control (targets 0)."""
    cfg = sc.study

    def change(sim: Simulation) -> None:
        vmax = cfg.servo_max_speed.per_second(sim.dt0)
        for body, axis in SERVOS.items():
            sim.set_servo(body, axis, 0.0, vmax, cfg.servo_gain)
    return change


def prepare(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    test = Test()

    def place(sim: Simulation) -> None:
        place_above(sim, "top", 0.5 * sc.disks.radius)
        servos(sc)(sim)

    stages = [*deposit(sc), edit("servos", place)]
    if cfg.axial_strain > 0.0:  # the isotropic test compresses in load(), breakage on
        stages += compress(sc, test)
    return observed(observe, test, stages)


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    test = Test()
    if cfg.axial_strain == 0.0:
        def start(sim: Simulation) -> None:
            servos(sc)(sim)  # a resumed sample: the servos as prepare left them
            sim.snapshot()  # the state the twin starts from: the grading's reference

        return observed(observe, test, [edit("servos", start), *compress(sc, test)])
    sigma3 = cfg.confining_stress

    def begin(sim: Simulation) -> int:
        left, right, top = box_extent(sim)
        test.stage, test.sigma, test.height0, test.area0 = 2, sigma3, top, (right - left) * top
        servos(sc)(sim)  # a resumed sample: the servos as prepare left them
        hold(sim, sigma3)
        sim.release_servo("top")
        speed = cfg.axial_speed.per_second(sim.dt0)
        sim.move_body("top", 0.0, -speed)
        sim.snapshot()
        return travel_steps(cfg.axial_strain * top, speed, sim.dt0)

    def strain(s: Simulation) -> float:
        return (test.height0 - box_extent(s)[2]) / test.height0

    def done(s: Simulation) -> bool:
        hold(s, sigma3, ("left", "right"))
        return strain(s) >= cfg.axial_strain

    return observed(observe, test, [Stage("axial loading", begin, until=done,
                                          fraction=lambda s: strain(s) / cfg.axial_strain)])


# --- how the study is read ----------------------------------------------------------------
def summary(run) -> dict:
    h = run.last_stage
    k = int(np.nanargmax(h["deviator"]))
    s3, s1 = float(h["sigma_xx"][k]), float(h["sigma_yy"][k])
    return {"peak_deviator": float(h["deviator"][k]), "sigma3": s3, "sigma1": s1,
            "axial_strain_at_peak": float(h["axial_strain"][k]),
            "phi_deg": math.degrees(math.asin((s1 - s3) / (s1 + s3)))}


def headlines(run, summary: dict) -> dict:
    """The friction angle at the peak; the isotropic test (no shear) has no peak to speak of:
    its void ratio at the end instead."""
    if run.scenario.biaxial.axial_strain == 0:
        return {"final_void_ratio": float(run.last_stage["void_ratio"][-1])}
    return {"phi_deg": summary["phi_deg"]}


def mean_stress(h: dict) -> np.ndarray:
    """The mean in-plane stress (sigma_xx + sigma_yy) / 2, Pa."""
    return 0.5 * (np.asarray(h["sigma_xx"]) + np.asarray(h["sigma_yy"]))


def findings(run) -> dict:
    out = {}
    stress, e = compression(run)
    if len(stress) >= 6:  # the isotropic test: the yield of its e - log stress curve, where
        # crushing gives it one (NaN: none, as an unbreakable twin's)
        found = strength.crushing_yield(stress, e, breaks_in_loading(run))["stress"]
        out["isotropic_yield_stress"] = math.nan if found is None else found
    steps = first_break_steps(run)
    if len(steps):
        h = run.history
        out["first_break_mean_stress"] = float(np.interp(steps.min(), h["step"], mean_stress(h)))
    return out


def compression(run):
    """The isotropic test (no axial strain): void ratio against the mean stress."""
    if run.scenario.biaxial.axial_strain != 0:
        return np.zeros(0), np.zeros(0)
    h = run.last_stage
    return mean_stress(h), h["void_ratio"]


def region(run, snap) -> tuple[float, float, float, float]:
    """Inside the walls of the last snapshot: the side walls move with the confining servo."""
    seg = np.asarray(snap["walls"], dtype=float).reshape(-1, 4)
    vertical = np.isclose(seg[:, 0], seg[:, 2])
    sides, ends = seg[vertical, 0], seg[~vertical][:, [1, 3]].mean(axis=1)
    return float(sides.min()), float(sides.max()), float(ends.min()), float(ends.max())


AXIAL_STRAIN = Axis("axial_strain", "axial strain [%]", 100.0)
STUDY = register(Study(
    "biaxial", BiaxialTable, "confining_stress (Pa) and the shear", build, prepare, load,
    "Biaxial compression", Axis("axial_strain", "axial strain [-]"),
    Axis("deviator", "deviator stress [kPa]", 1e-3), "axial_speed", summary, headlines,
    (("peak deviator stress [kPa]", ("study", "peak_deviator"), 1e-3),
     ("mobilised friction angle at the peak [deg]", ("study", "phi_deg"), 1.0),
     ("axial strain at the peak", ("study", "axial_strain_at_peak"), 1.0)),
    columns=("stage", "axial_strain", "deviator", "sigma_target", "sigma_xx", "sigma_yy", "sin_phi",
             "top_y", "void_ratio", "void_ratio_lower", "void_ratio_upper", "volumetric_strain",
             "width"),
    figures=(FigureSpec("biaxial", (
        Panel(Axis("mean_stress", "isotropic stress [kPa]", 1e-3),
              (Curve("void_ratio", "whole"), Curve("void_ratio_upper", "upper half"),
               Curve("void_ratio_lower", "lower half")), "void ratio e [-]", rows=1,
              xscale="log", mark="yield"),
        Panel(AXIAL_STRAIN, (Curve("deviator", scale=1e-3),),
              "deviator stress sigma1 - sigma3 [kPa]", rows=2, mark="peak_residual"),
        Panel(AXIAL_STRAIN, (Curve("volumetric_strain", scale=100.0),),
              "volumetric strain [%] (compression > 0)", rows=2)),
        needs=("deviator", "mean_stress")),),
    derived={"mean_stress": lambda h, sc: mean_stress(h)},
    findings_figures=findings, compression=compression,
    compression_label="mean stress [kPa]", region=region))
