"""Static stability margin and NESM on hand-checked geometry, plus properties over random input."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.stability import margin_of_point_mm, nesm_mm, static_margin_mm
from analysis.support import pad_polygons, support_polygon

TRI_345 = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])  # inradius (3 + 4 - 5) / 2 = 1, incentre (1, 1)


def test_incentre_margin_is_the_inradius():
    assert margin_of_point_mm([1.0, 1.0], TRI_345) == pytest.approx(1.0)


def test_equilateral_incentre():
    a = 90.0
    tri = np.array([[0.0, 0.0], [a, 0.0], [a / 2, a * math.sqrt(3) / 2]])
    assert margin_of_point_mm(tri.mean(axis=0), tri) == pytest.approx(a / (2 * math.sqrt(3)))


@pytest.mark.parametrize("p", [[1.5, 0.0], [0.0, 2.0], [1.5, 2.0], [0.0, 0.0], [3.0, 0.0]])
def test_on_an_edge_or_vertex_the_margin_is_zero(p):
    assert margin_of_point_mm(p, TRI_345) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("p, expected", [
    ([1.0, -2.0], -2.0),          # below the x edge
    ([-3.0, -4.0], -5.0),         # beyond the (0, 0) vertex
    ([5.5, 5.0], -5.0),           # 5 mm beyond the hypotenuse's midpoint along its normal (0.8, 0.6)
])
def test_outside_the_margin_is_minus_the_distance(p, expected):
    assert margin_of_point_mm(p, TRI_345) == pytest.approx(expected)


def test_square_stance_lift_puts_the_centre_on_the_diagonal():
    square = {"RF": (60, -60), "RB": (-60, -60), "LF": (60, 60), "LB": (-60, 60)}
    for lifted in square:
        tri = support_polygon(np.array([v for k, v in square.items() if k != lifted], dtype=float))
        assert margin_of_point_mm([0.0, 0.0], tri) == pytest.approx(0.0, abs=1e-9)
    all4 = support_polygon(np.array(list(square.values()), dtype=float))
    assert margin_of_point_mm([0.0, 0.0], all4) == pytest.approx(60.0)
    assert margin_of_point_mm([10.0, -5.0], all4) == pytest.approx(50.0)


def test_two_feet_segment():
    seg = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert margin_of_point_mm([4.0, 0.0], seg) == pytest.approx(0.0)
    assert margin_of_point_mm([4.0, 3.0], seg) == pytest.approx(-3.0)
    assert margin_of_point_mm([13.0, 4.0], seg) == pytest.approx(-5.0)


def test_one_foot_and_no_foot():
    assert margin_of_point_mm([3.0, 4.0], [[0.0, 0.0]]) == pytest.approx(-5.0)
    assert margin_of_point_mm([0.0, 0.0], [[0.0, 0.0]]) == pytest.approx(0.0)
    assert math.isnan(margin_of_point_mm([0.0, 0.0], np.zeros((0, 2))))


def test_vectorised_over_time():
    polys = [TRI_345, np.array([[0.0, 0.0], [10.0, 0.0]]), np.array([[0.0, 0.0]]), np.zeros((0, 2))]
    v, c = pad_polygons(polys)
    m = static_margin_mm(np.array([[1.0, 1.0], [4.0, 3.0], [3.0, 4.0], [0.0, 0.0]]), v, c)
    assert m[:3] == pytest.approx([1.0, -3.0, -5.0])
    assert math.isnan(m[3])


def _reference_margin(p, poly):
    """Plain-python reference: distance to the edge segments, sign from the barycentric test."""
    d = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        ab, ap = b - a, p - a
        t = min(1.0, max(0.0, float(ap @ ab) / float(ab @ ab)))
        d.append(float(np.hypot(*(p - (a + t * ab)))))
    inside = all((poly[(i + 1) % len(poly)] - poly[i])[0] * (p - poly[i])[1]
                 - (poly[(i + 1) % len(poly)] - poly[i])[1] * (p - poly[i])[0] > 0 for i in range(len(poly)))
    return min(d) if inside else -min(d)


coord = st.floats(-150, 150, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=3, max_size=4), st.tuples(coord, coord))
def test_margin_matches_a_plain_reference(feet, com):
    poly = support_polygon(np.array(feet))
    if len(poly) < 3:
        return
    p = np.array(com)
    assert margin_of_point_mm(p, poly) == pytest.approx(_reference_margin(p, poly), abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=1, max_size=4), st.tuples(coord, coord), st.randoms())
def test_margin_does_not_depend_on_foot_order(feet, com, rnd):
    shuffled = list(feet)
    rnd.shuffle(shuffled)
    a = margin_of_point_mm(com, support_polygon(np.array(feet)))
    b = margin_of_point_mm(com, support_polygon(np.array(shuffled)))
    assert a == pytest.approx(b, abs=1e-6)


def test_nesm_hand_values():
    # 30-40-50 triangle: a CoM 40 mm high, 30 mm from the edge, is 50 mm from the axis: rises 10 mm.
    assert nesm_mm(30.0, 40.0) == pytest.approx(10.0)
    assert nesm_mm(-30.0, 40.0) == pytest.approx(-10.0)
    assert nesm_mm(0.0, 40.0) == pytest.approx(0.0)
    assert nesm_mm(5.0, 0.0) == pytest.approx(5.0)  # a CoM on the floor: NESM = SSM
    assert math.isnan(float(nesm_mm(float("nan"), 40.0)))


def test_nesm_is_the_minimum_over_edges_of_the_literal_definition():
    # Rectangle 100 x 60 about the origin; CoM at (10, 5), 60 mm high. Edge distances 40, 60, 25, 35.
    rect = support_polygon(np.array([[50.0, 30.0], [-50.0, 30.0], [-50.0, -30.0], [50.0, -30.0]]))
    z = 60.0
    m = margin_of_point_mm([10.0, 5.0], rect)
    assert m == pytest.approx(25.0)
    literal = min(math.hypot(d, z) - z for d in (40.0, 60.0, 25.0, 35.0))
    assert literal == pytest.approx(5.0)  # sqrt(25^2 + 60^2) = 65
    assert nesm_mm(m, z) == pytest.approx(literal)


def test_nesm_vectorised():
    out = nesm_mm(np.array([30.0, 0.0, -30.0]), np.array([40.0, 40.0, 40.0]))
    assert out == pytest.approx([10.0, 0.0, -10.0])
