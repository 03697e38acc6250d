"""``quadsim crosscheck --out DIR``: every registered turn and the recipe in both engines, compared."""
from __future__ import annotations

import sys

from quadsim.cli.common import (add_progress_arg, add_robot_arg, add_seed_arg, add_workers_arg, check_output_dir,
                                check_robot_file, report_check)


def register(sub) -> None:
    from quadsim.studies.crosscheck import DEFAULT_AMOUNT_DEG, DEFAULT_SCENARIOS, DEFAULT_SEED

    p = sub.add_parser("crosscheck", help="run every registered turn variant and the recipe in PyBullet and in MuJoCo "
                                          "and compare the verdicts (extra quadsim[mujoco])")
    p.add_argument("--out", metavar="DIR", required=True, help="results folder; rerunning with it resumes")
    p.add_argument("--variants", metavar="FILE", default=None,
                   help="variants file (default: the registry, gaits/variants.yaml)")
    p.add_argument("--recipe", metavar="FILE", default=None, help="the recipe (default: gaits/recipe.yaml)")
    p.add_argument("--amount", metavar="DEG", type=float, default=DEFAULT_AMOUNT_DEG,
                   help=f"the variants' turn, deg (default: {DEFAULT_AMOUNT_DEG:g}); the recipe turns its own")
    p.add_argument("--scenarios", type=int, default=DEFAULT_SCENARIOS,
                   help=f"robots of the draw, scenario 0 the nominal one (default: {DEFAULT_SCENARIOS})")
    add_seed_arg(p, "the draw's seed")
    p.set_defaults(seed=DEFAULT_SEED)
    add_robot_arg(p)
    add_workers_arg(p)
    add_progress_arg(p)
    p.add_argument("--check", action="store_true",
                   help="run nothing; exit 1 if DIR's episodes or summaries are not what these inputs give")
    p.set_defaults(func=run)


def run(args) -> int:
    from quadsim.common.errors import InputError
    from quadsim.common.interrupt import stop_on_signals
    from quadsim.sim.engine import check_engine
    from quadsim.studies.crosscheck import plan, run as run_study, stale

    if args.workers < 1:
        raise InputError("--workers", "workers", f"must be >= 1, got {args.workers}")
    check_engine("mujoco", "crosscheck")  # the second engine must be installed: one line naming the extra
    check_robot_file(args.robot)
    p = plan(args.variants, args.amount, args.scenarios, args.seed, args.recipe, args.robot)
    if args.check:
        return report_check(stale(p, args.out), args.out, "crosscheck")
    check_output_dir(args.out, "--out")
    with stop_on_signals():
        s = run_study(p, args.out, workers=args.workers, progress=not args.no_progress)
    a = s["agreement"]
    print(f"verdict agreement {a['agree']}/{a['pairs']}, Spearman rho {s['spearman_rho']}", file=sys.stderr)
    print(f"wrote {args.out}/summary.md and summary.json", file=sys.stderr)
    return 0
