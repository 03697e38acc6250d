"""The ``quadsim`` command line: parses, calls the library, prints. Nothing runs at import."""
from __future__ import annotations

import argparse
import importlib
import sys

from quadsim import __version__
from quadsim.cli.common import HelpFormatter
from quadsim.common.errors import InputError
from quadsim.common.interrupt import Interrupted

# Each module defines register(subparsers); its parser sets ``func(args) -> int``.
COMMAND_MODULES = (
    "quadsim.cli.robot_cmd",
    "quadsim.cli.urdf_cmd",
    "quadsim.cli.compare_cmd",
    "quadsim.cli.tune_cmd",
    "quadsim.cli.robustness_cmd",
    "quadsim.cli.run_cmd",
    "quadsim.cli.firmware_cmd",
    "quadsim.cli.report_cmd",
    "quadsim.cli.client_cmd",
    "quadsim.cli.serve_cmd",
    "quadsim.cli.trim_cmd",
    "quadsim.cli.level_cmd",
    "quadsim.cli.validate_cmd",
    "quadsim.cli.crosscheck_cmd",
    "quadsim.cli.panel_cmd",
    "quadsim.cli.variants_cmd",
)

DESCRIPTION = ("Simulate the 2018 thesis quadruped in PyBullet, study its gaits and generate its firmware's "
               "parameters.")


class Parser(argparse.ArgumentParser):
    """argparse with a bad argument reported as one line (exit 2), like every other bad input, and
    every option's default in its help."""

    def __init__(self, *a, **kw):
        kw.setdefault("formatter_class", HelpFormatter)
        super().__init__(*a, **kw)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="quadsim", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"quadsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"quadsim: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        if exc.filename is None:
            raise
        # A file or folder the user named cannot be read or written: one line, like bad input.
        print(f"quadsim: error: {exc.filename}: cannot read or write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except Interrupted as exc:
        print(f"quadsim: interrupted by {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("quadsim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
