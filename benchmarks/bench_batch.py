"""Batch scaling: the same comparison with 1 and with 2 local workers; prints the speed-up.

Runs 2 registered variants x 4 scenarios of a 90 deg turn (8 episodes) into two fresh folders and
checks both give the same summary.csv. Goal: >= 1.8x on 2 cores. Last line ``speedup_2_workers: S``.

    .venv/bin/python benchmarks/bench_batch.py [--scenarios 4] [--amount 90]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from quadsim.batch import compare  # noqa: E402

VARIANTS = """variants:
  thesis: {base: thesis, params: {}}
  body_shift: {base: body_shift, params: {}}
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=4)
    ap.add_argument("--amount", type=float, default=90.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="quadsim-bench-") as tmp:
        vf = Path(tmp) / "variants.yaml"
        vf.write_text(VARIANTS)
        walls = {}
        for workers in (1, 2):
            out = Path(tmp) / f"w{workers}"
            t0 = time.perf_counter()
            compare(vf, "turn", out, amount=args.amount, scenarios=args.scenarios, workers=workers, progress=False)
            walls[workers] = time.perf_counter() - t0
            print(f"{workers} worker(s): {walls[workers]:.1f} s for {2 * args.scenarios} episodes", flush=True)
        same = (Path(tmp) / "w1" / "summary.csv").read_bytes() == (Path(tmp) / "w2" / "summary.csv").read_bytes()
        print(f"same summary.csv with 1 and 2 workers: {'yes' if same else 'NO'}")
    print(f"speedup_2_workers: {walls[1] / walls[2]:.2f}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
