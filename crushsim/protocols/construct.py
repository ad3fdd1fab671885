"""Construction steps of the field studies (pile, footing, ballast, pavement).

Compaction by a temporary top wall (``compact``): the wall is placed just above the surface and
moved down at a set speed until a stop condition holds (the largest contact force a fraction of
the break force, or some disks meeting the breakage criterion), then moved back up at the same
speed until the disks no longer touch it, and deleted. Embedding (``embed``): a rigid structure
is added after deleting every disk that overlaps it. ``layer_report`` measures the layer.

The break force of a disk is the diametral load that meets its strength: from sigma_t =
2 P / (pi D L) = sigma_max, P = pi r L sigma_max. The strength law is the scenario's [breakage]
table, or (while the twins' shared sample is made with breakage off) the crushable twin's
(``Simulation.strength_model``), or the [breakage] defaults when the scenario has none.
"""

from dataclasses import dataclass

import numpy as np

from crushsim.breakage import strengths
from crushsim.assembly.packing import random_sample
from crushsim.assembly.walls import open_box
from crushsim.engine import Simulation
from crushsim.stages import Stage
from crushsim.errors import PreparationFailure
from crushsim.kernels.disks import THICKNESS, break_force, counted_contacts
from crushsim.kernels.neighbours import distance_to_segments
from crushsim.protocols.budget import travel_steps
from crushsim.protocols.platen import place_above
from crushsim.scenario import Breakage
from crushsim.state import make_disks, make_walls

PLATEN = "platen"  # name of the temporary top wall


class ConstructionError(PreparationFailure):
    """A construction step did not reach its end; the message says what to change."""


def break_forces(sim: Simulation) -> np.ndarray:
    """The break force P = pi r L sigma_max of every live disk, N (inf where not crushable).
    Kept while the disks stay the same ones in the same rows: the stop checks call it every few
    steps, and Weibull strengths cost a generator a disk."""
    d = sim.disks
    n = d.n
    key = (n, sim.sorted_at, sim.n_broken, int(d.ids[:n].sum()))
    cached = sim.derived.get("break_forces")
    if cached is not None and cached[0] == key:
        return cached[1]
    model = sim.strength_model or Breakage()
    sigma = strengths(model, sim.sc.run.seed, d.radius[:n], d.ids[:n])
    forces = np.where(d.crushable[:n] == 1, break_force(sigma, d.radius[:n]), np.inf)
    sim.derived["break_forces"] = (key, forces)
    return forces


def force_ratio(sim: Simulation) -> float:
    """The largest of (largest normal contact force on a disk) / (its break force)."""
    d = sim.disks
    return float((d.pmax[: d.n] / break_forces(sim)).max())


def overloaded(sim: Simulation) -> int:
    """Disks that meet the breakage criterion now (coordination and load), whether or not the run
    breaks them."""
    d = sim.disks
    n = d.n
    model = sim.strength_model or Breakage()
    coord = counted_contacts(d.coord[:n], d.wcoord[:n], model.count_walls)
    return int(((d.pmax[:n] > break_forces(sim)) & (coord <= model.max_coordination)).sum())


@dataclass
class Compaction:
    """What the compaction stages measure and report (into ``sim.notes``, under ``prefix``)."""

    start: float = 0.0  # the wall's height when placed, m
    speed: float = 0.0  # m/s
    peak: float = 0.0  # its largest force, N


def compact(sc, until, width: float, check_every: int = 10, prefix: str = "") -> list[Stage]:
    """Compaction by a temporary top wall across ``width``: down at ``[<study>] compact_speed``
    until ``until(sim)`` (checked every ``check_every`` steps), back up at the same speed until
    it carries no force, then deleted. Reports into ``sim.notes`` (names after ``prefix``) the
    wall's travel down, its largest force and the force ratio (``force_ratio``) it stopped at."""
    c = Compaction()

    def place(sim: Simulation) -> int:
        w = sim.sc.walls
        sim.add_body(PLATEN, [(0.0, 0.0, width, 0.0)], w.kn, w.ks, w.mu)
        c.start = place_above(sim, PLATEN, 0.5 * sim.sc.disks.radius)
        c.speed = sc.study.compact_speed.per_second(sim.dt0)
        sim.move_body(PLATEN, 0.0, -c.speed)
        return travel_steps(c.start, c.speed, sim.dt0)

    def reached(sim: Simulation) -> bool:
        c.peak = max(c.peak, float(sim.walls.body_force(PLATEN)[1]))
        return until(sim)

    def stopped(sim: Simulation, finished: bool) -> None:
        if not finished:
            raise ConstructionError(
                f"the compaction wall travelled the whole sample height ({c.start:.3g} m) "
                "without reaching its stop condition; lower compact_to or compact_breaks")
        bottom = float(sim.walls.segments(PLATEN)[0, 1])
        sim.notes.update({f"{prefix}compaction_travel": c.start - bottom,
                          f"{prefix}compaction_peak_force": c.peak,
                          f"{prefix}compaction_force_ratio": force_ratio(sim)})

    def lift(sim: Simulation) -> int:
        sim.move_body(PLATEN, 0.0, c.speed)
        return travel_steps(c.start, c.speed, sim.dt0)

    return [Stage("compaction", place, until=reached, check_every=check_every, end=stopped,
                  state=(c,)),
            Stage("compaction: lift", lift, until=lambda s: s.walls.body_force(PLATEN)[1] <= 0.0,
                  check_every=10, end=lambda s, _: s.remove_body(PLATEN), state=(c,))]


def surface_height(sim: Simulation, x0: float, x1: float, bin_width: float | None = None) -> float:
    """Mean height of the top of the layer between x0 and x1, m: in bins 4 mean radii wide, the
    top of the highest disk, averaged over the bins."""
    d = sim.disks
    x, top = d.pos[: d.n, 0], d.pos[: d.n, 1] + d.radius[: d.n]
    bin_width = bin_width or 4.0 * float(d.radius[: d.n].mean())
    edges = np.arange(x0, x1 + 0.5 * bin_width, bin_width)
    k = np.digitize(x, edges) - 1
    inside = (k >= 0) & (k < len(edges) - 1)
    highest = np.full(len(edges) - 1, -np.inf)
    np.maximum.at(highest, k[inside], top[inside])
    return float(highest[np.isfinite(highest)].mean())


def layer_report(sim: Simulation, width: float, gravity: float) -> dict:
    """Layer thickness (mean surface height, m) and bulk unit weight (the disks' weight over the
    layer's volume, N/m^3) of a layer on the bottom y = 0 across ``width``."""
    d = sim.disks
    thickness = surface_height(sim, 0.0, width)
    weight = float(d.mass[: d.n].sum()) * gravity
    return {"layer_thickness": thickness,
            "unit_weight": weight / (thickness * width * THICKNESS)}


def inside_polygon(px: np.ndarray, py: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Whether each point lies inside the closed polygon made of ``segments`` (k, 4): crossing
    number of a ray to +x."""
    x0, y0, x1, y1 = (segments[:, c][None, :] for c in range(4))
    py_, px_ = py[:, None], px[:, None]
    straddles = (y0 > py_) != (y1 > py_)
    with np.errstate(divide="ignore", invalid="ignore"):
        cross_x = x0 + (py_ - y0) * (x1 - x0) / (y1 - y0)
    return ((straddles & (px_ < cross_x)).sum(axis=1) % 2) == 1


def overlapping(sim: Simulation, segments: np.ndarray) -> np.ndarray:
    """The live disks that overlap the closed structure made of ``segments``: centre inside it,
    or closer to its outline than their radius."""
    d = sim.disks
    x, y, r = d.pos[: d.n, 0], d.pos[: d.n, 1], d.radius[: d.n]
    segments = np.asarray(segments, np.float64).reshape(-1, 4)
    return inside_polygon(x, y, segments) | (distance_to_segments(np.ascontiguousarray(x),
                                                                  np.ascontiguousarray(y), segments) < r)


def embed(sim: Simulation, name: str, segments: list, mu: float | None = None) -> int:
    """Delete the disks that overlap the closed structure ``segments`` and add it as the rigid
    body ``name`` (wall material, friction ``mu`` if given); returns the disks deleted."""
    gone = overlapping(sim, np.array(segments))
    deleted = sim.delete_disks(gone)
    w = sim.sc.walls
    sim.add_body(name, segments, w.kn, w.ks, w.mu if mu is None else mu)
    return deleted



def container(sc) -> tuple:
    """The random initial sample of ``[disks]`` in an open box ``[box] width`` wide, its side
    walls as tall as the generation region: (disks, walls)."""
    d = sc.disks
    x, y, r, top = random_sample(sc)
    disks = make_disks(x, y, r, d.density, d.kn, d.ks, d.mu, spare=1.0)
    walls = make_walls(open_box(sc.box.width, top + 2.0 * r.max()), sc.walls.kn, sc.walls.ks,
                       sc.walls.mu)
    return disks, walls


def compact_to_force(sc, prefix: str = "") -> list[Stage]:
    """``compact`` until the largest contact force is ``[<study>] compact_to`` of the break
    force."""
    return compact(sc, lambda s: force_ratio(s) >= sc.study.compact_to, sc.box.width,
                   prefix=prefix)
