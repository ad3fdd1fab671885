"""Tiny named DEM systems for the physics tests, each a Simulation ready to run."""

import dataclasses
import math

import numpy as np

from crushsim.engine import Simulation
from crushsim.kernels import layout as L
from crushsim.output.states import load_state, save_state
from crushsim.scenario import loads
from crushsim.state import make_disks, make_walls
from crushsim.threads import ThreadChoice

BASE = """
[run]
name = "test"
protocol = "oedometer"
[box]
width = 1.0
height = 1.0
[disks]
count = 1
radius = 0.003
[oedometer]
stop_strain = 0.1
"""


def scenario(extra: str = "", width: float = 1.0, height: float = 1.0):
    """The base scenario, its box ``width`` x ``height``, plus the tables in TOML text ``extra``."""
    text = BASE.replace("width = 1.0\nheight = 1.0", f"width = {width}\nheight = {height}")
    if "[periodic]" in extra:  # a study that is periodic in x takes the table
        text = text.replace('protocol = "oedometer"', 'protocol = "simple_shear"').replace(
            "[oedometer]\nstop_strain = 0.1", "[simple_shear]\nnormal_stress = 1e5")
    for block in extra.strip().split("\n\n"):
        if block.strip():
            text += "\n" + block.strip() + "\n"
    return loads(text)


def far_wall():
    """A wall nobody touches (the kernels want at least one segment)."""
    return make_walls({"far": [(-10.0, -10.0, -9.0, -10.0)]}, 1e9, 1e9, 0.0)


def squeezed_fragment(r, big, speed=1e-7, extra="[damping]"):
    """A disk of radius r (row 0) between two of radius ``big`` (rows 1, below, and 2, above)
    in a column on a fixed bottom platen, a top platen touching the upper disk moving down at
    ``speed`` m/step; no gravity. Every centre on x = 0, so the forces stay vertical and the
    column stands. Bodies ``bottom``, ``top``."""
    sc = scenario(extra)
    y = [2 * big + r, big, 2 * big + 2 * r + big]
    d = make_disks([0.0] * 3, y, [r, big, big], 2500.0, 1e8, 1e8, 0.7)
    top = 4 * big + 2 * r
    walls = make_walls({"bottom": [(-2 * big, 0.0, 2 * big, 0.0)],
                        "top": [(-2 * big, top, 2 * big, top)]}, 1e9, 1e9, 0.7)
    sim = Simulation(sc, d, walls)
    sim.walls.vel[walls.body_index("top")] = (0.0, -speed / sim.dt)
    return sim


def two_disks(r1, r2, speed, gap=1e-5, extra="", kn=1e8, ks=1e8, mu=0.0, density=2500.0):
    """Disks of radii r1 (left) and r2 (right) approaching head-on along x, each at ``speed``,
    with a surface gap ``gap``; no gravity, no damping unless ``extra`` adds them."""
    sc = scenario(extra)
    d = make_disks([0.0, r1 + r2 + gap], [0.0, 0.0], [r1, r2], density, kn, ks, mu)
    d.vel[0, 0] = speed
    d.vel[1, 0] = -speed
    return Simulation(sc, d, far_wall())


def disk_on_wall(r, angle_deg, mu, length=1.0, extra="[gravity]", kn=1e8, wall_kn=1e9):
    """A disk resting at its equilibrium overlap on a straight wall through the origin inclined
    at ``angle_deg``; gravity acts in -y. Returns (sim, unit vector down the slope)."""
    sc = scenario(extra)
    th = math.radians(angle_deg)
    down = np.array([-math.cos(th), -math.sin(th)])  # the wall rises to the right
    normal = np.array([-math.sin(th), math.cos(th)])
    m = 2500.0 * math.pi * r * r
    k = kn * wall_kn / (kn + wall_kn)
    overlap = m * sc.gravity.g * math.cos(th) / k if sc.gravity else 0.0
    c = (r - overlap) * normal
    d = make_disks([c[0]], [c[1]], [r], 2500.0, kn, kn, mu)
    walls = make_walls({"slope": [(-length * math.cos(th), -length * math.sin(th),
                                   length * math.cos(th), length * math.sin(th))]},
                       wall_kn, wall_kn, mu)
    return Simulation(sc, d, walls), down


def disks_in_box(n, width, height, seed=0, mu=0.5, wall_mu=0.0, extra="[gravity]\n\n[damping]",
                 spread=0.2, r=0.003):
    """``n`` disks placed at random in a closed box of the given size (walls: bottom, left,
    right, top as separate bodies)."""
    from crushsim.assembly.packing import draw_radii, place_disks

    sc = scenario(extra)
    rng = np.random.default_rng(seed)
    x, y, rr = place_disks(rng, draw_radii(rng, n, r, spread), 0.0, width, 0.0, height)
    d = make_disks(x, y, rr, 2500.0, 1e8, 1e8, mu)
    walls = make_walls({"bottom": [(0.0, 0.0, width, 0.0)], "left": [(0.0, 0.0, 0.0, height)],
                        "right": [(width, 0.0, width, height)],
                        "top": [(0.0, height, width, height)]}, 1e9, 1e9, wall_mu)
    return Simulation(sc, d, walls)


def settled_box(path, n, seed, steps, width=0.05, height=0.08):
    """``disks_in_box`` (mu 0.5, walls 0.3) settled under gravity for ``steps`` steps and saved
    as a state at ``path``; returns (its scenario, ``path``), for ``resumed``."""
    sim = disks_in_box(n, width, height, seed=seed, mu=0.5, wall_mu=0.3)
    sim.run(steps)
    save_state(path, sim.disks, sim.walls, sim.contacts, step=sim.step, t=sim.t, dt0=sim.dt0,
               scenario_toml="", energy=sim.energy, e0=sim.e0)
    return sim.sc, path


def resumed(settled, threads, blocks=1):
    """The state of ``settled_box`` on ``threads`` threads, fixed, its passes in ``blocks``
    blocks (set by hand: a run splits only systems of PARALLEL_MIN_DISKS disks and more)."""
    sc, path = settled
    sc = dataclasses.replace(sc, numerics=dataclasses.replace(sc.numerics, threads=threads))
    d, w, c, a = load_state(path)
    sim = Simulation(sc, d, w, contacts=c, step=int(a["step"]), t=float(a["t"]),
                     dt0=float(a["dt0"]), energy=a["energy"], e0=a["e0"])
    sim.iparams[L.BLOCKS] = blocks
    sim.threads = ThreadChoice(threads, adaptive=False)
    return sim


def disk_between_platens(r, speed=1e-8, extra="[damping]\n\n[breakage]", sides=False):
    """One disk on a fixed bottom platen, a top platen touching it that moves down at
    ``speed`` m/step; no gravity. ``sides`` adds side walls 5 % of r clear of the disk, which
    keep its fragments between the platens. Bodies ``bottom``, ``top`` (and ``sides``)."""
    sc = scenario(extra)
    d = make_disks([0.0], [r], [r], 2500.0, 1e8, 1e8, 0.7)
    bodies = {"bottom": [(-2 * r, 0.0, 2 * r, 0.0)], "top": [(-2 * r, 2 * r, 2 * r, 2 * r)]}
    if sides:
        a = 1.05 * r
        bodies["sides"] = [(-a, -r, -a, 3 * r), (a, -r, a, 3 * r)]
    walls = make_walls(bodies, 1e9, 1e9, 0.7)
    sim = Simulation(sc, d, walls)
    sim.walls.vel[walls.body_index("top")] = (0.0, -speed / sim.dt)
    return sim
