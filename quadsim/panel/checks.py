"""What the panel refuses before it sends, and why the robot refused what it sent, in words. Pure: no I/O.

The robot answers a refused request with one byte (NAK) and no reason; :func:`explain_refusal` finds the
reason the firmware's rules give (the same rules as ``quadsim.firmware.vectors``) from the robot file the
panel was started with. Angles in the GUI are degrees; everything here takes and returns servo angles in
degrees (4, 3) or foot positions in mm (4, 3), body frame (X right, Y up, Z forward), leg order RF RB LF LB.
"""
from __future__ import annotations

import math

import numpy as np

from quadsim.model import kinematics
from quadsim.firmware.vectors import OFFSET_MAX_RAD, TURN_MAX_RAD, WALK_MAX_DM
from quadsim.model.robot import LEG_NAMES, Robot

JOINT_NAMES = ("coxa", "femur", "tibia")
KIND_WORDS = {"joints": "set joints", "offsets": "set offsets", "positions": "set positions"}


def servo_limits_deg(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper), each (4, 3) deg: the servo limits of the robot file."""
    lo = np.degrees([robot.leg(n).lower_arr for n in LEG_NAMES])
    hi = np.degrees([robot.leg(n).upper_arr for n in LEG_NAMES])
    return lo, hi


def _where(i: int, j: int) -> str:
    return f"{LEG_NAMES[i].upper()} {JOINT_NAMES[j]}"


def check_table(robot: Robot, kind: str, values) -> str | None:
    """Why ``values`` (4, 3) of table ``kind`` ("joints" deg, "offsets" deg, "positions" mm) must not be
    sent, or None when they may. Joints outside the servo limits and offsets beyond a half servo range are
    refused here; a position's reach is the robot's to judge (it refuses what its kinematics cannot reach)."""
    v = np.asarray(values, dtype=float).reshape(4, 3)
    bad = np.argwhere(~np.isfinite(v))
    if len(bad):
        i, j = bad[0]
        return f"{_where(i, j) if kind != 'positions' else LEG_NAMES[i].upper() + ' ' + 'xyz'[j]}: not a number"
    if kind == "joints":
        lo, hi = servo_limits_deg(robot)
        for i, j in np.argwhere((v < lo) | (v > hi)):
            return (f"{_where(i, j)}: {v[i, j]:g} deg is outside the servo limits "
                    f"[{lo[i, j]:g}, {hi[i, j]:g}] deg; nothing sent")
    if kind == "offsets":
        limit_deg = math.degrees(OFFSET_MAX_RAD)
        for i, j in np.argwhere(np.abs(v) > limit_deg):
            return f"{_where(i, j)}: offset {v[i, j]:g} deg is beyond +-{limit_deg:g} deg; nothing sent"
    return None


def check_amount(command: str, amount: float) -> str | None:
    """Why a walk (dm) or turn (deg) ``amount`` must not be sent, or None."""
    if not math.isfinite(amount):
        return f"{command}: not a number"
    limit = WALK_MAX_DM if command == "walk" else math.degrees(TURN_MAX_RAD)
    unit = "dm" if command == "walk" else "deg"
    if abs(amount) > limit:
        return f"{command}: {amount:g} {unit} is beyond the robot's +-{limit:g} {unit} at once; nothing sent"
    return None


def explain_refusal(robot: Robot, command: str, values=None) -> str:
    """The refusal of ``command`` ("set joints", "set offsets", "set positions", "walk", "turn", "stop")
    with the values sent (deg (4, 3) for angles, mm (4, 3) for positions, dm or deg for walk and turn), in
    words: what was refused and the firmware rule it broke. The robot's state is unchanged by a refusal."""
    head = f"The robot refused {command}"
    tail = "; nothing changed on the robot."
    kind = command.removeprefix("set ")
    if command.startswith("set ") and values is not None:
        why = check_table(robot, kind, values)
        if why:
            return f"{head}: {why.removesuffix('; nothing sent')}{tail}"
        if kind == "positions":
            v = np.asarray(values, dtype=float).reshape(4, 3)
            far = []
            for i, name in enumerate(LEG_NAMES):
                try:
                    kinematics.solve(robot.leg(name), v[i], knee="up")
                except kinematics.UnreachableError:
                    far.append(f"the {name.upper()} foot at ({v[i, 0]:g}, {v[i, 1]:g}, {v[i, 2]:g}) mm")
            if far:
                return (f"{head}: {' and '.join(far)} {'is' if len(far) == 1 else 'are'} out of the leg's reach "
                        f"or need{'s' if len(far) == 1 else ''} a servo beyond its limits{tail}")
        return (f"{head}: its robot file differs from this panel's ({robot.source}): a value outside the "
                f"robot's own limits{tail}")
    if command in ("walk", "turn") and values is not None:
        why = check_amount(command, float(values))
        if why:
            return f"{head}: {why.removesuffix('; nothing sent')}{tail}"
        return (f"{head}: its queue of walks and turns is full; press Stop, or wait until it has walked "
                f"what it holds{tail}")
    return f"{head}: the robot does not know the command{tail}"
