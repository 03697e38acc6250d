"""``quadsim firmware regen|vectors``: write the generated C headers / test vectors, or --check them."""
from __future__ import annotations

import sys

from quadsim.common.fileio import is_stale, write_atomic
from quadsim.common.fileio import repo_relative
from quadsim.common.resources import checkout_path
from quadsim.firmware.codegen import DEFAULT_GAIT_FILE, regen_command, render_headers, render_vectors
from quadsim.cli.common import add_robot_arg, robot_path


def register(sub) -> None:
    p = sub.add_parser("firmware", help="firmware generators: parameter headers and shared test vectors")
    fsub = p.add_subparsers(dest="firmware_command", metavar="ACTION", required=True)
    r = fsub.add_parser("regen", help="generate firmware/include/robot_params.h, walk_params.h, ws_params_init.h, "
                                      "firmware/board/board.h and the pin table of firmware/README.md")
    add_robot_arg(r)
    r.add_argument("--params", metavar="FILE", default=str(DEFAULT_GAIT_FILE),
                   help="gait parameter YAML (default: gaits/default.yaml)")
    r.add_argument("--variant", metavar="NAME", default=None,
                   help="a registered variant (gaits/variants.yaml), its overrides on top of --params")
    r.add_argument("--board", metavar="FILE", default=None,
                   help="board description YAML for firmware/board/board.h and the README pin table "
                        "(default: firmware/board/board.yaml)")
    r.add_argument("--check", action="store_true", help="exit 1 if a committed header is stale; write nothing")
    r.set_defaults(func=run_regen)
    v = fsub.add_parser("vectors", help="generate the FK/IK/servo, sag-compensation and protocol test vectors of the C tests")
    add_robot_arg(v)
    v.add_argument("--check", action="store_true", help="exit 1 if a committed vectors file is stale; write nothing")
    v.set_defaults(func=run_vectors)


def _write_or_check(files: dict, check: bool, command: str) -> int:
    if check:
        stale = [path for path, text in files.items() if is_stale(path, text)]
        for path in stale:
            print(f"{repo_relative(path)}: stale; regenerate with `{command}`", file=sys.stderr)
        for path in files:
            if path not in stale:
                print(f"{repo_relative(path)}: up to date")
        return 1 if stale else 0
    for path, text in files.items():
        write_atomic(path, text)
        print(f"wrote {repo_relative(path)}")
    return 0


def run_regen(args) -> int:
    checkout_path("firmware", "quadsim firmware regen")
    # Render everything first: a bad input raises InputError before any file is touched.
    return _write_or_check(render_headers(robot_path(args), args.params, args.variant, args.board), args.check,
                           regen_command(args.variant))


def run_vectors(args) -> int:
    checkout_path("firmware", "quadsim firmware vectors")
    return _write_or_check(render_vectors(robot_path(args)), args.check, "quadsim firmware vectors")
