"""quadsim.model.sag: the planned loads where the centre lies on a support diagonal."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from quadsim.model import kinematics, sag
from quadsim.gait.walk import GaitParams, home_stance
from quadsim.model.robot import default_robot

SQUARE_XZ_MM = np.array([[80.0, 70.0], [80.0, -70.0], [-80.0, 70.0], [-80.0, -70.0]])  # RF RB LF LB


def _feet(angle_rad, scale):
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    xz = scale * SQUARE_XZ_MM @ np.array([[c, -s], [s, c]])
    return np.stack([xz[:, 0], np.full(4, -50.0), xz[:, 1]], axis=1)


@given(st.floats(0.0, 2 * math.pi), st.floats(0.5, 1.5))
def test_a_foot_beside_the_centres_diagonal_carries_nothing(angle_rad, scale):
    """RB lifted, the centre on the RF-LB diagonal: LF's planned load is exactly 0 (in float64 it
    comes out near 1e-16 N, whose sign would add half a deadband), so LF is commanded to its target,
    as the C firmware commands it (firmware/tests/test_sag.c)."""
    robot = default_robot()
    feet = _feet(angle_rad, scale)
    stance = np.array([True, False, True, True])
    loads = sag.stance_loads_n(feet, stance, 3.0)
    assert loads[1] == 0.0 and loads[2] == 0.0
    assert abs(loads[0] + loads[3] - 3.0) < 1e-12
    q = np.full((4, 3), 0.2)
    out = sag.compensate(robot, q, feet, stance, 1.0)
    np.testing.assert_array_equal(out[2], q[2])
    assert np.all(out[0, 1:] != q[0, 1:])  # the loaded feet are compensated


def test_a_small_real_load_is_kept():
    """Only loads below LOAD_FLOOR_FRACTION of the weight are dropped: a centre 1 mm off the diagonal loads LF."""
    feet = _feet(0.0, 1.0)
    loads = sag.stance_loads_n(feet, np.array([True, False, True, True]), 3.0, com_xz_mm=(-0.7, 0.7))
    assert loads[2] > 10 * sag.LOAD_FLOOR_FRACTION * 3.0


servo_angle = st.floats(-1.2, 1.2, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(servo_angle, min_size=12, max_size=12), st.integers(0, 3), st.floats(0.1, 2.0))
def test_compliance_is_the_sag_models_give(angles, leg_i, load_n):
    """A vertical load F on one foot: the joints yield by its holding torque over the stiffness (the
    model sag.compensate commands against), and FK moves the foot by C[:, Y] * F to first order. Checked
    at F / 1000, where the second order is below 1e-3 of the move (at 0.3 N it reaches 10 % in some
    poses: C is the tangent, not the secant)."""
    robot = default_robot()
    q = np.array(angles).reshape(4, 3)
    loads = np.zeros(4)
    loads[leg_i] = load_n / 1000.0
    yield_rad = -sag.holding_torques_nm(robot, q, loads) / sag.servo_stiffness_nm_per_rad(robot)
    moved = kinematics.feet_from_servos(robot, q + yield_rad) - kinematics.feet_from_servos(robot, q)
    predicted = sag.foot_compliance_mm_per_n(robot, q)[leg_i, :, 1] * loads[leg_i]
    np.testing.assert_allclose(moved[leg_i], predicted, atol=1e-3 * np.linalg.norm(predicted) + 1e-12)
    np.testing.assert_array_equal(np.delete(moved, leg_i, axis=0), 0.0)


@settings(max_examples=100, deadline=None)
@given(st.lists(servo_angle, min_size=12, max_size=12))
def test_compliance_is_symmetric_positive_semidefinite(angles):
    c = sag.foot_compliance_mm_per_n(default_robot(), np.array(angles).reshape(4, 3))
    np.testing.assert_allclose(c, np.swapaxes(c, -1, -2), atol=1e-12)
    assert np.all(np.linalg.eigvalsh(c) > -1e-9)


def test_a_wide_stance_gives_sideways_under_load_and_a_narrow_one_does_not():
    """The registered stance (feet 85 mm out and forward, 48 mm below the body origin) moves a loaded
    foot 1.9 mm sideways per N; feet 65 mm out and forward, 45 mm below, about 37 mm from the coxa
    axis, give almost straight down (the femur's and the tibia's sideways give cancel)."""
    robot = default_robot()

    def coupling(half_mm, height_mm):
        feet = home_stance(GaitParams(leg_x_pos_mm=half_mm, leg_z_retracted_mm=half_mm - 25.0, leg_stretch_half_mm=25.0,
                                      belly_y_mm=height_mm))
        return sag.horizontal_sag_mm_per_n(robot, kinematics.servos_from_feet(robot, feet))

    wide = coupling(85.0, 48.0)
    np.testing.assert_allclose(wide, wide[0], rtol=1e-9)  # the legs mirror each other
    assert 1.8 < wide[0] < 2.0
    assert np.all(coupling(65.0, 45.0) < 0.05)
