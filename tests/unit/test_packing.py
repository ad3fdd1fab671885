"""Random initial samples: non-overlapping, inside their region, reproducible, taller when full."""

import numpy as np
import pytest

from crushsim.build.packing import (PLACEMENT_FRACTION, PackingError, draw_radii,
                                    generation_height, lowest_gap, place_disks)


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


def test_jammed_placement_says_what_to_change():
    with pytest.raises(PackingError, match="lower \\[disks\\] count"):
        place_disks(np.random.default_rng(0), np.full(60, 0.003), 0.0, 0.05, 0.0, 0.05)
