"""The SG-90 servo model, pure part: command -> joint target, calibration, backlash, the torque law.

No pybullet here; :mod:`quadsim.sim.pybullet_engine` holds :meth:`ServoBank.update`'s targets for 20 ms and applies
:func:`servo_torque_nm` to every joint at every physics step.

Angles are radians, shape (4, 3) in leg order RF RB LF LB and joint order coxa, femur, tibia.
Chain from the firmware's commanded servo angle ``q_cmd`` to the physical joint:

- pulse angle (what the PWM asks of the servo): ``s = dir * (q_cmd + offset)``, clipped to the
  servo's range (the firmware calibration of docs/spec.md, Servo calibration; ``assembly`` in the robot file);
- the horn is mounted so that the calibration undoes the mounting exactly, plus a residual
  ``true_error`` (a scenario's "true assembly error"): ``joint = dir * s - offset + true_error``.
  So with the nominal calibration and no error, ``joint = q_cmd``;
- a ``correction`` the builder measured afterwards (foot leveling, :mod:`quadsim.model.leveling`) is added
  to the firmware's offsets but not to the mounting: ``s = dir * (q_cmd + offset + correction)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadsim.model.robot import LEG_NAMES, Robot

# Inside the backlash gap the gear train only transmits friction: this fraction of the stall torque.
BACKLASH_FREE_TORQUE_FRACTION = 0.05


@dataclass(frozen=True)
class ServoParams:
    """One SG-90 (all twelve are the same). Torque N m, speed rad/s, angles rad, rates Hz."""

    stall_torque_nm: float
    no_load_speed_rad_s: float
    position_gain_per_s: float
    deadband_rad: float
    backlash_rad: float
    update_hz: float
    armature_kgm2: float  # rotor inertia reflected through the gears, about the output axis
    derivative_time_s: float  # the controller's rate feedback: it drives on e - T_d * omega
    lower: tuple  # servo range (3,), rad
    upper: tuple

    @classmethod
    def from_robot(cls, robot: Robot, torque_scale: float = 1.0, backlash_rad: float | None = None) -> "ServoParams":
        sv = robot.servo
        return cls(
            stall_torque_nm=sv.stall_torque_nm * float(torque_scale),
            no_load_speed_rad_s=sv.no_load_speed_rad_s,
            position_gain_per_s=sv.position_gain_per_s,
            deadband_rad=sv.deadband_rad,
            backlash_rad=sv.backlash_rad if backlash_rad is None else float(backlash_rad),
            update_hz=sv.update_hz,
            armature_kgm2=sv.armature_kgm2,
            derivative_time_s=sv.derivative_time_s,
            lower=tuple(sv.lower),
            upper=tuple(sv.upper),
        )


def servo_torque_nm(target, q, omega, tau_max, band_rad: float, omega0: float, derivative_s: float,
                    deadband_rad: float) -> np.ndarray:
    """The SG-90's output torque (N m): a DC motor behind a proportional controller with a deadband.

    The controller drives on the error e = target - q - T_d * omega (rate feedback); inside half the
    deadband it does not drive at all, beyond it the drive grows over the proportional band and
    saturates; back-EMF takes torque away with speed:
    tau = tau_max * (clip(dz(e) / band, -1, 1) - omega / omega0), dz(e) = sign(e) max(|e| - db/2, 0).
    Arrays of any matching shape, rad and rad/s.
    """
    e = target - q - derivative_s * omega
    drive = np.minimum(np.maximum((np.abs(e) - 0.5 * deadband_rad) / band_rad, 0.0), 1.0)
    return tau_max * (np.copysign(drive, e) - omega / omega0)


def proportional_band_rad(params: ServoParams) -> float:
    """Error (rad) at which the servo's drive saturates: omega_0 / gain.

    Inside it the drive is proportional, so a free joint closes its error at ``position_gain_per_s``
    while a loaded one yields: the holding stiffness is stall torque / band (N m/rad).
    """
    return params.no_load_speed_rad_s / params.position_gain_per_s


class ServoBank:
    """The twelve servos' state: the target each holds between 50 Hz updates.

    ``offset``/``direction``: the firmware calibration (4, 3); ``true_error``: residual assembly error
    (4, 3) rad, added to the joint; ``correction``: (4, 3) rad the firmware adds to its offsets on top
    of the mounting's (a later calibration, such as foot leveling).
    """

    def __init__(self, params: ServoParams, offset=None, direction=None, true_error=None, correction=None):
        self.params = params
        self.offset = np.zeros((4, 3)) if offset is None else np.asarray(offset, dtype=float).reshape(4, 3)
        self.correction = (np.zeros((4, 3)) if correction is None
                           else np.asarray(correction, dtype=float).reshape(4, 3))
        self.direction = np.ones((4, 3)) if direction is None else np.asarray(direction, dtype=float).reshape(4, 3)
        self.true_error = np.zeros((4, 3)) if true_error is None else np.asarray(true_error, dtype=float).reshape(4, 3)
        self._lower = np.broadcast_to(np.asarray(params.lower, dtype=float), (4, 3))
        self._upper = np.broadcast_to(np.asarray(params.upper, dtype=float), (4, 3))
        self.target = None  # (4, 3) joint target held by the servo, rad
        self.force = np.full((4, 3), params.stall_torque_nm)

    @classmethod
    def from_robot(cls, robot: Robot, params: ServoParams, true_error=None, correction=None) -> "ServoBank":
        off = np.array([robot.assembly[n].offset for n in LEG_NAMES], dtype=float)
        dirs = np.array([robot.assembly[n].direction for n in LEG_NAMES], dtype=float)
        return cls(params, off, dirs, true_error, correction)

    def joint_from_command(self, q_cmd) -> np.ndarray:
        """Joint angle (4, 3) rad the servo would settle at for firmware angles ``q_cmd`` (4, 3)."""
        fw_offset = self.offset + self.correction
        s = np.clip(self.direction * (np.asarray(q_cmd, dtype=float) + fw_offset), self._lower, self._upper)
        return self.direction * s - self.offset + self.true_error

    def reset(self, q_cmd) -> np.ndarray:
        """Hold ``q_cmd`` with no deadband history; returns the joint target (4, 3)."""
        self.target = self.joint_from_command(q_cmd)
        self.force = np.full((4, 3), self.params.stall_torque_nm)
        return self.target

    def update(self, q_cmd, q_meas) -> tuple[np.ndarray, np.ndarray]:
        """A 50 Hz servo frame: new (target (4, 3) rad, max torque (4, 3) N m) from the command and the
        measured joint angles (4, 3) rad.

        Backlash (width b): the output floats within +-b/2 of the gear's position; the motor holds the
        gap edge nearest to the output, and inside the gap only a friction torque acts.
        """
        return self.hold(self.joint_from_command(q_cmd), q_meas)

    def hold(self, want, q_meas) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`update` for a joint target ``want`` (4, 3) rad that :meth:`joint_from_command` gave
        (an episode converts all its commands at once)."""
        p = self.params
        # The deadband acts on the error inside the servo's loop (servo_torque_nm), not on the command.
        self.target = want
        if p.backlash_rad > 0.0:
            q_meas = np.asarray(q_meas, dtype=float).reshape(4, 3)
            half = 0.5 * p.backlash_rad
            rel = q_meas - self.target
            inside = np.abs(rel) < half
            hold = self.target + np.clip(rel, -half, half)
            self.force = np.where(inside, BACKLASH_FREE_TORQUE_FRACTION * p.stall_torque_nm, p.stall_torque_nm)
            return hold, self.force
        return self.target, self.force


def servo_command_from_ticks(robot: Robot, bank: "ServoBank", ticks) -> np.ndarray:
    """The command (4, 3) rad to give :class:`ServoBank` so its servos hold what PWM compare values
    ``ticks`` (4, 3) ask for: ticks -> pulse (us) -> pulse angle, then the bank's calibration model undone."""
    pulse_us = np.asarray(ticks, dtype=float) * 1e6 / robot.pwm_timer_tick_hz
    lo, hi = robot.servo.pulse_min_us, robot.servo.pulse_max_us
    pulse_angle_rad = (pulse_us - 0.5 * (lo + hi)) * math.pi / (hi - lo)
    # The bank turns a command c into the pulse angle dir * (c + offset); dir is +-1, so this inverts it.
    return bank.direction * pulse_angle_rad - bank.offset
