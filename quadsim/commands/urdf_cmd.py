"""``quadsim urdf``: write urdf/quadruped.urdf from the xacro and the robot file, or --check it."""
from __future__ import annotations

import sys
from pathlib import Path

from ..fileio import is_stale, write_atomic
from ..urdfgen import URDF_FILE, render_urdf
from .common import add_robot_arg


def register(sub) -> None:
    p = sub.add_parser("urdf", help="generate urdf/quadruped.urdf (or --check that it is current)")
    add_robot_arg(p)
    p.add_argument("--out", metavar="FILE", default=str(URDF_FILE), help="output URDF (default: urdf/quadruped.urdf)")
    p.add_argument("--check", action="store_true", help="exit 1 if the file on disk is stale; write nothing")
    p.set_defaults(func=run)


def run(args) -> int:
    text = render_urdf(args.robot)
    out = Path(args.out)
    if args.check:
        if is_stale(out, text):
            print(f"{out}: stale; regenerate with `quadsim urdf`", file=sys.stderr)
            return 1
        print(f"{out}: up to date")
        return 0
    write_atomic(out, text)
    print(f"wrote {out}")
    return 0
