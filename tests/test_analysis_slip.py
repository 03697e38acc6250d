"""Slip odometer, stance phases and friction use on synthetic contact tracks."""
import numpy as np
import pytest

from analysis.slip import (analyse_slip, friction_use, runs, slip_increments_mm, slip_speed_mm_s,
                           stance_phases)
from analysis.testing import SyntheticEpisode


def _track(points_mm, contact=None):
    p = np.asarray(points_mm, dtype=float).reshape(-1, 1, 2)
    c = np.ones((len(p), 1), bool) if contact is None else np.asarray(contact, bool).reshape(-1, 1)
    return p, c


def test_runs():
    assert runs([False, True, True, False, True]) == [(1, 2), (4, 4)]
    assert runs([]) == []
    assert runs([True] * 3) == [(0, 2)]


def test_a_foot_held_still_reads_zero_even_with_contact_noise():
    rng = np.random.default_rng(0)
    p, c = _track(np.array([12.0, -7.0]) + rng.uniform(-0.01, 0.01, size=(500, 2)))
    inc = slip_increments_mm(p, c)
    assert inc.sum() == 0.0


@pytest.mark.parametrize("ticks", [10, 50, 1000])  # 1 mm/tick down to 0.01 mm/tick, below the noise floor
def test_a_foot_dragged_10_mm_reads_10_mm(ticks):
    s = np.linspace(0.0, 1.0, ticks + 1)
    p, c = _track(np.stack([10.0 * s, np.zeros_like(s)], axis=1))
    assert slip_increments_mm(p, c).sum() == pytest.approx(10.0, abs=0.1)


def test_a_slow_noisy_drag_still_reads_its_length():
    rng = np.random.default_rng(1)
    s = np.linspace(0.0, 1.0, 801)
    pts = np.stack([6.0 * s, 8.0 * s], axis=1) + rng.uniform(-0.005, 0.005, size=(801, 2))
    p, c = _track(pts)
    assert slip_increments_mm(p, c).sum() == pytest.approx(10.0, abs=0.1)


def test_slip_is_path_length_and_drift_is_displacement():
    leg1 = [[x, 0.0] for x in np.linspace(0, 5, 26)]
    leg2 = [[5.0, y] for y in np.linspace(0, 5, 26)[1:]]
    p, c = _track(leg1 + leg2)
    inc = slip_increments_mm(p, c)
    ph = stance_phases(p, c, inc, np.zeros(c.shape))
    assert len(ph) == 1
    assert ph[0].slip_mm == pytest.approx(10.0, abs=0.1)
    assert ph[0].drift_mm == pytest.approx(np.hypot(5, 5))


def test_out_and_back_has_zero_drift_but_its_slip():
    xs = np.concatenate([np.linspace(0, 3, 31), np.linspace(3, 0, 31)[1:]])
    p, c = _track(np.stack([xs, np.zeros_like(xs)], axis=1))
    inc = slip_increments_mm(p, c)
    ph = stance_phases(p, c, inc, np.zeros(c.shape))[0]
    assert ph.drift_mm == pytest.approx(0.0, abs=1e-12)
    assert ph.max_drift_mm == pytest.approx(3.0)
    assert ph.slip_mm == pytest.approx(6.0, abs=0.1)


def test_motion_in_the_air_is_not_slip():
    pts = [[0, 0]] * 5 + [[10, 0], [20, 0], [30, 0]] + [[30, 0]] * 5
    contact = [True] * 5 + [False] * 3 + [True] * 5
    p, c = _track(pts, contact)
    inc = slip_increments_mm(p, c)
    assert inc.sum() == 0.0
    ph = stance_phases(p, c, inc, np.zeros(c.shape))
    assert [(x.start, x.end) for x in ph] == [(0, 4), (8, 12)]


def test_slip_speed():
    p, c = _track([[0, 0], [0.2, 0], [0.2, 0]], [True, True, False])
    v = slip_speed_mm_s(p, c, 0.02)
    assert v[:, 0] == pytest.approx([0.0, 10.0, 0.0])


def test_friction_use():
    fr = np.array([[[0.3, 0.4, 0.0], [0.3, 0.4, 0.0], [0.3, 0.4, 0.0]]])
    fn = np.array([[2.0, 0.01, 2.0]])
    use = friction_use(fr, fn, mu=0.5, contact=np.array([[True, True, False]]))
    # |Ft| = 0.5 N, mu Fn = 1 N -> 0.5; a grazing contact and a foot in the air read 0
    assert use[0] == pytest.approx([0.5, 0.0, 0.0])


def test_analyse_slip_on_a_synthetic_episode():
    ep = SyntheticEpisode(mu=0.5)
    ep.stand(5)
    ep.leg_step("RF", 10, to_xy_mm=(70, -70), slide_mm={"LB": (-3.0, 4.0)}, friction_use={"LB": 0.9})
    ep.stand(5)
    sl = analyse_slip(ep.build(), mu=0.5)
    assert sl.cumulative_mm[-1] == pytest.approx([0.0, 0.0, 0.0, 5.0], abs=0.1)
    assert sl.friction_use[:, 3].max() == pytest.approx(0.9)
    assert sl.friction_use[:, :3].max() == 0.0


def test_slip_counts_the_feet_that_touched_during_the_tick():
    # LB slides 5 mm while RF steps, but at the end of 3 of those ticks it hovers: read at the tick's
    # end (foot_contact), its stance phase is cut and the motion across the cuts lost; read over the
    # tick (foot_touched, "interval" sampling), it is one stance phase of 5 mm.
    ep = SyntheticEpisode(mu=0.5)
    ep.stand(5)
    ep.leg_step("RF", 10, to_xy_mm=(70, -70), slide_mm={"LB": (-3.0, 4.0)})
    ep.stand(5)
    log = ep.build()
    whole = analyse_slip(log, mu=0.5)
    cut = log.foot_contact.copy()
    cut[[7, 10, 13], 3] = False
    log.arrays["foot_touched"] = log.foot_contact.copy()
    log.arrays["foot_touch_point_m"] = log.foot_contact_point_m.copy()
    log.arrays["foot_contact"] = cut
    touched = analyse_slip(log, mu=0.5)
    assert touched.cumulative_mm[-1, 3] == pytest.approx(whole.cumulative_mm[-1, 3])
    assert len([p for p in touched.phases if p.foot == 3]) == len([p for p in whole.phases if p.foot == 3])
    log.arrays["foot_touched"] = cut
    instant = analyse_slip(log, mu=0.5)
    assert instant.cumulative_mm[-1, 3] < whole.cumulative_mm[-1, 3] - 1.0
    assert len([p for p in instant.phases if p.foot == 3]) == len([p for p in whole.phases if p.foot == 3]) + 3
