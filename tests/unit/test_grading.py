"""Grading measures (crushsim.measures.grading) on constructed disk sets with known answers."""

import math

import numpy as np
import pytest

from crushsim.measures.grading import (
    FractalFit,
    b10,
    einav_breakage,
    fractal_fit,
    hardin_breakage,
    mass_exponent,
    percentile_diameter,
    size_distribution,
)

MM = 1e-3


def power_law(D, n, r_max=1.0 * MM):
    """r_k = r_max k^(-1/D): exactly k disks have R >= r_k, so N(R >= r) = r_max^D r^-D."""
    return r_max * np.arange(1, n + 1) ** (-1.0 / D)


# -- the fractal count law -------------------------------------------------------------------


@pytest.mark.parametrize("D", [1.2, 1.5, 1.8, 2.4])
def test_fractal_fit_recovers_the_dimension_of_an_exact_power_law(D):
    r = np.random.default_rng(1).permutation(power_law(D, 300))
    fit = fractal_fit(r)
    assert isinstance(fit, FractalFit)
    assert fit.D == pytest.approx(D, abs=0.02)
    assert fit.r_squared > 0.99
    assert fit.K == pytest.approx((1.0 * MM) ** D, rel=1e-3)
    assert fit.n_disks == 300
    assert (fit.r_min, fit.r_max) == pytest.approx((r.min(), r.max()))
    # the unit of length does not matter
    assert fractal_fit(r * 1e-3).D == pytest.approx(fit.D, abs=1e-9)


def test_fractal_fit_window_ignores_sizes_outside_it():
    law = power_law(1.5, 200)
    # piles of a few small sizes bend the whole-range fit
    fines = np.repeat(law.min() * np.array([0.3, 0.5, 0.7, 0.9]), 300)
    r = np.concatenate([law, fines])
    assert abs(fractal_fit(r).D - 1.5) > 0.02
    fit = fractal_fit(r, r_min=law.min())
    assert fit.D == pytest.approx(1.5, abs=1e-6)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-9)
    assert fit.n_disks == 200 and fit.r_min == pytest.approx(law.min())
    # the counts include every larger disk, also those above r_max
    top = fractal_fit(r, r_min=law.min(), r_max=law[20])
    assert top.D == pytest.approx(1.5, abs=1e-6) and top.n_disks == 180
    assert top.r_max == pytest.approx(law[20])


def test_fractal_fit_with_fewer_than_three_sizes_is_nan():
    for r in ([1e-3, 1e-3, 2e-3], [1e-3] * 5):
        fit = fractal_fit(r)
        assert math.isnan(fit.D) and math.isnan(fit.K) and math.isnan(fit.r_squared)
        assert fit.n_disks == len(r)
    assert math.isnan(fractal_fit(power_law(1.5, 50), r_min=0.9 * MM).D)


@pytest.mark.parametrize("D", [1.0, 1.2])
def test_mass_exponent_matches_the_mass_grading_of_the_count_law(D):
    assert mass_exponent(D) == pytest.approx(2.0 - D)
    # M(R < r) of the exact power law, by area, goes as r^(2 - D) well inside its range
    r = np.sort(power_law(D, 200_000))
    mass = np.concatenate(([0.0], np.cumsum(r * r)))
    at = (1.0 * MM) * np.array([100.0, 1000.0]) ** (-1.0 / D)  # 100 and 1000 disks larger
    finer = mass[np.searchsorted(r, at)]  # mass of R < at
    slope = np.diff(np.log(finer)) / np.diff(np.log(at))
    assert slope[0] == pytest.approx(mass_exponent(D), abs=0.02)


# -- grading curves --------------------------------------------------------------------------

HAND = np.array([1.0, 2.0, 2.0, 3.0, 3.0]) * MM  # d = 2, 4, 4, 6, 6 mm; r^2 = 1, 4, 4, 9, 9


def test_size_distribution_by_count_and_by_mass():
    d, finer = size_distribution(np.random.default_rng(0).permutation(HAND))
    np.testing.assert_allclose(d, [2 * MM, 4 * MM, 6 * MM])
    np.testing.assert_allclose(finer, [20.0, 60.0, 100.0])
    d, finer = size_distribution(HAND, by="mass")
    np.testing.assert_allclose(finer, [100 / 27, 900 / 27, 100.0])  # 1, 9, 27 of 27
    with pytest.raises(ValueError):
        size_distribution(HAND, by="volume")
    with pytest.raises(ValueError):
        size_distribution([1e-3, 0.0])


def test_percentile_diameters():
    # by mass, 10 % lies between (2 mm, 100/27 %) and (4 mm, 900/27 %):
    # d10 = 2 + 2 (10 - 100/27) / (800/27) = 2 + 2 * 170/800 = 2.425 mm
    assert percentile_diameter(HAND, 10) == pytest.approx(2.425 * MM)
    # by count 10 % < 20 %: nothing is finer than the smallest size
    assert percentile_diameter(HAND, 10, by="count") == pytest.approx(2.0 * MM)
    assert percentile_diameter(HAND, 50, by="count") == pytest.approx(3.5 * MM)
    assert percentile_diameter(HAND, 100) == pytest.approx(6.0 * MM)
    np.testing.assert_allclose(percentile_diameter(HAND, [10, 100]), [2.425 * MM, 6.0 * MM])


# -- breakage indices ------------------------------------------------------------------------

UNIFORM = np.full(2, 1.0 * MM)  # all d = 2 mm
# half the mass at d = 2 mm (one disk, r^2 = 1) and half at d = 1 mm (four disks, r^2 = 1/4)
HALVED = np.array([1.0, 0.5, 0.5, 0.5, 0.5]) * MM


def test_hardin_breakage_of_hand_computed_gradings():
    # F0 = 0 below 2 mm and 1 from 2 mm; F1 = 0 below 1 mm, 1/2 on [1, 2) mm, 1 from 2 mm.
    # cutoff 0.5 mm: Bp = integral of 1 over log10 d from 0.5 to 2 = log10 4 = 2 log10 2,
    # Bt = 1/2 (log10 2 - log10 1) = log10(2) / 2, so Br = 1/4.
    assert hardin_breakage(UNIFORM, HALVED, cutoff=0.5 * MM) == pytest.approx(0.25)
    # cutoff 1 mm: Bp = log10 2, Bt the same, Br = 1/2
    assert hardin_breakage(UNIFORM, HALVED, cutoff=1.0 * MM) == pytest.approx(0.5)
    # fines below the cutoff count as fully broken: half the mass at 0.5 mm, cutoff 1 mm,
    # F1 = 1/2 on [1, 2) mm: Br = 1/2 again
    finer = np.array([1.0] + [0.25] * 16) * MM
    assert hardin_breakage(UNIFORM, finer, cutoff=1.0 * MM) == pytest.approx(0.5)
    # a graded start: F0 = 1/2 on [1, 2) mm, everything ground to below the cutoff: Br = 1
    assert hardin_breakage(HALVED, [0.1 * MM], cutoff=0.5 * MM) == pytest.approx(1.0)


def test_hardin_breakage_of_unchanged_gradings_is_zero():
    assert hardin_breakage(UNIFORM, UNIFORM) == 0.0
    assert hardin_breakage(HAND, np.random.default_rng(2).permutation(HAND)) == 0.0
    assert math.isnan(hardin_breakage(UNIFORM, UNIFORM, cutoff=3 * MM))


def test_b10():
    # d10(UNIFORM) = 2 mm; d10(HALVED) = 1 mm (10 % < the 50 % at the smallest size)
    assert b10(UNIFORM, HALVED) == pytest.approx(0.5)
    assert b10(HAND, HAND) == 0.0
    assert b10(HAND, HALVED) == pytest.approx(1 - 1.0 / 2.425)


def ultimate_disks(d_max, d_min, D=1.5, classes=150, scale=1e4):
    """Disks whose mass grading follows (d / d_max)^(2 - D): the mass Fu(d_min) at d_min, and
    each of `classes` equal steps of d carrying its increment of Fu at its midpoint (the
    midpoints make the step function's error second order in the step)."""
    fu = lambda d: (d / d_max) ** (2 - D)  # noqa: E731
    edges = np.linspace(d_min, d_max, classes + 1)
    sizes = np.concatenate(([d_min], 0.5 * (edges[:-1] + edges[1:])))
    mass = np.concatenate(([fu(d_min)], np.diff(fu(edges))))
    counts = np.rint(scale * mass / (sizes / d_max) ** 2).astype(int)
    return np.repeat(0.5 * sizes, counts)


def test_einav_breakage_reaches_one_on_the_ultimate_grading():
    r0 = np.full(10, 1.0 * MM)
    r1 = ultimate_disks(2.0 * MM, 0.5 * MM)
    assert einav_breakage(r0, r1) == pytest.approx(1.0, abs=2e-3)
    # another ultimate dimension is another target: the same r1 is then not at B = 1
    assert abs(einav_breakage(r0, r1, D_ultimate=1.8) - 1.0) > 0.05
    r1 = ultimate_disks(2.0 * MM, 0.5 * MM, D=1.8)
    assert einav_breakage(r0, r1, D_ultimate=1.8) == pytest.approx(1.0, abs=2e-3)


def test_einav_breakage_by_hand_and_unchanged():
    # UNIFORM -> HALVED, d from 1 to 2 mm (linear): Bt = 1/2 * 1 mm; Fu = (d / 2 mm)^(1/2),
    # integral Fu dd = 2/1.5 (1 - (1/2)^1.5) mm, F0 = 0 below 2 mm
    expected = 0.5 / (2 / 1.5 * (1 - 0.5**1.5))
    assert einav_breakage(UNIFORM, HALVED) == pytest.approx(expected)
    assert einav_breakage(HAND, HAND) == 0.0
    assert einav_breakage(UNIFORM, UNIFORM) == 0.0  # d_m = d_M: no potential, no change
    with pytest.raises(ValueError):
        einav_breakage(UNIFORM, HALVED, d_min=1.5 * MM)


def test_the_grading_figure_draws_the_percent_finer_as_measured():
    """90 disks of r = 3 mm and 10 of 1.5 mm: 2.70 % of the mass is finer than 3 mm."""
    from crushsim.measures import grading
    from crushsim.output.figures_run import grading_figure

    r = np.array([3e-3] * 90 + [1.5e-3] * 10)
    state = {"label": "end", "r": r, "fit": grading.fractal_fit(r),
             "by_mass": grading.size_distribution(r, by="mass")}
    fig = grading_figure([state])
    finer = fig.axes[0].get_lines()[0].get_ydata()
    assert finer[0] == 0.0 and finer[-1] == 100.0
    assert finer[1] == pytest.approx(100.0 * 10 * 1.5**2 / (90 * 3**2 + 10 * 1.5**2))


def test_the_ring_shears_fractal_dimension_is_kept_until_the_radii_change(monkeypatch):
    """``ring_shear.fractal_dimension`` fits once for the same radii and again when they change."""
    from types import SimpleNamespace

    from crushsim.measures import grading
    from crushsim.protocols import ring_shear

    rng = np.random.default_rng(3)
    radius = np.concatenate([rng.choice([0.003, 0.0015, 0.001, 0.0005], 400), np.zeros(100)])
    sim = SimpleNamespace(disks=SimpleNamespace(n=400, radius=radius), derived={})
    fits = []
    real = grading.fractal_fit
    monkeypatch.setattr(ring_shear.grading, "fractal_fit", lambda r: fits.append(1) or real(r))
    first = ring_shear.fractal_dimension(sim)
    assert first == real(radius[:400]).D
    assert ring_shear.fractal_dimension(sim) == first and len(fits) == 1  # the next row
    sim.disks.radius[400:408] = 0.00025  # a break: eight fragments more
    sim.disks.n = 408
    assert ring_shear.fractal_dimension(sim) == real(radius[:408]).D != first
    assert len(fits) == 2
