"""Why a robot standing still already leans on friction: how far each loaded foot gives sideways.

No physics. An SG-90 yields under load, and for most stances a leg's give is not straight down: at
the registered stance a foot moves about 1.9 mm sideways per newton it carries. Four legs giving
sideways cannot all follow one rigid body, so the floor holds the difference as sideways force. That
is the standing friction use of the reports, and a load change (a leg lifting or landing) releases
it as slip on a slippery floor. This prints ``quadsim.model.sag.horizontal_sag_mm_per_n`` for each
registered turn variant (at its home stance, and the median over the stance feet of its 360 deg
turn) next to the sideways/normal force ratio the simulator measured standing still on the committed
robustness study's friction draws (standing friction use x mu, over the draws it did not saturate;
sag compensation, which commands each leg past its planned sag, takes some of it away), then maps
it over square stances. Last line ``wave_lift_horizontal_sag_mm_per_n: X``.

    .venv/bin/python benchmarks/stance_coupling.py
"""
from __future__ import annotations

import dataclasses
import json
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from quadsim.model import kinematics, sag  # noqa: E402
from quadsim.studies.batch import VARIANTS_FILE, load_variants_file  # noqa: E402
from quadsim.gait.walk import GaitParams, home_stance, plan_command  # noqa: E402
from quadsim.model.robot import default_robot  # noqa: E402
from quadsim.model.scenarios import draw_scenarios, load_ranges  # noqa: E402

FRICTION_GROUP = ROOT / "results" / "robustness-turn" / "friction"
SATURATED = 0.99  # a friction use this close to 1 is a foot at the cone's edge, not a ratio


def measured_ratios(robot) -> dict[str, float]:
    """Median standing sideways/normal force ratio per variant on the committed friction draws."""
    episodes = FRICTION_GROUP / "episodes.jsonl"
    if not episodes.exists():
        return {}
    draws = draw_scenarios(20, 0, load_ranges(FRICTION_GROUP / "ranges.yaml"))
    ratios: dict[str, list[float]] = {}
    for line in episodes.read_text().splitlines():
        rec = json.loads(line)
        use = (rec.get("summary") or {}).get("standing_friction_use")
        if use is None or use >= SATURATED or rec["scenario"] >= len(draws):
            continue
        mu = draws[rec["scenario"]]["friction"] or robot.floor_friction  # scenario 0: the robot file's floor
        ratios.setdefault(rec["variant"], []).append(use * mu)
    return {k: statistics.median(v) for k, v in ratios.items()}


def square_coupling(robot, half_mm: float, height_mm: float) -> float:
    """The largest home give (mm/N) of the square home stance with feet half_mm out and forward."""
    base = GaitParams()
    feet = home_stance(dataclasses.replace(base, leg_x_pos_mm=half_mm, belly_y_mm=height_mm,
                                           leg_z_retracted_mm=half_mm - base.leg_stretch_half_mm))
    try:
        q = kinematics.servos_from_feet(robot, feet)
    except kinematics.UnreachableError:
        return float("nan")
    return float(sag.horizontal_sag_mm_per_n(robot, q).max())


def main() -> int:
    robot = default_robot()
    measured = measured_ratios(robot)
    print("sideways give of a loaded foot (mm per N of vertical load), 360 deg turn:")
    print(f"{'variant':<16} {'home':>6} {'turn median':>12} {'sag comp.':>10} {'measured standing sideways/normal':>34}")
    home_of = {}
    for v in load_variants_file(VARIANTS_FILE):
        feet, stance = plan_command(v.params, "turn", 360.0)
        q = kinematics.servos_from_feet(robot, feet)
        give = sag.horizontal_sag_mm_per_n(robot, q)
        home_of[v.name] = float(give[0].max())
        ratio = measured.get(v.name)
        shown = f"{ratio:.3f}" if ratio is not None else "-"
        print(f"{v.name:<16} {home_of[v.name]:6.2f} {float(np.median(give[stance])):12.2f} "
              f"{v.params.sag_compensation:10.2f} {shown:>34}")
    print("\nsquare stances (feet at +-half out and forward, height below the body origin), home give mm/N:")
    halves = range(60, 111, 10)
    print("height " + " ".join(f"{h:>6d}" for h in halves))
    for height in (40, 45, 50, 55):
        print(f"{height:6d} " + " ".join(f"{square_coupling(robot, h, height):6.2f}" for h in halves))
    print(f"wave_lift_horizontal_sag_mm_per_n: {home_of['wave_lift']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
