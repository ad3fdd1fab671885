"""Strength measures from test histories: peak and residual values, Mohr-Coulomb parameters,
bearing capacity and the compression yield point (SI units: stresses and
pressures in Pa, lengths in m, unit weights in N/m^3; compression positive).

Pure functions of history columns; no file access.
"""

from __future__ import annotations

import math

import numpy as np


def _column(values) -> np.ndarray:
    return np.asarray(values, dtype=float).ravel()


def peak_and_residual(x, y, residual_fraction: float = 0.2) -> dict[str, float]:
    """Peak and residual of a curve ``y(x)`` (e.g. shear stress against shear displacement).

    ``peak``: the largest ``y``; ``at``: its ``x`` (the first, if repeated); ``residual``: the
    mean ``y`` over the last ``residual_fraction`` of the ``x`` range, i.e. over the samples
    with ``x >= x_max - residual_fraction (x_max - x_min)``. NaNs in ``y`` are ignored.
    """
    x, y = _column(x), _column(y)
    if x.size != y.size or x.size == 0:
        raise ValueError("x and y must be non-empty and of equal length")
    if not 0 <= residual_fraction <= 1:
        raise ValueError("residual_fraction must lie in [0, 1]")
    i = int(np.nanargmax(y))
    x_lo, x_hi = np.nanmin(x), np.nanmax(x)
    tail = x >= x_hi - residual_fraction * (x_hi - x_lo)
    return {"peak": float(y[i]), "at": float(x[i]), "residual": float(np.nanmean(y[tail]))}


def mohr_coulomb(sigma3, sigma1) -> dict[str, float]:
    """Mohr-Coulomb envelope ``tau = c + sigma tan(phi)`` from the peak Mohr circles of several
    tests (principal stresses ``sigma3 <= sigma1``, compression positive).

    Each circle has centre ``s = (s1 + s3) / 2`` and radius ``t = (s1 - s3) / 2``; a circle
    touches the envelope when ``t = c cos(phi) + s sin(phi)``, so a least-squares line
    ``t = a + b s`` gives ``phi = asin(b)`` and ``c = a / cos(phi)`` (units of the stresses),
    with ``r_squared`` of that line. ``phi_deg_cohesionless`` is the fit through the origin,
    ``sin(phi) = sum(s t) / sum(s^2)`` (``t / s`` for one circle). With one circle, or circles
    all of one centre, only ``phi_deg_cohesionless`` is defined (the rest NaN); ``r_squared``
    is NaN where all radii are equal.
    """
    s3, s1 = _column(sigma3), _column(sigma1)
    if s3.size != s1.size or s3.size == 0:
        raise ValueError("sigma3 and sigma1 must be non-empty and of equal length")
    s, t = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
    with np.errstate(invalid="ignore"):
        phi0 = float(np.degrees(np.arcsin(np.sum(s * t) / np.sum(s * s))))
    out = {"phi_deg": np.nan, "cohesion": np.nan, "r_squared": np.nan,
           "phi_deg_cohesionless": phi0}
    ds = s - s.mean()
    sxx = float(np.sum(ds * ds))
    if s.size < 2 or not sxx > 0:
        return out
    slope = float(np.sum(ds * (t - t.mean())) / sxx)
    intercept = float(t.mean() - slope * s.mean())
    with np.errstate(invalid="ignore"):
        phi = float(np.arcsin(slope))
    ss_res = float(np.sum((t - intercept - slope * s) ** 2))
    ss_tot = float(np.sum((t - t.mean()) ** 2))
    out.update(phi_deg=float(np.degrees(phi)), cohesion=intercept / float(np.cos(phi)),
               r_squared=1.0 - ss_res / ss_tot if ss_tot > 0 else np.nan)
    return out


PEAK_DROP = 0.05
"""Drop after the largest pressure, as a fraction of it, that makes it a peak."""


def bearing_capacity(settlement, pressure, width: float, limit: float = 0.1) -> dict:
    """Ultimate bearing pressure ``q_ult`` [Pa] of a footing ``width`` [m] wide from its load
    curve (``pressure`` [Pa] against ``settlement`` [m], in recorded order).

    1. ``"peak"``: if the largest pressure is followed by a drop of at least
       :data:`PEAK_DROP` (5 %) of it, ``q_ult`` is that pressure, at its settlement;
    2. otherwise ``"0.1B"`` (``f"{limit:g}B"``): the pressure where the settlement first
       reaches ``limit * width``, interpolated linearly between the samples around it;
    3. ``"end"``: the last pressure, if the curve stops before that settlement.

    Returns ``dict(q_ult, settlement, criterion)``.
    """
    s, p = _column(settlement), _column(pressure)
    if s.size != p.size or s.size == 0:
        raise ValueError("settlement and pressure must be non-empty and of equal length")
    i = int(np.nanargmax(p))
    peak = p[i]
    if i < p.size - 1 and peak > 0 and np.nanmin(p[i + 1:]) <= (1.0 - PEAK_DROP) * peak:
        return {"q_ult": float(peak), "settlement": float(s[i]), "criterion": "peak"}
    s_lim = limit * width
    reached = np.flatnonzero(s >= s_lim)
    if reached.size == 0:
        return {"q_ult": float(p[-1]), "settlement": float(s[-1]), "criterion": "end"}
    k = int(reached[0])
    if k == 0 or s[k] == s[k - 1]:
        q = p[k]
    else:
        q = p[k - 1] + (p[k] - p[k - 1]) * (s_lim - s[k - 1]) / (s[k] - s[k - 1])
    return {"q_ult": float(q), "settlement": float(s_lim), "criterion": f"{limit:g}B"}


def n_gamma(q_ult: float, unit_weight: float, width: float) -> float:
    """Bearing capacity factor ``N_gamma = 2 q_ult / (gamma B)`` [-] of a surface strip
    footing on cohesionless soil, from Terzaghi's ``q_ult = gamma B N_gamma / 2`` (``gamma``
    the unit weight [N/m^3], ``B`` the width [m], ``q_ult`` [Pa])."""
    return 2.0 * float(q_ult) / (float(unit_weight) * float(width))


def yield_point(stress, void_ratio) -> dict[str, float]:
    """Crushing onset (yield stress) from a compression curve ``e`` against ``log10(stress)``.

    The samples with positive stress, sorted by stress, are split in two at every index
    leaving at least 3 points each side; each side gets its own least-squares line in
    ``(x = log10 stress, e)`` (a discontinuous two-segment fit) and the split with the least
    total squared error wins. The yield point is where the two lines meet, clipped to the gap
    between the last point of the first segment and the first of the second; ``void_ratio``
    is the mean of the two lines there (their common value when not clipped);
    ``index_before`` and ``index_after`` are the compression indices of the two lines,
    ``-de/dlog10(stress)``. NaN with fewer than 6 usable points or parallel lines.

    The fit always finds a break, curve or not: ``crushing_yield`` says when it is a yield.
    """
    sigma, e = _column(stress), _column(void_ratio)
    if sigma.size != e.size:
        raise ValueError("stress and void_ratio must be of equal length")
    ok = (sigma > 0) & np.isfinite(sigma) & np.isfinite(e)
    order = np.argsort(sigma[ok], kind="stable")
    x, y = np.log10(sigma[ok][order]), e[ok][order]
    n = x.size
    nan = {"stress": float("nan"), "void_ratio": float("nan"), "index_before": float("nan"),
           "index_after": float("nan")}
    if n < 6:
        return nan
    x0, y0 = x.mean(), y.mean()  # centred sums keep the prefix sums well conditioned
    xc, yc = x - x0, y - y0

    def prefix(v):
        return np.concatenate(([0.0], np.cumsum(v)))

    sums = [prefix(v) for v in (np.ones(n), xc, yc, xc * xc, xc * yc, yc * yc)]
    k = np.arange(3, n - 2)  # first k points on the left, n - k on the right

    def sse(lo, hi):
        c, sx, sy, sxx, sxy, syy = (p[hi] - p[lo] for p in sums)
        vxx, vxy, vyy = sxx - sx * sx / c, sxy - sx * sy / c, syy - sy * sy / c
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(vxx > 0, vyy - vxy * vxy / vxx, vyy)

    total = sse(np.zeros_like(k), k) + sse(k, np.full_like(k, n))
    split = int(k[np.argmin(total)])
    left = np.polyfit(xc[:split], yc[:split], 1)
    right = np.polyfit(xc[split:], yc[split:], 1)
    if left[0] == right[0]:
        return nan
    xb = (right[1] - left[1]) / (left[0] - right[0])
    xb = float(np.clip(xb, xc[split - 1], xc[split]))
    eb = 0.5 * (np.polyval(left, xb) + np.polyval(right, xb))
    return {"stress": float(10.0 ** (xb + x0)), "void_ratio": float(eb + y0),
            "index_before": float(-left[0]), "index_after": float(-right[0])}


def crushing_yield(stress, void_ratio, breaks: int) -> dict:
    """The yield of a compression curve (``e`` against ``log10(stress)``) where crushing gives
    it one, else none.

    The yield stress of a crushable granular material is where its grains begin to crush and
    the curve steepens. The two-segment fit of ``yield_point`` is taken as that yield when
    (1) at least one disk broke during the loading (``breaks``: without crushing the fit's
    break is the bend of an elastic packing, or of its first seating, and means nothing) and
    (2) the curve steepens there: the compression index after it is positive and larger
    than the one before. Otherwise, and with fewer than 6 usable points, the yield is none:
    ``stress`` and ``void_ratio`` are None and ``none`` says why. The fit's compression
    indices are kept either way (NaN where there was no fit).
    """
    fit = yield_point(stress, void_ratio)
    before, after = fit["index_before"], fit["index_after"]
    why = ("no disk broke in the loading: no crushing yield" if breaks <= 0 else
           "no two-segment fit (fewer than 6 points of positive stress, or parallel "
           "segments)" if not math.isfinite(fit["stress"]) else
           f"the curve does not steepen at the fit's break (compression index {before:.3g} "
           f"before it, {after:.3g} after)" if not 0 < after > before else "")
    if why:
        return {"stress": None, "void_ratio": None, "index_before": before,
                "index_after": after, "none": why}
    return fit
