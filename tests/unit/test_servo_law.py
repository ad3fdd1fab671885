"""The servo law of kernels.motion.servo on prepared arrays: v = G (F_target - F) along the
servo axis with G = gain / (k dt), capped; closing in at the cap without contact; the velocity
across the axis left as prescribed; a body without a servo untouched."""

import numpy as np
import pytest

from crushsim.kernels.motion import body_forces, servo

pytestmark = pytest.mark.kernels

DT, GAIN = 1e-6, 0.8


def bodies(push_on_servo):
    """Two bodies: 0 without a servo, 1 (two segments) pressed by the disks with (fx, fy) in
    all, its servo axis pointing down into the sample."""
    wbody = np.array([0, 1, 1])
    wforce = np.array([[5.0, 7.0], [0.5 * push_on_servo[0], 0.5 * push_on_servo[1]],
                       [0.5 * push_on_servo[0], 0.5 * push_on_servo[1]]])
    axis = np.array([[0.0, 0.0], [0.0, -1.0]])
    bvel = np.array([[0.1, 0.2], [0.03, -0.5]])
    return wbody, wforce, axis, bvel


def test_body_forces_sum_the_segments_of_each_body():
    wbody, wforce, _, _ = bodies((1.0, 300.0))
    fx, fy = body_forces(3, wbody, wforce, 2)
    np.testing.assert_allclose(fx, [5.0, 1.0])
    np.testing.assert_allclose(fy, [7.0, 300.0])


@pytest.mark.parametrize("measured, k, expected", [
    (300.0, 1e11, GAIN * (1000.0 - 300.0) / (1e11 * DT)),  # too little force: in, 5.6 mm/s
    (1500.0, 1e11, GAIN * (1000.0 - 1500.0) / (1e11 * DT)),  # too much: backs off
    (300.0, 1e6, 0.02),  # the law asks for 560 m/s: capped
    (1500.0, 1e6, -0.02),
    (0.0, 0.0, 0.02),  # no contact: closes in at the cap
])
def test_servo_speed_along_its_axis(measured, k, expected):
    wbody, wforce, axis, bvel = bodies((0.0, measured))  # the disks push the body up (+y)
    servo(3, wbody, wforce, np.array([0.0, k]), bvel, axis, np.array([0.0, 1000.0]),
          np.array([0.0, 0.02]), GAIN, DT)
    assert bvel[1, 1] == pytest.approx(-expected, rel=1e-12)  # along the axis (0, -1)
    assert bvel[1, 0] == 0.03  # across the axis: as prescribed
    np.testing.assert_array_equal(bvel[0], [0.1, 0.2])  # no servo: untouched
