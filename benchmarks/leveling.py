"""What foot leveling does to the four feet's plane, without physics.

The plan of `sweep_hold`'s 360 deg turn and the 19 drawn error sets of the default draw's scenarios 1-19 (seed 0,
each servo within +-3 deg): at every tick with all four feet at the stance height, how far the feet of rigid legs
with those errors are off one plane (quadsim.model.leveling.non_planarity_mm), as drawn and once leveled the
way `quadsim compare --level-feet` levels them (heights read in the rest stance to +-0.1 and +-0.3 mm).
The leveling is measured in one pose and the feet stand in others, so some is left; what is left is
what the simulated turn has to share out on four feet. Last line ``median_non_planarity_leveled_mm: X`` (at +-0.1 mm).

    .venv/bin/python benchmarks/leveling.py [--variant sweep_hold] [--amount 360] [--scenarios 20]
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from quadsim.model import kinematics  # noqa: E402
from quadsim.gait.walk import plan_command, rest_stance  # noqa: E402
from quadsim.model.leveling import level_scenario, non_planarity_mm  # noqa: E402
from quadsim.model.robot import default_robot  # noqa: E402
from quadsim.model.scenarios import draw_scenarios  # noqa: E402
from quadsim.gait.variants import recommended_turn, resolve_params  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", default=recommended_turn(), help="gait variant (default: the recommended turn)")
    ap.add_argument("--amount", type=float, default=360.0)
    ap.add_argument("--scenarios", type=int, default=20)
    args = ap.parse_args()
    robot = default_robot()
    params = resolve_params(args.variant)
    feet, _ = plan_command(params, "turn", args.amount)
    # Four feet down: every foot at the stance height (a stepping foot is "moving" while it holds, but down).
    four = np.all(feet[..., 1] < -params.belly_y_mm + 1e-6, axis=1)
    q = kinematics.servos_from_feet(robot, feet[four])
    rest = rest_stance(params)
    print(f"{args.variant}, {args.amount:g} deg: feet off one plane over its {int(four.sum())} four-foot ticks, mm")
    print(f"{'scenario':>8} {'as drawn':>9} {'+-0.1 mm':>9} {'+-0.3 mm':>9}")
    cols = {"drawn": [], 0.1: [], 0.3: []}
    for s in draw_scenarios(args.scenarios, seed=0)[1:]:
        err = np.asarray(s["assembly_error_rad"])
        row = {"drawn": float(np.max(non_planarity_mm(kinematics.feet_from_servos(robot, q + err))))}
        for res in (0.1, 0.3):
            c = np.asarray(level_scenario(robot, rest, s, 0, res)[0]["offset_correction_rad"])
            row[res] = float(np.max(non_planarity_mm(kinematics.feet_from_servos(robot, q + err + c))))
        for k, v in row.items():
            cols[k].append(v)
        print(f"{s['index']:>8} {row['drawn']:9.2f} {row[0.1]:9.2f} {row[0.3]:9.2f}")
    print(f"{'median':>8} {statistics.median(cols['drawn']):9.2f} {statistics.median(cols[0.1]):9.2f} "
          f"{statistics.median(cols[0.3]):9.2f}")
    print(f"{'worst':>8} {max(cols['drawn']):9.2f} {max(cols[0.1]):9.2f} {max(cols[0.3]):9.2f}")
    print(f"median_non_planarity_leveled_mm: {statistics.median(cols[0.1]):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
