"""Grain size measures of a set of disks: grading curves, the fractal count law and breakage
indices (SI units: radii and diameters in m).

2D disks of unit thickness: a disk's mass is proportional to its area ``pi r^2``, so "by mass"
means by area (the density and the ``pi`` cancel in every fraction). Fractions finer ``F`` are
cumulative: the share of the disks (by count or by mass) whose diameter is ``<= d``, a right-
continuous step function of ``d``. Pure functions of radius arrays; no file access.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HARDIN_CUTOFF = 0.074e-3
"""Hardin's (1985) lower size limit of breakage, the No. 200 sieve opening [m]."""


def _radii(radii) -> np.ndarray:
    """Radii as a flat float array; ValueError when empty or not all finite and positive."""
    r = np.asarray(radii, dtype=float).ravel()
    if r.size == 0 or not np.all(np.isfinite(r) & (r > 0)):
        raise ValueError("radii must be a non-empty array of finite positive numbers")
    return r


def _weights(r: np.ndarray, by: str) -> np.ndarray:
    """Weight of each disk: 1 by count, ``r^2`` (area over ``pi``) by mass."""
    if by == "count":
        return np.ones_like(r)
    if by == "mass":
        return r * r
    raise ValueError(f"by must be 'count' or 'mass', not {by!r}")


SAME_SIZE = 1e-9
"""Relative tolerance under which two radii are one size (fragment radii computed two ways)."""


def _size_starts(r_sorted: np.ndarray) -> np.ndarray:
    """Index of the first (smallest) radius of each distinct size in ascending radii: a new size
    starts where a radius exceeds the one before it by more than :data:`SAME_SIZE`
    (relatively), so the grouping does not depend on the unit of length."""
    new = r_sorted[1:] > r_sorted[:-1] * (1.0 + SAME_SIZE)
    return np.concatenate(([0], np.flatnonzero(new) + 1))


def _fraction_finer(radii, d, by: str = "mass") -> np.ndarray:
    """Fraction [0..1] of the disks (by count or mass) with diameter ``<= d``, at each ``d``."""
    r = np.sort(_radii(radii))
    cum = np.concatenate(([0.0], np.cumsum(_weights(r, by))))
    return cum[np.searchsorted(2.0 * r, np.asarray(d, dtype=float), side="right")] / cum[-1]


# -- grading curves --------------------------------------------------------------------------


def material_radii(snap: dict) -> np.ndarray:
    """The radii of a snapshot's crushable material, the disks a grading is made of: a
    pavement's wheel and asphalt (``crushable`` 0) are left out."""
    r = snap["r"]
    return r[snap["crushable"] == 1] if "crushable" in snap else r


def size_distribution(radii, by: str = "count") -> tuple[np.ndarray, np.ndarray]:
    """Grading curve ``(d, finer)``: the distinct diameters ``d = 2 r`` [m] ascending and the
    percentage [%] of the disks, by ``"count"`` or by ``"mass"`` (area ``pi r^2``), with
    diameter ``<= d`` at each, so ``finer`` increases strictly to 100 (values in (0, 100]).

    Diameters equal to a relative 1e-9 are one size (the smallest of them), as a sieve curve
    has one point per size.
    """
    r = np.sort(_radii(radii))
    starts = _size_starts(r)
    d = 2.0 * r[starts]
    w = np.add.reduceat(_weights(r, by), starts)
    finer = 100.0 * np.cumsum(w) / w.sum()
    finer[-1] = 100.0
    return d, finer


def percentile_diameter(radii, percent, by: str = "mass"):
    """Diameter ``d_p`` [m] that ``percent`` [%] of the disks (by mass unless ``by="count"``)
    are finer than: the grading curve of :func:`size_distribution` inverted by linear
    interpolation in ``d`` between its points, e.g. ``d10 = percentile_diameter(r, 10)``.

    Below the first point (less than the share of the smallest size) ``d_p`` is the smallest
    diameter: nothing is finer. A float for a scalar ``percent``, an array for an array.
    """
    p = np.asarray(percent, dtype=float)
    if np.any((p < 0) | (p > 100)) or not np.all(np.isfinite(p)):
        raise ValueError("percent must lie in [0, 100]")
    d, finer = size_distribution(radii, by)
    out = np.interp(p, finer, d)
    return float(out) if out.ndim == 0 else out


# -- the fractal count law -------------------------------------------------------------------


@dataclass(frozen=True)
class FractalFit:
    """Least-squares fit of the count law ``N(R >= r) = K r^-D`` (see :func:`fractal_fit`).

    ``D`` [-]; ``K`` [m^D] (so ``N`` is a count for ``r`` in m); ``r_squared`` of the fit of
    ``log N`` on ``log r``; ``n_disks``: the disks with radius in the fitted window;
    ``r_min``, ``r_max`` [m]: the smallest and largest distinct radius fitted (NaN if none).
    """

    D: float
    K: float
    r_squared: float
    n_disks: int
    r_min: float
    r_max: float


def _count_law_points(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct radii (see :func:`_size_starts`) and ``N(R >= s)``, the number of disks of
    each size or larger."""
    ordered = np.sort(r)
    starts = _size_starts(ordered)
    return ordered[starts], r.size - starts


def fractal_fit(radii, r_min: float | None = None, r_max: float | None = None) -> FractalFit:
    """Fragmentation fractal dimension from the 2D count law ``N(R > r) = K r^-D`` (Sammis et
    al. 1987; Tyler and Wheatcraft 1992).

    ``N(R >= s)``, the number of all disks at least as large as ``s``, is counted at each
    distinct radius ``s``; the points with ``r_min <= s <= r_max`` (default: all) are fitted by
    least squares of ``ln N = ln K - D ln s``, and ``r_squared = 1 - SS_res / SS_tot`` of that
    fit. ``D``, ``K`` and ``r_squared`` are NaN with fewer than three distinct sizes in the
    window. Distinct sizes are radii apart by more than a relative 1e-9, so the result does not
    depend on the unit of length.
    """
    r = _radii(radii)
    lo = -np.inf if r_min is None else float(r_min)
    hi = np.inf if r_max is None else float(r_max)
    sizes, count = _count_law_points(r)
    keep = (sizes >= lo) & (sizes <= hi)
    sizes, count = sizes[keep], count[keep]
    n_disks = int(np.count_nonzero((r >= lo) & (r <= hi)))
    span = (float(sizes[0]), float(sizes[-1])) if sizes.size else (np.nan, np.nan)
    if sizes.size < 3:
        return FractalFit(np.nan, np.nan, np.nan, n_disks, *span)
    x, y = np.log(sizes), np.log(count.astype(float))
    slope, intercept = np.polyfit(x, y, 1)
    ss_res = float(np.sum((y - (intercept + slope * x)) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else np.nan
    return FractalFit(float(-slope), float(np.exp(intercept)), r2, n_disks, *span)


def mass_exponent(D: float) -> float:
    """Exponent ``2 - D`` of the mass grading of disks that follow the count law with
    dimension ``D``: ``M(R < r) / M_T = (r / r_L)^(2 - D)`` (mass = area in 2D; ``r_L`` the
    largest radius).

    From ``dN = D K r^(-D-1) dr`` and a disk's area ``pi r^2``: ``M(R < r)`` is proportional to
    the integral of ``r^2 r^(-D-1) dr``, i.e. to ``r^(2 - D)`` for ``D < 2``. The 3D sieve form
    (Tyler and Wheatcraft 1992) is ``(r / r_L)^(3 - D3)`` with ``D3 = D + 1`` for the same
    material cut by a plane, so both give the same exponent ``2 - D = 3 - D3``.
    """
    return 2.0 - float(D)


# -- breakage indices ------------------------------------------------------------------------


def hardin_breakage(r0, r1, cutoff: float = HARDIN_CUTOFF) -> float:
    """Hardin's (1985) relative breakage ``Br = Bt / Bp`` [-] from radii ``r0`` (before) to
    ``r1`` (after), gradings by mass.

    The breakage potential of a size fraction is ``bp = 1 - F`` for ``d >= cutoff`` (0 below),
    ``F`` the fraction finer by mass; ``cutoff`` is a diameter [m] (Hardin: 0.074 mm, the No.
    200 sieve; DEM samples will usually want a cutoff scaled to the smallest fragment). With
    ``d_top`` the largest diameter of both sets::

        Bp = integral_{cutoff}^{d_top} (1 - F0) dlog10(d)
        Bt = integral_{cutoff}^{d_top} (F1 - F0) dlog10(d)

    integrated exactly on the step functions (``F`` is constant between consecutive
    diameters). NaN when ``cutoff >= d_top`` (no potential).
    """
    if not cutoff > 0:
        raise ValueError("cutoff must be a positive diameter")
    d0, d1 = 2.0 * _radii(r0), 2.0 * _radii(r1)
    d_top = max(d0.max(), d1.max())
    if cutoff >= d_top:
        return float("nan")
    edges = np.unique(np.concatenate(([cutoff, d_top], d0[d0 > cutoff], d1[d1 > cutoff])))
    width = np.diff(np.log10(edges))
    f0 = _fraction_finer(r0, edges[:-1])
    f1 = _fraction_finer(r1, edges[:-1])
    bp = float(np.sum((1.0 - f0) * width))
    bt = float(np.sum((f1 - f0) * width))
    return bt / bp if bp > 0 else float("nan")


def b10(r0, r1) -> float:
    """Breakage index ``B10 = 1 - d10(r1) / d10(r0)`` [-] (Lade et al. 1996), ``d10`` by mass
    from :func:`percentile_diameter`."""
    return 1.0 - percentile_diameter(r1, 10.0) / percentile_diameter(r0, 10.0)


def einav_breakage(r0, r1, D_ultimate: float = 1.5, d_min: float | None = None) -> float:
    """Einav's (2007) breakage ``B = Bt / Bp`` [-] from radii ``r0`` (before) to ``r1``
    (after), gradings by mass against the ultimate (fractal) grading::

        B = integral_{d_m}^{d_M} (F1 - F0) dd / integral_{d_m}^{d_M} (Fu - F0) dd
        Fu(d) = (d / d_M)^(2 - D_ultimate)

    on a linear ``d`` axis (Einav's choice; Hardin's is logarithmic). ``Fu`` is the mass
    grading of disks following the count law with ``D = D_ultimate`` (:func:`mass_exponent`);
    the default 1.5 is the 2D counterpart of the 3D ultimate ``D3 ~ 2.5`` (``D = D3 - 1``).
    ``d_M`` is the largest diameter of both sets, ``d_m`` the smallest (or ``d_min`` [m] if
    given, e.g. the smallest fragment the breakage model can make); ``Fu(d_m) > 0`` is the mass
    at ``d_m`` and below, as Einav's truncated power law has it.

    The step functions are integrated exactly, ``Fu`` in closed form:
    ``integral Fu dd = d_M / (a + 1) (1 - (d_m / d_M)^(a + 1))``, ``a = 2 - D_ultimate``.
    With no potential (``d_m = d_M``, or ``F0 = Fu``) the result is 0 if nothing changed and
    NaN otherwise.
    """
    a = 2.0 - float(D_ultimate)
    if not a > -1.0:
        raise ValueError("D_ultimate must be below 3")
    d0, d1 = 2.0 * _radii(r0), 2.0 * _radii(r1)
    d_big = max(d0.max(), d1.max())
    d_small = min(d0.min(), d1.min()) if d_min is None else float(d_min)
    if not 0 < d_small <= min(d0.min(), d1.min()):
        raise ValueError("d_min must be positive and no larger than the smallest diameter")
    edges = np.unique(np.concatenate(([d_small, d_big], d0, d1)))
    width = np.diff(edges)
    f0 = _fraction_finer(r0, edges[:-1])
    f1 = _fraction_finer(r1, edges[:-1])
    bt = float(np.sum((f1 - f0) * width))
    ultimate = d_big / (a + 1.0) * (1.0 - (d_small / d_big) ** (a + 1.0))
    bp = ultimate - float(np.sum(f0 * width))
    if bp > 0:
        return bt / bp
    return 0.0 if bt == 0 else float("nan")
