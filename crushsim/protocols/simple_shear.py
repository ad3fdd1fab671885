"""Simple shear: a strip periodic in x between two flat rough walls.

Geometry: the x axis is periodic with period ``[box] width`` (the scenario needs a
``[periodic]`` table), so the layer has no side walls and shears uniformly; the bottom wall is
fixed, the top wall is servoed to the vertical force ``normal_stress`` x width x 1 m and moved
sideways. Both are flat and rough at the scale of a grain: a row of fins (segments normal to
the wall) ``roughness_over_radius`` mean radii high, about ``pitch_over_radius`` apart (a
whole number of them across the width, so that the walls are periodic too), stands on each
(a disk would roll along a smooth wall, which would then carry little shear). Fins, not
triangular teeth: a disk on the apex of a tooth would touch both its flanks at one point, a
double contact; the free end of a fin is one. They reach a
pitch beyond the strip on each side, the top one further left by the largest distance it may
travel, so that every disk in [0, width) always has wall beneath and above it.

``prepare``: settle under gravity; bring the top wall down just above the sample and servo it to
the vertical force until it holds within ``tolerance``: the recorded sample.
``load``: keep the servo; move the top wall at ``shear_speed`` until the shear strain (its
displacement over the layer height at the start of shearing) reaches ``shear_strain``.

History columns: stage, shear_displacement (m), shear_strain, normal_force and shear_force (on
the top wall, N; the shear force is the force the disks put on it against its motion),
tau_over_sigma (their ratio: the mobilised friction of the layer), top_y (the top wall's
base, m), porosity (between the two bases, exact disk areas).

[simple_shear]: normal_stress [Pa] (required); shear_speed = "1e-7 m/step"; shear_strain =
0.3; roughness_over_radius = 1; pitch_over_radius = 4; servo_gain = 0.8; servo_max_speed =
"1e-6 m/step"; tolerance = 0.01.
"""

from dataclasses import dataclass

import numpy as np

from crushsim.assembly.packing import draw_radii, generation_height, place_disks
from crushsim.engine import Simulation
from crushsim.measures import geometry
from crushsim.protocols.consolidate import consolidate
from crushsim.protocols.platen import place_above
from crushsim.protocols.readings import friction_figures, friction_headlines, friction_summary
from crushsim.protocols.settle import deposit
from crushsim.protocols.travel import travel
from crushsim.stages import Stage, observed
from crushsim.scenario import Scenario, Speed, key, periodic_needed
from crushsim.state import make_disks, make_walls
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register


@dataclass(frozen=True)
class SimpleShearTable:
    """[simple_shear]: a periodic strip between flat walls; the top wall servoed to a normal
    stress, then moved sideways at constant speed."""
    normal_stress: float = key("normal stress held on the top wall, Pa (force over the width "
                               "x 1 m)", gt=0.0)
    shear_speed: Speed = key("speed of the top wall, m/step or m/s", Speed(1e-7, "m/step"))
    shear_strain: float = key("shear strain at the end: top wall travel over the layer height",
                              0.3, gt=0.0, le=2.0)
    roughness_over_radius: float = key("height of the walls' fins, in mean radii", 1.0, ge=0.0)
    pitch_over_radius: float = key("distance between the walls' fins, in mean radii", 4.0,
                                   gt=0.0)
    servo_gain: float = key("servo gain (PFC style)", 0.8, gt=0.0, le=1.0)
    servo_max_speed: Speed = key("top wall speed cap, m/step or m/s", Speed(1e-6, "m/step"))
    tolerance: float = key(
        "consolidated when the normal force is within this fraction of its target", 0.01,
        gt=0.0, lt=1.0)

    def check(self, sc) -> None:
        if message := periodic_needed(sc):
            raise ValueError(message)


@dataclass
class Layer:
    width: float
    stage: int = 0
    height0: float = np.nan  # layer height at the start of shearing, m


def finned_wall(x0: float, x1: float, y0: float, fin: float, pitch: float) -> list:
    """Segments of a wall on y = y0 from x0 to x1 with fins ``fin`` high (negative: pointing
    down) every ``pitch`` (none where fin is 0)."""
    feet = np.arange(x0 + 0.5 * pitch, x1, pitch)
    fins = [] if fin == 0.0 else [(x, y0, x, y0 + fin) for x in feet]
    return [(x0, y0, x1, y0)] + fins


def base(walls, body: str) -> float:
    """The height of a finned wall's base, m."""
    return float(walls.segments(body)[0, 1])


def build(sc: Scenario) -> tuple:
    d, cfg, width = sc.disks, sc.study, sc.box.width
    rng = np.random.default_rng(sc.run.seed)
    radii = draw_radii(rng, d.count, d.radius, d.radius_spread)
    fin = cfg.roughness_over_radius * d.radius
    # a whole number of fins across the period: a disk that crosses x = width meets the same
    # wall on the other side
    pitch = width / max(round(width / (cfg.pitch_over_radius * d.radius)), 1)
    height = generation_height(radii, width, sc.box.height)
    x, y, r = place_disks(rng, radii, 0.0, width, fin, fin + height)
    disks = make_disks(x, y, r, d.density, d.kn, d.ks, d.mu, spare=1.0)
    travel = cfg.shear_strain * max(sc.box.height, height)  # the most the top wall may travel
    top = 2.0 * fin + height + 2.0 * float(r.max())
    bodies = {"bottom": finned_wall(-pitch, width + pitch, 0.0, fin, pitch),
              "top": finned_wall(-pitch * (1 + np.ceil(travel / pitch)), width + pitch, top,
                                 -fin, pitch)}
    return disks, make_walls(bodies, sc.walls.kn, sc.walls.ks, sc.walls.mu)


def observe(layer: Layer, sim: Simulation) -> dict[str, float]:
    d, walls = sim.disks, sim.walls
    n = d.n
    bottom_y, top_y = base(walls, "bottom"), base(walls, "top")
    normal = float(walls.body_force("top")[1])
    shear = float(-walls.body_force("top")[0])
    displacement = float(walls.disp[walls.body_index("top"), 0])
    solid = geometry.disk_area_in_band(d.pos[:n, 1], d.radius[:n], bottom_y, top_y).sum()
    return {"stage": float(layer.stage), "shear_displacement": displacement,
            "shear_strain": displacement / layer.height0 if layer.stage == 1 else 0.0,
            "normal_force": normal, "shear_force": shear,
            "tau_over_sigma": shear / normal if normal > 0 else np.nan, "top_y": top_y,
            "porosity": float(geometry.porosity(solid, layer.width * (top_y - bottom_y)))}


def prepare(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    force = cfg.normal_stress * sc.box.width

    def place(sim: Simulation) -> None:
        place_above(sim, "top", 0.5 * sc.disks.radius)
        sim.set_servo("top", (0.0, -1.0), force, cfg.servo_max_speed.per_second(sim.dt0),
                      cfg.servo_gain)

    stages = [*deposit(sc), consolidate("top", force, cfg.tolerance, begin=place)]
    return observed(observe, Layer(width=sc.box.width), stages)


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    force = cfg.normal_stress * sc.box.width
    layer = Layer(width=sc.box.width, stage=1)

    def setup(sim: Simulation, shear) -> None:
        sim.set_servo("top", (0.0, -1.0), force, cfg.servo_max_speed.per_second(sim.dt0),
                      cfg.servo_gain)
        layer.height0 = base(sim.walls, "top") - base(sim.walls, "bottom")
        shear.distance = cfg.shear_strain * layer.height0

    return observed(observe, layer, [travel("shear", ("top",), (1.0, 0.0), cfg.shear_speed,
                                            setup=setup)])


# --- how the study is read ----------------------------------------------------------------
STRAIN = Axis("shear_strain", "shear strain [-]")
STUDY = register(Study(
    "simple_shear", SimpleShearTable, "normal_stress (Pa) and the shear", build, prepare, load,
    "Simple shear", STRAIN, Axis("tau_over_sigma", "tau / sigma [-]"), "shear_speed",
    friction_summary("tau_over_sigma"), friction_headlines, friction_figures("tau / sigma"),
    columns=("stage", "normal_force", "porosity", "shear_displacement", "shear_force",
             "shear_strain", "tau_over_sigma", "top_y"),
    figures=(FigureSpec("shear", (
        Panel(STRAIN, (Curve("tau_over_sigma"),), "tau / sigma [-]", rows=1,
              mark="peak_residual"),
        Panel(STRAIN, (Curve("top_y", scale=1e3, relative=True),), "dilation: platen rise [mm]",
              rows=1),
        Panel(STRAIN, (Curve("porosity"),), "porosity [-]", rows=1)),
        needs=("tau_over_sigma", "shear_strain", "porosity"), stacked=True),)))
