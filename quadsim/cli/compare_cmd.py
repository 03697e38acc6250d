"""``quadsim compare VARIANTS.yaml --gait turn --out DIR``: every variant on every scenario, ranked."""
from __future__ import annotations

import sys

from quadsim.cli.common import add_batch_args, add_level_feet_arg, check_batch_inputs, report_check


def add_yes_arg(p) -> None:
    """--yes: run a batch above the size a run needs to be asked for."""
    from quadsim.studies.batch import MAX_EPISODES_WITHOUT_YES

    p.add_argument("--yes", action="store_true",
                   help=f"run a batch of more than {MAX_EPISODES_WITHOUT_YES} episodes (variants x scenarios"
                        f"{' x factor groups' if 'robustness' in p.prog else ''}); without it such a batch is "
                        "refused before anything runs")


def register(sub) -> None:
    p = sub.add_parser("compare", help="run every (variant, scenario) episode and rank the variants")
    add_batch_args(p, "results folder; rerunning with it resumes", 1,
                   "scenarios per variant; scenario 0 is nominal (default: 1)")
    p.add_argument("--trim-turn", metavar="DEG", type=float, default=None, dest="trim_turn",
                   help="trim each robot's turn first, as a builder does: a calibration turn of DEG, then the "
                        "episode with turn_scale x DEG / its measured yaw (see `quadsim trim-turn`; default: no trim)")
    add_level_feet_arg(p, "level each robot's feet first, as a builder does: each foot's height read to +-MM "
                          "(body on a block, legs in the rest stance), then the servo offsets corrected (see "
                          "`quadsim level`); before --trim-turn's calibration turn (default: no leveling)")
    add_yes_arg(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from quadsim.studies.batch import check_batch_size, compare
    from quadsim.common.interrupt import stop_on_signals

    with stop_on_signals():  # SIGINT/SIGTERM: one line, exit 130/143, every finished episode kept
        check_batch_size(args.variants_file, args.scenarios, yes=args.yes)  # before a grid is expanded
        return _run(args, compare)


def _run(args, compare) -> int:
    check_batch_inputs(args)
    if args.check:
        from quadsim.studies.batch import stale_compare

        why = stale_compare(args.variants_file, args.gait, args.out, amount=args.amount, scenarios=args.scenarios,
                            seed=args.seed, physics_hz=args.physics_hz, thresholds_file=args.thresholds,
                            ranges_file=args.scenario_ranges, contact_sampling=args.contact_sampling,
                            trim_turn_deg=args.trim_turn, level_feet_mm=args.level_feet, robot_file=args.robot,
                            engine=args.engine, self_collision=args.self_collision)
        return report_check(why, args.out, "compare")
    rows = compare(args.variants_file, args.gait, args.out, amount=args.amount, scenarios=args.scenarios,
                   seed=args.seed, workers=args.workers, scheduler=args.scheduler, physics_hz=args.physics_hz,
                   progress=not args.no_progress, thresholds_file=args.thresholds,
                   ranges_file=args.scenario_ranges, contact_sampling=args.contact_sampling, reuse=args.reuse,
                   trim_turn_deg=args.trim_turn, level_feet_mm=args.level_feet, robot_file=args.robot,
                   engine=args.engine, self_collision=args.self_collision)
    from analysis.passrate import percent_range

    for r in rows:
        print(f"{r['rank']:>3}  {r['variant']:<40} pass {r['passed']}/{r['episodes']} "
              f"({percent_range((r['pass_rate_low'], r['pass_rate_high']))})  "
              f"worst margin {r['worst_margin_mm']:.1f} mm  worst slip/step {r['worst_slip_per_step_mm']:.2f} mm")
    print(f"wrote {args.out}/summary.csv and summary.md", file=sys.stderr)
    return 0
