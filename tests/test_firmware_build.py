"""The Cortex-M4F cross build links and fits its budget; the fuzz target replays its seed corpus."""
from __future__ import annotations

import re
import subprocess

import pytest

from quadsim.common.resources import REPO_ROOT

pytestmark = pytest.mark.slow  # the C build

# The core library's own ceiling against bloat (the image's budget is the board's, below).
CORE_FLASH_BUDGET_BYTES = 20 * 1024
CORE_RAM_BUDGET_BYTES = 2 * 1024
# The board image's budget: flash (text + data) and RAM (data + bss + the stack's reserve).
IMAGE_FLASH_BUDGET_BYTES = 32 * 1024
IMAGE_RAM_BUDGET_BYTES = 8 * 1024


def _make(*args):
    return subprocess.run(["make", "-s", *args], cwd=REPO_ROOT, capture_output=True, text=True, timeout=600)


def test_arm_build_fits_the_budget():
    r = _make("firmware-arm")
    assert r.returncode == 0, r.stdout + r.stderr
    # Core library totals: text, data, bss of the (TOTALS) line.
    total = re.search(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+\d+\s+\w+\s+\(TOTALS\)", r.stdout, re.MULTILINE)
    assert total, r.stdout
    text, data, bss = map(int, total.groups())
    assert text < CORE_FLASH_BUDGET_BYTES
    assert data + bss < CORE_RAM_BUDGET_BYTES
    flash = re.search(r"^flash \(text\+data\): (\d+) B", r.stdout, re.MULTILINE)
    ram = re.search(r"^RAM incl\. stack: (\d+) B", r.stdout, re.MULTILINE)
    assert flash and ram, r.stdout
    # The whole image, newlib-nano's libm included, fits: flash, and static RAM with the stack.
    assert int(flash.group(1)) <= IMAGE_FLASH_BUDGET_BYTES
    assert int(ram.group(1)) <= IMAGE_RAM_BUDGET_BYTES
    for ext in ("elf", "bin", "hex"):
        assert (REPO_ROOT / f"firmware/build-arm/quadsim.{ext}").stat().st_size > 0
    nm = subprocess.run(["arm-none-eabi-nm", str(REPO_ROOT / "firmware/build-arm/quadsim.elf")],
                        capture_output=True, text=True, check=True).stdout
    for sym in ("kin_inverse", "ws_update", "proto_feed", "servo_pulse_from_angle", "TIM4_IRQHandler",
                "UART4_IRQHandler", "SysTick_Handler"):
        assert re.search(rf"\b{sym}\b", nm), f"{sym} was garbage-collected"
    assert not re.search(r"\b_?v?printf\b", nm), "printf was pulled in"
    assert not re.search(r"\b(malloc|_malloc_r|free|calloc|realloc)\b", nm), "dynamic memory was pulled in"


@pytest.mark.parametrize("symbol, budget, message", [("_flash_budget", "16K", "flash (text + data) over the budget"),
                                                     ("_ram_budget", "4K", "RAM (stack + data + bss) over the budget")])
def test_the_link_refuses_an_image_over_its_budget(tmp_path, symbol, budget, message):
    assert _make("firmware-arm").returncode == 0
    out = REPO_ROOT / "firmware/build-arm"
    arch = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
    objects = [str(out / f"{o}.o") for o in ("startup", "main", "hal_stm32l476")] + [str(out / "libquadsim_core.a")]

    def link(*extra):
        # --defsym before the script, so the script's DEFINED() sees it
        return subprocess.run(["arm-none-eabi-gcc", *arch, "--specs=nano.specs", "--specs=nosys.specs", "-nostartfiles",
                               "-Wl,--gc-sections", *extra, "-Wl,-T,stm32l476.ld", *objects, "-lm", "-o",
                               str(tmp_path / "x.elf")], cwd=REPO_ROOT / "firmware/arm", capture_output=True, text=True)

    ok = link()
    assert ok.returncode == 0, ok.stderr
    r = link(f"-Wl,--defsym={symbol}={budget}")
    assert r.returncode != 0 and message in r.stderr, r.stderr


def test_fuzz_target_replays_the_seed_corpus():
    r = subprocess.run(["make", "-s", "-C", "firmware/fuzz", "replay"], cwd=REPO_ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
