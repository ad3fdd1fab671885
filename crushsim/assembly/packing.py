"""Initial samples: random, non-overlapping disk placements from a seed.

Random sequential addition: radii are drawn first (uniform in r (1 +- spread)), then each disk,
largest first, is tried at uniformly random centres until it overlaps nothing, checked against
a cell grid; the placement loop is compiled (kernels/placement.py). Sequential addition jams
near an area fraction of 0.55 for equal disks, so the generation region is made taller than the
box when the box is too full: its height is chosen for an area fraction of
``PLACEMENT_FRACTION``, and the sample settles down into the box under gravity. Whether the
settled sample can fit at all is checked from the densest packing when the scenario is read
(scenario.py).
"""

import math

import numpy as np

from crushsim.errors import PreparationFailure
from crushsim.kernels.placement import place_sequentially

PLACEMENT_FRACTION = 0.35  # area fraction of the generation region
TRIES_PER_DISK = 2000


class PackingError(PreparationFailure):
    """The placement failed; the message says which scenario key to change."""


def draw_radii(rng: np.random.Generator, count: int, radius: float, spread: float) -> np.ndarray:
    """``count`` radii uniform in radius * (1 +- spread), m."""
    return radius * (1.0 + spread * rng.uniform(-1.0, 1.0, count))


def generation_height(radii: np.ndarray, width: float, height: float) -> float:
    """Height of the region the disks are placed in: the box height, or taller when the disks
    would fill more than PLACEMENT_FRACTION of it (m)."""
    area = float(np.pi * (radii**2).sum())
    return max(height, area / (PLACEMENT_FRACTION * width))


def place_disks(rng: np.random.Generator, radii: np.ndarray, x0: float, x1: float, y0: float,
                y1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random non-overlapping centres for ``radii`` inside [x0, x1] x [y0, y1] (each disk wholly
    inside). Returns (x, y, r) with the disks in placement order (largest first). The placement
    itself is compiled (kernels/placement.py) and draws from ``rng``."""
    r = np.ascontiguousarray(np.sort(np.asarray(radii, dtype=np.float64))[::-1])
    x, y, placed = place_sequentially(rng, r, float(x0), float(x1), float(y0), float(y1),
                                      TRIES_PER_DISK)
    if placed < 0:
        ri = r[-1 - placed]
        raise PackingError(f"a disk of radius {ri:g} m does not fit in the region "
                           f"{x1 - x0:g} m x {y1 - y0:g} m; enlarge [box] or reduce [disks] radius")
    if placed < len(r):
        raise PackingError(
            f"random placement jammed after {placed} of {len(r)} disks in {x1 - x0:g} m x "
            f"{y1 - y0:g} m; lower [disks] count or enlarge [box]")
    return x, y, r


def lowest_gap(x: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Smallest surface gap between any two disks, m (for tests: must be >= 0)."""
    d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :]) - r[:, None] - r[None, :]
    np.fill_diagonal(d, math.inf)
    return float(d.min())


def random_sample(sc) -> tuple:
    """The scenario's initial sample: (x, y, r, top) for ``[disks]`` placed at random from
    ``[run] seed`` across ``[box] width``, in a region ``top`` tall (the box height, or taller
    when the box is too full for random placement)."""
    rng = np.random.default_rng(sc.run.seed)
    d, w = sc.disks, sc.box
    radii = draw_radii(rng, d.count, d.radius, d.radius_spread)
    top = generation_height(radii, w.width, w.height)
    x, y, r = place_disks(rng, radii, 0.0, w.width, 0.0, top)
    return x, y, r, top
