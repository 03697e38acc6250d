"""Intervals of tilt, body contact, CoM outside support, and falls."""
import math

import numpy as np
import pytest

from analysis import tipping


def test_intervals_and_their_worst_values():
    mask = [False, True, True, False, True]
    vals = [0.0, 3.0, 7.0, 9.0, 1.0]
    ivs = tipping.intervals(mask, vals, dt_s=0.02, worst="max")
    assert [(i.start, i.end) for i in ivs] == [(1, 2), (4, 4)]
    assert [i.duration_s for i in ivs] == pytest.approx([0.04, 0.02])
    assert [i.worst for i in ivs] == [7.0, 1.0]
    assert ivs[0].worst_tick == 2


def test_tilt_intervals():
    rpy = np.zeros((10, 3))
    rpy[3:6, 0] = math.radians(12.0)
    rpy[5, 1] = math.radians(-20.0)
    ivs = tipping.tilt_intervals(rpy, max_tilt_deg=10.0, dt_s=0.02)
    assert len(ivs) == 1
    assert (ivs[0].start, ivs[0].end) == (3, 5)
    assert ivs[0].worst == pytest.approx(20.0)
    assert ivs[0].duration_s == pytest.approx(0.06)


def test_outside_support_intervals_count_no_support_as_outside():
    m = np.array([5.0, -1.0, -3.0, 2.0, np.nan, 4.0])
    ivs = tipping.outside_support_intervals(m, dt_s=0.02)
    assert [(i.start, i.end) for i in ivs] == [(1, 2), (4, 4)]
    assert ivs[0].worst == -3.0 and ivs[0].duration_s == pytest.approx(0.04)
    assert math.isnan(ivs[1].worst)


def test_body_contact_intervals_and_links():
    bc = np.array([False, True, True, False])
    links = np.array([[0, 0], [1, 0], [1, 1], [0, 0]], dtype=bool)
    ivs = tipping.body_contact_intervals(bc, 0.02)
    assert [(i.start, i.end) for i in ivs] == [(1, 2)]
    assert tipping.links_in_contact(links, ["base_link", "rf_tibia"], 1, 2) == ["base_link", "rf_tibia"]
    assert tipping.links_in_contact(links, ["base_link", "rf_tibia"], 1, 1) == ["base_link"]


def test_fall_by_height_or_by_tilt():
    pos = np.zeros((6, 3))
    pos[:, 2] = [0.06, 0.06, 0.05, 0.012, 0.01, 0.01]
    rpy = np.zeros((6, 3))
    assert tipping.fall_tick(pos, rpy, fall_height_mm=15.0, fall_tilt_deg=45.0) == 3
    pos[:, 2] = 0.06
    assert tipping.fall_tick(pos, rpy, 15.0, 45.0) is None
    rpy[4, 1] = math.radians(50.0)
    assert tipping.fall_tick(pos, rpy, 15.0, 45.0) == 4
