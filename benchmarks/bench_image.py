"""Emulated control ticks of the ARM image per wall second, on the emulated STM32L476 (stm32emu).

The image (firmware/build-arm/quadsim.elf, built if missing) boots, is commanded into its home stance,
then walks 1 dm and turns 90 deg over emulated UART4; every control tick (TIM4, 20 ms of emulated time)
is timed, with the RAM reads the episode controller makes each tick. Real time is 50 ticks/s.

Usage: .venv/bin/python benchmarks/bench_image.py [--repeat 3]
The last line is the headline figure (best of the repeats): `image_ticks_per_s: N`.
"""
import argparse
import math
import time

from quadsim.firmware import protocol
from quadsim.firmware.image import ImageController, default_image


def one_run() -> tuple[int, float, dict]:
    ctrl = ImageController(default_image())
    assert ctrl.feed(protocol.encode_set(protocol.SET_POSITIONS, ctrl.feet_mm)) == bytes([protocol.SET_POSITIONS])
    m = ctrl.b.m
    ticks, wall_s = 0, 0.0
    t_emul0, e0 = m.now_ps, m.exceptions_taken
    for command in (lambda: ctrl.add_walk_straight(1.0), lambda: ctrl.add_turn(math.radians(90))):
        command()
        while True:
            t0 = time.perf_counter()
            ctrl.update(0.02)
            _ = (ctrl.joints_rad, ctrl.feet_mm, ctrl.planned_stance, ctrl.servo_ticks)
            wall_s += time.perf_counter() - t0
            ticks += 1
            if ctrl.idle:
                break
    emul_s = (m.now_ps - t_emul0) / 1e12
    stats = {"emulated_s": emul_s, "exceptions_per_tick": (m.exceptions_taken - e0) / ticks}
    return ticks, wall_s, stats


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    best = 0.0
    for k in range(args.repeat):
        ticks, wall_s, st = one_run()
        rate = ticks / wall_s
        best = max(best, rate)
        print(f"run {k}: {ticks} ticks ({st['emulated_s']:.2f} s emulated) in {wall_s:.2f} s wall: {rate:.0f} ticks/s; "
              f"{st['exceptions_per_tick']:.1f} interrupts taken per tick")
    print(f"real time is 50 ticks/s; best of {args.repeat}: {best / 50:.1f}x real time")
    print(f"image_ticks_per_s: {best:.0f}")


if __name__ == "__main__":
    main()
