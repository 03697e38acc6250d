"""The C WalkScript and control tick (through libquadsim_fw) against the Python WalkScript, tick by tick."""
from __future__ import annotations

import math

import numpy as np
import pytest

from quadsim.model import kinematics, sag
from quadsim.firmware.binding import FirmwareWalkScript
from quadsim.gait.walk import LF, LB, RB, RF, REACH_MARGIN_MM, GaitParams, WalkScript, load_gait_params
from quadsim.common.resources import REPO_ROOT
from quadsim.model.robot import default_robot
from quadsim.gait.variants import resolve_params

pytestmark = pytest.mark.slow  # the C firmware's host build (cffi)

DT_S = 0.02
TOL_RAD = 1e-3
IDLE_TICKS_COMPARED = 3


def _params(**kw) -> GaitParams:
    base = load_gait_params()
    return GaitParams(**{**base.__dict__, **kw})


def _compare(params: GaitParams, commands, max_ticks=20000, clear_at=None, after_clear=()):
    """Run both controllers on the same commands, and a few idle ticks past them; return the number
    of ticks until both were idle and the worst error. At tick ``clear_at`` both are cleared and given
    the commands ``after_clear``."""
    robot = default_robot()
    py, c = WalkScript(params), FirmwareWalkScript(params)
    for name, arg in commands:
        getattr(py, name)(arg)
        getattr(c, name)(arg)
    worst, ticks, busy = 0.0, 0, None
    coxa = sag.CoxaDeadband(robot, params.deadband_compensation, kinematics.servos_from_feet(robot, py.feet_mm, knee="up"))
    # On past the end: the idle robot stands on all four feet, and its command must say so in both.
    while busy is None or ticks < max(busy + IDLE_TICKS_COMPARED, clear_at or 0):
        py.update(DT_S)
        c.update(DT_S)
        ticks += 1
        if ticks == clear_at:
            py.clear()
            c.clear()
            for name, arg in after_clear:
                getattr(py, name)(arg)
                getattr(c, name)(arg)
                busy = None
        q_py = kinematics.servos_from_feet(robot, py.feet_mm, knee="up")
        # As run_episode commands the Python controller: its IK compensated for the planned sag.
        q_py = coxa(q_py, sag.compensate(robot, q_py, py.feet_mm, py.planned_stance, params.sag_compensation))
        err = float(np.max(np.abs(q_py - c.joints_rad)))
        assert err < TOL_RAD, f"tick {ticks}: joint error {err:.2e} rad"
        assert c.last_tick_status == 0, f"tick {ticks}: the firmware found no IK solution"
        assert (py.moving, py.step_index, py.idle) == (c.moving, c.step_index, c.idle), f"tick {ticks}"
        assert np.array_equal(py.planned_stance, c.planned_stance), f"tick {ticks}"
        worst = max(worst, err)
        assert ticks < max_ticks, "did not finish"
        if busy is None and py.idle and c.idle:
            busy = ticks
    return busy, worst


def test_straight_walk_1dm_tick_by_tick():
    ticks, worst = _compare(load_gait_params(), [("add_walk_straight", 1.0)])
    assert ticks == 14 * 25  # 2 creep cycles of 6 actions and 2 start steps, 0.5 s each at 50 Hz
    assert worst < TOL_RAD


def test_turn_360deg_tick_by_tick():
    ticks, worst = _compare(load_gait_params(), [("add_turn", 2 * math.pi)])
    assert ticks == 8 * 5 * 25
    assert worst < TOL_RAD


@pytest.mark.parametrize("commands", [
    [("add_walk_straight", -0.73)],
    [("add_turn", -1.3), ("add_walk_straight", 0.4)],
    [("add_walk_straight", 1e-8)],
])
def test_other_commands_tick_by_tick(commands):
    _compare(load_gait_params(), commands)


def test_body_shift_and_left_balanced_variant():
    p = _params(body_shift_mm=10.0, right_balanced=False)
    _compare(p, [("add_walk_straight", 0.5), ("add_turn", math.pi / 4)])


@pytest.mark.parametrize("variant,commands", [
    ("wave_turn", [("add_walk_straight", -0.5)]),  # its 20 mm shifts would take RF out of reach
    ("tuned", [("add_walk_straight", 0.5), ("add_walk_straight", -0.5)]),
])
def test_reach_limited_body_shifts_tick_by_tick(variant, commands):
    """Where a full body shift would stretch a leg past full reach, both controllers cut it short the
    same way (the test fails if the C port shifted in full: RF's IK fails, or the joints disagree)."""
    p = resolve_params(variant)
    py = WalkScript(p)
    for name, arg in commands:
        getattr(py, name)(arg)
    # How far inside full stretch each foot stands after each shift.
    slack = kinematics.reach_slack_mm(default_robot(), [a.target for a in py.script if a.kind == "shift"])
    assert slack.min() == pytest.approx(REACH_MARGIN_MM, abs=1e-6), "no shift was cut short by reach"
    _compare(p, commands)


# A tuned gait that uses the sag compensation (body shift, so three feet always carry the weight well inside).
SAG_GAIT = dict(body_shift_mm=22.0, speed_steps_per_s=1.0, belly_y_mm=55.0, leg_x_pos_mm=80.0,
                leg_z_retracted_mm=55.0, leg_lift_mm=12.0, max_turn_at_once_rad=math.radians(30.0),
                sag_compensation=1.0)


@pytest.mark.parametrize("commands", [
    [("add_turn", math.pi / 2)],
    [("add_walk_straight", 1.0)],
    [("add_turn", -1.0), ("add_walk_straight", 0.3)],
])
def test_sag_compensation_tick_by_tick(commands):
    ticks, worst = _compare(_params(**SAG_GAIT), commands)
    assert ticks > 0 and worst < TOL_RAD


def test_sag_compensation_changes_the_command():
    """With the gain on, every stance femur is commanded past the plain IK; a stepping leg is not."""
    robot = default_robot()
    c = FirmwareWalkScript(_params(**SAG_GAIT))
    c.add_turn(math.pi / 4)
    seen = set()
    while not c.idle:
        c.update(DT_S)
        q_plan = kinematics.servos_from_feet(robot, c.feet_mm, knee="up")
        d = c.joints_rad - q_plan
        for leg in range(4):
            if leg == c.moving:
                assert abs(d[leg]).max() < 1e-5
                seen.add(leg)
            else:
                assert d[leg, 1] > 5e-3  # the femur pushed down past its target, ~0.01-0.04 rad
    assert seen == {0, 1, 2, 3}


def test_clear_mid_action_tick_by_tick():
    _compare(load_gait_params(), [("add_walk_straight", 1.0)], clear_at=40)


def test_overflow_raises_and_queues_nothing():
    c = FirmwareWalkScript()
    for _ in range(c.pending_capacity):
        c.add_walk_straight(1.0)
    with pytest.raises(OverflowError):
        c.add_walk_straight(1.0)
    assert c.pending == c.pending_capacity and c.queued == 0
    with pytest.raises(ValueError):
        c.add_turn(math.inf)
    c.clear()
    with pytest.raises(OverflowError):
        c.add_walk_straight(1e30)  # more gait cycles than one command can count
    assert c.pending == 0


def test_a_command_takes_up_to_max_cycles():
    c = FirmwareWalkScript()
    cycle_dm = 2.0 * load_gait_params().leg_stretch_half_mm / 100.0
    c.add_walk_straight(c.max_cycles * cycle_dm)
    assert c.pending == 1
    with pytest.raises(OverflowError, match=f"more than {c.max_cycles} gait cycles in one command"):
        c.add_walk_straight((c.max_cycles + 1) * cycle_dm)
    assert c.pending == 1 and c.max_cycles == 65535  # WS_MAX_CYCLES: the count is stored in 16 bits


def test_tuned_turn_360deg_tick_by_tick():
    """The committed tuned gait's 360 deg turn: 126 actions, three times the C FIFO, planned a cycle
    at a time as it drains, the same as the Python plan tick by tick."""
    params = load_gait_params(REPO_ROOT / "results" / "tuned-turn" / "tuned.yaml")
    ticks, worst = _compare(params, [("add_turn", 2 * math.pi)])
    assert ticks > 3 * FirmwareWalkScript().fifo_capacity * round(50 / params.speed_steps_per_s)
    assert worst < TOL_RAD


WAVE = dict(turn_wave=True, deadband_compensation=1.0, body_shift_mm=20.0, leg_x_pos_mm=90.0, leg_z_retracted_mm=65.0,
            belly_y_mm=51.0, speed_steps_per_s=0.668, leg_lift_mm=19.4, sag_compensation=0.97)


@pytest.mark.parametrize("angle_rad, shifts", [(2 * math.pi, 2), (-math.pi / 2, 2), (0.3, 4), (-0.1, 4)])
def test_wave_turn_tick_by_tick(angle_rad, shifts):
    """The rotation-wave turn with its coxa deadband compensation: left, right, and one-cycle turns whose
    stagger is too small to hold the centre inside, so that every lift shifts the body."""
    ticks, worst = _compare(_params(**WAVE), [("add_turn", angle_rad)])
    cycles = math.ceil(abs(angle_rad) / math.radians(45.0) - 1e-9)
    assert ticks == (8 * cycles + shifts) * round(50 / WAVE["speed_steps_per_s"])  # 4 steps and 4 turns a cycle
    assert worst < TOL_RAD


def test_wave_turn_without_a_shift_tick_by_tick():
    """A wave with body_shift_mm 0 whose order runs against the turn: the centre leaves the triangles,
    and neither controller queues a shift (there is none to make). Its first lift has the centre on a
    diagonal, where the third foot's load rounds to 1e-16 N in float64 and 0 or 1e-7 N in float32;
    both drop it (sag LOAD_FLOOR_FRACTION), or the half-deadband term would take its sign."""
    params = _params(**{**WAVE, "body_shift_mm": 0.0, "turn_leg_order": (3, 2, 0, 1)})
    ticks, worst = _compare(params, [("add_turn", math.pi / 2)])
    assert ticks == 8 * 2 * round(50 / WAVE["speed_steps_per_s"])  # 4 steps and 4 turns a cycle, no shift
    assert worst < TOL_RAD


@pytest.mark.parametrize("command", [("add_turn", math.pi), ("add_turn", -0.3), ("add_walk_straight", 1.0)])
def test_vertical_step_ends_tick_by_tick(command):
    """swing_vertical_fraction: the firmware's steps rise and land vertically where the Python plan's do
    (the registered `wave_lift` variant, and a straight walk of the thesis' gait with the same ends)."""
    params = resolve_params("wave_lift") if command[0] == "add_turn" else _params(swing_vertical_fraction=0.3)
    assert params.swing_vertical_fraction > 0.0
    ticks, worst = _compare(params, [command])
    assert worst < TOL_RAD


@pytest.mark.parametrize("command", [("add_turn", -0.7), ("add_walk_straight", 0.5)])
def test_lift_exponent_tick_by_tick(command):
    """swing_lift_exponent: the firmware's rise, expf(n logf |u|), is the Python plan's |u| ** n (a
    non-integer exponent, with vertical step ends)."""
    ticks, worst = _compare(_params(swing_lift_exponent=3.7, swing_vertical_fraction=0.15), [command])
    assert worst < TOL_RAD


@pytest.mark.parametrize("command", [("add_turn", math.pi / 2), ("add_turn", -math.pi / 2)])
def test_sag_compensated_variant_tick_by_tick(command):
    """The registered `sag_compensated` variant: the thesis' square stance puts the centre on a
    diagonal at the first lift of every turn cycle, with the third foot's load at the float noise."""
    ticks, worst = _compare(resolve_params("sag_compensated"), [command])
    assert worst < TOL_RAD


@pytest.mark.parametrize("command", [("add_turn", 2 * math.pi), ("add_walk_straight", -1.0), ("add_turn", -0.2)])
def test_shift_to_margin_tick_by_tick(command):
    """body_shift_to_margin: the firmware stops each shift where the Python plan does."""
    ticks, worst = _compare(_params(body_shift_mm=15.0, body_shift_to_margin=True), [command])
    assert worst < TOL_RAD


# The sweep at the thesis' speed (the plan is what is compared; 2 steps/s keeps the test short).
SWEEP = dict(turn_sweep_margin_mm=20.0, body_shift_mm=15.0, max_turn_at_once_rad=math.radians(20.0), belly_y_mm=48.0,
             leg_lift_mm=19.0, sag_compensation=1.17, swing_vertical_fraction=0.15)


@pytest.mark.parametrize("commands", [
    [("add_turn", -math.pi / 2), ("add_turn", 0.3), ("add_turn", -0.1)],
    [("add_walk_straight", 0.5), ("add_turn", -0.2), ("add_turn", math.pi / 4)],
])
def test_sweep_turn_tick_by_tick(commands):
    """The sweep turn: the firmware boots into the same stagger, finds the same pattern at the start of
    each turn (left after right, or after a walk's square, which it steps out of first) and plans it
    half a cycle at a time, as the Python plan does tick by tick."""
    params = _params(**SWEEP)
    np.testing.assert_allclose(FirmwareWalkScript(params).feet_mm, WalkScript(params).feet_mm, atol=1e-4)
    ticks, worst = _compare(params, commands, max_ticks=40000)
    assert worst < TOL_RAD


@pytest.mark.parametrize("commands", [
    [("add_turn", -math.pi / 2), ("add_turn", 0.3), ("add_turn", -0.1)],
    [("add_walk_straight", 0.5), ("add_turn", 2 * math.pi), ("add_turn", -math.pi / 4)],
])
def test_sweep_with_merged_ends_tick_by_tick(commands):
    """turn_sweep_merge_ends: each body turn made while a sweep's end leg is in the air, merged across
    the half cycles the firmware plans one at a time, left and right, and after a walk."""
    ticks, worst = _compare(_params(**SWEEP, turn_sweep_merge_ends=True), commands, max_ticks=40000)
    assert worst < TOL_RAD


@pytest.mark.parametrize("commands,clear_at,after_clear", [
    ([("add_turn", -math.pi / 2), ("add_turn", 0.3), ("add_walk_straight", 0.3)], None, ()),
    # Cleared while the turn's last foot is held up (the 0.5 rad turn is done at tick 325), then a turn.
    ([("add_turn", 0.5)], 400, [("add_turn", -0.3)]),
])
def test_rest_on_the_last_tripod_tick_by_tick(commands, clear_at, after_clear):
    """turn_rest_hover_mm: the firmware holds the last foot up where the Python plan does, leaves it
    out of the planned stance (so neither compensates it for a load), and sets it down in the next
    turn's first step, in a walk's repositioning, or in the repositioning after a clear."""
    # RF first in the turn: the held foot is RF, which a repositioning must step before the back legs.
    params = _params(**SWEEP, turn_sweep_merge_ends=True, turn_rest_hover_mm=8.0, turn_leg_order=(RF, LF, LB, RB))
    ticks, worst = _compare(params, commands, max_ticks=40000, clear_at=clear_at, after_clear=after_clear)
    assert worst < TOL_RAD


@pytest.mark.parametrize("hover_mm", [0.0, 8.0])
def test_turning_the_body_while_clear_tick_by_tick(hover_mm):
    """turn_body_while_clear: the firmware turns the body over the middle of each turning step, as the
    Python plan does, left and right, resting on four feet or on the last tripod."""
    params = _params(**SWEEP, turn_sweep_merge_ends=True, turn_body_while_clear=True, turn_rest_hover_mm=hover_mm)
    assert params.swing_vertical_fraction > 0.0
    ticks, worst = _compare(params, [("add_turn", 1.3), ("add_turn", -0.4)], max_ticks=40000)
    assert worst < TOL_RAD


@pytest.mark.parametrize("params, commands", [
    (dict(SWEEP, turn_sweep_merge_ends=True, turn_rest_hover_mm=8.0, swing_hold_fraction=0.014),
     [("add_turn", 1.3), ("add_turn", -0.4), ("add_walk_straight", 0.3)]),
    (dict(swing_hold_fraction=0.2), [("add_walk_straight", 0.5), ("add_turn", 0.6)]),
])
def test_swing_hold_tick_by_tick(params, commands):
    """swing_hold_fraction: the firmware finishes every leg step that fraction early and holds the foot
    at its target, as the Python plan does (the merged sweep resting on the last tripod, then a walk;
    the thesis' walk and turn)."""
    ticks, worst = _compare(_params(**params), commands, max_ticks=40000)
    assert worst < TOL_RAD


@pytest.mark.parametrize("params", [dict(turn_scale=0.93), dict(SWEEP, turn_scale=1.07)])
def test_turn_scale_tick_by_tick(params):
    """turn_scale: the firmware scales a turn before planning it, as the Python plan does (the thesis'
    turn and the sweep, left and right)."""
    ticks, worst = _compare(_params(**params), [("add_turn", 1.3), ("add_turn", -0.4)], max_ticks=40000)
    assert worst < TOL_RAD


def test_commands_queued_back_to_back_tick_by_tick():
    """Four pending commands of mixed kinds, longer together than the FIFO, run as Python plans them."""
    _compare(load_gait_params(), [("add_walk_straight", 2.0), ("add_turn", 2 * math.pi),
                                 ("add_walk_straight", -1.0), ("add_turn", -1.0)])


def test_servo_ticks_follow_the_joints():
    c = FirmwareWalkScript()
    assert np.all(c.servo_ticks == 1500)  # centred at boot: 1.5 ms at a 1 MHz tick
    c.add_walk_straight(0.5)
    for _ in range(30):
        c.update(DT_S)
    expected = np.clip(np.floor(1500.0 + c.joints_rad * 1000.0 / math.pi + 0.5), 1000, 2000)
    np.testing.assert_array_equal(c.servo_ticks, expected)
