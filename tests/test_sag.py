"""quadsim.sag: the planned loads where the centre lies on a support diagonal."""
import math

import numpy as np
from hypothesis import given, strategies as st

from quadsim import sag
from quadsim.robot import default_robot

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
