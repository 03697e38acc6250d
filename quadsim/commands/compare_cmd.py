"""``quadsim compare VARIANTS.yaml --gait turn --out DIR``: every variant on every scenario, ranked."""
from __future__ import annotations

import sys

from ..errors import InputError


def register(sub) -> None:
    p = sub.add_parser("compare", help="run every (variant, scenario) episode and rank the variants")
    p.add_argument("variants_file", metavar="VARIANTS.yaml", help="variants by list or grid (see gaits/variants.yaml)")
    p.add_argument("--gait", choices=("turn", "straight"), default="turn")
    p.add_argument("--amount", type=float, default=None, help="deg for turn (default 90), dm for straight (default 1)")
    p.add_argument("--out", metavar="DIR", required=True, help="results folder; rerunning with it resumes")
    p.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    p.add_argument("--scenarios", type=int, default=1, help="scenarios per variant; scenario 0 is nominal")
    p.add_argument("--seed", type=int, default=0, help="seed of the scenario draw and the episodes")
    p.add_argument("--physics-hz", type=float, default=None)
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="send the episodes to a Dask distributed scheduler (extra quadsim[cluster])")
    p.add_argument("--thresholds", metavar="FILE", default=None,
                   help="pass criteria (YAML of analysis.thresholds names), e.g. gaits/turn_pass.yaml")
    p.add_argument("--scenario-ranges", metavar="FILE", default=None,
                   help="YAML of factor: [low, high] for the scenario draw (default: issue 5's ranges), "
                        "e.g. gaits/scenarios_calibrated.yaml")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--check", action="store_true",
                   help="run nothing; exit 1 if DIR's episodes or summaries are not what these inputs give")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..batch import compare, load_variants_file

    if args.scenarios < 1:
        raise InputError("--scenarios", "scenarios", f"must be >= 1, got {args.scenarios}")
    if args.workers < 1:
        raise InputError("--workers", "workers", f"must be >= 1, got {args.workers}")
    load_variants_file(args.variants_file)  # refuse bad input before anything runs
    if args.thresholds is not None:
        from analysis.thresholds import load_thresholds

        load_thresholds(args.thresholds)
    from ..scenarios import load_ranges

    load_ranges(args.scenario_ranges)
    if args.check:
        from ..batch import stale_compare

        why = stale_compare(args.variants_file, args.gait, args.out, amount=args.amount, scenarios=args.scenarios,
                            seed=args.seed, physics_hz=args.physics_hz, thresholds_file=args.thresholds,
                            ranges_file=args.scenario_ranges)
        for line in why:
            print(f"{line}; regenerate with `quadsim compare` and the same arguments", file=sys.stderr)
        if not why:
            print(f"{args.out}: up to date")
        return 1 if why else 0
    rows = compare(args.variants_file, args.gait, args.out, amount=args.amount, scenarios=args.scenarios,
                   seed=args.seed, workers=args.workers, scheduler=args.scheduler, physics_hz=args.physics_hz,
                   progress=not args.no_progress, thresholds_file=args.thresholds,
                   ranges_file=args.scenario_ranges)
    for r in rows:
        print(f"{r['rank']:>3}  {r['variant']:<40} pass {r['passed']}/{r['episodes']}  "
              f"worst margin {r['worst_margin_mm']:.1f} mm  worst slip/step {r['worst_slip_per_step_mm']:.2f} mm")
    print(f"wrote {args.out}/summary.csv and summary.md", file=sys.stderr)
    return 0
