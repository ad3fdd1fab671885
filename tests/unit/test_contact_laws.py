"""Each scalar law of crushsim.kernels.contacts against its formula, and every elastic law as
the derivative of its energy: F = dU/d(overlap) for the normal springs (compression and, for a
bond, tension), f_s = -dU/du for the shear spring, by central differences.

The compiled functions are called (numba's dispatchers); ``make coverage`` runs them
interpreted as well (the ``kernels`` marker)."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crushsim.kernels.contacts import (bond_response, break_bond, contact_response,
                                       coulomb_cap, dashpot_coefficient, normal_force, series,
                                       shear_force, spring_energy)

pytestmark = pytest.mark.kernels

KN, KS, MU, DT = 5e7, 4e7, 0.5, 1e-6
stiffness = st.floats(1e5, 1e11)
overlaps = st.floats(1e-9, 1e-3)


def test_series_springs():
    assert series(1e8, 1e8) == pytest.approx(5e7, rel=1e-15)
    assert series(1e8, 1e9) == pytest.approx(1e17 / 1.1e9, rel=1e-15)
    assert series(3.0, 0.0) == 0.0  # a spring in series with none carries nothing
    assert series(0.0, 0.0) == 0.0  # and two absent springs are not a division by zero


@given(stiffness, stiffness)
def test_series_is_symmetric_and_softer_than_either(a, b):
    k = series(a, b)
    assert k == pytest.approx(series(b, a), rel=1e-15)
    assert k <= min(a, b) * (1 + 1e-15)
    assert 1.0 / k == pytest.approx(1.0 / a + 1.0 / b, rel=1e-12)


def test_normal_force_is_linear_and_never_pulls():
    assert normal_force(KN, 2e-5) == pytest.approx(KN * 2e-5, rel=1e-15)
    assert normal_force(KN, 0.0) == 0.0
    assert normal_force(KN, -1e-5) == 0.0  # apart: no tension in a contact


def test_dashpot_coefficient():
    m_eff = 0.03
    assert dashpot_coefficient(0.2, m_eff, KN) == pytest.approx(2 * 0.2 * math.sqrt(m_eff * KN),
                                                                rel=1e-15)
    assert dashpot_coefficient(0.0, m_eff, KN) == 0.0


@pytest.mark.parametrize("trial, fn, expected", [
    (3.0, 10.0, 3.0),  # inside the cone: unchanged
    (7.0, 10.0, 5.0),  # beyond it: onto the cone, keeping the sign
    (-7.0, 10.0, -5.0),
    (5.0, 10.0, 5.0),  # on it
    (1.0, 0.0, 0.0),  # no normal force: no friction
])
def test_coulomb_cap(trial, fn, expected):
    assert coulomb_cap(trial, MU, fn) == expected


def test_a_sticking_contact_loads_its_shear_spring_without_loss():
    fs, loss = shear_force(2.0, KS, 0.01, DT, MU, 100.0)  # du = 1e-8 m: ks du = 0.4 N
    assert fs == pytest.approx(2.0 - KS * 0.01 * DT, rel=1e-15)
    assert loss == 0.0


def test_a_slipping_contact_is_capped_and_loses_the_work_not_stored():
    fs_old, vt, fn = 40.0, 0.5, 100.0  # trial 40 - 20 = 20 N: within mu fn = 50 N, sticks
    assert shear_force(fs_old, KS, vt, DT, MU, fn)[1] == 0.0
    fs_old, vt = 45.0, -0.5  # trial 45 + 20 = 65 N > 50 N: slips
    fs, loss = shear_force(fs_old, KS, vt, DT, MU, fn)
    assert fs == MU * fn
    du = vt * DT
    work_in = -0.5 * (fs_old + fs) * du  # the trapezoidal work put into the spring
    stored = (fs * fs - fs_old * fs_old) / (2 * KS)
    assert loss == pytest.approx(work_in - stored, rel=1e-12)
    assert loss > 0.0


def test_a_falling_normal_force_lowers_the_cap_and_the_excess_is_lost():
    fs, loss = shear_force(30.0, KS, 0.0, DT, MU, 20.0)  # no slip velocity, cap falls to 10 N
    assert fs == 10.0
    assert loss == pytest.approx((30.0**2 - 10.0**2) / (2 * KS), rel=1e-12)


@settings(max_examples=200)
@given(st.floats(-100.0, 100.0), st.floats(-1.0, 1.0), st.floats(0.0, 500.0))
def test_slip_never_creates_energy(fs_old, vt, fn):
    fs_old = coulomb_cap(fs_old, MU, fn)  # a state the law can be in
    fs, loss = shear_force(fs_old, KS, vt, DT, MU, fn)
    assert abs(fs) <= MU * fn * (1 + 1e-15)
    assert loss >= -1e-12 * max(1.0, spring_energy(fs_old, KS))


def test_spring_energy():
    assert spring_energy(10.0, KN) == pytest.approx(100.0 / (2 * KN), rel=1e-15)
    assert spring_energy(10.0, 0.0) == 0.0


def test_contact_response_without_and_with_its_dashpot():
    overlap, vn, vt, m_eff = 1e-5, 0.2, 0.05, 0.02
    fn_el, fn, fs, friction, viscous = contact_response(overlap, vn, vt, 0.0, KN, KS, MU, 0.0,
                                                        m_eff, DT)
    assert fn_el == fn == KN * overlap and fs == -KS * vt * DT
    assert friction == 0.0 and viscous == 0.0
    beta = 0.3
    fn_el, fn, fs, friction, viscous = contact_response(overlap, vn, vt, 0.0, KN, KS, MU, beta,
                                                        m_eff, DT)
    c = 2 * beta * math.sqrt(m_eff * KN)
    assert fn_el == KN * overlap and fn == pytest.approx(KN * overlap + c * vn, rel=1e-15)
    assert viscous == pytest.approx(c * vn * vn * DT, rel=1e-15)
    # the cap is set by the spring's force, not by the dashpot's
    fs_capped = contact_response(overlap, vn, 1e3, 0.0, KN, KS, MU, beta, m_eff, DT)[2]
    assert fs_capped == -MU * KN * overlap


def test_bond_response_pulls_in_tension_and_never_slips():
    fn_el, fs = bond_response(-2e-6, 0.1, 3.0, KN, KS, DT)
    assert fn_el == -KN * 2e-6  # tension
    assert fs == pytest.approx(3.0 - KS * 0.1 * DT, rel=1e-15)
    fn_el, fs = bond_response(1e-6, 1e3, 0.0, KN, KS, DT)  # far beyond any Coulomb cap
    assert fs == -KS * 1e3 * DT


def test_a_broken_bond_keeps_compression_and_releases_the_rest():
    fn_el, fs = -KN * 1e-6, 40.0  # in tension, with a shear force
    fn_new, fs_new, released = break_bond(fn_el, fs, KN, KS, MU)
    assert (fn_new, fs_new) == (0.0, 0.0)  # no tension, no normal force: no friction
    assert released == pytest.approx(spring_energy(fn_el, KN) + spring_energy(fs, KS), rel=1e-15)
    fn_el = KN * 1e-6  # 50 N in compression: the shear force is capped at 25 N
    fn_new, fs_new, released = break_bond(fn_el, fs, KN, KS, MU)
    assert (fn_new, fs_new) == (fn_el, MU * fn_el)
    assert released == pytest.approx(spring_energy(fs, KS) - spring_energy(MU * fn_el, KS),
                                     rel=1e-12)


def derivative(energy, x, h):
    """Central difference dU/dx, error O(h^2)."""
    return (energy(x + h) - energy(x - h)) / (2.0 * h)


@settings(max_examples=100)
@given(stiffness, stiffness, overlaps)
def test_the_normal_force_is_the_derivative_of_the_normal_spring_energy(k_a, k_b, overlap):
    k = series(k_a, k_b)
    energy = lambda d: spring_energy(normal_force(k, d), k)  # noqa: E731
    fn = contact_response(overlap, 0.0, 0.0, 0.0, k, KS, MU, 0.0, 0.0, DT)[0]
    assert fn == pytest.approx(derivative(energy, overlap, 1e-3 * overlap), rel=1e-6)


@settings(max_examples=100)
@given(stiffness, st.floats(-1e-3, 1e-3).filter(lambda d: abs(d) > 1e-9))
def test_the_bond_force_is_the_derivative_of_its_energy_in_tension_and_compression(k, overlap):
    energy = lambda d: spring_energy(bond_response(d, 0.0, 0.0, k, KS, DT)[0], k)  # noqa: E731
    fn = bond_response(overlap, 0.0, 0.0, k, KS, DT)[0]
    assert fn == pytest.approx(derivative(energy, overlap, 1e-3 * abs(overlap)), rel=1e-6)


@settings(max_examples=100)
@given(stiffness, st.floats(-1e-4, 1e-4).filter(lambda u: abs(u) > 1e-10))
def test_the_shear_force_is_minus_the_derivative_of_the_shear_spring_energy(ks, u):
    """A sticking shear spring displaced by u from rest (in one increment, vt dt = u) carries
    fs = -ks u; its energy is U(u) = fs^2 / (2 ks), and fs = -dU/du, for contacts and bonds."""
    def fs_of(u_):
        return shear_force(0.0, ks, u_ / DT, DT, 1e30, 1e30)[0]
    energy = lambda u_: spring_energy(fs_of(u_), ks)  # noqa: E731
    slope = derivative(energy, u, 1e-3 * abs(u))
    assert fs_of(u) == pytest.approx(-slope, rel=1e-6)
    assert bond_response(0.0, u / DT, 0.0, 1.0, ks, DT)[1] == pytest.approx(-slope, rel=1e-6)
