"""How well must the servos be calibrated? Kinematic slip of each registered turn variant under the
drawn servo assembly errors, and the error bound at which it reaches the 1 mm pass criterion.

No physics: the plan of a 360 deg turn and the 19 drawn error sets of the default draw's scenarios 1-19 (seed
0, each servo within +-3 deg) go through analysis.consistency.kinematic_slip_mm, the slip that rigid
legs would force on the stance feet. The slip grows linearly with the error, so scaling a draw by k
scales its slip by k; the tolerance is the bound (deg) at which the worst draw reaches 1 mm per stance
phase, checked by re-running the scaled draws. The simulator's slip is larger still (compliant legs
hand most of it to the least loaded foot, and a bumpy floor adds its own), so these are upper bounds
on the error a gait can live with. Last line ``tuned_servo_tolerance_deg: X``.

    .venv/bin/python benchmarks/calibration_tolerance.py [--amount 360] [--scenarios 20]
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.consistency import kinematic_slip_mm  # noqa: E402
from quadsim.studies.batch import VARIANTS_FILE, load_variants_file  # noqa: E402
from quadsim.gait.walk import plan_command  # noqa: E402
from quadsim.model.robot import default_robot  # noqa: E402
from quadsim.model.scenarios import RANGES, draw_scenarios  # noqa: E402

CRITERION_MM = 1.0  # gaits/turn_pass.yaml max_slip_mm_per_stance_phase


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--amount", type=float, default=360.0)
    ap.add_argument("--scenarios", type=int, default=20)
    args = ap.parse_args()
    robot = default_robot()
    bound_deg = RANGES["assembly_error_deg"][1]
    errors = [np.asarray(s["assembly_error_rad"]) for s in draw_scenarios(args.scenarios, seed=0)[1:]]
    print(f"kinematic slip per stance phase, {args.amount:g} deg turn, {len(errors)} draws of +-{bound_deg:g} deg:")
    print(f"{'variant':<16} {'worst mm':>9} {'median mm':>10} {'tolerance deg':>14} {'worst at tolerance':>19}")
    tolerance = {}
    for v in load_variants_file(VARIANTS_FILE):
        feet, stance = plan_command(v.params, "turn", args.amount)
        worst_each = [kinematic_slip_mm(robot, feet, stance, e)["max_per_phase_mm"] for e in errors]
        worst = max(worst_each)
        k = CRITERION_MM / worst
        check = max(kinematic_slip_mm(robot, feet, stance, k * e)["max_per_phase_mm"] for e in errors)
        tolerance[v.name] = k * bound_deg
        print(f"{v.name:<16} {worst:9.2f} {statistics.median(worst_each):10.2f} {tolerance[v.name]:14.2f} "
              f"{check:16.2f} mm", flush=True)
    print(f"tuned_servo_tolerance_deg: {tolerance['tuned']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
