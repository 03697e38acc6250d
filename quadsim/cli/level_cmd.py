"""``quadsim level --heights RF RB LF LB --out ROBOT.yaml``: four measured foot heights -> servo offsets."""
from __future__ import annotations

import sys

from quadsim.cli.common import add_robot_arg, add_variant_args, robot_path, check_gait_stance, check_output_file, gait_params


def register(sub) -> None:
    p = sub.add_parser("level", help="turn four measured foot heights into corrected servo assembly offsets")
    p.add_argument("--heights", metavar="MM", type=float, nargs=4, required=True,
                   help="each foot's height above the table, mm (+ above, - below), RF RB LF LB, with the body "
                        "on a block belly_y_mm tall and the legs in the rest stance the robot powers up in")
    add_robot_arg(p)
    add_variant_args(p, variants_file=True, what="gait variant whose rest stance was measured")
    p.add_argument("--out", metavar="FILE", required=True,
                   help="robot file to write: --robot with the corrected offsets (may be --robot itself), for "
                        "`quadsim firmware regen --robot FILE`")
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from quadsim.common.fileio import write_atomic
    from quadsim.gait.walk import rest_stance
    from quadsim.model.leveling import check_heights, format_deg, level_offsets_rad, robot_text_with_offsets
    from quadsim.model.robot import LEG_NAMES, load_robot

    heights = check_heights(args.heights, "--heights")
    check_output_file(args.out, "--out")
    params = gait_params(args)
    check_gait_stance(args, params)
    robot_file = robot_path(args)
    robot = load_robot(robot_file)
    correction_deg = np.degrees(level_offsets_rad(robot, rest_stance(params), heights))
    old_deg = np.degrees([robot.assembly[n].offset for n in LEG_NAMES])
    with open(robot_file, encoding="utf-8") as f:
        text = robot_text_with_offsets(f.read(), str(robot_file), old_deg + correction_deg)
    write_atomic(args.out, text)
    written = load_robot(args.out)  # what was written reads back as a robot file
    for name, h, c, new in zip(LEG_NAMES, heights, correction_deg, old_deg + correction_deg):
        print(f"{name.upper()}: foot {h:+.2f} mm -> offsets {format_deg(c, '+')} deg (now {format_deg(new)})")
    rad = " ".join(f"{round(float(v), 6) + 0.0:g}" for n in LEG_NAMES for v in written.assembly[n].offset)
    print(f"wrote {args.out}; next: `quadsim firmware regen --robot {args.out}`, or to try it on the running "
          f"firmware first: `quadsim client --port PORT set offsets {rad}`", file=sys.stderr)
    return 0
