"""Tests of crushsim.measures.geometry on tiny named systems against closed-form answers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from crushsim.measures.geometry import (
    contact_counts,
    coordination_number,
    disk_area_below,
    disk_area_in_band,
    disk_area_in_rect,
    porosity,
    void_ratio,
)

HEX_POROSITY = 1.0 - np.pi / (2.0 * np.sqrt(3.0))
SQUARE_POROSITY = 1.0 - np.pi / 4.0


def hex_lattice(r, n_cols, n_rows):
    """Touching disks of radius r, rows sqrt(3) r apart, odd rows shifted by r."""
    rows, cols = np.meshgrid(np.arange(n_rows), np.arange(n_cols), indexing="ij")
    x = 2.0 * r * cols + r * (rows % 2)
    y = np.sqrt(3.0) * r * rows
    return x.ravel(), y.ravel(), np.full(x.size, r)


def square_lattice(r, n):
    rows, cols = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return 2.0 * r * cols.ravel(), 2.0 * r * rows.ravel(), np.full(n * n, r)


def region_porosity(x, y, r, x0, x1, y0, y1):
    solid = disk_area_in_rect(x, y, r, x0, x1, y0, y1).sum()
    return porosity(solid, (x1 - x0) * (y1 - y0))


def grid_area(inside, x0, x1, y0, y1, n=2001):
    """Fine midpoint-grid estimate of the area of the set {inside(X, Y)} in a box."""
    xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
    ys = y0 + (np.arange(n) + 0.5) * (y1 - y0) / n
    X, Y = np.meshgrid(xs, ys)
    return inside(X, Y).sum() * (x1 - x0) * (y1 - y0) / n**2


def chord_in_rect_quad(xc, yc, r, x0, x1, y0, y1):
    """Reference: integral over x of the chord length inside [y0, y1], split at its kinks."""

    def chord(x):
        w = np.sqrt(max(r * r - (x - xc) ** 2, 0.0))
        return max(min(yc + w, y1) - max(yc - w, y0), 0.0)

    a, b = max(x0, xc - r), min(x1, xc + r)
    if b <= a:
        return 0.0
    kinks = [xc + s * np.sqrt(r * r - (yy - yc) ** 2) for yy in (y0, y1) for s in (-1, 1) if abs(yy - yc) < r]
    edges = [a] + sorted(k for k in kinks if a < k < b) + [b]
    return sum(quad(chord, p, q, epsabs=1e-14, epsrel=1e-13)[0] for p, q in zip(edges[:-1], edges[1:]))


# -- porosity of lattices ------------------------------------------------------------------


def test_hex_packing_porosity_whole_periods():
    r = 0.5e-3
    x, y, rr = hex_lattice(r, 60, 60)
    # 20 x 10 periodic cells (2r by 2 sqrt(3) r), at an arbitrary offset well inside the lattice.
    x0, y0 = 17.3 * r, 21.7 * r
    x1, y1 = x0 + 20 * 2 * r, y0 + 10 * 2 * np.sqrt(3) * r
    assert region_porosity(x, y, rr, x0, x1, y0, y1) == pytest.approx(HEX_POROSITY, abs=1e-9)


def test_hex_packing_porosity_any_large_region():
    r = 1.0
    x, y, rr = hex_lattice(r, 120, 140)
    n = region_porosity(x, y, rr, 20.3, 200.0, 15.1, 205.7)
    assert n == pytest.approx(HEX_POROSITY, abs=1e-3)


def test_square_packing_porosity():
    r = 2.0e-3
    x, y, rr = square_lattice(r, 200)
    # Whole periods (60 x 60 cells of 2r) are exact; any region of ~180 cells is within 1e-3.
    assert region_porosity(x, y, rr, 11.1 * r, 131.1 * r, 9.4 * r, 129.4 * r) == pytest.approx(
        SQUARE_POROSITY, abs=1e-9
    )
    assert region_porosity(x, y, rr, 10.3 * r, 370.0 * r, 12.9 * r, 373.3 * r) == pytest.approx(
        SQUARE_POROSITY, abs=1e-3
    )


def test_void_ratio_matches_porosity():
    solid, region = 3.0, 5.0
    n = porosity(solid, region)
    assert n == pytest.approx(0.4)
    assert void_ratio(solid, region) == pytest.approx(n / (1 - n))
    assert np.isinf(void_ratio(0.0, 1.0))


# -- circular segments, bands and rectangles -----------------------------------------------


def test_disk_area_below_limits():
    y_c = np.array([0.0, 0.0, 0.0, 5.0])
    r = np.array([1.0, 1.0, 1.0, 0.0])
    area = disk_area_below(y_c, r, np.array([-2.0, 0.0, 2.0, 6.0]))
    np.testing.assert_allclose(area, [0.0, np.pi / 2, np.pi, 0.0], atol=1e-15)


def test_disk_area_below_random_against_quadrature_and_grid():
    rng = np.random.default_rng(7)
    y_c = rng.uniform(-1.0, 1.0, 6)
    r = rng.uniform(0.2, 1.0, 6)
    y_line = rng.uniform(-1.0, 1.0, 6)
    area = disk_area_below(y_c, r, y_line)
    for k in range(6):
        lo, hi = y_c[k] - r[k], min(y_line[k], y_c[k] + r[k])
        ref = quad(lambda s: 2 * np.sqrt(max(r[k] ** 2 - (s - y_c[k]) ** 2, 0.0)), lo, hi)[0] if hi > lo else 0.0
        assert area[k] == pytest.approx(ref, rel=1e-9, abs=1e-14)
        est = grid_area(
            lambda X, Y: (X**2 + (Y - y_c[k]) ** 2 <= r[k] ** 2) & (Y < y_line[k]),
            -r[k], r[k], y_c[k] - r[k], y_c[k] + r[k],
        )
        assert area[k] == pytest.approx(est, abs=2e-3 * np.pi * r[k] ** 2)


def test_disk_area_in_band_fully_inside():
    r = np.array([0.3, 1.2])
    np.testing.assert_allclose(disk_area_in_band(np.array([0.0, 0.5]), r, -5.0, 5.0), np.pi * r**2)


def test_disk_area_in_rect_limits():
    assert disk_area_in_rect(0.0, 0.0, 1.0, -2, 2, -2, 2) == pytest.approx(np.pi)
    assert disk_area_in_rect(0.0, 0.0, 1.0, 0, 2, 0, 2) == pytest.approx(np.pi / 4)
    assert disk_area_in_rect(0.0, 0.0, 1.0, 3, 4, -1, 1) == 0.0
    inf = np.inf
    assert disk_area_in_rect(0.0, 0.3, 1.0, -inf, inf, -inf, 0.5) == pytest.approx(disk_area_below(0.3, 1.0, 0.5))


def test_disk_area_in_rect_against_quadrature_and_grid():
    rng = np.random.default_rng(11)
    for _ in range(40):
        xc, yc = rng.uniform(-1, 1, 2)
        r = rng.uniform(0.1, 1.5)
        x0, x1 = np.sort(rng.uniform(-2, 2, 2))
        y0, y1 = np.sort(rng.uniform(-2, 2, 2))
        got = float(disk_area_in_rect(xc, yc, r, x0, x1, y0, y1))
        assert got == pytest.approx(chord_in_rect_quad(xc, yc, r, x0, x1, y0, y1), rel=1e-9, abs=1e-12 * r * r)
    xc, yc, r, x0, x1, y0, y1 = 0.2, -0.1, 0.8, -0.3, 1.5, -0.5, 0.4
    est = grid_area(
        lambda X, Y: ((X - xc) ** 2 + (Y - yc) ** 2 <= r * r) & (X > x0) & (X < x1) & (Y > y0) & (Y < y1),
        xc - r, xc + r, yc - r, yc + r,
    )
    assert float(disk_area_in_rect(xc, yc, r, x0, x1, y0, y1)) == pytest.approx(est, rel=2e-3)


@settings(max_examples=200, deadline=None)
@given(
    xc=st.floats(-2, 2), yc=st.floats(-2, 2), r=st.floats(1e-3, 2),
    xm=st.floats(-3, 3), ym=st.floats(-3, 3),
)
def test_rect_quarters_sum_to_disk(xc, yc, r, xm, ym):
    """Four rectangles meeting at (xm, ym) and covering the disk add up to pi r^2."""
    big = 10.0
    parts = [
        disk_area_in_rect(xc, yc, r, -big, xm, -big, ym),
        disk_area_in_rect(xc, yc, r, xm, big, -big, ym),
        disk_area_in_rect(xc, yc, r, -big, xm, ym, big),
        disk_area_in_rect(xc, yc, r, xm, big, ym, big),
    ]
    assert all(p >= 0 for p in parts)
    assert sum(parts) == pytest.approx(np.pi * r * r, rel=1e-12, abs=1e-15)


# -- coordination --------------------------------------------------------------------------


def test_coordination_three_disks_and_a_wall():
    # Disks 0-1 and 1-2 pressed together, 0-2 touching without force; disks 0 and 2 on a wall,
    # 2's wall contact unloaded. Counts: disk 0 -> 1 + 1 wall, disk 1 -> 2, disk 2 -> 1.
    pair_i, pair_j, fn = np.array([0, 1, 0]), np.array([1, 2, 2]), np.array([5.0, 2.0, 0.0])
    wall_i, wall_fn = np.array([0, 2]), np.array([3.0, 0.0])
    np.testing.assert_array_equal(contact_counts(3, pair_i, pair_j, wall_i, fn, wall_fn), [2, 2, 1])
    assert coordination_number(3, pair_i, pair_j, wall_i, fn, wall_fn) == pytest.approx(5 / 3)


def test_coordination_no_contacts():
    empty_i, empty_f = np.zeros(0, dtype=np.int64), np.zeros(0)
    assert coordination_number(4, empty_i, empty_i, empty_i, empty_f, empty_f) == 0.0
    assert np.isnan(coordination_number(0, empty_i, empty_i, empty_i, empty_f, empty_f))
