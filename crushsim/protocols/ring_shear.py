"""Ring shear: a strip periodic in x between two rough walls.

Geometry: the x axis is periodic with period ``[box] width`` (15 cm; the scenario needs a
``[periodic]`` table). The bottom and top walls are waves y = y0 + h/2 sin(2 pi x / lambda)
(``wave_length`` 2.5 cm, ``wave_height`` 0.5 cm peak to peak) made of ``segments_per_wave``
segments. The bottom wave spans one wavelength beyond the strip on each side; the top wave, which
moves ``shear_distance`` to the right, starts that much further left, so that every disk in
[0, width) always has wall beneath and above it without ever re-placing a wall (which would
reset its contacts' shear history). The walls start ``wall_gap`` apart; the sample is placed
above the bottom wave (taller when too full) and settles under gravity.

``prepare``: settle; bring the top wall down just above the sample and servo it to the vertical
``normal_force`` until it holds within ``tolerance``: the recorded sample.
``load``: raise the target to ``raise_to`` when given (the source study's 1.5e5 N run, raised
from the 1e5 N state) and consolidate again; mark a vertical strip of disks (``marked`` in the
snapshots); move the top wall at ``shear_speed`` for ``shear_distance`` while the servo holds
the vertical force.

History columns: stage, shear_displacement, normal_force (N), shear_force (the force the disks
put on the top wall against its motion, N), friction (shear over normal force: the mobilised
friction coefficient), top_y (the top wave's mid-line, m), porosity (between the two mid-lines,
exact disk areas), fractal_dimension (count law N(R > r) ~ r^-D over the disk radii; NaN while
fewer than three sizes are present).
"""

from dataclasses import dataclass

import numpy as np

from crushsim.measures import geometry, grading
from crushsim.assembly.packing import draw_radii, generation_height, place_disks
from crushsim.engine import Simulation
from crushsim.protocols.consolidate import consolidate
from crushsim.protocols.platen import place_above
from crushsim.protocols.settle import deposit
from crushsim.protocols.travel import travel
from crushsim.stages import Stage, edit, observed
from crushsim.scenario import Scenario, ScenarioError, Speed, key, periodic_needed
from crushsim.protocols.readings import friction_figures, friction_headlines, friction_summary
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register
from crushsim.state import make_disks, make_walls


@dataclass(frozen=True)
class RingShearTable:
    """[ring_shear]: a strip periodic in x between wavy walls; the top wall servoed to a vertical
    force, then moved sideways at constant speed."""
    normal_force: float = key("vertical force held on the top wall, N", gt=0.0)
    raise_to: float | None = key(
        "raise the vertical force to this before shearing, N (left out: keep normal_force)",
        None, gt=0.0)
    shear_speed: Speed = key("speed of the top wall, m/step or m/s", Speed(5e-7, "m/step"))
    shear_distance: float = key("shear displacement at the end, m", 0.15, gt=0.0)
    wave_length: float = key("wave length of the rough walls, m", 0.025, gt=0.0)
    wave_height: float = key("peak-to-peak height of the waves, m", 0.005, ge=0.0)
    wall_gap: float = key("distance between the walls' mid-lines before generation, m", 0.06,
                           gt=0.0)
    segments_per_wave: int = key("segments a wave length is made of", 16, ge=2)
    strip_over_radius: float = key("width of the marked vertical strip, in mean radii", 4.0,
                                    gt=0.0)
    servo_gain: float = key("servo gain (PFC style)", 0.8, gt=0.0, le=1.0)
    servo_max_speed: Speed = key("top wall speed cap, m/step or m/s", Speed(1e-6, "m/step"))
    tolerance: float = key(
        "consolidated when the vertical force is within this fraction of its target", 0.01,
        gt=0.0, lt=1.0)

    def check(self, sc) -> None:
        if message := periodic_needed(sc):
            raise ValueError(message)


@dataclass
class Strip:
    width: float
    stage: int = 0


def wave(x0: float, x1: float, y0: float, length: float, height: float, per_wave: int):
    """Segments of the wave y0 + height/2 sin(2 pi x / length) from x0 to x1."""
    n = max(int(np.ceil((x1 - x0) / length * per_wave)), 1)
    x = np.linspace(x0, x1, n + 1)
    y = y0 + 0.5 * height * np.sin(2.0 * np.pi * x / length)
    return [(x[k], y[k], x[k + 1], y[k + 1]) for k in range(n)]


def build(sc: Scenario) -> tuple:
    if message := periodic_needed(sc):  # a scenario made in Python, not read from a file
        raise ScenarioError(message)
    d, cfg, width = sc.disks, sc.study, sc.box.width
    rng = np.random.default_rng(sc.run.seed)
    radii = draw_radii(rng, d.count, d.radius, d.radius_spread)
    floor = 0.5 * cfg.wave_height
    height = generation_height(radii, width, cfg.wall_gap - cfg.wave_height)
    x, y, r = place_disks(rng, radii, 0.0, width, floor, floor + height)
    disks = make_disks(x, y, r, d.density, d.kn, d.ks, d.mu, spare=1.0)
    lam = cfg.wave_length
    top = max(cfg.wall_gap, floor + height + floor + 2 * r.max())
    bodies = {
        "bottom": wave(-lam, width + lam, 0.0, lam, cfg.wave_height, cfg.segments_per_wave),
        "top": wave(-lam - cfg.shear_distance, width + lam, top, lam, cfg.wave_height,
                    cfg.segments_per_wave),
    }
    return disks, make_walls(bodies, sc.walls.kn, sc.walls.ks, sc.walls.mu)


def fractal_dimension(sim: Simulation) -> float:
    """The fractal dimension of the disks' sizes now (``grading.fractal_fit``), kept while the
    radii stay the same: they change only where disks break or are added or removed, and the
    fit sorts every radius at each history row."""
    d = sim.disks
    r = d.radius[: d.n]
    key = (d.n, float(r.sum()))
    cached = sim.derived.get("fractal_dimension")
    if cached is None or cached[0] != key:
        cached = sim.derived["fractal_dimension"] = (key, grading.fractal_fit(r).D)
    return cached[1]


def observe(strip: Strip, sim: Simulation) -> dict[str, float]:
    d, walls = sim.disks, sim.walls
    n = d.n
    top_mid = float(walls.segments("top")[:, [1, 3]].mean())
    normal = float(walls.body_force("top")[1])
    shear = float(-walls.body_force("top")[0])
    y, r = d.pos[:n, 1], d.radius[:n]
    solid = geometry.disk_area_in_band(y, r, 0.0, top_mid).sum()
    dim = fractal_dimension(sim)
    return {"stage": float(strip.stage),
            "shear_displacement": float(walls.disp[walls.body_index("top"), 0]),
            "normal_force": normal, "shear_force": shear,
            "friction": shear / normal if normal > 0 else np.nan, "top_y": top_mid,
            "porosity": float(geometry.porosity(solid, strip.width * top_mid)),
            "fractal_dimension": dim}


def prepare(sc: Scenario) -> list[Stage]:
    cfg = sc.study

    def place(sim: Simulation) -> None:
        place_above(sim, "top", 0.5 * sc.disks.radius)
        sim.set_servo("top", (0.0, -1.0), cfg.normal_force,
                      cfg.servo_max_speed.per_second(sim.dt0), cfg.servo_gain)

    stages = [*deposit(sc), consolidate("top", cfg.normal_force, cfg.tolerance, begin=place)]
    return observed(observe, Strip(width=sc.box.width), stages)


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    strip = Strip(width=sc.box.width, stage=1)
    target = cfg.raise_to or cfg.normal_force

    def servo(sim: Simulation) -> None:
        sim.set_servo("top", (0.0, -1.0), target, cfg.servo_max_speed.per_second(sim.dt0),
                      cfg.servo_gain)

    def mark(sim: Simulation, _) -> None:
        d = sim.disks
        middle = 0.5 * sc.box.width
        half = 0.5 * cfg.strip_over_radius * sc.disks.radius
        sim.mark(np.abs(d.pos[: d.n, 0] - middle) < half)
        strip.stage = 2

    stages = [consolidate("top", target, cfg.tolerance, begin=servo) if cfg.raise_to is not None
              else edit("servo", servo),
              travel("shear", ("top",), (1.0, 0.0), cfg.shear_speed, cfg.shear_distance,
                     setup=mark)]
    return observed(observe, strip, stages)


# --- how the study is read ----------------------------------------------------------------
SHEAR = Axis("shear_displacement", "shear displacement [cm]", 1e2)

STUDY = register(Study(
    "ring_shear", RingShearTable, "normal_force (N) and the shear", build, prepare, load,
    "Ring shear", Axis("shear_displacement", "shear displacement [cm]", 1e2),
    Axis("friction", "mobilised friction [-]"), "shear_speed",
    friction_summary("friction"), friction_headlines, friction_figures("mobilised friction"),
    columns=("stage", "fractal_dimension", "friction", "normal_force", "porosity",
             "shear_displacement", "shear_force", "top_y"),
    figures=(FigureSpec("shear", (
        Panel(SHEAR, (Curve("friction"),), "mobilised friction [-]", relative=True,
              mark="peak_residual"),
        Panel(SHEAR, (Curve("top_y", scale=1e3, relative=True),), "dilation: platen rise [mm]",
              relative=True),
        Panel(SHEAR, (Curve("porosity"),), "porosity [-]", relative=True)),
        needs=("friction", "porosity", "top_y"), stacked=True),)))
