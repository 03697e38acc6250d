"""Contacts over the whole control interval (Sim ``contact_sampling="interval"``), in real pybullet.

The interval rule must count what the instant rule counts and more, leave the physics and the support
(contact at the tick's end) alone, and put the extra contacts on the floor under the foot.
"""
import subprocess
import sys

import numpy as np
import pytest

from quadsim.sim.episode import run_episode
from quadsim.common.errors import InputError


@pytest.fixture(scope="module")
def pair():
    """The thesis' 90 deg turn at the default rate, contacts sampled both ways (about 2 s each)."""
    return {s: run_episode(gait="turn", amount=90.0, contact_sampling=s) for s in ("instant", "interval")}


def test_sampling_does_not_change_the_physics(pair):
    a, b = pair["instant"], pair["interval"]
    for name in ("base_pos_m", "base_quat_xyzw", "q_meas_rad", "joint_torque_nm", "foot_pos_m", "foot_contact",
                 "foot_contact_point_m", "foot_normal_force_n", "foot_floor_gap_m"):
        np.testing.assert_array_equal(a.arrays[name], b.arrays[name], err_msg=name)
    assert a.meta["contact_sampling"] == "instant" and b.meta["contact_sampling"] == "interval"
    # Instant sampling touches exactly what is in contact at the tick's end.
    np.testing.assert_array_equal(a.foot_touched, a.foot_contact)
    np.testing.assert_array_equal(a.foot_touch_point_m, a.foot_contact_point_m)


def test_interval_contacts_contain_the_instant_ones_and_more(pair):
    a, b = pair["instant"].foot_touched, pair["interval"].foot_touched
    assert not (a & ~b).any(), "a foot in contact at the sample instant must be in contact over its interval"
    # This turn drags barely loaded feet that touch and leave within a tick (18 such foot-ticks at 1 kHz).
    assert (b & ~a).sum() >= 5
    same = a & b
    np.testing.assert_array_equal(pair["instant"].foot_touch_point_m[same], pair["interval"].foot_touch_point_m[same])


def test_an_extra_contact_is_on_the_floor_under_its_foot(pair):
    log = pair["interval"]
    extra = log.foot_touched & ~log.foot_contact
    p = log.foot_touch_point_m[extra]
    feet = log.foot_pos_m[extra]
    # The foot touched within the last 20 ms: its contact point is on the floor (z = 0) and within a
    # few mm of where the foot's centre is now (a 4 mm sphere moving at most ~100 mm/s).
    assert np.all(np.abs(p[:, 2]) < 2e-4), p[:, 2]
    assert np.all(np.linalg.norm(p[:, :2] - feet[:, :2], axis=1) < 6e-3)


def test_interval_sampling_keeps_the_worst_stance_phase_whole(pair):
    from analysis.report import build_report

    # Under the instant rule a flickering contact splits a dragged foot's stance phase; on this turn the
    # interval rule reads more slip in total and at least as much in the worst stance phase.
    ra, rb = (build_report(pair[s])["summary"] for s in ("instant", "interval"))
    assert rb["total_slip_mm"] > ra["total_slip_mm"]
    assert rb["max_slip_mm_per_stance_phase"] >= ra["max_slip_mm_per_stance_phase"]
    assert build_report(pair["interval"])["contact_sampling"] == "interval"


def test_support_and_margin_do_not_depend_on_the_sampling(pair):
    from analysis.report import build_report

    ra, rb = (build_report(pair[s]) for s in ("instant", "interval"))
    for key in ("min_stability_margin_mm", "min_margin_at_lift_mm", "min_nesm_mm", "com_outside_support_s"):
        assert ra["summary"][key] == rb["summary"][key], key
    sa, sb = ra["samples"], rb["samples"]
    assert set(sa) == set(sb)
    for key in sa:
        if not key.startswith("slip"):
            assert sa[key] == sb[key], key


def test_unknown_sampling_is_refused():
    with pytest.raises(InputError, match="contact_sampling"):
        run_episode(gait="turn", amount=10.0, contact_sampling="sometimes")


def test_cli_refuses_an_unknown_sampling_with_status_2():
    p = subprocess.run([sys.executable, "-m", "quadsim", "run", "--gait", "turn", "--amount", "10",
                        "--contact-sampling", "sometimes"], capture_output=True, text=True)
    assert p.returncode == 2
    assert "--contact-sampling" in p.stderr and "Traceback" not in p.stderr


def test_the_command_line_offers_exactly_the_simulators_contact_rules():
    import argparse

    from quadsim.cli.common import add_contact_sampling_arg
    from quadsim.cli.run_cmd import CONTACT_WORDS
    from quadsim.sim.pybullet_engine import CONTACT_SAMPLING

    p = argparse.ArgumentParser()
    add_contact_sampling_arg(p)
    action = next(a for a in p._actions if a.dest == "contact_sampling")
    assert tuple(action.choices) == CONTACT_SAMPLING and action.default is None
    assert set(CONTACT_WORDS) == set(CONTACT_SAMPLING)


def test_interval_contacts_are_the_union_of_each_physics_steps():
    """A Sim stepping a tick at once reads, per foot, whether it touched at any physics step and the
    point of its last touching step, and the links that touched at any; a twin stepping one physics
    step at a time (instant rule) reads each step; the same for link-link contact, at its deepest. A weak,
    heavy robot turning drags its belly too."""
    from quadsim.model.robot import default_robot
    from quadsim.model.servo import ServoBank, ServoParams
    from quadsim.gait.variants import resolve_params
    from quadsim.sim.episode import controller_commands, steps_in_tick
    from quadsim.sim.pybullet_engine import Sim

    robot = default_robot()
    cmd = controller_commands(robot, resolve_params("thesis", None), "turn", 45.0)
    servo = ServoParams.from_robot(robot, torque_scale=0.3)
    sims = [Sim(robot, servo=servo, mass_scale=1.6, contact_sampling=s) for s in ("interval", "instant")]
    banks = [ServoBank.from_robot(robot, servo) for _ in sims]
    extra = belly = legs = 0
    try:
        for sim, bank in zip(sims, banks):
            sim.reset_state([0.0, 0.0, cmd.stand_z_m], 0.0, bank.joint_from_command(cmd.q_home_rad))
        for tick in range(len(cmd.plan.moving)):
            for sim, bank in zip(sims, banks):
                sim.command_servos(*bank.update(cmd.q_cmd_rad[tick], sim.joint_state()[0]))
            whole, one = sims
            whole.step(steps_in_tick(tick, whole.physics_hz))
            touched, point, other, deepest = np.zeros(4, dtype=bool), np.zeros((4, 3)), None, {}
            for _ in range(steps_in_tick(tick, one.physics_hz)):
                one.step(1)
                fc, oth = one.contacts(one.link_states()[1])
                point[fc.touched] = fc.touch_point_m[fc.touched]
                touched |= fc.touched
                other = oth if other is None else other | oth
                for a, b, depth in one.self_contacts():
                    deepest[(a, b)] = max(depth, deepest.get((a, b), -1.0))
            got, got_other = whole.contacts(whole.link_states()[1])
            np.testing.assert_array_equal(got.contact, fc.contact)
            np.testing.assert_array_equal(got.point_m, fc.point_m)
            np.testing.assert_array_equal(got.touched, touched)
            np.testing.assert_array_equal(got.touch_point_m[touched], point[touched])
            np.testing.assert_array_equal(got_other, other)
            got_self = whole.self_contacts()
            assert {(a, b): d for a, b, d in got_self} == deepest
            assert [p[:2] for p in got_self] == [p for p in whole.self_pair_names if p in deepest]
            legs += len(deepest)
            extra += int((touched & ~fc.contact).sum())
            belly += int(other.any() and not oth.any())
    finally:
        for sim in sims:
            sim.close()
    # The episode has all: feet that touch and leave within a tick, a belly that does, legs that touch
    # each other (2, 1 and 10 at 1 kHz).
    assert extra >= 1 and belly >= 1 and legs >= 1, (extra, belly, legs)
