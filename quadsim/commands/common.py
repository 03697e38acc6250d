"""Arguments shared by several subcommands."""
from __future__ import annotations

from ..robot import DEFAULT_ROBOT_FILE


def add_robot_arg(p) -> None:
    p.add_argument("--robot", metavar="FILE", default=str(DEFAULT_ROBOT_FILE),
                   help="robot description YAML (default: urdf/robot.yaml)")
