"""Kinematic slip: what servo assembly errors force on the stance feet of a planned gait (no physics)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from analysis.consistency import kinematic_slip_mm, rigid_residuals_batch_mm, rigid_residuals_mm
from quadsim.gait.walk import load_gait_params, plan_command
from quadsim.model.robot import default_robot

ROBOT = default_robot()
PARAMS = load_gait_params()
FEET, STANCE = plan_command(PARAMS, "turn", 45.0)  # one thesis turn cycle


@given(st.floats(-math.pi, math.pi), st.floats(-50, 50), st.floats(-50, 50),
       st.lists(st.tuples(st.floats(-150, 150), st.floats(-150, 150)), min_size=2, max_size=4))
@settings(max_examples=200, deadline=None)
def test_a_rigid_motion_leaves_no_residual(angle, tx, tz, pts):
    a = np.array(pts)
    r = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    b = a @ r.T + [tx, tz]
    assert np.all(rigid_residuals_mm(b, a) < 1e-6)


def test_one_foot_off_by_d_among_four_keeps_its_share():
    sq = np.array([[100.0, 100.0], [100.0, -100.0], [-100.0, 100.0], [-100.0, -100.0]])
    moved = sq.copy()
    d = 0.01
    moved[0, 0] += d
    # By hand: the best translation takes d/4 along x; the best turn, (r x delta) / sum |r|^2 = -d/800 rad,
    # takes d/8 along x and d/8 across; the foot keeps (5d/8, -d/8).
    res = rigid_residuals_mm(sq, moved)
    assert res[0] == pytest.approx(d * math.hypot(0.625, 0.125), rel=1e-3)
    assert rigid_residuals_mm(sq[:1], moved[:1]).tolist() == [0.0]


def test_perfect_servos_need_no_slip():
    r = kinematic_slip_mm(ROBOT, FEET, STANCE, np.zeros((4, 3)))
    assert r["max_per_phase_mm"] < 1e-6
    assert len(r["per_phase_mm"]) >= 4  # every leg has stance phases


@given(st.lists(st.floats(-0.0524, 0.0524), min_size=12, max_size=12), st.floats(0.2, 0.5))
@settings(max_examples=25, deadline=None)
def test_slip_scales_with_the_error(errs, k):
    """Half the assembly error, half the slip (to first order): the calibration a gait needs."""
    e = np.array(errs).reshape(4, 3)
    full = kinematic_slip_mm(ROBOT, FEET, STANCE, e)["max_per_phase_mm"]
    part = kinematic_slip_mm(ROBOT, FEET, STANCE, k * e)["max_per_phase_mm"]
    if full > 0.05:
        assert part == pytest.approx(k * full, rel=0.15)


def test_a_foot_is_only_charged_while_it_stands():
    e = np.full((4, 3), math.radians(2.0))
    inc = kinematic_slip_mm(ROBOT, FEET, STANCE, e)["increments_mm"]
    assert np.all(inc[~STANCE] == 0.0) and inc.sum() > 0.0


@pytest.mark.slow
@given(st.integers(0, 2**32 - 1), st.integers(2, 4))
@settings(max_examples=50, deadline=None)
def test_the_batched_fit_is_the_fit_of_each_set(seed, k):
    """Fitting many point sets at once gives each one's own best rigid motion (reflections refused)."""
    rng = np.random.default_rng(seed)
    prev = rng.uniform(-150, 150, (6, k, 2))
    cur = prev + rng.normal(0, 5, (6, k, 2))
    cur[0] = prev[0] * [-1, 1]  # a mirror image: the reflection would fit it, a body motion cannot
    batched = rigid_residuals_batch_mm(prev, cur)
    for m in range(6):
        a, b = cur[m], prev[m]
        # Brute force over the turn: for each angle the best translation is the centroid's.
        t = np.linspace(-math.pi, math.pi, 20001)
        r = np.stack([np.stack([np.cos(t), -np.sin(t)], -1), np.stack([np.sin(t), np.cos(t)], -1)], -2)
        fit = np.einsum("tij,kj->tki", r, a - a.mean(0)) + b.mean(0)
        best = fit[np.argmin(((fit - b) ** 2).sum(axis=(1, 2)))]
        np.testing.assert_allclose(batched[m], np.hypot(*(best - b).T), atol=0.05)
