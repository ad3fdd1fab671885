"""Random initial samples: non-overlapping, inside their region, reproducible, taller when full."""

import numpy as np
import pytest

from crushsim.assembly.packing import (PLACEMENT_FRACTION, PackingError, draw_radii,
                                    generation_height, lowest_gap, place_disks)
from crushsim.kernels.placement import place_sequentially


def test_placement_is_non_overlapping_inside_and_reproducible():
    radii = draw_radii(np.random.default_rng(4), 200, 0.003, 0.2)
    x, y, r = place_disks(np.random.default_rng(5), radii, 0.0, 0.1, 0.0, 0.15)
    assert lowest_gap(x, y, r) >= 0.0
    assert np.all((x - r >= 0) & (x + r <= 0.1) & (y - r >= 0) & (y + r <= 0.15))
    again = place_disks(np.random.default_rng(5), radii, 0.0, 0.1, 0.0, 0.15)
    np.testing.assert_array_equal(x, again[0])


def test_a_full_box_gets_a_taller_generation_region():
    radii = np.full(120, 0.003)  # the oedometer: 68 % of its 5 cm x 10 cm box
    h = generation_height(radii, 0.05, 0.10)
    assert h > 0.10
    assert np.pi * (radii**2).sum() / (0.05 * h) == pytest.approx(PLACEMENT_FRACTION)
    assert generation_height(radii[:10], 0.05, 0.10) == 0.10


@pytest.mark.kernels
def test_jammed_placement_says_what_to_change():
    with pytest.raises(PackingError, match="lower \\[disks\\] count"):
        place_disks(np.random.default_rng(0), np.full(60, 0.003), 0.0, 0.05, 0.0, 0.05)


@pytest.mark.kernels
def test_the_compiled_placement_draws_what_the_interpreted_one_draws():
    """The kernel takes NumPy's Generator: compiled or not, the same draws in the same order,
    so a seed gives the same sample either way (and the generator ends in the same state).
    With the JIT off (make coverage) both calls are interpreted."""
    radii = np.sort(draw_radii(np.random.default_rng(1), 150, 0.003, 0.5))[::-1]
    a, b = np.random.default_rng(9), np.random.default_rng(9)
    compiled = place_sequentially(a, radii, 0.01, 0.09, 0.02, 0.2, 2000)
    interpreted = getattr(place_sequentially, "py_func", place_sequentially)(
        b, radii, 0.01, 0.09, 0.02, 0.2, 2000)
    assert compiled[2] == interpreted[2] == len(radii)
    np.testing.assert_array_equal(compiled[0], interpreted[0])
    np.testing.assert_array_equal(compiled[1], interpreted[1])
    assert a.uniform() == b.uniform()


@pytest.mark.kernels
def test_placement_in_an_offset_region_of_mixed_sizes_is_inside_and_apart():
    radii = draw_radii(np.random.default_rng(2), 300, 0.002, 0.6)  # sizes 1:4
    x, y, r = place_disks(np.random.default_rng(3), radii, -0.05, 0.07, 0.3, 0.5)
    assert list(r) == sorted(radii, reverse=True)
    assert lowest_gap(x, y, r) >= 0.0
    assert np.all((x - r >= -0.05) & (x + r <= 0.07) & (y - r >= 0.3) & (y + r <= 0.5))


@pytest.mark.kernels
def test_a_disk_larger_than_the_region_says_what_to_change():
    with pytest.raises(PackingError, match="does not fit in the region"):
        place_disks(np.random.default_rng(0), np.array([0.003, 0.03]), 0.0, 0.05, 0.0, 0.05)
