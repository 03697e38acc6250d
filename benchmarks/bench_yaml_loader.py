"""The strict YAML reader: how fast it reads the committed input files and how fast it refuses an alias bomb.

Reads urdf/robot.yaml, gaits/default.yaml and gaits/variants.yaml ``--repeat`` times each with the
strict reader (quadsim.common.yamlio) and with plain yaml.CSafeLoader (what the project used before), and
times the refusal of a 9-level alias bomb (9**9 = 387 million strings from 486 bytes of text) and its peak
memory (tracemalloc). Goal: the bomb refused in well under a second. Last line
``alias_bomb_refusal_ms: T``.

    .venv/bin/python benchmarks/bench_yaml_loader.py [--repeat 50]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import yaml  # noqa: E402

from quadsim.common.errors import InputError  # noqa: E402
from quadsim.common.yamlio import load_yaml_text  # noqa: E402

FILES = ("urdf/robot.yaml", "gaits/default.yaml", "gaits/variants.yaml")


def bomb_text(levels: int = 9) -> bytes:
    parts = ['&b0 [' + ", ".join(['"lol"'] * 9) + "]"]
    parts += [f"&b{i} [" + ", ".join([f"*b{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return ("mass_g: [" + ", ".join(parts) + "]\n").encode()


def median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args()
    plain = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    for name in FILES:
        raw = (ROOT / name).read_bytes()
        strict = median_ms(lambda: load_yaml_text(raw, name), args.repeat)
        base = median_ms(lambda: yaml.load(raw.decode(), Loader=plain), args.repeat)
        print(f"{name}: strict {strict:.2f} ms, plain {plain.__name__} {base:.2f} ms")
    raw = bomb_text()

    def refuse():
        try:
            load_yaml_text(raw, "bomb.yaml")
        except InputError:
            return
        raise AssertionError("the alias bomb was accepted")

    tracemalloc.start()
    refuse()
    peak_kib = tracemalloc.get_traced_memory()[1] / 1024.0
    tracemalloc.stop()
    print(f"alias bomb of {len(raw)} bytes: peak {peak_kib:.0f} KiB while refusing it")
    print(f"alias_bomb_refusal_ms: {median_ms(refuse, args.repeat):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
