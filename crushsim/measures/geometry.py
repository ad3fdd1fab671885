"""Pure functions from particle arrays and histories to results (SI units throughout).

No file access and no plotting here: callers read with ``crushsim.output.hdf5`` and draw with
``crushsim.output.plots``.

Geometry conventions: a disk has centre ``(x_c, y_c)`` [m] and radius ``r`` [m]; areas are in
m^2 (per unit thickness in 2D). Array arguments broadcast against each other with numpy rules.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# -- areas of disks cut by lines and rectangles ---------------------------------------------
# Scalar laws, lifted over arrays by numba's ufuncs (numpy broadcasting, compiled and cached):
# a protocol measures its regions at every history row, where numpy's per-call cost on a few
# hundred disks was a fifth of a small scene's run time.


def _jit(fn):
    """numba's njit, cached: the measures layer does not import the kernels' decorator."""
    return numba.njit(cache=True, nogil=True)(fn)


def _ufunc(n_args: int):
    """The scalar law lifted over float64 arrays, built at its first call (a process that
    measures no region, a field study's, does not load it)."""
    def lift(fn):
        built = None

        def ufunc(*args):
            nonlocal built
            if built is None:
                if numba.config.DISABLE_JIT:  # interpreted (coverage): numpy's loop over it
                    built = np.vectorize(fn, otypes=[np.float64])
                else:
                    built = numba.vectorize([f"float64({', '.join(['float64'] * n_args)})"],
                                            cache=True)(fn)
            return built(*args)

        ufunc.__doc__ = fn.__doc__
        return ufunc

    return lift


@_jit
def _segment(s, r):
    """Area of a disk of radius ``r`` lying in ``{x' < s}``, ``s`` measured from the centre.

    With ``u = clip(s / r, -1, 1)``::

        A(s) = integral_{-r}^{s} 2 sqrt(r^2 - t^2) dt = r^2 (u sqrt(1 - u^2) + asin(u) + pi/2)

    so ``A(-r) = 0``, ``A(0) = pi r^2 / 2``, ``A(r) = pi r^2``. A zero radius gives 0.
    """
    if r <= 0.0:
        return 0.0
    u = min(max(s / r, -1.0), 1.0)
    return r * r * (u * math.sqrt(1.0 - u * u) + math.asin(u) + 0.5 * math.pi)


@_jit
def _quadrant(a, b, r):
    """Area of a centred disk of radius ``r`` inside the quadrant ``{x < a, y < b}``.

    ``G(a, b) = integral_{-r}^{a'} L(x) dx`` with ``a' = clip(a, -r, r)`` and the chord length
    below ``y = b`` at abscissa ``x``, ``L(x) = w + clip(b, -w, w)``, ``w = sqrt(r^2 - x^2)``.
    The clip equals ``b`` where ``|x| < c = sqrt(r^2 - b'^2)`` (``b' = clip(b, -r, r)``) and
    ``sign(b) w`` elsewhere, which integrates in closed form with ``S(s) = A(s) / 2``
    (``A`` from :func:`_segment`, ``S(s) = integral_{-r}^{s} w dx``)::

        G = S(a') + sign(b) [S(min(a', -c)) + S(max(a', c)) - S(c)] + b' (clip(a', -c, c) + c)
    """
    a = min(max(a, -r), r)
    b = min(max(b, -r), r)
    c = math.sqrt(max(r * r - b * b, 0.0))
    outer = 0.5 * (_segment(min(a, -c), r) + _segment(max(a, c), r) - _segment(c, r))
    sign = 1.0 if b > 0.0 else (-1.0 if b < 0.0 else 0.0)
    return 0.5 * _segment(a, r) + sign * outer + b * (min(max(a, -c), c) + c)


@_ufunc(3)
def _below(y_c, r, y_line):
    return _segment(y_line - y_c, r)


@_ufunc(7)
def _in_rect(x_c, y_c, r, x0, x1, y0, y1):
    if x_c - r >= x0 and x_c + r <= x1 and y_c - r >= y0 and y_c + r <= y1:
        return math.pi * r * r  # the whole disk: no corner to cut
    if x_c + r <= x0 or x_c - r >= x1 or y_c + r <= y0 or y_c - r >= y1:
        return 0.0
    ax0, ax1, by0, by1 = x0 - x_c, x1 - x_c, y0 - y_c, y1 - y_c
    area = (_quadrant(ax1, by1, r) - _quadrant(ax0, by1, r) - _quadrant(ax1, by0, r)
            + _quadrant(ax0, by0, r))
    return max(area, 0.0)


def disk_area_below(y_c, r, y_line):
    """Area [m^2] of each disk lying below the horizontal line ``y = y_line``.

    Circular segment: with ``h = y_line - y_c`` and ``u = clip(h / r, -1, 1)``,
    ``A = r^2 (u sqrt(1 - u^2) + asin(u) + pi/2)``: 0 for a disk entirely above the line,
    ``pi r^2`` for one entirely below.
    """
    return _below(y_c, r, y_line)


def disk_area_in_band(y_c, r, y0, y1):
    """Area [m^2] of each disk inside the band ``y0 <= y <= y1``: ``below(y1) - below(y0)``."""
    return disk_area_below(y_c, r, y1) - disk_area_below(y_c, r, y0)


def disk_area_in_rect(x_c, y_c, r, x0, x1, y0, y1):
    """Exact area [m^2] of each disk intersected with the rectangle ``[x0, x1] x [y0, y1]``.

    ``pi r^2`` for a disk wholly inside, 0 for one wholly outside; for a disk the rectangle
    cuts, inclusion-exclusion of the four corner quadrants (see :func:`_quadrant`), in
    coordinates relative to its centre::

        A = G(x1, y1) - G(x0, y1) - G(x1, y0) + G(x0, y0)

    Infinite bounds are allowed (``x0 = -inf, x1 = inf`` gives :func:`disk_area_in_band`).
    The result is clipped at 0 against round-off; it needs ``x0 <= x1`` and ``y0 <= y1``.
    """
    return _in_rect(x_c, y_c, r, x0, x1, y0, y1)


# -- packing measures ------------------------------------------------------------------------


def porosity(solid_area, region_area):
    """Porosity ``n = 1 - A_solid / A_region`` [-]."""
    return 1.0 - np.asarray(solid_area, dtype=float) / np.asarray(region_area, dtype=float)


def void_ratio(solid_area, region_area):
    """Void ratio ``e = (A_region - A_solid) / A_solid = n / (1 - n)`` [-] (inf for no solid)."""
    solid = np.asarray(solid_area, dtype=float)
    with np.errstate(divide="ignore"):
        return (np.asarray(region_area, dtype=float) - solid) / solid


def contact_counts(n_disks, pair_i, pair_j, wall_i, fn, wall_fn):
    """Number of force-bearing contacts of each disk, shape ``(n_disks,)`` int64.

    A disk-disk contact ``(pair_i[k], pair_j[k])`` with ``fn[k] > 0`` counts once for each of
    its two disks; a disk-wall contact ``wall_i[k]`` with ``wall_fn[k] > 0`` counts once.
    """
    pair_i, pair_j, wall_i = (np.asarray(v, dtype=np.int64) for v in (pair_i, pair_j, wall_i))
    loaded = np.asarray(fn, dtype=float) > 0
    wall_loaded = np.asarray(wall_fn, dtype=float) > 0
    counts = np.bincount(pair_i[loaded], minlength=n_disks)
    counts += np.bincount(pair_j[loaded], minlength=n_disks)
    counts += np.bincount(wall_i[wall_loaded], minlength=n_disks)
    return counts.astype(np.int64)


def coordination_number(n_disks, pair_i, pair_j, wall_i, fn, wall_fn) -> float:
    """Mean coordination number ``Z = (2 C_dd + C_dw) / N`` [-].

    ``C_dd``: disk-disk contacts with ``fn > 0``; ``C_dw``: disk-wall contacts with
    ``wall_fn > 0``; ``N = n_disks`` (rattlers included). NaN when there are no disks.
    """
    if n_disks == 0:
        return float("nan")
    return float(contact_counts(n_disks, pair_i, pair_j, wall_i, fn, wall_fn).sum() / n_disks)
