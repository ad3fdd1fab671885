"""measures.strength.crushing_yield: the two-segment fit is a yield only where crushing gives
the curve one (a disk broke, the curve steepens); else none, saying why."""

import math

import numpy as np
import pytest

from crushsim.measures.strength import crushing_yield, yield_point

X = np.linspace(4.0, 7.0, 61)  # log10 stress: 10 kPa to 10 MPa


def bilinear(cr, cc, xb=math.log10(2e6)):
    return 10.0**X, np.where(X < xb, 0.8 - cr * (X - 4), 0.8 - cr * (xb - 4) - cc * (X - xb))


def test_a_curve_that_steepens_with_breaks_has_the_fits_yield():
    stress, e = bilinear(0.01, 0.2)
    out = crushing_yield(stress, e, breaks=3)
    assert out["stress"] == pytest.approx(2e6, rel=1e-6) == yield_point(stress, e)["stress"]
    assert out["index_before"] == pytest.approx(0.01) and out["index_after"] == pytest.approx(0.2)
    assert "none" not in out


def test_no_break_no_yield_even_where_the_curve_bends():
    stress, e = bilinear(0.01, 0.2)  # the same bend, but nothing crushed
    out = crushing_yield(stress, e, breaks=0)
    assert out["stress"] is None and out["void_ratio"] is None
    assert out["none"] == "no disk broke in the loading: no crushing yield"
    assert out["index_after"] == pytest.approx(0.2)  # the fit is kept, as a fit


def test_a_curve_that_flattens_has_no_yield():
    stress, e = bilinear(0.2, 0.01)
    out = crushing_yield(stress, e, breaks=5)
    assert out["stress"] is None and "does not steepen" in out["none"]


def test_too_few_points_no_yield():
    out = crushing_yield([1e4, 1e5, 1e6, 1e7, 1e8], [0.8, 0.79, 0.7, 0.5, 0.3], breaks=2)
    assert out["stress"] is None and "fewer than 6 points" in out["none"]
