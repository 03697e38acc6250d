"""A plain-data summary of a robot file (what ``quadsim robot`` prints)."""
from __future__ import annotations

import math

import numpy as np

from quadsim.model import kinematics
from quadsim.model.robot import JOINT_NAMES, LEG_NAMES, Robot


def robot_summary(robot: Robot) -> dict:
    """Masses (g, kg), stand height (mm), servo limits (deg) and per-leg reach (mm)."""
    centred = np.zeros((4, 3))
    feet = kinematics.feet_from_servos(robot, centred)
    # The tip point is the foot sphere's centre, so the floor is one radius below it.
    stand_height = float(-feet[:, 1].mean()) + robot.foot_radius_mm
    legs = {}
    for n in LEG_NAMES:
        g = robot.leg(n)
        lo, hi = kinematics.reach_annulus_mm(g, -stand_height + robot.foot_radius_mm)
        legs[n] = {
            "max_stretch_mm": g.d1_mm + math.hypot(g.d2_mm + g.d3_mm, g.d3x_mm),
            "reach_at_stand_height_mm": [lo, hi],
            "foot_with_servos_centred_mm": [float(v) for v in feet[LEG_NAMES.index(n)]],
        }
    sv = robot.servo
    return {
        "name": robot.name,
        "source": robot.source,
        "total_mass_kg": robot.total_mass_kg,
        "mass_breakdown_g": robot.mass_breakdown_g(),
        "stand_height_mm": stand_height,
        "stand_belly_clearance_mm": stand_height - robot.belly_below_origin_mm,
        "servo_limits_deg": {j: [math.degrees(sv.lower[i]), math.degrees(sv.upper[i])] for i, j in enumerate(JOINT_NAMES)},
        "servo": {
            "stall_torque_nm": sv.stall_torque_nm,
            "no_load_speed_rad_s": sv.no_load_speed_rad_s,
            "deadband_deg": math.degrees(sv.deadband_rad),
            "update_hz": sv.update_hz,
            "mass_g": sv.mass_g,
        },
        "legs": legs,
    }
