"""The SG-90 servo model: the pure-Python bank, and the step response in both real engines at every rate."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from quadsim.model.robot import default_robot
from quadsim.model.servo import ServoBank, ServoParams, proportional_band_rad, servo_torque_nm
from quadsim.sim.engine import ENGINES, make_sim
from quadsim.sim.pybullet_engine import SUPPORTED_PHYSICS_HZ


def _params(**kw):
    p = ServoParams.from_robot(default_robot())
    return ServoParams(**{**p.__dict__, **kw})


def test_nominal_calibration_is_identity():
    bank = ServoBank.from_robot(default_robot(), _params())
    q = np.linspace(-1.2, 1.2, 12).reshape(4, 3)
    np.testing.assert_allclose(bank.joint_from_command(q), q)


def test_calibration_offset_direction_and_true_error():
    off = np.full((4, 3), 0.1)
    dirs = np.ones((4, 3))
    dirs[1] = -1
    err = np.zeros((4, 3))
    err[2, 1] = 0.05
    bank = ServoBank(_params(), off, dirs, err)
    q = np.full((4, 3), 0.3)
    # The calibration undoes the mounting: joint = command + true error.
    np.testing.assert_allclose(bank.joint_from_command(q), q + err)
    # Beyond the servo's range the pulse saturates at +-90 deg, whatever the direction.
    j = bank.joint_from_command(np.full((4, 3), 1.55))
    assert j[0, 0] == pytest.approx(math.pi / 2 - 0.1)
    assert j[1, 0] == pytest.approx(math.pi / 2 - 0.1)


def test_deadband_is_a_dead_zone_in_the_servo_loop():
    """No drive inside half the deadband; beyond it the drive grows over the band from zero."""
    p = _params()
    band = proportional_band_rad(p)
    args = (band, p.no_load_speed_rad_s, p.derivative_time_s, p.deadband_rad)
    half = 0.5 * p.deadband_rad
    small = servo_torque_nm(np.array([0.9 * half, -0.9 * half]), 0.0, 0.0, p.stall_torque_nm, *args)
    np.testing.assert_array_equal(small, 0.0)
    mid = servo_torque_nm(np.array([half + 0.5 * band]), 0.0, 0.0, p.stall_torque_nm, *args)
    np.testing.assert_allclose(mid, 0.5 * p.stall_torque_nm)
    big = servo_torque_nm(np.array([1.0, -1.0]), 0.0, 0.0, p.stall_torque_nm, *args)
    np.testing.assert_allclose(big, [p.stall_torque_nm, -p.stall_torque_nm])
    # back-EMF: no torque left at the no-load speed, however large the error
    np.testing.assert_allclose(servo_torque_nm(1.0, 0.0, p.no_load_speed_rad_s, p.stall_torque_nm, band,
                                               p.no_load_speed_rad_s, 0.0, p.deadband_rad), 0.0, atol=1e-12)
    # the command itself is passed on unchanged: the dead zone lives in the loop
    bank = ServoBank(p)
    target, _ = bank.update(np.full((4, 3), 0.4 * p.deadband_rad), np.zeros((4, 3)))
    np.testing.assert_allclose(target, 0.4 * p.deadband_rad)


def test_backlash_floats_inside_the_gap():
    p = _params(backlash_rad=math.radians(2.0), deadband_rad=0.0)
    bank = ServoBank(p)
    q0 = np.zeros((4, 3))
    bank.update(q0, q0)
    meas = np.full((4, 3), math.radians(0.5))  # inside the +-1 deg gap: held where it is, weakly
    target, force = bank.update(q0, meas)
    np.testing.assert_allclose(target, meas)
    assert np.all(force < p.stall_torque_nm)
    meas = np.full((4, 3), math.radians(3.0))  # outside: pulled back to the gap's edge at full torque
    target, force = bank.update(q0, meas)
    np.testing.assert_allclose(target, math.radians(1.0))
    np.testing.assert_allclose(force, p.stall_torque_nm)


def _step_response(hz: float, leg: int, joint: int, step_deg: float = 60.0, deadband: bool = False,
                   engine: str = "pybullet"):
    """Joint angle (deg) after each physics step for a step command, robot hung in the air.

    The datasheet's step is the servo's dynamics; by default the deadband (a separate, +-0.5 deg
    effect tested on its own) is off so that overshoot and settling are measured to 0.1 deg.
    """
    robot = default_robot()
    servo = ServoParams.from_robot(robot)
    if not deadband:
        servo = ServoParams(**{**servo.__dict__, "deadband_rad": 0.0})
    sim = make_sim(engine, robot, physics_hz=hz, fixed_base=True, base_pos_m=(0.0, 0.0, 0.5), servo=servo)
    try:
        q = np.zeros((4, 3))
        sim.reset_state([0.0, 0.0, 0.5], 0.0, q)
        bank = ServoBank.from_robot(robot, sim.servo)
        bank.reset(q)
        cmd = q.copy()
        cmd[leg, joint] = math.radians(step_deg)
        n = int(round(0.3 * hz))
        t, y = np.arange(1, n + 1) / hz, np.zeros(n)
        tick = 0
        for i in range(n):
            if i == int(math.floor(tick * hz / 50.0 + 0.5)):  # 50 Hz servo frames
                target, force = bank.update(cmd, sim.joint_state()[0])
                sim.command_servos(target, force)
                tick += 1
            sim.step(1)
            y[i] = math.degrees(sim.joint_state()[0][leg, joint])
        return t, y
    finally:
        sim.close()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("hz", SUPPORTED_PHYSICS_HZ)
@pytest.mark.parametrize("leg,joint", [(0, 0), (3, 2)], ids=["rf_coxa", "lb_tibia"])
def test_60_deg_step_reaches_90_percent_in_90_ms_without_overshoot(hz, leg, joint, engine):
    """The leg hung in the air; the tibia carries only the foot piece (the unloaded case).

    With the deadband on, the same step settles within half the deadband of the target.

    The femur, which swings the whole tibia, overshoots by under 1 deg and is not held to this.
    """
    t, y = _step_response(hz, leg, joint, engine=engine)
    t90 = t[np.argmax(y >= 54.0)]
    assert 0.07 <= t90 <= 0.11, f"t90 = {t90:.4f} s at {hz} Hz"
    assert y.max() <= 60.0 + 0.1, f"overshoot {y.max() - 60:.3f} deg at {hz} Hz"
    assert abs(y[-1] - 60.0) < 0.5
    # About the no-load speed (10.47 rad/s = 600 deg/s): the motor's torque falls to zero there, and
    # gravity on the swinging link can overhaul it by a few percent, as it would a real gear motor.
    top = np.max(np.diff(y)) * hz
    w0 = math.degrees(default_robot().servo.no_load_speed_rad_s)
    assert 0.9 * w0 <= top <= 1.05 * w0


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("leg,joint", [(0, 0), (3, 2)], ids=["rf_coxa", "lb_tibia"])
def test_with_the_deadband_the_step_settles_within_half_of_it(leg, joint, engine):
    half_deg = math.degrees(default_robot().servo.deadband_rad) / 2
    t, y = _step_response(1000.0, leg, joint, deadband=True, engine=engine)
    assert 0.07 <= t[np.argmax(y >= 54.0)] <= 0.11
    assert abs(y[-1] - 60.0) <= half_deg + 0.1
    assert y.max() <= 60.0 + half_deg


@pytest.mark.parametrize("engine", ENGINES)
def test_the_simulator_applies_exactly_the_servo_law(engine):
    """Each adapter inlines servo_torque_nm for speed (pybullet in Python, MuJoCo in C); both must give
    its torques, from the state before each physics step."""
    robot = default_robot()
    sim = make_sim(engine, robot, physics_hz=1000.0, fixed_base=True, base_pos_m=(0.0, 0.0, 0.5))
    try:
        sim.reset_state([0.0, 0.0, 0.5], 0.0, np.zeros((4, 3)))
        target = np.linspace(-0.3, 0.3, 12).reshape(4, 3)
        force = np.full((4, 3), robot.servo.stall_torque_nm)
        sim.command_servos(target, force)
        for _ in range(5):
            q, w, _ = sim.joint_state()
            sim.step(1)
            p = sim.servo
            want = servo_torque_nm(target, q, w, force, proportional_band_rad(p), p.no_load_speed_rad_s,
                                   p.derivative_time_s, p.deadband_rad)
            np.testing.assert_allclose(sim.joint_state()[2], want, rtol=1e-12, atol=1e-15)
    finally:
        sim.close()


_angle = st.floats(-2.0, 2.0, allow_nan=False, width=64)


@settings(max_examples=50, deadline=None)
@given(q_cmd=st.lists(st.lists(_angle, min_size=12, max_size=12), min_size=1, max_size=6),
       q_meas=st.lists(_angle, min_size=12, max_size=12), err=st.lists(_angle, min_size=12, max_size=12),
       backlash=st.sampled_from([0.0, 0.03]))
def test_commands_converted_at_once_hold_as_tick_by_tick(q_cmd, q_meas, err, backlash):
    """An episode converts all its commands with one joint_from_command and holds each (ServoBank.hold):
    the same bits as update() tick by tick, with or without backlash."""
    dirs = np.where(np.arange(12).reshape(4, 3) % 2 == 0, 1.0, -1.0)
    q_cmd = np.array(q_cmd).reshape(-1, 4, 3)
    q_meas = np.array(q_meas).reshape(4, 3)
    banks = [ServoBank(_params(backlash_rad=backlash), np.full((4, 3), 0.1), dirs, 0.05 * np.array(err).reshape(4, 3))
             for _ in range(2)]
    want = banks[1].joint_from_command(q_cmd)
    for k in range(len(q_cmd)):
        for a, b in zip(banks[0].update(q_cmd[k], q_meas), banks[1].hold(want[k], q_meas)):
            assert a.tobytes() == b.tobytes()
