"""Can any turn gait of this family hold its margin and keep the slip bar on +-3 deg servos?

The project's bar for a turn is a gait that passes on 90 % of the default draw's scenarios, each with every servo
assembled up to 3 deg off. This study asks the question without physics, over the whole parameter
space of the turn (classic creep with body shift, to the incentre or to the margin, and the rotation
wave), on the two figures that decide it:

- the planned margin: the least distance (mm) of the body centre inside the support triangle at any
  lift, from the plan alone (the simulator's margin is lower still: the CoM is not at the centre,
  the legs sag);
- the kinematic slip: the worst slip per stance phase (mm) that the drawn error sets of the default
  draw's scenarios 1-19 force on rigid legs (analysis.consistency; the simulator measures 2-3 times it).
  Passing 90 % of 20 scenarios means the nominal one and 17 of these 19, so the figure is the 17th
  smallest of the 19 (the third worst): a gait must keep it under 1 mm.

A margin at a lift needs the body centre away from the diagonal of the lifted leg's neighbours, so
the stance feet must move under the body between lifts (a shift, or the stagger of the wave); with
per-servo errors each leg turns that motion by its own coxa error and the feet cannot follow one
rigid motion. So margin costs slip in this space. (A wave that runs round the body and back holds
the margin with the steps alone; it is outside this space and slides for other reasons: docs/results.md,
"Experiments tried and not kept".) The study samples the space (seeded Sobol points), prints the
least slip found for each margin bar, then refines the 15 mm bar (the pass criteria's, with nothing left for
the CoM offset) with scipy's differential evolution. Its last line is
``min_kinematic_slip_at_15mm_margin_mm: X``: above 1 mm, no gait in the space can pass 90 % of the
default draw's scenarios even in this kinematic model, before the floor and the compliance add their slip.

    .venv/bin/python benchmarks/feasibility.py [--samples 512] [--maxiter 50] [--seed 0]
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution
from scipy.stats import qmc

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.consistency import kinematic_slip_mm  # noqa: E402
from analysis.slip import runs  # noqa: E402
from analysis.stability import margin_of_point_mm  # noqa: E402
from analysis.support import support_polygon  # noqa: E402
from quadsim.gait import walk as g  # noqa: E402
from quadsim.model.kinematics import UnreachableError  # noqa: E402
from quadsim.model.robot import default_robot  # noqa: E402
from quadsim.model.scenarios import RANGES, draw_scenarios  # noqa: E402

# (name, low, high): the searched space; the last three are choices (rounded).
SPACE = [
    ("leg_x_pos_mm", 70.0, 110.0),
    ("leg_z_retracted_mm", 45.0, 85.0),
    ("leg_stretch_half_mm", 15.0, 35.0),
    ("belly_y_mm", 45.0, 60.0),
    ("body_shift_mm", 0.0, 40.0),
    ("max_turn_at_once_deg", 8.0, 45.0),
    ("turn_wave", 0.0, 1.0),
    ("diagonal_order", 0.0, 1.0),
    ("body_shift_to_margin", 0.0, 1.0),
]
MARGIN_BARS_MM = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0)
REFINED_BAR_MM = 15.0  # gaits/turn_pass.yaml min_stability_margin_mm
CYCLES = 3  # first, middle and last cycle: a longer turn repeats the middle one
INFEASIBLE = 1e3
BOUND_DEG = RANGES["assembly_error_deg"][1]  # the default draw's +-3 deg
SCENARIOS = 20  # the default draw of the committed comparison; scenario 0 is the nominal robot
# Drawn error sets that must pass for 90 % of the scenarios, the nominal one passing: 17 of 19.
PASSES_NEEDED = math.ceil(0.9 * SCENARIOS) - 1


def params_of(x) -> g.GaitParams:
    """Gait parameters of one point of SPACE (speed fixed: the kinematic slip does not depend on it)."""
    v = dict(zip((n for n, _, _ in SPACE), x))
    order = (g.RB, g.LF, g.RF, g.LB) if round(v.pop("diagonal_order")) else (g.RB, g.RF, g.LF, g.LB)
    turn = math.radians(v.pop("max_turn_at_once_deg"))
    return replace(g.GaitParams(), max_turn_at_once_rad=turn, turn_wave=bool(round(v.pop("turn_wave"))),
                   body_shift_to_margin=bool(round(v.pop("body_shift_to_margin"))), turn_leg_order=order, **v)


def plan(p: g.GaitParams):
    """(feet, stance) of a turn of CYCLES whole cycles."""
    return g.plan_command(p, "turn", CYCLES * math.degrees(p.max_turn_at_once_rad))


def planned_margin_mm(feet, stance) -> float:
    """Least margin (mm) of the body centre in the support triangle over the lifts (feet are still
    while a leg swings, so the first tick of each three-foot run stands for the run)."""
    three = stance.sum(axis=1) == 3
    return min(margin_of_point_mm(np.zeros(2), support_polygon(feet[s][stance[s]][:, [0, 2]]))
               for s, _ in runs(three))


def evaluate(x, robot, errors) -> tuple[float, float]:
    """(planned margin mm, third-worst draw's kinematic slip per stance phase mm) of one point; NaNs
    when a foot is out of reach."""
    feet, stance = plan(params_of(x))
    try:
        slips = sorted(kinematic_slip_mm(robot, feet, stance, e)["max_per_phase_mm"] for e in errors)
    except UnreachableError:  # some foot target is outside the leg's reach or servo limits
        return math.nan, math.nan
    return planned_margin_mm(feet, stance), slips[PASSES_NEEDED - 1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=512, help="Sobol points (a power of 2)")
    ap.add_argument("--maxiter", type=int, default=50, help="differential evolution generations")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.samples < 32 or args.samples & (args.samples - 1):
        ap.error(f"--samples: {args.samples} must be a power of 2, at least 32 (a Sobol sequence)")
    if args.maxiter < 1:
        ap.error(f"--maxiter: {args.maxiter} must be at least 1")
    robot = default_robot()
    errors = [np.asarray(s["assembly_error_rad"]) for s in draw_scenarios(SCENARIOS, seed=0)[1:]]
    lo = np.array([s[1] for s in SPACE])
    hi = np.array([s[2] for s in SPACE])

    points = qmc.scale(qmc.Sobol(len(SPACE), seed=args.seed).random(args.samples), lo, hi)
    found = [(x, *evaluate(x, robot, errors)) for x in points]
    found = [f for f in found if not math.isnan(f[1])]
    print(f"{len(found)} of {args.samples} sampled gaits reachable; least kinematic slip per stance phase "
          f"(third worst of the 19 drawn servo error sets) among those with planned margin >= bar:")
    print(f"{'margin bar mm':>13} {'gaits':>6} {'least slip mm':>14}  parameters")
    for bar in MARGIN_BARS_MM:
        ok = [f for f in found if f[1] >= bar]
        if not ok:
            print(f"{bar:13.0f} {0:6d} {'-':>14}")
            continue
        best = min(ok, key=lambda f: f[2])
        print(f"{bar:13.0f} {len(ok):6d} {best[2]:14.2f}  {describe(best[0])}", flush=True)

    def penalised(margin, slip):
        if math.isnan(margin):
            return INFEASIBLE
        return slip if margin >= REFINED_BAR_MM else INFEASIBLE / 2 + (REFINED_BAR_MM - margin)

    # The search starts from the best sampled gaits (those that meet the bar first).
    start = sorted(found, key=lambda f: penalised(f[1], f[2]))[:3 * len(SPACE)]
    res = differential_evolution(lambda x: penalised(*evaluate(x, robot, errors)), list(zip(lo, hi)),
                                 seed=args.seed, maxiter=args.maxiter, polish=False, tol=0.0,
                                 init=np.array([f[0] for f in start]) if len(start) >= 5 else "sobol")
    feasible = [f for f in found if f[1] >= REFINED_BAR_MM]
    margin, slip = evaluate(res.x, robot, errors)
    print(f"refined (differential evolution, {res.nfev} gaits): margin {margin:.1f} mm, kinematic slip "
          f"{slip:.2f} mm per stance phase: {describe(res.x)}")
    at_bar = [f[2] for f in feasible] + ([slip] if margin >= REFINED_BAR_MM else [])
    if not at_bar:
        print(f"no gait found with a planned margin of {REFINED_BAR_MM:g} mm")
        return 1
    least = min(at_bar)
    # The slip grows linearly with the error: the best gait's servos must be within this to reach 1 mm.
    print(f"so even the best gait needs its servos within +-{BOUND_DEG / least:.2f} deg (kinematic bound)")
    print(f"min_kinematic_slip_at_15mm_margin_mm: {least:.2f}")
    return 0


def describe(x) -> str:
    p = params_of(x)
    kind = "wave" if p.turn_wave else ("classic, diagonal" if p.turn_leg_order[1] == g.LF else "classic")
    kind += ", shift to margin" if p.body_shift_to_margin else ""
    return (f"{kind}, x {p.leg_x_pos_mm:.0f}, z {p.leg_z_retracted_mm:.0f}+{p.leg_stretch_half_mm:.0f}, "
            f"belly {p.belly_y_mm:.0f}, shift {p.body_shift_mm:.1f}, {math.degrees(p.max_turn_at_once_rad):.1f} deg/cycle")


if __name__ == "__main__":
    sys.exit(main())
