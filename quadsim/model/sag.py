"""Sag compensation: command each stance leg a little past its target so that it sags onto it.

An SG-90 holds its angle with a finite stiffness (stall torque over its proportional band), so a leg
carrying load ends short of the commanded pose. With four feet down the stance is statically
indeterminate: as the body moves, the loads shift between the legs, the sags change, and the feet
(held by friction) are pushed sideways until they slide. If every stance leg is commanded the angle
at which it will sag exactly onto its target under the load it is planned to carry, the loads need
no sideways forces at all.

Pure numpy. Thesis frame (X right, Y up, Z forward), mm, N, N m, rad; leg order RF RB LF LB.
"""
from __future__ import annotations

import numpy as np

from quadsim.model import kinematics
from quadsim.model.robot import LEG_NAMES, Robot

G_M_S2 = 9.81
# A planned load below this fraction of the total is none: with the centre on a diagonal the third
# foot's comes out at 1e-16 N in float64 and 0 or 1e-7 N in float32, and the half-deadband takes its sign.
LOAD_FLOOR_FRACTION = 1e-4


def stance_loads_n(feet_mm, weights, weight_n: float, com_xz_mm=(0.0, 0.0)) -> np.ndarray:
    """Vertical load (N) on each foot (..., 4): the weighted least-norm split of the weight that puts
    the centre of pressure under the CoM (minimise sum f^2 / w); a foot of weight 0 carries nothing,
    none is negative, and one below LOAD_FLOOR_FRACTION of the total carries nothing (the rest is renormalised).

    feet_mm (..., 4, 3) body frame; weights (..., 4) in [0, 1] (or stance bools); com_xz_mm: the CoM's
    (X, Z) in the body frame.
    """
    feet = np.asarray(feet_mm, dtype=float)
    w = np.asarray(weights, dtype=float)
    # Rows: sum F = W, sum F x = W xc, sum F z = W zc; scaled columns give the weighted solution.
    a = np.stack([np.ones(feet.shape[:-1]), feet[..., 0] - com_xz_mm[0], feet[..., 2] - com_xz_mm[1]], axis=-2)
    sw = np.sqrt(w)
    b = np.zeros(feet.shape[:-2] + (3,))
    b[..., 0] = weight_n
    f = sw * np.einsum("...ij,...j->...i", np.linalg.pinv(a * sw[..., None, :]), b)
    f = np.where(w > 0, np.maximum(f, 0.0), 0.0)
    f = np.where(f > LOAD_FLOOR_FRACTION * f.sum(axis=-1, keepdims=True), f, 0.0)
    total = f.sum(axis=-1, keepdims=True)
    return np.where(total > 0, f * weight_n / np.where(total > 0, total, 1.0), 0.0)


def holding_torques_nm(robot: Robot, q, loads_n) -> np.ndarray:
    """Motor torques (..., 4, 3) N m that hold each leg against a vertical ground force ``loads_n``.

    With the ground pushing the foot up by F, tau = -J^T (0, F, 0); only the femur and tibia rows
    of the foot's Y Jacobian are non-zero: (0, C23 d3 + C2 d2, C23 d3) * F.
    """
    q = np.asarray(q, dtype=float)
    loads = np.asarray(loads_n, dtype=float)
    tau = np.zeros(q.shape)
    for i, n in enumerate(LEG_NAMES):
        g = robot.leg(n)
        t2 = q[..., i, 1] + g.alpha[1]
        t23 = t2 + q[..., i, 2] + g.alpha[2]
        c23d3 = np.cos(t23) * g.d3_mm
        tau[..., i, 1] = loads[..., i] * (c23d3 + np.cos(t2) * g.d2_mm) / 1000.0
        tau[..., i, 2] = loads[..., i] * c23d3 / 1000.0
    return tau


def servo_stiffness_nm_per_rad(robot: Robot) -> float:
    """Holding stiffness of the servo model: stall torque over the proportional band."""
    sv = robot.servo
    return sv.stall_torque_nm * sv.position_gain_per_s / sv.no_load_speed_rad_s


def foot_compliance_mm_per_n(robot: Robot, q) -> np.ndarray:
    """How each foot gives under a force on it: C (..., 4, 3, 3) mm/N, body frame, at servo angles q
    (..., 4, 3) rad; a force F (N) on foot i moves it by C[i] @ F (mm) with the body held.

    Each joint yields tau / k (k: :func:`servo_stiffness_nm_per_rad`, the same for all twelve), so
    C = J J^T / k with J the foot Jacobian. Linear, outside the deadband (inside it a joint is free
    for half the deadband either way)."""
    q = np.asarray(q, dtype=float)
    j = np.stack([kinematics.jacobian_mm_per_rad(robot.leg(n), kinematics.joint_from_servo(robot.leg(n), q[..., i, :]))
                  for i, n in enumerate(LEG_NAMES)], axis=-3)
    # J is mm/rad: torque from a force is J^T F in N mm, hence the 1000 against k in N m/rad.
    return np.einsum("...ij,...kj->...ik", j, j) / (1000.0 * servo_stiffness_nm_per_rad(robot))


def horizontal_sag_mm_per_n(robot: Robot, q) -> np.ndarray:
    """How far (..., 4) mm each loaded foot would move sideways per newton of vertical load, at servo
    angles q (..., 4, 3) rad: what friction must hold, and what a load change on that foot releases.

    Standing on four feet, the legs' sideways give under their share of the weight cannot all follow
    one rigid body, so the floor holds it as sideways force (the standing friction use). Where the
    femur's and the tibia's sideways give cancel, a foot gives straight down and needs none.
    hypot(C_xy, C_zy) of :func:`foot_compliance_mm_per_n`."""
    c = foot_compliance_mm_per_n(robot, q)
    return np.hypot(c[..., 0, 1], c[..., 2, 1])


def expected_sag_rad(robot: Robot, q, feet_mm, stance) -> np.ndarray:
    """How far (..., 4, 3) rad each joint will yield under its planned load: the holding torque over
    the servo stiffness, plus half the deadband (inside it the servo does not drive at all)."""
    loads = stance_loads_n(feet_mm, stance, robot.total_mass_kg * G_M_S2)
    tau = holding_torques_nm(robot, q, loads)
    return tau / servo_stiffness_nm_per_rad(robot) + np.sign(tau) * 0.5 * robot.servo.deadband_rad


def compensate(robot: Robot, q, feet_mm, stance, gain: float = 1.0) -> np.ndarray:
    """Servo commands (..., 4, 3) rad: ``q`` plus ``gain`` times the sag each leg's planned load causes.

    feet_mm (..., 4, 3): the controller's foot targets (body frame); stance (..., 4): its planned
    stance feet. A stepping leg sheds its load at once: measured, that slips less than fading it out
    over the first millimetres of the lift.
    """
    q = np.asarray(q, dtype=float)
    if gain == 0.0:
        return q.copy()
    return q + gain * expected_sag_rad(robot, q, feet_mm, stance)


# A planned coxa change below this (rad) per tick is holding still: well above float32 noise (~1e-7),
# so the C port and this agree on the sign where a coxa reverses.
COXA_MOTION_EPS_RAD = 1e-4


class CoxaDeadband:
    """Deadband compensation of the coxa joints, one control tick at a time.

    An SG-90 stops driving once it is within half its deadband of the command, so a joint that moved
    comes to rest short of its target on the side it came from. For the femur and tibia the planned
    load decides the side (the sag term above); the coxa turns about a vertical axis and holds no
    load, so this commands each coxa ``gain`` x deadband / 2 further in the direction of its last
    planned motion (no offset before it first moves). Without it a rotation-wave turn loses about 1
    deg per cycle. firmware/src/fw_state.c (fw_command) does the same in float32.
    """

    def __init__(self, robot: Robot, gain: float, q_plan_start):
        self.offset_rad = float(gain) * 0.5 * robot.servo.deadband_rad
        self.prev_rad = np.array(np.asarray(q_plan_start, dtype=float)[:, 0])
        self.sign = np.zeros(4)

    def __call__(self, q_plan, q_cmd) -> np.ndarray:
        """``q_cmd`` (4, 3) rad with the coxa offsets for this tick's planned angles ``q_plan`` (4, 3)."""
        coxa = np.asarray(q_plan, dtype=float)[:, 0]
        d = coxa - self.prev_rad
        self.sign = np.where(np.abs(d) > COXA_MOTION_EPS_RAD, np.sign(d), self.sign)
        self.prev_rad = coxa.copy()
        out = np.array(q_cmd, dtype=float)
        out[:, 0] += self.offset_rad * self.sign
        return out


def deadband_compensate(robot: Robot, q_cmd, q_plan, gain: float) -> np.ndarray:
    """:class:`CoxaDeadband` over a whole plan: ``q_cmd`` and ``q_plan`` (N, 4, 3) rad, tick 0 the
    pose held before the command."""
    q_cmd = np.asarray(q_cmd, dtype=float)
    if gain == 0.0 or len(q_cmd) == 0:
        return q_cmd.copy()
    comp = CoxaDeadband(robot, gain, q_plan[0])
    return np.array([comp(qp, qc) for qp, qc in zip(q_plan, q_cmd)])
