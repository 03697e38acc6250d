"""Support polygons: hulls of 0..4 feet, degenerate cases, and the log helpers."""
import numpy as np
import pytest

from analysis.support import (ground_xy_mm, measured_support, pad_polygons, planned_support, polygon_kind,
                              support_polygon, unpad)
from analysis.testing import SyntheticEpisode


def _signed_area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_ground_xy_is_mm_of_world_xy():
    assert np.allclose(ground_xy_mm([[0.1, -0.02, 0.3]]), [[100.0, -20.0]])


def test_empty_and_single_point():
    assert support_polygon(np.zeros((0, 2))).shape == (0, 2)
    assert np.allclose(support_polygon([[3.0, 4.0]]), [[3.0, 4.0]])


def test_coincident_points_collapse_to_one():
    p = support_polygon([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0 + 1e-5]])
    assert p.shape == (1, 2)
    assert np.allclose(p, [[1.0, 1.0]], atol=1e-4)


def test_two_points_are_a_segment():
    p = support_polygon([[0.0, 0.0], [10.0, 0.0]])
    assert p.shape == (2, 2)
    assert {tuple(x) for x in p} == {(0.0, 0.0), (10.0, 0.0)}


@pytest.mark.parametrize("pts", [
    [[0, 0], [5, 5], [10, 10]],
    [[10, 10], [0, 0], [5, 5], [2, 2]],
    [[0, 0], [5, 1e-5], [10, 0]],  # thinner than the tolerance
])
def test_collinear_points_are_the_segment_between_the_extremes(pts):
    p = support_polygon(np.asarray(pts, dtype=float))
    assert p.shape == (2, 2)
    ends = sorted(tuple(np.round(x, 3)) for x in p)
    assert ends[0] == (0.0, 0.0) and ends[1][0] == 10.0


def test_triangle_is_counter_clockwise_whatever_the_input_order():
    tri = np.array([[0.0, 0.0], [0.0, 4.0], [3.0, 0.0]])  # clockwise input
    p = support_polygon(tri)
    assert p.shape == (3, 2)
    assert _signed_area(p) == pytest.approx(6.0)


def test_interior_foot_is_not_a_vertex():
    p = support_polygon([[0, 0], [10, 0], [0, 10], [2, 2]])
    assert p.shape == (3, 2)
    assert (2.0, 2.0) not in {tuple(x) for x in p}


def test_square_has_four_vertices():
    p = support_polygon([[60, -60], [-60, -60], [60, 60], [-60, 60]])
    assert p.shape == (4, 2)
    assert _signed_area(p) == pytest.approx(120.0 * 120.0)


def test_pad_repeats_first_vertex_and_unpad_inverts():
    polys = [np.zeros((0, 2)), np.array([[1.0, 2.0]]), np.array([[0.0, 0], [1, 0], [0, 1]])]
    v, c = pad_polygons(polys)
    assert v.shape == (3, 4, 2) and list(c) == [0, 1, 3]
    assert np.all(np.isnan(v[0]))
    assert np.allclose(v[2, 3], v[2, 0])
    assert np.allclose(unpad(v[2], c[2]), polys[2])


def test_polygon_kind_words():
    assert [polygon_kind(n) for n in range(5)] == ["nothing", "point", "segment", "triangle", "quadrilateral"]


def test_measured_and_planned_support_of_a_synthetic_lift():
    ep = SyntheticEpisode()
    ep.stand(2)
    ep.leg_step("RF", 4, to_xy_mm=(70.0, -50.0))
    log = ep.build()
    v, c = measured_support(log)
    pv, pc = planned_support(log)
    assert list(c) == [4, 4, 3, 3, 3, 4]  # RF in the air for 3 of its 4 ticks
    assert list(pc) == [4, 4, 3, 3, 3, 3]  # planned: RF is the moving leg for the whole step
    tri = {tuple(x) for x in unpad(v[3], c[3])}
    assert tri == {(-60.0, -60.0), (60.0, 60.0), (-60.0, 60.0)}


def test_a_foot_hovering_within_the_contact_gap_still_supports():
    from analysis.support import support_feet

    ep = SyntheticEpisode()
    ep.stand(4)
    log = ep.build()
    log.arrays["foot_contact"][2:, 3] = False           # LB loses contact ...
    log.arrays["foot_pos_m"][2, 3, 2] += 0.1e-3         # ... hovering 0.1 mm above the floor,
    log.arrays["foot_pos_m"][3, 3, 2] += 1.0e-3         # then 1 mm
    assert support_feet(log, 0.0)[:, 3].tolist() == [True, True, False, False]
    assert support_feet(log, 0.2)[:, 3].tolist() == [True, True, True, False]
    _, c = measured_support(log, 0.2)
    assert list(c) == [4, 4, 4, 3]


def test_a_foot_the_physics_reports_just_above_a_bump_still_supports():
    """On a bumpy floor the foot's height says nothing; pybullet's reported gap under it does."""
    import numpy as np

    from analysis.support import support_feet

    ep = SyntheticEpisode()
    ep.stand(4)
    log = ep.build()
    log.arrays["foot_contact"][2:, 3] = False
    log.arrays["foot_pos_m"][2:, 3, 2] += 2.0e-3        # LB stands 2 mm higher, over a bump ...
    gap = np.full((4, 4), -1e-5)
    gap[2:, 3] = [0.08e-3, 1e-3]                       # ... 0.08 mm above it, then out of pybullet's range
    log.arrays["foot_floor_gap_m"] = gap
    assert support_feet(log, 0.2)[:, 3].tolist() == [True, True, True, False]
    assert support_feet(log, 0.05)[:, 3].tolist() == [True, True, False, False]
    del log.arrays["foot_floor_gap_m"]                 # older logs: the flat-floor rule alone
    assert support_feet(log, 0.2)[:, 3].tolist() == [True, True, False, False]
