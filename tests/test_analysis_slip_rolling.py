"""A rolling round tip moves its contact point without sliding: the slip odometer must not count it."""
import math

import numpy as np
from scipy.spatial.transform import Rotation

from analysis.slip import rolling_corrected_xy_mm, slip_increments_mm

R_MM = 4.0


def _rolling(n=50, total_deg=20.0, axis="x"):
    ang = np.radians(np.linspace(0.0, total_deg, n))
    quat = np.zeros((n, 4, 4))
    quat[..., 3] = 1.0
    quat[:, 0] = Rotation.from_euler(axis, ang[:, None]).as_quat()
    xy = np.zeros((n, 4, 2))
    # rolling about +x by phi moves the contact point by (phi x r z) = (0, -r phi)
    if axis == "x":
        xy[:, 0, 1] = -R_MM * ang
    else:
        xy[:, 0, 0] = R_MM * ang
    return xy, quat, np.ones((n, 4), dtype=bool)


def test_pure_rolling_reads_zero_slip():
    for axis in ("x", "y"):
        xy, quat, c = _rolling(axis=axis)
        moved = float(np.hypot(*xy[-1, 0]))
        assert moved > 1.3  # 20 deg of rolling moves the contact point 1.4 mm
        corrected = rolling_corrected_xy_mm(xy, quat, c, R_MM)
        np.testing.assert_allclose(corrected[:, 0], 0.0, atol=1e-9)
        assert slip_increments_mm(corrected, c).sum() == 0.0


def test_sliding_without_rolling_still_counts():
    xy, quat, c = _rolling()
    quat[:] = [0.0, 0.0, 0.0, 1.0]
    corrected = rolling_corrected_xy_mm(xy, quat, c, R_MM)
    total = slip_increments_mm(corrected, c).sum()
    assert abs(total - R_MM * math.radians(20.0)) < 0.06


def test_rolling_the_wrong_way_is_twice_the_slip():
    xy, quat, c = _rolling()
    corrected = rolling_corrected_xy_mm(-xy, quat, c, R_MM)
    assert abs(slip_increments_mm(corrected, c).sum() - 2 * R_MM * math.radians(20.0)) < 0.1


def test_spinning_about_the_vertical_is_not_rolling():
    xy, quat, c = _rolling(axis="x")
    quat[:, 0] = Rotation.from_euler("z", np.radians(np.linspace(0, 30, len(quat)))[:, None]).as_quat()
    xy[:] = 0.0
    corrected = rolling_corrected_xy_mm(xy, quat, c, R_MM)
    np.testing.assert_allclose(corrected, 0.0, atol=1e-9)
