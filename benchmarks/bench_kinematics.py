"""Vectorised FK and IK throughput (targets per second) for 1e6 targets on one leg.

Usage: .venv/bin/python benchmarks/bench_kinematics.py [--n 1000000] [--repeat 5]
The last line is the headline figure: `ik_targets_per_s: N`.
"""
import argparse
import time

import numpy as np

from quadsim.model import kinematics as k
from quadsim.model.robot import default_robot


def best_of(fn, repeat):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    leg = default_robot().leg("rf")
    rng = np.random.default_rng(0)
    theta = k.joint_from_servo(leg, rng.uniform(leg.lower_arr, leg.upper_arr, size=(args.n, 3)))
    p = k.forward(leg, theta)
    t_fk = best_of(lambda: k.forward(leg, theta), args.repeat)
    t_ik = best_of(lambda: k.inverse(leg, p), args.repeat)
    t_solve = best_of(lambda: k.solve(leg, p), args.repeat)
    fk, ik, solve = args.n / t_fk, args.n / t_ik, args.n / t_solve
    print(f"targets: {args.n}, best of {args.repeat}")
    print(f"fk_targets_per_s: {fk:.3e}")
    print(f"ik_all_4_solutions_targets_per_s: {ik:.3e}  (IK / FK time: {t_ik / t_fk:.2f}x)")
    print(f"solve_targets_per_s: {solve:.3e}  (solve / FK time: {t_solve / t_fk:.2f}x)")
    print(f"ik_targets_per_s: {ik:.0f}")


if __name__ == "__main__":
    main()
