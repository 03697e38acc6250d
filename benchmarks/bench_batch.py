"""Batch scaling: the same comparison with 1 and with 2 local workers; prints the speed-up.

Runs 2 registered variants x 8 scenarios of a 180 deg turn (16 episodes, about 25 s on one core) into
fresh folders, after an untimed warm-up, ``--repeat`` times, and checks every run gives the same
summary.csv. The batch is sized like real use (the committed comparison is 120 episodes of 360 deg):
on 8 sub-second episodes, pool start-up and the last episode's tail are a tenth of the wall time.
Goal: >= 1.8x on 2 cores. The headline is the median over the repeats; last line
``speedup_2_workers: S``.

    .venv/bin/python benchmarks/bench_batch.py [--scenarios 8] [--amount 180] [--repeat 3]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from quadsim.studies.batch import compare  # noqa: E402

VARIANTS = """variants:
  thesis: {base: thesis, params: {}}
  body_shift: {base: body_shift, params: {}}
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=8)
    ap.add_argument("--amount", type=float, default=180.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    speedups, summaries = [], set()
    with tempfile.TemporaryDirectory(prefix="quadsim-bench-") as tmp:
        vf = Path(tmp) / "variants.yaml"
        vf.write_text(VARIANTS)
        # Untimed warm-up (imports, URDF text, first pybullet client), so neither run pays it alone.
        compare(vf, "turn", Path(tmp) / "warm", amount=10.0, scenarios=1, workers=1, progress=False)
        for rep in range(args.repeat):
            walls = {}
            for workers in (1, 2):
                out = Path(tmp) / f"r{rep}w{workers}"
                t0 = time.perf_counter()
                compare(vf, "turn", out, amount=args.amount, scenarios=args.scenarios, workers=workers,
                        progress=False)
                walls[workers] = time.perf_counter() - t0
                summaries.add((out / "summary.csv").read_bytes())
            speedups.append(walls[1] / walls[2])
            print(f"run {rep + 1}: 1 worker {walls[1]:.1f} s, 2 workers {walls[2]:.1f} s for "
                  f"{2 * args.scenarios} episodes: {speedups[-1]:.2f}x", flush=True)
    same = len(summaries) == 1
    print(f"same summary.csv in every run: {'yes' if same else 'NO'}")
    print(f"speedup_2_workers: {statistics.median(speedups):.2f}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
