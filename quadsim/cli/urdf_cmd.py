"""``quadsim urdf``: write urdf/quadruped.urdf from the xacro and the robot file, or --check it."""
from __future__ import annotations

import sys
from pathlib import Path

from quadsim.common.fileio import is_stale, repo_relative, write_atomic
from quadsim.model.urdfgen import URDF_FILE, render_urdf
from quadsim.cli.common import add_robot_arg, robot_path


def register(sub) -> None:
    p = sub.add_parser("urdf", help="generate urdf/quadruped.urdf (or --check that it is current)")
    add_robot_arg(p)
    p.add_argument("--out", metavar="FILE", default=str(URDF_FILE), help="output URDF (default: urdf/quadruped.urdf)")
    p.add_argument("--check", action="store_true", help="exit 1 if the file on disk is stale; write nothing")
    p.set_defaults(func=run)


def run(args) -> int:
    text = render_urdf(robot_path(args))
    out = Path(args.out)
    if args.check:
        if is_stale(out, text):
            print(f"{repo_relative(out)}: stale; regenerate with `quadsim urdf`", file=sys.stderr)
            return 1
        print(f"{repo_relative(out)}: up to date")
        return 0
    write_atomic(out, text)
    print(f"wrote {repo_relative(out)}")
    return 0
