"""``quadsim robustness VARIANTS.yaml --gait turn --out DIR``: the comparison, one scenario factor at a time."""
from __future__ import annotations

import sys

from quadsim.cli.common import add_batch_args, check_batch_inputs, report_check
from quadsim.cli.compare_cmd import add_yes_arg


def register(sub) -> None:
    p = sub.add_parser("robustness", help="pass rates with one scenario factor drawn at a time (which imperfection breaks a gait)")
    add_batch_args(p, "results folder, one comparison per factor group; rerunning resumes", 20,
                   "scenarios per variant and group; 0 is nominal (default: 20)")
    add_yes_arg(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from quadsim.studies.batch import check_batch_size
    from quadsim.common.interrupt import stop_on_signals
    from quadsim.studies.robustness import GROUPS

    with stop_on_signals():  # SIGINT/SIGTERM: one line, exit 130/143, every finished episode kept
        check_batch_size(args.variants_file, args.scenarios, len(GROUPS), yes=args.yes)  # before expanding
        return _run(args)


def _run(args) -> int:
    from analysis.passrate import percent_range
    from quadsim.studies.robustness import GROUPS, robustness, stale_robustness

    check_batch_inputs(args)
    common = dict(amount=args.amount, scenarios=args.scenarios, seed=args.seed, physics_hz=args.physics_hz,
                  thresholds_file=args.thresholds, ranges_file=args.scenario_ranges,
                  contact_sampling=args.contact_sampling, robot_file=args.robot, engine=args.engine, self_collision=args.self_collision)
    if args.check:
        why = stale_robustness(args.variants_file, args.gait, args.out, **common)
        return report_check(why, args.out, "robustness")
    by_group = robustness(args.variants_file, args.gait, args.out, workers=args.workers, scheduler=args.scheduler,
                          progress=not args.no_progress, reuse=args.reuse, **common)
    for row in by_group["all"]:
        v = row["variant"]
        cells = "  ".join(f"{g} {r['passed']}/{r['episodes']} ({percent_range((r['pass_rate_low'], r['pass_rate_high']))})"
                          for g in GROUPS for r in by_group[g] if r["variant"] == v)
        print(f"{v:<24} {cells}")
    print(f"wrote {args.out}/summary.csv and summary.md", file=sys.stderr)
    return 0
