"""Pure functions from particle arrays and histories to results (SI units throughout).

No file access and no plotting here: callers read with ``crushsim.output.hdf5`` and draw with
``crushsim.output.plots``.

Geometry conventions: a disk has centre ``(x_c, y_c)`` [m] and radius ``r`` [m]; areas are in
m^2 (per unit thickness in 2D). Array arguments broadcast against each other with numpy rules.
"""

from __future__ import annotations

import numpy as np

# -- areas of disks cut by lines and rectangles ---------------------------------------------


def _segment_area(s, r):
    """Area of a disk of radius ``r`` lying in ``{x' < s}``, ``s`` measured from the centre.

    With ``u = clip(s / r, -1, 1)``::

        A(s) = integral_{-r}^{s} 2 sqrt(r^2 - t^2) dt = r^2 (u sqrt(1 - u^2) + asin(u) + pi/2)

    so ``A(-r) = 0``, ``A(0) = pi r^2 / 2``, ``A(r) = pi r^2``. A zero radius gives 0.
    """
    s, r = np.broadcast_arrays(np.asarray(s, dtype=float), np.asarray(r, dtype=float))
    u = np.divide(s, r, out=np.where(s > 0, 1.0, -1.0), where=r > 0)
    u = np.clip(u, -1.0, 1.0)
    return r * r * (u * np.sqrt(1.0 - u * u) + np.arcsin(u) + 0.5 * np.pi)


def disk_area_below(y_c, r, y_line):
    """Area [m^2] of each disk lying below the horizontal line ``y = y_line``.

    Circular segment: with ``h = y_line - y_c`` and ``u = clip(h / r, -1, 1)``,
    ``A = r^2 (u sqrt(1 - u^2) + asin(u) + pi/2)``: 0 for a disk entirely above the line,
    ``pi r^2`` for one entirely below.
    """
    return _segment_area(np.asarray(y_line, dtype=float) - np.asarray(y_c, dtype=float), r)


def disk_area_in_band(y_c, r, y0, y1):
    """Area [m^2] of each disk inside the band ``y0 <= y <= y1``: ``below(y1) - below(y0)``."""
    return disk_area_below(y_c, r, y1) - disk_area_below(y_c, r, y0)


def _quadrant_area(a, b, r):
    """Area of a centred disk of radius ``r`` inside the quadrant ``{x < a, y < b}``.

    ``G(a, b) = integral_{-r}^{a'} L(x) dx`` with ``a' = clip(a, -r, r)`` and the chord length
    below ``y = b`` at abscissa ``x``, ``L(x) = w + clip(b, -w, w)``, ``w = sqrt(r^2 - x^2)``.
    The clip equals ``b`` where ``|x| < c = sqrt(r^2 - b'^2)`` (``b' = clip(b, -r, r)``) and
    ``sign(b) w`` elsewhere, which integrates in closed form with ``S(s) = A(s) / 2``
    (``A`` from :func:`_segment_area`, ``S(s) = integral_{-r}^{s} w dx``)::

        G = S(a') + sign(b) [S(min(a', -c)) + S(max(a', c)) - S(c)] + b' (clip(a', -c, c) + c)
    """
    a, b, r = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, r)))
    a = np.clip(a, -r, r)
    b = np.clip(b, -r, r)
    c = np.sqrt(np.maximum(r * r - b * b, 0.0))

    def half(s):
        return 0.5 * _segment_area(s, r)

    outer = half(np.minimum(a, -c)) + half(np.maximum(a, c)) - half(c)
    return half(a) + np.sign(b) * outer + b * (np.clip(a, -c, c) + c)


def disk_area_in_rect(x_c, y_c, r, x0, x1, y0, y1):
    """Exact area [m^2] of each disk intersected with the rectangle ``[x0, x1] x [y0, y1]``.

    Inclusion-exclusion of the four corner quadrants (see :func:`_quadrant_area`), in
    coordinates relative to each disk centre::

        A = G(x1, y1) - G(x0, y1) - G(x1, y0) + G(x0, y0)

    Infinite bounds are allowed (``x0 = -inf, x1 = inf`` gives :func:`disk_area_in_band`).
    The result is clipped at 0 against round-off; it needs ``x0 <= x1`` and ``y0 <= y1``.
    """
    x_c = np.asarray(x_c, dtype=float)
    y_c = np.asarray(y_c, dtype=float)
    ax0, ax1 = np.asarray(x0, dtype=float) - x_c, np.asarray(x1, dtype=float) - x_c
    by0, by1 = np.asarray(y0, dtype=float) - y_c, np.asarray(y1, dtype=float) - y_c
    area = (
        _quadrant_area(ax1, by1, r)
        - _quadrant_area(ax0, by1, r)
        - _quadrant_area(ax1, by0, r)
        + _quadrant_area(ax0, by0, r)
    )
    return np.maximum(area, 0.0)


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
