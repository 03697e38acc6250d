"""``quadsim tune --gait turn --out DIR``: search gait parameters until the turn passes."""
from __future__ import annotations

from quadsim.common.errors import InputError
from quadsim.cli.common import (MAX_SCENARIO_INDEX, add_amount_arg, add_contact_sampling_arg, add_engine_arg, add_self_collision_arg, add_gait_arg,
                                add_level_feet_arg, add_physics_hz_arg, add_progress_arg, add_robot_arg,
                                add_scenario_ranges_arg, add_seed_arg, add_variant_args, add_workers_arg,
                                check_output_dir, check_physics_hz, check_reachable_stance, check_robot_file, report_check,
                                resolve_gait)


def register(sub) -> None:
    p = sub.add_parser("tune", help="search the gait parameters with scipy.optimize (differential evolution)")
    add_gait_arg(p, old_positional=True)
    add_amount_arg(p, turn_default_deg=360.0)
    add_variant_args(p, what="the gait the search starts from (its values replace the searched parameters, "
                              "the others, turn_wave, ..., stay)")
    add_robot_arg(p)
    p.add_argument("--out", metavar="DIR", required=True, help="writes DIR/tuned.yaml and DIR/report.md")
    p.add_argument("--budget", type=int, default=60,
                   help="candidate parameter sets to simulate, in whole generations of differential evolution and "
                        "at least 2 per searched parameter")
    p.add_argument("--scenarios", type=int, default=3, help="scenarios per candidate; 0 is nominal")
    add_seed_arg(p, "seed of the scenario draw, the search and the episodes")
    add_workers_arg(p)
    p.add_argument("--search", metavar="KEY=LO:HI", action="append", default=None,
                   help="search this gait parameter between LO and HI (YAML units); repeat for more. Replaces the "
                        "default box (body_shift_mm, max_turn_at_once_deg, belly_y_mm, leg_lift_mm, leg_x_pos_mm, "
                        "speed_steps_per_s, sag_compensation); the others keep the --variant's values")
    add_physics_hz_arg(p)
    add_contact_sampling_arg(p)
    add_self_collision_arg(p)
    add_engine_arg(p)
    add_scenario_ranges_arg(p)
    add_level_feet_arg(p, "level each robot's feet first, each foot's height read to +-MM, as compare's "
                          "--level-feet (default: no leveling)")
    add_progress_arg(p)
    p.add_argument("--check", action="store_true",
                   help="run nothing; exit 1 if DIR/report.md or tuned.yaml differ from a rendering of DIR/tuned.yaml")
    p.set_defaults(func=run)


def run(args) -> int:
    import sys

    from quadsim.studies.tune import SEARCH_BOUNDS, budget_notice, inert_search_keys, parse_search, stale_tuned_files, tune

    resolve_gait(args)
    if args.check:
        return report_check([f"{p}: stale" for p in stale_tuned_files(args.out)], args.out,
                            f"tune --gait {args.gait} --out {args.out}")

    for name in ("budget", "scenarios", "workers"):
        if getattr(args, name) < 1:
            raise InputError(f"--{name}", name, f"must be >= 1, got {getattr(args, name)}")
    if args.scenarios > MAX_SCENARIO_INDEX:
        raise InputError("--scenarios", "scenarios", f"must be <= {MAX_SCENARIO_INDEX}, got {args.scenarios}")
    check_physics_hz(args.physics_hz)
    check_robot_file(args.robot)
    from quadsim.model.scenarios import load_ranges
    from quadsim.gait.variants import VARIANTS_FILE, resolve_params

    load_ranges(args.scenario_ranges)  # refuse a bad file before the search starts
    if args.level_feet is not None:
        from quadsim.model.leveling import check_level_resolution

        check_level_resolution(args.level_feet, "--level-feet")
    check_output_dir(args.out, "--out")
    start = resolve_params(args.variant, args.params)  # and a bad starting gait
    check_reachable_stance(start, args.robot, str(args.params or VARIANTS_FILE),
                           "" if args.params else f"variants.{args.variant}.params.")
    search = parse_search(args.search) if args.search is not None else dict(SEARCH_BOUNDS)
    amount = args.amount if args.amount is not None else (360.0 if args.gait == "turn" else 1.0)
    if args.search is not None:
        for k in inert_search_keys(start, search, args.gait, amount):
            lo, hi = search[k]
            print(f"tune: --search {k}: {lo:g} and {hi:g} command the same {args.gait} for this gait "
                  "(a parameter of another kind of gait?); searched anyway", file=sys.stderr)
    notice = budget_notice(args.budget, len(search))
    if notice:
        print(f"tune: {notice}", file=sys.stderr)
    rec = tune(args.out, gait=args.gait, amount=amount, budget=args.budget, scenarios=args.scenarios, seed=args.seed,
               workers=args.workers, physics_hz=args.physics_hz, params_file=args.params, variant=args.variant,
               progress=not args.no_progress, ranges_file=args.scenario_ranges, search=search,
               contact_sampling=args.contact_sampling, level_feet_mm=args.level_feet, robot_file=args.robot,
               engine=args.engine, self_collision=args.self_collision)
    b, a = rec["before"], rec["after"]
    print(f"{b['label']}: passes {b['passed']}/{rec['scenarios']} scenarios, score {b['score']:.3f}")
    print(f"tuned:  passes {a['passed']}/{rec['scenarios']} scenarios, score {a['score']:.3f}")
    print("tuned parameters: " + ", ".join(f"{k}={v}" for k, v in rec["params"].items()))
    print(f"wrote {args.out}/tuned.yaml and {args.out}/report.md")
    return 0
