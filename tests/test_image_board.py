"""The ARM image (firmware/build-arm/quadsim.elf) on the emulated STM32L476: boot, clock tree, servo PWM,
watchdog and stack, held to the board description (firmware/board/board.yaml, board.h)."""
from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadsim.firmware import protocol
from quadsim.firmware.board import load_board
from quadsim.firmware.codegen import servo_pulse_us
from quadsim.firmware.image import ImageBoard, default_image
from quadsim.common.resources import REPO_ROOT
from quadsim.model.robot import default_robot
from stm32emu import Machine
from stm32emu.pinmux import pin_signal

pytestmark = pytest.mark.slow  # the ARM image on the emulated board

BOOT_INSTRUCTIONS_MAX = 100_000  # reset to the main loop's first sleep (measured: 16,490, 2.1 ms)
BOARD_H = REPO_ROOT / "firmware" / "board" / "board.h"


@pytest.fixture(scope="module")
def elf():
    return default_image()


@pytest.fixture(scope="module")
def board():
    return load_board()


def board_h_constant(name: str) -> int:
    m = re.search(rf"#define {name} (\d+)u?", BOARD_H.read_text())
    assert m, f"{name} not in {BOARD_H}"
    return int(m.group(1))


def test_boot_enables_the_fpu_first_and_reaches_the_main_loop(elf):
    # Counting every instruction; the machine's FP check would have raised on a float instruction run
    # before CPACR granted CP10/CP11 (test_image_model.py shows that it does).
    m = Machine(elf, count_instructions=True)
    m.add_breakpoint(m.image.address("board_sleep"))
    assert m.run_until(max_ps=int(0.1e12)), "the main loop's sleep was never reached"
    assert m.fpu_enabled
    assert 0 < m.instructions <= BOOT_INSTRUCTIONS_MAX
    assert m.resets == [] and m.active == []


def test_clock_tree_reaches_the_frequencies_the_firmware_claims(elf, board):
    b = ImageBoard(elf, board)
    b.boot()
    rcc = b.m.rcc
    assert rcc.sysclk_hz == board.clock.sysclk_hz == board_h_constant("BOARD_SYSCLK_HZ") == 80_000_000
    assert rcc.hclk_hz == board_h_constant("BOARD_HCLK_HZ")
    assert rcc.pclk1_hz == board_h_constant("BOARD_PCLK1_HZ")
    assert rcc.pclk2_hz == board_h_constant("BOARD_PCLK2_HZ")
    assert rcc.timer_clock_hz(1) == board_h_constant("BOARD_APB1_TIMER_HZ")
    assert rcc.timer_clock_hz(2) == board_h_constant("BOARD_APB2_TIMER_HZ")
    assert (rcc.regs[rcc.CFGR] >> 2 & 3) == 3, "SYSCLK is not the PLL"
    assert b.m.flash.latency == board.clock.flash_wait_states == board_h_constant("BOARD_FLASH_LATENCY_WS")
    assert b.m.uart4.baud() == pytest.approx(board.uart_baud, rel=0.005)
    assert b.m.scs.systick_hz() / (b.m.scs.regs[0x014] + 1) == pytest.approx(board.systick_hz, rel=1e-9)
    assert b.tim4.update_hz() == pytest.approx(board.control_tick_hz, rel=1e-9)


def test_servo_outputs_give_no_pulses_until_armed(elf, board):
    b = ImageBoard(elf, board)
    b.boot()
    assert b.exchange(protocol.encode_get(protocol.GET_JOINTS))[:1] == bytes([protocol.GET_JOINTS])
    b.tick()
    assert all(b.pwm(ch)[2] == 0.0 for ch in range(12)), "a get must not arm the outputs"
    assert not b.led("servos")


def test_pwm_channels_at_50_hz_on_their_pins_with_the_servo_mapping(elf, board):
    robot = default_robot()
    b = ImageBoard(elf, board)
    b.boot()
    q = np.linspace(-0.9, 0.9, 12).reshape(4, 3)  # every channel at a different angle
    offsets = np.array([[0.05, -0.04, 0.03], [-0.02, 0.01, 0.0], [0.04, 0.02, -0.03], [0.0, -0.05, 0.06]])
    for step, (cmd, values) in enumerate(((protocol.SET_JOINTS, q), (protocol.SET_OFFSETS, offsets))):
        assert b.exchange(protocol.encode_set(cmd, values)) == bytes([cmd])
        b.tick()  # the tick writes the compare registers (preloaded) ...
        b.tick()  # ... and each timer's next update event loads them
        for ch, s in enumerate(board.servos):
            driving, hz, pulse_us = b.pwm(ch)
            assert driving, f"{s.name}: TIM{s.timer} CH{s.timer_channel} does not drive {s.pin.name}"
            assert pin_signal(b.m, s.pin.port, s.pin.number) == f"TIM{s.timer}_CH{s.timer_channel}"
            assert b.m.pin_mode(s.pin.port, s.pin.number) == (2, s.af)
            assert hz == pytest.approx(50.0, rel=0.005)
            leg, joint = divmod(ch, 3)
            want = servo_pulse_us(robot, leg, joint, q[leg, joint], None if step == 0 else offsets[leg, joint])
            assert abs(pulse_us - want) <= 1.0, f"{s.name}: {pulse_us} us, want {want:.2f} us"
    assert b.led("servos")


def test_control_tick_runs_at_50_hz_of_emulated_time(elf, board):
    b = ImageBoard(elf, board)
    b.boot()
    t0, n0 = b.m.now_s, b.ticks
    b.run_for(2.0)
    assert (b.ticks - n0) == pytest.approx(2.0 * board.control_tick_hz, abs=1)
    assert b.m.now_s - t0 == pytest.approx(2.0)
    assert b.u32("board_tick_overruns") == 0


def test_a_hung_loop_is_reset_by_the_watchdog(elf, board):
    b = ImageBoard(elf, board)
    b.boot()
    b.run_for(0.5)
    assert b.m.resets == [], "the watchdog fired on a healthy loop"
    # Patch a branch-to-self over the control tick: the next tick hangs the main loop there.
    hang_at = b.image.address("app_control_tick")
    b.m.patch(hang_at, b"\xfe\xe7")
    t_hang = b.m.now_s
    b.run_for(0.4)
    assert [cause for _, cause in b.m.resets][:1] == ["IWDG"]
    t_reset = b.m.resets[0][0] / 1e12
    timeout_s = board.watchdog_timeout_ms / 1000.0
    # The last refresh was at the tick before the hang: within one control period before t_hang.
    assert timeout_s - 1.0 / board.control_tick_hz <= t_reset - t_hang <= timeout_s
    assert b.m.rcc.regs[0x94] >> 29 & 1, "RCC.CSR.IWDGRSTF not set after the watchdog reset"


def test_stack_high_water_by_painting(elf):
    out = subprocess.run([sys.executable, "-m", "stm32emu.stack", str(elf), "--seconds", "3"],
                         capture_output=True, text=True, check=True).stdout
    last = out.strip().splitlines()[-1]
    m = re.fullmatch(r"stack high-water: (\d+) B", last)
    assert m, last
    img = Machine(elf).image
    reserve = img.address("_estack") - img.address("_sstack")
    assert 200 < int(m.group(1)) < reserve


def test_the_arm_button_arms_the_servos_after_its_debounce(elf, board):
    b = ImageBoard(elf, board)
    b.boot()
    b.press("arm")
    for _ in range(board.debounce_ticks - 1):
        b.tick()
    assert not b.u32("board_servos_on"), "armed before the debounce"
    b.press("arm", False)  # a bounce: released before it counted
    for _ in range(board.debounce_ticks + 1):
        b.tick()
    assert not b.u32("board_servos_on")
    b.press("arm")
    for _ in range(board.debounce_ticks + 2):
        b.tick()
    assert b.u32("board_servos_on") and b.led("servos")
    assert all(b.pwm(ch)[2] > 0 for ch in range(12))


def test_the_red_led_follows_the_battery_with_hysteresis(elf, board):
    b = ImageBoard(elf, board, battery_v=8.0)
    b.boot()
    seen = []
    for volts in (8.0, board.battery_low_v + 0.1, board.battery_low_v - 0.1, board.battery_ok_v - 0.1,
                  board.battery_ok_v + 0.1):
        b.set_battery_v(volts)
        b.tick()
        b.tick()  # one tick converts, the next reads the result
        seen.append(b.led("battery_low"))
    assert seen == [False, False, True, True, False]


_BOARD_CACHE = {}


def _armed_board(elf):
    if "b" not in _BOARD_CACHE:
        b = ImageBoard(elf)
        b.boot()
        _BOARD_CACHE["b"] = b
    return _BOARD_CACHE["b"]


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_commanded_angles_give_the_servo_mapping_pulses(elf, data):
    robot = default_robot()
    b = _armed_board(elf)
    q = np.zeros((4, 3))
    for leg, name in enumerate(("rf", "rb", "lf", "lb")):
        g = robot.leg(name)
        for j in range(3):
            q[leg, j] = data.draw(st.floats(float(g.lower_arr[j]), float(g.upper_arr[j])), label=f"{name}{j}")
    q = q.astype(np.float32).astype(float)  # what the wire carries
    assert b.exchange(protocol.encode_set(protocol.SET_JOINTS, q)) == bytes([protocol.SET_JOINTS])
    b.tick()
    b.tick()
    for ch in range(12):
        leg, joint = divmod(ch, 3)
        _, hz, pulse_us = b.pwm(ch)
        assert abs(pulse_us - servo_pulse_us(robot, leg, joint, q[leg, joint])) <= 1.0
