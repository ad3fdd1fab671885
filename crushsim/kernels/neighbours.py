"""Neighbour lists: a half pair list in CSR rows built from a cell grid, and disk-wall pairs.

Disk-disk pairs: row i of the CSR list (``rowptr[i]:rowptr[i+1]`` of ``col``) holds, sorted
ascending, every j > i with |x_i - x_j| < r_i + r_j + skin. The cell side is
2 r_max + skin, so all such pairs lie in the 3 x 3 cells around i (Allen & Tildesley 1987).

Disk-wall pairs: every (i, w) with the distance from disk centre i to segment w below
r_i + skin, sorted by (i, w).

Each contact's history (shear force, rolling moment, bond strengths: the columns of
``hist`` and ``wp_hist``, layout.H_*) lives in rows parallel to these lists; a rebuild carries
the rows over to the new list by merging the sorted rows, so a contact that persists keeps its
history however often the list is rebuilt.
"""

import math

import numba
import numpy as np
from numba import prange

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit, jit_parallel
from crushsim.kernels.contacts import series


@jit
def segment_closest_point(px, py, x0, y0, x1, y1):
    """Closest point of the segment (x0, y0)-(x1, y1) to (px, py)."""
    ex = x1 - x0
    ey = y1 - y0
    length2 = ex * ex + ey * ey
    s = 0.0
    if length2 > 0.0:
        s = ((px - x0) * ex + (py - y0) * ey) / length2
        s = min(1.0, max(0.0, s))
    return x0 + s * ex, y0 + s * ey


@jit
def distance_to_segments(px, py, seg):
    """Distance (m) from each point (px[k], py[k]) to the nearest of the segments ``seg``
    (m, 4): ``segment_closest_point`` over arrays."""
    out = np.full(len(px), np.inf)
    for k in range(len(px)):
        for w in range(seg.shape[0]):
            qx, qy = segment_closest_point(px[k], py[k], seg[w, 0], seg[w, 1], seg[w, 2], seg[w, 3])
            out[k] = min(out[k], math.hypot(px[k] - qx, py[k] - qy))
    return out


@jit
def _insertion_sort(a, n):
    for k in range(1, n):
        v = a[k]
        m = k - 1
        while m >= 0 and a[m] > v:
            a[m + 1] = a[m]
            m -= 1
        a[m + 1] = v


@jit
def min_image(dx, period):
    """The x separation under the periodic boundary (period 0: none): dx - period round(dx/period)."""
    if period > 0.0:
        return dx - period * np.floor(dx / period + 0.5)
    return dx


#: ``min_image`` lifted over arrays
min_image_of = numba.vectorize(["float64(float64, float64)"], cache=True)(
    getattr(min_image, "py_func", min_image))  # (the plain function with NUMBA_DISABLE_JIT)


@jit
def _percentile(ordered, q):
    """The ``q`` th percentile of sorted values, interpolated linearly between the closest
    ranks as ``np.percentile`` does (its numba form takes seconds to compile)."""
    n = ordered.shape[0]
    if n == 1:
        return ordered[0]
    rank = 1.0 + (n - 1) * (q / 100.0)  # from 1, as numba's np.percentile counts (0 < q < 100)
    f = math.floor(rank)
    m = rank - f
    k = int(f)
    return ordered[k - 1] * (1.0 - m) + ordered[k] * m


@jit
def _bulk(x, lo, hi, cell):
    """The span of the bulk of coordinates ``x`` within [lo, hi]: the 1st to the 99th
    percentile, widened by half that range and a cell on either side."""
    ordered = np.sort(x)
    q_lo = _percentile(ordered, 1.0)
    q_hi = _percentile(ordered, 99.0)
    pad = 0.5 * (q_hi - q_lo) + cell
    return max(lo, q_lo - pad), min(hi, q_hi + pad)


@jit
def _grid_cell(offset, width, count):
    """The grid cell, 0..count-1, of a disk ``offset`` from the grid's origin along one axis; a
    disk beyond the grid joins its edge cell. Clamping brings no two cells further apart, so
    two disks within one cell width of each other stay in the same or neighbouring cells."""
    return int(min(max(offset / width, 0.0), count - 1.0))


@jit
def _grid(n, pos, radius, skin, period):
    """The cell grid of a pair search: (nx, ny, cell_of, start, order), nx by ny cells at least
    the largest reach wide, the cell of each disk, and the disks cell by cell
    (``order[start[c]:start[c + 1]]``, in increasing index within a cell)."""
    r_max = radius[:n].max()
    xmin = pos[:n, 0].min()
    ymin = pos[:n, 1].min()
    xmax = pos[:n, 0].max()
    ymax = pos[:n, 1].max()
    cell = 2.0 * r_max + skin
    if period > 0.0:
        xmin, xmax = 0.0, period
    limit = 4.0 * n + 16.0  # cells: about four per disk at most
    if ((xmax - xmin) / cell + 1.0) * ((ymax - ymin) / cell + 1.0) > limit:
        # a runaway disk must not blow the grid up: the grid spans the bulk of the disks, and
        # one beyond it joins the edge cells (see _grid_cell)
        if period == 0.0:
            xmin, xmax = _bulk(pos[:n, 0], xmin, xmax, cell)
        ymin, ymax = _bulk(pos[:n, 1], ymin, ymax, cell)
    while ((xmax - xmin) / cell + 1.0) * ((ymax - ymin) / cell + 1.0) > limit:
        cell *= 2.0  # a bulk still too wide: coarser cells
    nx = int((xmax - xmin) / cell) + 1
    if period > 0.0:  # columns of width >= cell tiling the period exactly
        nx = max(int(period / cell), 1)
    ny = int((ymax - ymin) / cell) + 1
    width = period / nx if period > 0.0 else cell
    cell_of = np.empty(n, np.int64)
    start = np.zeros(nx * ny + 1, np.int64)
    for i in range(n):
        cx = _grid_cell(pos[i, 0] - xmin, width, nx)
        cy = _grid_cell(pos[i, 1] - ymin, cell, ny)
        cell_of[i] = cx + nx * cy
        start[cell_of[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    order = np.empty(n, np.int64)
    fill = start[:-1].copy()
    for i in range(n):
        order[fill[cell_of[i]]] = i
        fill[cell_of[i]] += 1
    return nx, ny, cell_of, start, order


@jit
def _search(lo, hi, pos, radius, skin, period, grid, out, counts):
    """The rows lo..hi-1 of the half pair list: each disk's partners j > i within reach,
    sorted, one row after another into ``out`` as far as it holds them, and each row's length
    into ``counts[i]``. Returns the pairs found."""
    nx, ny, cell_of, start, order = grid
    capacity = out.shape[0]
    row = np.empty(64, np.int64)
    total = 0
    for i in range(lo, hi):
        cx = cell_of[i] % nx
        cy = cell_of[i] // nx
        k = 0
        if period > 0.0 and nx < 3:  # every column is a neighbour: visit each once
            gx_lo, gx_hi = 0, nx
        elif period > 0.0:
            gx_lo, gx_hi = cx - 1, cx + 2
        else:
            gx_lo, gx_hi = max(cx - 1, 0), min(cx + 2, nx)
        for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
            for gxx in range(gx_lo, gx_hi):
                gx = gxx % nx if period > 0.0 else gxx
                c = gx + nx * gy
                # a cell's disks are in increasing index: from its last down to the first j <= i
                for m in range(start[c + 1] - 1, start[c] - 1, -1):
                    j = order[m]
                    if j <= i:
                        break
                    dx = min_image(pos[j, 0] - pos[i, 0], period)
                    dy = pos[j, 1] - pos[i, 1]
                    reach = radius[i] + radius[j] + skin
                    if dx * dx + dy * dy < reach * reach:
                        if k == row.shape[0]:
                            bigger = np.empty(2 * k, np.int64)
                            bigger[:k] = row
                            row = bigger
                        row[k] = j
                        k += 1
        _insertion_sort(row, k)
        if total + k <= capacity:
            out[total : total + k] = row[:k]
        total += k
        counts[i] = k
    return total


@jit_parallel
def _parallel_search(n, chunks, pos, radius, skin, period, grid, outs, counts, found):
    """``_search`` of ``chunks`` blocks of rows on numba's threads, block c into ``outs[c]``."""
    for c in prange(chunks):
        found[c] = _search(c * n // chunks, (c + 1) * n // chunks, pos, radius, skin, period,
                           grid, outs[c], counts)


@jit
def build_pairs(n, pos, radius, skin, rowptr, col, period, chunks, threaded):
    """Fill ``rowptr`` (n+1) and ``col`` with the half pair list; returns the pair count.

    With ``period`` > 0 the x axis is periodic (disks in [0, period)): the grid's columns wrap
    and distances are minimum images (0: not periodic). If ``col`` is too small the rows are
    still counted but not stored and the (positive) number of pairs needed is returned as a
    negative number. With ``chunks`` > 1 the rows are searched in that many blocks, on numba's
    threads where ``threaded``, and put together in order: the same list as one search.
    """
    if n == 0:
        rowptr[0] = 0
        return 0
    grid = _grid(n, pos, radius, skin, period)
    capacity = col.shape[0]
    counts = np.empty(n, np.int64)
    if chunks == 1:
        total = _search(np.int64(0), n, pos, radius, skin, period, grid, col, counts)
    else:
        outs = np.empty((chunks, capacity), np.int64)
        found = np.zeros(chunks, np.int64)
        if threaded:
            _parallel_search(n, chunks, pos, radius, skin, period, grid, outs, counts, found)
        else:
            for c in range(chunks):
                found[c] = _search(c * n // chunks, (c + 1) * n // chunks, pos, radius, skin,
                                   period, grid, outs[c], counts)
        total = found.sum()
        if total <= capacity:
            at = 0
            for c in range(chunks):
                col[at : at + found[c]] = outs[c, : found[c]]
                at += found[c]
    rowptr[0] = 0
    for i in range(n):
        rowptr[i + 1] = rowptr[i] + counts[i]
    if total > capacity:
        return -total
    return total


@jit
def build_wall_pairs(n, pos, radius, n_walls, seg, skin, wp_disk, wp_wall):
    """Fill ``wp_disk``/``wp_wall`` with the disk-wall pairs; returns their count (negative if
    the arrays are too small, as in ``build_pairs``)."""
    capacity = wp_disk.shape[0]
    total = 0
    for i in range(n):
        for w in range(n_walls):
            qx, qy = segment_closest_point(pos[i, 0], pos[i, 1], seg[w, 0], seg[w, 1], seg[w, 2], seg[w, 3])
            reach = radius[i] + skin
            dx = pos[i, 0] - qx
            dy = pos[i, 1] - qy
            if dx * dx + dy * dy < reach * reach:
                if total < capacity:
                    wp_disk[total] = i
                    wp_wall[total] = w
                total += 1
    if total > capacity:
        return -total
    return total


@jit
def pair_materials(n, rowptr, col, kn, ks, mu, mat):
    """Each pair's contact stiffnesses (the two disks' springs in series, N/m) and friction
    coefficient (the smaller), stored with the list (``mat``, columns layout.M_*) so the step
    loop reads them in order."""
    for i in range(n):
        for k in range(rowptr[i], rowptr[i + 1]):
            j = col[k]
            mat[k, L.M_KN] = series(kn[i], kn[j])
            mat[k, L.M_KS] = series(ks[i], ks[j])
            mat[k, L.M_MU] = min(mu[i], mu[j])


@jit
def carry_pair_history(n, rowptr_old, col_old, hist_old, rowptr, col, hist, bonds):
    """History rows of the new CSR list from the old one: a pair in both keeps its row, a new
    pair starts at zero (unbonded). Rows of both lists are sorted, so each row is one merge.
    With ``bonds``, returns the number of bonded pairs that dropped out of the list (their disks
    moved apart by more than the skin: the bond is lost); otherwise 0."""
    lost = 0
    for i in range(n):
        a = rowptr_old[i]
        a_end = rowptr_old[i + 1]
        for k in range(rowptr[i], rowptr[i + 1]):
            j = col[k]
            while a < a_end and col_old[a] < j:
                if bonds and hist_old[a, L.H_BN] > 0.0:
                    lost += 1
                a += 1
            if a < a_end and col_old[a] == j:
                hist[k] = hist_old[a]
                a += 1
            else:
                hist[k] = 0.0
        if bonds:
            for q in range(a, a_end):
                if hist_old[q, L.H_BN] > 0.0:
                    lost += 1
    return lost


@jit
def carry_wall_history(n_old, disk_old, wall_old, hist_old, n_new, disk_new, wall_new, hist_new):
    """The same merge for the disk-wall pairs, both sorted by (disk, wall)."""
    a = 0
    for k in range(n_new):
        while a < n_old and (disk_old[a] < disk_new[k]
                             or (disk_old[a] == disk_new[k] and wall_old[a] < wall_new[k])):
            a += 1
        if a < n_old and disk_old[a] == disk_new[k] and wall_old[a] == wall_new[k]:
            hist_new[k] = hist_old[a]
        else:
            hist_new[k] = 0.0


@jit
def brute_force_pairs(n, pos, radius, skin, period=0.0):
    """Reference O(n^2) search, for tests: an (m, 2) array of pairs i < j in row order."""
    out = []
    for i in range(n):
        for j in range(i + 1, n):
            dx = min_image(pos[j, 0] - pos[i, 0], period)
            dy = pos[j, 1] - pos[i, 1]
            reach = radius[i] + radius[j] + skin
            if dx * dx + dy * dy < reach * reach:
                out.append((i, j))
    result = np.empty((len(out), 2), np.int64)
    for k in range(len(out)):
        result[k, 0] = out[k][0]
        result[k, 1] = out[k][1]
    return result


@jit
def relabel_pairs(n, new_of, rowptr, col, rowptr_out, col_out, source):
    """The CSR pair list with disk i renamed ``new_of[i]``: pairs (a, b) stored in row min(a, b),
    rows sorted. ``source[m]`` is the old slot of new slot m, so every per-pair array (shear
    history, bonds) follows with ``a[source]``. The scalar ``fs`` needs no sign change when a
    pair's order flips: it is the shear force on the pair's first disk along that disk's tangent.
    Returns the pair count."""
    n_pairs = rowptr[n]
    count = np.zeros(n + 1, np.int64)
    for i in range(n):
        for k in range(rowptr[i], rowptr[i + 1]):
            a = min(new_of[i], new_of[col[k]])
            count[a + 1] += 1
    for i in range(n):
        count[i + 1] += count[i]
    rowptr_out[: n + 1] = count
    fill = count[:n].copy()
    for i in range(n):
        for k in range(rowptr[i], rowptr[i + 1]):
            a = new_of[i]
            b = new_of[col[k]]
            if a > b:
                a, b = b, a
            m = fill[a]
            col_out[m] = b
            source[m] = k
            fill[a] += 1
    for a in range(n):  # sort each row by column, carrying the source slot along
        for m in range(rowptr_out[a] + 1, rowptr_out[a + 1]):
            c, f = col_out[m], source[m]
            q = m - 1
            while q >= rowptr_out[a] and col_out[q] > c:
                col_out[q + 1] = col_out[q]
                source[q + 1] = source[q]
                q -= 1
            col_out[q + 1] = c
            source[q + 1] = f
    return n_pairs
