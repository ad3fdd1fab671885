"""Random sequential addition of disks into a rectangle, checked against a cell grid.

The disks are placed in the order given (the caller sorts them largest first). Each is tried at
uniformly random centres, drawn from the NumPy ``Generator`` passed in, until it overlaps none
of those already placed; numba draws from a Generator exactly as NumPy does, so the placement is
the same whether this function is compiled or interpreted, and the generator's state advances
by the same draws.

The grid's cells are one largest diameter wide, so a disk can only overlap disks in its own and
the eight neighbouring cells; each cell holds a linked list of the disks placed in it
(``head[cell]`` the last placed, ``next_in_cell[i]`` the one before it).
"""

import numpy as np

from crushsim.kernels._jit import jit


@jit
def _overlaps_any(xi, yi, ri, cx, cy, nx, ny, head, next_in_cell, x, y, r):
    """True when the disk (xi, yi, ri) in cell (cx, cy) overlaps a placed disk."""
    for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
        for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
            j = head[gx * ny + gy]
            while j >= 0:
                dx = x[j] - xi
                dy = y[j] - yi
                reach = r[j] + ri
                if dx * dx + dy * dy < reach * reach:
                    return True
                j = next_in_cell[j]
    return False


@jit
def place_sequentially(rng, r, x0, x1, y0, y1, tries):
    """Centres for the disks of radii ``r`` (placement order) wholly inside [x0, x1] x [y0, y1],
    none overlapping another, each tried at most ``tries`` times.

    Returns (x, y, placed): placed = len(r) on success; otherwise the index of the first disk
    that found no room (placed = -1 - i when disk i is larger than the region itself).
    """
    n = r.shape[0]
    x = np.empty(n)
    y = np.empty(n)
    if n == 0:
        return x, y, 0
    cell = 2.0 * r.max()
    nx = int((x1 - x0) // cell) + 1
    ny = int((y1 - y0) // cell) + 1
    head = np.full(nx * ny, -1, dtype=np.int64)
    next_in_cell = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        ri = r[i]
        if x1 - x0 < 2.0 * ri or y1 - y0 < 2.0 * ri:
            return x, y, -1 - i
        found = False
        for _ in range(tries):
            xi = rng.uniform(x0 + ri, x1 - ri)
            yi = rng.uniform(y0 + ri, y1 - ri)
            cx = min(int((xi - x0) // cell), nx - 1)
            cy = min(int((yi - y0) // cell), ny - 1)
            if not _overlaps_any(xi, yi, ri, cx, cy, nx, ny, head, next_in_cell, x, y, r):
                found = True
                break
        if not found:
            return x, y, i
        x[i] = xi
        y[i] = yi
        next_in_cell[i] = head[cx * ny + cy]
        head[cx * ny + cy] = i
    return x, y, n
