"""The Cortex-M4F cross build links and fits its budget; the fuzz target replays its seed corpus."""
from __future__ import annotations

import re
import subprocess

from quadsim.robot import REPO_ROOT

# Our own ceiling against bloat, not the part's (the STM32L476 has 1 MiB of flash): 16 KiB until the
# sweep turn took the image to 16.9 KB.
FLASH_BUDGET_BYTES = 20 * 1024
RAM_BUDGET_BYTES = 2 * 1024


def _make(*args):
    return subprocess.run(["make", "-s", *args], cwd=REPO_ROOT, capture_output=True, text=True, timeout=600)


def test_arm_build_fits_the_budget():
    r = _make("firmware-arm")
    assert r.returncode == 0, r.stdout + r.stderr
    # Core library totals: text, data, bss of the (TOTALS) line.
    total = re.search(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+\d+\s+\w+\s+\(TOTALS\)", r.stdout, re.MULTILINE)
    assert total, r.stdout
    text, data, bss = map(int, total.groups())
    assert text < FLASH_BUDGET_BYTES
    assert data + bss < RAM_BUDGET_BYTES
    image = re.search(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+\d+\s+\w+\s+\S*quadsim\.elf", r.stdout, re.MULTILINE)
    assert image, r.stdout
    itext, idata, ibss = map(int, image.groups())
    # The whole image, newlib-nano's libm included, still fits: flash and static RAM (FIFO included).
    assert itext + idata < FLASH_BUDGET_BYTES
    assert idata + ibss < RAM_BUDGET_BYTES
    nm = subprocess.run(["arm-none-eabi-nm", str(REPO_ROOT / "firmware/build-arm/quadsim.elf")],
                        capture_output=True, text=True, check=True).stdout
    for sym in ("kin_inverse", "ws_update", "proto_feed", "servo_pulse_from_angle"):
        assert re.search(rf"\b{sym}\b", nm), f"{sym} was garbage-collected"
    assert not re.search(r"\b_?v?printf\b", nm), "printf was pulled in"
    assert not re.search(r"\b(malloc|_malloc_r|free|calloc|realloc)\b", nm), "dynamic memory was pulled in"


def test_fuzz_target_replays_the_seed_corpus():
    r = subprocess.run(["make", "-s", "-C", "firmware/fuzz", "replay"], cwd=REPO_ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
