"""``quadsim robot``: the summary a person wants before simulating."""
from __future__ import annotations

import json
import math

from quadsim.model.robot import JOINT_NAMES, LEG_NAMES, load_robot
from quadsim.model.summary import robot_summary
from quadsim.cli.common import add_robot_arg, robot_path


def register(sub) -> None:
    p = sub.add_parser("robot", help="print the robot summary: mass, reach, servo limits")
    add_robot_arg(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    s = robot_summary(load_robot(robot_path(args)))
    if args.json:
        print(json.dumps(s, indent=2, sort_keys=True))
        return 0
    print(f"robot {s['name']} ({s['source']})")
    print(f"total mass: {s['total_mass_kg'] * 1000:.1f} g")
    for k, v in s["mass_breakdown_g"].items():
        print(f"  {k:<12} {v:7.1f} g")
    print(f"stand height with servos centred: {s['stand_height_mm']:.1f} mm (body origin above floor), "
          f"belly clearance {s['stand_belly_clearance_mm']:.1f} mm")
    print("servo limits (deg):", ", ".join(
        f"{j} [{s['servo_limits_deg'][j][0]:.0f}, {s['servo_limits_deg'][j][1]:.0f}]" for j in JOINT_NAMES))
    sv = s["servo"]
    print(f"servo: stall {sv['stall_torque_nm']} N m, {sv['no_load_speed_rad_s']} rad/s, "
          f"deadband {sv['deadband_deg']:.2f} deg, {sv['update_hz']:.0f} Hz")
    print("reach from the first servo axis, feet at stand height (mm):")
    for n in LEG_NAMES:
        r = s["legs"][n]
        lo, hi = r["reach_at_stand_height_mm"]
        print(f"  {n.upper()}: max stretch {r['max_stretch_mm']:.1f}, at stand height "
              + (f"{lo:.1f} .. {hi:.1f}" if math.isfinite(lo) else "unreachable"))
    return 0
