"""Strength measures (crushsim.measures.strength) on synthetic curves with known answers."""

import math

import numpy as np
import pytest

from crushsim.measures.strength import (
    bearing_capacity,
    mohr_coulomb,
    n_gamma,
    peak_and_residual,
    yield_point,
)

KPA = 1e3


def test_peak_and_residual():
    x = np.linspace(2.0, 7.0, 101)  # the range is 5 long and does not start at 0
    # rises to 2 at x = 3.5, falls to 1 at x = 5, flat at 1 after
    y = np.interp(x, [2.0, 3.5, 5.0, 7.0], [0.0, 2.0, 1.0, 1.0])
    y[96:] += np.array([0.1, -0.1, 0.2, -0.2, 0.0])  # mean-zero noise at the end
    out = peak_and_residual(x, y)
    assert out["peak"] == pytest.approx(2.0) and out["at"] == pytest.approx(3.5)
    assert out["residual"] == pytest.approx(1.0)
    # the window is the last fraction of the x range: from x = 4.5 it takes in the fall
    tail = x >= 4.5
    assert peak_and_residual(x, y, 0.5)["residual"] == pytest.approx(y[tail].mean())
    assert peak_and_residual(x, y, 0.5)["residual"] > 1.03


def circles(phi_deg, c, sigma3):
    """Principal stresses on the envelope: s1 = s3 tan^2(45 + phi/2) + 2 c tan(45 + phi/2)."""
    k = math.tan(math.radians(45 + phi_deg / 2))
    sigma3 = np.asarray(sigma3, dtype=float)
    return sigma3, sigma3 * k * k + 2 * c * k


@pytest.mark.parametrize("c", [0.0, 10 * KPA])
def test_mohr_coulomb_recovers_friction_and_cohesion(c):
    s3, s1 = circles(30.0, c, [50 * KPA, 100 * KPA, 200 * KPA, 400 * KPA])
    out = mohr_coulomb(s3, s1)
    assert out["phi_deg"] == pytest.approx(30.0, abs=0.1)
    assert out["cohesion"] == pytest.approx(c, abs=1.0)
    assert out["r_squared"] == pytest.approx(1.0)
    if c == 0:
        assert out["phi_deg_cohesionless"] == pytest.approx(30.0, abs=0.1)
    else:  # forcing the envelope through the origin takes the cohesion into the angle
        assert out["phi_deg_cohesionless"] > 31.0


def test_mohr_coulomb_with_one_circle():
    s3, s1 = circles(30.0, 0.0, [100 * KPA])  # s1 = 3 s3: sin(phi) = t / s = 1/2
    out = mohr_coulomb(s3, s1)
    assert out["phi_deg_cohesionless"] == pytest.approx(30.0)
    assert all(math.isnan(out[k]) for k in ("phi_deg", "cohesion", "r_squared"))


B = 0.1  # footing width, m
GAMMA = 16 * KPA  # unit weight, N/m^3


def test_bearing_capacity_of_a_curve_with_a_peak_and_n_gamma():
    s = np.linspace(0.0, 0.05, 501)
    p = np.interp(s, [0.0, 0.02, 0.05], [0.0, 300 * KPA, 200 * KPA])
    out = bearing_capacity(s, p, B)
    assert out == {"q_ult": pytest.approx(300 * KPA), "settlement": pytest.approx(0.02),
                   "criterion": "peak"}
    # N_gamma = 2 q / (gamma B) = 2 * 300e3 / (16e3 * 0.1) = 375
    assert n_gamma(out["q_ult"], GAMMA, B) == pytest.approx(375.0)


def test_bearing_capacity_of_a_monotonic_curve_at_a_tenth_of_the_width():
    s = 0.0003 * np.arange(60)  # 0.01 = 0.1 B is not a sample
    p = 1e6 * np.sqrt(s)
    out = bearing_capacity(s, p, B)
    assert out["criterion"] == "0.1B" and out["settlement"] == pytest.approx(0.01)
    lo, hi = 1e6 * math.sqrt(0.0099), 1e6 * math.sqrt(0.0102)  # the samples around 0.01
    assert out["q_ult"] == pytest.approx(lo + (hi - lo) * (0.0001 / 0.0003))
    # a dip of less than 5 % is not a peak
    bumpy = p.copy()
    bumpy[40:] = np.minimum(bumpy[40:], 0.97 * p[39])
    bumpy[39] = p[39]
    assert bearing_capacity(s, bumpy, B)["criterion"] == "0.1B"
    # ... a dip of 5 % or more is
    bumpy[45:] = 0.9 * p[39]
    assert bearing_capacity(s, bumpy, B)["criterion"] == "peak"
    # a curve that stops short of 0.1 B gives its last pressure
    out = bearing_capacity(s[:20], p[:20], B)
    assert out == {"q_ult": p[19], "settlement": s[19], "criterion": "end"}
    assert bearing_capacity(s, p, B, limit=0.05)["criterion"] == "0.05B"


def bilinear(x, xb, e0=0.8, cr=0.01, cc=0.2):
    """e against x = log10(stress): slope -cr below the break xb and -cc above it."""
    return np.where(x < xb, e0 - cr * (x - 4.0), e0 - cr * (xb - 4.0) - cc * (x - xb))


@pytest.mark.parametrize("noise", [0.0, 5e-4])
def test_yield_point_recovers_the_break_of_a_bilinear_curve(noise):
    x = np.linspace(4.0, 7.0, 61)  # 10 kPa to 10 MPa, 0.05 apart in log10
    xb = math.log10(2.0e6)  # 6.301, between samples
    e = bilinear(x, xb) + noise * np.random.default_rng(3).standard_normal(x.size)
    stress = np.concatenate(([0.0], 10.0**x))  # a zero stress is left out
    out = yield_point(stress, np.concatenate(([0.9], e)))
    assert abs(math.log10(out["stress"]) - xb) <= 0.05
    assert out["void_ratio"] == pytest.approx(bilinear(np.array(xb), xb), abs=0.01)
    if noise == 0:
        assert out["stress"] == pytest.approx(2.0e6, rel=1e-6)
    # the order of the samples does not matter
    order = np.random.default_rng(4).permutation(x.size)
    assert yield_point(10.0**x[order], e[order]) == pytest.approx(
        yield_point(10.0**x, e))


def test_yield_point_needs_six_points():
    out = yield_point([1e4, 1e5, 1e6, 1e7, 1e8], [0.8, 0.79, 0.7, 0.5, 0.3])
    assert math.isnan(out["stress"]) and math.isnan(out["void_ratio"])
