"""``quadsim validate --seeds S ... --out DIR``: the recipe on fresh draws, the pooled pass rate and its interval."""
from __future__ import annotations

import sys

from quadsim.cli.common import (add_contact_sampling_arg, add_engine_arg, add_physics_hz_arg, add_progress_arg, add_robot_arg,
                                add_scenario_ranges_arg, add_workers_arg, check_output_dir,
                                check_physics_hz, check_robot_file, report_check, seed_arg)


def register(sub) -> None:
    p = sub.add_parser("validate", help="run the recipe on fresh draws of robots: the pass rate a builder may "
                                        "expect, with its 95 %% interval (development seeds refused)")
    p.add_argument("--recipe", metavar="FILE", default=None,
                   help="the recipe: variant, turn, leveling, trim, pass criteria (default: gaits/recipe.yaml)")
    p.add_argument("--seeds", metavar="SEED", type=seed_arg, nargs="+", required=True,
                   help="the draws' seeds; a development seed of gaits/seeds.yaml is refused")
    p.add_argument("--scenarios", type=int, default=20,
                   help="robots drawn per seed: scenarios 1..N (the nominal robot, 0, is left out; default 20)")
    p.add_argument("--out", metavar="DIR", required=True, help="results folder; rerunning with it resumes")
    p.add_argument("--variant", default=None, help="run this variant instead of the recipe's")
    p.add_argument("--variants", metavar="FILE", default=None,
                   help="look the variant up in this variants file (default: the registry, gaits/variants.yaml)")
    p.add_argument("--amount", metavar="DEG", type=float, default=None, help="the turn, deg (default: the recipe's)")
    p.add_argument("--level-feet", metavar="MM", type=float, default=None, dest="level_feet",
                   help="the leveling's resolution, mm, instead of the recipe's (see `quadsim compare --level-feet`)")
    p.add_argument("--trim-turn", metavar="DEG", type=float, default=None, dest="trim_turn",
                   help="the calibration turn, deg, instead of the recipe's (see `quadsim compare --trim-turn`)")
    p.add_argument("--thresholds", metavar="FILE", default=None,
                   help="pass criteria (default: the recipe's)")
    add_scenario_ranges_arg(p)
    add_robot_arg(p)
    add_engine_arg(p)
    p.add_argument("--friction-range", metavar=("LO", "HI"), type=float, nargs=2, default=None, dest="friction_range",
                   help="draw the floor friction within [LO, HI] (after --scenario-ranges): one band of floors")
    add_workers_arg(p)
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="send the episodes to a Dask distributed scheduler (extra quadsim[cluster])")
    add_physics_hz_arg(p)
    add_contact_sampling_arg(p)
    p.add_argument("--yes", action="store_true", help="run more than 5000 episodes")
    add_progress_arg(p)
    p.add_argument("--check", action="store_true",
                   help="run nothing; exit 1 if DIR's episodes or summaries are not what these inputs give")
    p.set_defaults(func=run)


def _plan(args):
    from dataclasses import replace
    from pathlib import Path

    from quadsim.common.errors import InputError
    from quadsim.studies.validate import load_recipe, plan

    if args.workers < 1:
        raise InputError("--workers", "workers", f"must be >= 1, got {args.workers}")
    check_physics_hz(args.physics_hz)
    check_robot_file(args.robot)
    recipe = load_recipe(args.recipe)
    overrides = {"variant": args.variant, "turn_deg": args.amount, "level_feet_mm": args.level_feet,
                 "trim_turn_deg": args.trim_turn,
                 "thresholds_file": None if args.thresholds is None else Path(args.thresholds)}
    recipe = replace(recipe, **{k: v for k, v in overrides.items() if v is not None})
    return plan(recipe, args.seeds, args.scenarios, variants_file=args.variants, ranges_file=args.scenario_ranges,
                friction_range=args.friction_range, physics_hz=args.physics_hz,
                contact_sampling=args.contact_sampling, yes=args.yes,
                **({"robot_file": args.robot} if args.robot is not None else {}),
                **({"engine": args.engine} if args.engine is not None else {}))


def run(args) -> int:
    from quadsim.common.interrupt import stop_on_signals

    with stop_on_signals():  # SIGINT/SIGTERM: one line, exit 130/143, every finished episode kept
        return _run(args)


def _run(args) -> int:
    from analysis.passrate import percent_range
    from quadsim.studies.validate import stale_validation, validate

    p = _plan(args)
    if args.check:
        return report_check(stale_validation(p, args.out), args.out, "validate")
    check_output_dir(args.out, "--out")
    s = validate(p, args.out, workers=args.workers, scheduler=args.scheduler, progress=not args.no_progress)
    for row in s["per_seed"]:
        print(f"seed {row['seed']:<8} pass {row['passed']}/{row['episodes']} "
              f"({percent_range((row['wilson95_low'], row['wilson95_high']))})")
    pooled = s["pooled"]
    print(f"pooled        pass {pooled['passed']}/{pooled['episodes']} "
          f"({percent_range((pooled['wilson95_low'], pooled['wilson95_high']))}), {len(s['failures'])} failed, "
          f"{len(s['errors'])} errors")
    print(f"wrote {args.out}/summary.md and summary.json", file=sys.stderr)
    return 0
