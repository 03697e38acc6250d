"""Where a turn loses its stability margin under servo assembly errors: on three feet of four.

Runs one variant's turn (default `wave_turn`, 360 deg) on the default draw's scenarios with only the servo
assembly errors drawn (+-3 deg each, seed 0; every other factor nominal, as the robustness study's
`servo_errors` group), and prints the report's ``margin_loss`` (analysis.report): the ticks whose
measured margin is below turn_pass.yaml's 15 mm bar, sorted into

- leg_up: a leg is in the air by plan, the support is its triangle;
- rocking: all four feet are planned down but one is off the floor (more than contact_gap_mm above
  where it touches): unequal leg lengths leave the robot on a tripod, and the centre is near the
  diagonal it rocks about (on both in a square stance);
- four_feet: all four down and still under the bar.

Per scenario it prints those counts, where the rocking ticks under the bar are (standing still before
or after the command, in the first cycle that steps out of the home stance, the steady cycles, the
last cycle that steps back), the measured margin at the lifts, overall and in the steady cycles, and
how often four planned feet stand on three. Then the share of the ticks under the bar that are rocking,
and last ``min_margin_between_first_and_last_cycle_mm: X``, over all scenarios.

    .venv/bin/python benchmarks/margin_under_servo_errors.py [--variant wave_turn] [--scenarios 20] [--workers 2]
"""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.report import build_report  # noqa: E402
from analysis.thresholds import load_thresholds  # noqa: E402
from quadsim.sim.episode import run_episode  # noqa: E402
from quadsim.studies.robustness import group_ranges  # noqa: E402
from quadsim.model.scenarios import RANGES, draw_scenarios  # noqa: E402

TH = load_thresholds(ROOT / "gaits" / "turn_pass.yaml")


def classify(args) -> dict:
    variant, amount, scenario = args
    log = run_episode(gait="turn", amount=amount, variant=variant, scenario=scenario)
    rep = build_report(log, TH)
    loss, s = rep["margin_loss"], rep["summary"]
    # Cycle of a step: leg steps in fours, a body move with the leg step before it (the first shift with
    # the first leg). The first and last cycle step out of and back to the home stance; the ones between
    # are the steady gait.
    legs, cycle = 0, {}
    for st in rep["steps"]:
        legs += st["moving"] != "body"
        cycle[st["index"]] = max(legs - 1, 0) // 4
    last = max(cycle.values(), default=0)
    steady = [st["min_margin_mm"] for st in rep["steps"] if 0 < cycle[st["index"]] < last and st["min_margin_mm"] is not None]
    ends = sorted({"first" if cycle[k] == 0 else "last" if cycle[k] == last else "steady" for k in loss["rocking_below_bar_steps"]})
    return {"index": scenario["index"], **loss["ticks_below_bar"], "standing": loss["rocking_below_bar_standing"],
            "where": "+".join((["standing"] if loss["rocking_below_bar_standing"] else []) + ends) or "-",
            "steady_min_margin_mm": min(steady) if steady else float("nan"),
            "on_three_of_four": loss["rocking_s"] / loss["four_feet_planned_s"] if loss["four_feet_planned_s"] else 0.0,
            "min_margin_mm": s["min_stability_margin_mm"], "min_margin_at_lift_mm": s["min_margin_at_lift_mm"],
            "slip_mm": s["max_slip_mm_per_stance_phase"]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", default="wave_turn")
    ap.add_argument("--amount", type=float, default=360.0)
    ap.add_argument("--scenarios", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    scns = draw_scenarios(args.scenarios, seed=0, ranges=group_ranges(RANGES, "servo_errors"))
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(classify, [(args.variant, args.amount, s) for s in scns]))
    print(f"{args.variant}, turn {args.amount:g} deg, servo assembly errors only (+-3 deg), ticks below the "
          f"{TH.min_stability_margin_mm:g} mm bar:")
    print("scenario    leg_up  rocking  four_feet  rocking_where         margin_at_lifts_mm  min_margin_mm  "
          "steady_min_margin_mm  4-foot_time_on_3  slip_mm")
    for r in rows:
        print(f"{r['index']:8d}  {r['leg_up']:8d}  {r['rocking']:7d}  {r['four_feet']:9d}  {r['where']:20s}  "
              f"{r['min_margin_at_lift_mm']:18.1f}  {r['min_margin_mm']:13.1f}  {r['steady_min_margin_mm']:20.1f}  "
              f"{r['on_three_of_four']:16.0%}  {r['slip_mm']:7.2f}")
    total = sum(r["leg_up"] + r["rocking"] + r["four_feet"] for r in rows)
    rocking = sum(r["rocking"] for r in rows)
    print(f"ticks below the bar: {total} ({rocking} rocking); scenarios whose lifts all keep the bar: "
          f"{sum(r['min_margin_at_lift_mm'] >= TH.min_stability_margin_mm for r in rows)}/{len(rows)}")
    print(f"share_of_low_margin_ticks_rocking: {rocking / total if total else 0.0:.3f}")
    print(f"min_margin_between_first_and_last_cycle_mm: {min(r['steady_min_margin_mm'] for r in rows):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
