"""Where a turn loses its stability margin under servo assembly errors: on three feet of four.

Runs one variant's turn (default `wave_turn`, 360 deg) on issue 5's scenarios with only the servo
assembly errors drawn (+-3 deg each, seed 0; every other factor nominal, as the robustness study's
`servo_errors` group), and prints the report's ``margin_loss`` (analysis.report): the ticks whose
measured margin is below turn_pass.yaml's 15 mm bar, sorted into

- leg_up: a leg is in the air by plan, the support is its triangle;
- rocking: all four feet are planned down but one is off the floor (more than contact_gap_mm above
  where it touches): unequal leg lengths leave the robot on a tripod, and the centre is near the
  diagonal it rocks about, which every creep or wave cycle must cross twice;
- four_feet: all four down and still under the bar.

Per scenario it prints those counts, the measured margin at the lifts and overall, and how often
four planned feet stand on three. Last line ``share_of_low_margin_ticks_rocking: X`` (0-1, over all
scenarios).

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
from quadsim.episode import run_episode  # noqa: E402
from quadsim.robustness import group_ranges  # noqa: E402
from quadsim.scenarios import RANGES, draw_scenarios  # noqa: E402

TH = load_thresholds(ROOT / "gaits" / "turn_pass.yaml")


def classify(args) -> dict:
    variant, amount, scenario = args
    log = run_episode(gait="turn", amount=amount, variant=variant, scenario=scenario)
    rep = build_report(log, TH)
    loss, s = rep["margin_loss"], rep["summary"]
    return {"index": scenario["index"], **loss["ticks_below_bar"],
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
    print("scenario    leg_up  rocking  four_feet  margin_at_lifts_mm  min_margin_mm  4-foot_time_on_3  slip_mm")
    for r in rows:
        print(f"{r['index']:8d}  {r['leg_up']:8d}  {r['rocking']:7d}  {r['four_feet']:9d}  "
              f"{r['min_margin_at_lift_mm']:18.1f}  {r['min_margin_mm']:13.1f}  {r['on_three_of_four']:16.0%}  "
              f"{r['slip_mm']:7.2f}")
    total = sum(r["leg_up"] + r["rocking"] + r["four_feet"] for r in rows)
    rocking = sum(r["rocking"] for r in rows)
    print(f"ticks below the bar: {total} ({rocking} rocking); scenarios whose lifts all keep the bar: "
          f"{sum(r['min_margin_at_lift_mm'] >= TH.min_stability_margin_mm for r in rows)}/{len(rows)}")
    print(f"share_of_low_margin_ticks_rocking: {rocking / total if total else 0.0:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
