"""``quadsim report``: run one episode (or load a saved log) and write report.json, report.md and plots."""
from __future__ import annotations

import math
from pathlib import Path

from quadsim.common.errors import InputError
from quadsim.cli.common import (add_episode_args, add_gait_arg, add_log_arg, add_thresholds_arg, check_output_dir,
                                check_source_stance, episode_source, report_check, resolve_gait)


def register(sub) -> None:
    p = sub.add_parser("report", help="simulate a gait and write its balance/slip report (json, md, plots)")
    add_gait_arg(p, old_positional=True)
    add_episode_args(p)
    p.add_argument("--controller", choices=("python", "firmware"), default="python",
                   help="python: the WalkScript port; firmware: the C firmware (host build)")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    add_thresholds_arg(p)
    p.add_argument("--threshold", metavar="NAME=VALUE", action="append", default=[],
                   help="override one pass threshold (repeatable; applied after --thresholds)")
    p.add_argument("--from-log", metavar="FILE", default=None, dest="from_log",
                   help="analyse a saved episode log (.npz) instead of simulating")
    add_log_arg(p, into_out=True)
    p.add_argument("--strict", action="store_true", help="exit 1 when the verdict is fail")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if the files in --out differ from a fresh run (committed reports)")
    p.set_defaults(func=run)


def _thresholds(args):
    from analysis.thresholds import Thresholds, load_thresholds, parse_assignments, with_overrides

    th = load_thresholds(args.thresholds) if args.thresholds else Thresholds()
    return with_overrides(th, parse_assignments(args.threshold), "--threshold", from_text=True)


def _episode(args):
    from quadsim.sim.log import EpisodeLog

    if args.from_log:
        for name in ("variants", "scenario", "scenario_ranges", "level_feet"):
            if getattr(args, name) is not None:
                raise InputError(f"--{name.replace('_', '-')}", name, "cannot be combined with --from-log "
                                 "(the saved log is the episode)")
        if not Path(args.from_log).is_file():  # a FIFO or a device would block or read for ever
            raise InputError(args.from_log, "--from-log", "cannot read: not a regular file")
        try:
            return EpisodeLog.load(args.from_log)
        except (OSError, ValueError, KeyError) as exc:
            raise InputError(args.from_log, "(file)", f"cannot read episode log: {exc}") from None
    if args.amount is not None:
        from quadsim.gait.walk import check_amount

        check_amount(args.gait, args.amount)
    if args.friction is not None and not (math.isfinite(args.friction) and args.friction > 0):
        raise InputError("--friction", "friction", f"must be a finite number > 0, got {args.friction}")
    source = episode_source(args)
    check_source_stance(args, source)
    from quadsim.sim.episode import run_episode  # imports pybullet; only when simulating

    return run_episode(robot_file=args.robot, gait=args.gait, amount=args.amount, friction=args.friction,
                       seed=args.seed, physics_hz=args.physics_hz, controller=args.controller,
                       contact_sampling=args.contact_sampling, engine=args.engine, self_collision=args.self_collision, **source)


def run(args) -> int:
    from analysis.report import build_report, check_report_folder, stale_report_files, write_report

    resolve_gait(args)
    th = _thresholds(args)  # a bad thresholds file fails before a long simulation
    if not args.check:
        check_output_dir(args.out, "--out")  # and so does a folder the report could not be written to
        check_report_folder(args.out)  # or one holding other files, which replacing it would delete
    log = _episode(args)
    report = build_report(log, th)
    out = Path(args.out)
    if args.check:
        return report_check([f"{p}: stale" for p in stale_report_files(report, log, out)], out,
                            f"report --gait {args.gait} --out {args.out}")
    # A log read from the folder is this report's episode: it stays (the new folder replaces the old whole).
    from_here = args.from_log is not None and Path(args.from_log).resolve() == (out / "episode.npz").resolve()
    paths = write_report(report, log, out, save_log=args.log or from_here)  # all at once: old or new
    s = report["summary"]
    print(f"{report['gait']} ({report['variant']}): {s['verdict'].upper()}")
    for f in s["failures"]:
        print(f"  - {f}")
    print(f"min stability margin {s['min_stability_margin_mm']} mm, total slip {s['total_slip_mm']} mm, "
          f"commanded {s['commanded']} {s['goal_unit']}, achieved {s['achieved']} {s['goal_unit']}")
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return 1 if args.strict and s["verdict"] != "pass" else 0
