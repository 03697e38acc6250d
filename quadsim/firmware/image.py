"""The firmware image in the loop: the very ARM ELF that is flashed, run on the emulated STM32L476
(:mod:`stm32emu`), wired as the board description says.

:class:`ImageBoard` is the board: the host writes bytes into UART4 and reads what the image sends back,
at the programmed baud in emulated time; the twelve servo compare values are read from the PWM timers'
registers at the board's timer/channel of each servo; the battery voltage feeds the ADC through the
board's divider.

:class:`ImageController` has the interface of :class:`quadsim.firmware.binding.FirmwareWalkScript`
(``run_episode(controller="image")``): its commands go over emulated UART4 as protocol frames, and each
``update`` is one TIM4 control tick of the image. What it reports is read from the image's RAM by DWARF
name (the firmware's own state): ``joints_rad`` is ``app.fw.q_rad``, the float angles the firmware
commands, so an episode with the image commands the simulated servos as one with the host build does (to
within 1e-6 rad: newlib's sinf and glibc's differ in the last bit);
``servo_ticks`` are the PWM compare registers (1 us per tick: 0.18 deg), which the tests hold equal, tick
for tick, to the host build's. Controller "image_pwm" commands the simulated servos from those compare
values instead (what the real servos get): the summaries then differ from the host build's, because the
float commands of the other controllers are finer than the pulses (docs/image-in-the-loop.md).

Emulated time runs half a control period out of phase with TIM4: a command sent between two ``update``
calls arrives (a 49-byte frame takes 4.3 ms at 115200 baud) before the next tick, as the host build's
``feed`` before its next ``update``.
"""
from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import subprocess
from pathlib import Path

import numpy as np

from quadsim.firmware import protocol
from quadsim.common.errors import InputError
from quadsim.common.resources import REPO_ROOT
from quadsim.model.robot import Robot

ARM_DIR = REPO_ROOT / "firmware" / "arm"
BUILD_ARM = REPO_ROOT / "firmware" / "build-arm"
DEFAULT_IMAGE = BUILD_ARM / "quadsim.elf"
VARIANT_IMAGES = BUILD_ARM / "variants"
WS_IDLE = -1
HELD_UP_TOL_MM = np.float32(1e-3)  # walkscript.c: a foot above the stance height by more is held up
REPLY_TIMEOUT_S = 0.05
BOOT_TIMEOUT_S = 0.5


def _image_error(exc, source: str = "image") -> InputError:
    return InputError(getattr(exc, "path", source), getattr(exc, "field", "image"), getattr(exc, "problem", str(exc)))


class ImageBoard:
    """The image on the emulated chip, wired as ``board`` (default: firmware/board/board.yaml) says.
    ``battery_v``: the cells' voltage at the divider. InputError for a missing or non-ARM ELF."""

    def __init__(self, elf=DEFAULT_IMAGE, board=None, battery_v: float = 8.0, **machine_kw):
        try:
            from stm32emu import ImageError, Machine
        except ImportError:
            raise InputError(str(elf), "image", "running an image needs the `image` extra: pip install -e '.[image]'") from None

        from quadsim.firmware.board import load_board

        self.board = board or load_board()
        try:
            self.m = Machine(elf, hse_hz=self.board.clock.hse_hz, **machine_kw)
        except ImageError as exc:
            raise _image_error(exc) from None
        self.image = self.m.image
        self.tim4 = self.m.tim[4]
        self.set_battery_v(battery_v)

    # ---- wiring ------------------------------------------------------------------------------------------
    def set_battery_v(self, volts: float) -> None:
        self.m.set_adc_input(self.board.battery_channel, volts / self.board.battery_divider)

    def press(self, name: str, pressed: bool = True) -> None:
        """Hold button ``name`` (arm, disarm) pressed or released."""
        b = next(b for b in self.board.buttons if b.name == name)
        self.m.set_pin(b.pin.port, b.pin.number, pressed == b.active_high)

    def led(self, name: str) -> bool:
        led = next(x for x in self.board.leds if x.name == name)
        return self.m.gpio[led.pin.port].output(led.pin.number)

    def servo_ticks(self) -> np.ndarray:
        """(4, 3) the PWM compare registers (CCRx) of the twelve servo channels, legs RF RB LF LB."""
        out = [self.m.tim[s.timer].regs[0x30 + 4 * s.timer_channel] for s in self.board.servos]
        return np.array(out, dtype=np.int64).reshape(4, 3)

    def pwm(self, channel: int) -> tuple[bool, float, float]:
        """(driving, frequency Hz, pulse width us) of servo ``channel`` (leg * 3 + joint)."""
        s = self.board.servos[channel]
        t = self.m.tim[s.timer]
        driving = t.channel_enabled(s.timer_channel) and self.m.pin_mode(s.pin.port, s.pin.number) == (2, s.af)
        return driving, t.update_hz(), t.pulse_s(s.timer_channel) * 1e6

    # ---- time ----------------------------------------------------------------------------------------------
    @property
    def period_ps(self) -> int:
        return 10**12 // self.board.control_tick_hz

    def run_for(self, seconds: float) -> None:
        self.run(lambda: False, seconds)

    def run(self, stop, seconds: float) -> bool:
        """Run until ``stop()`` (True) or ``seconds`` of emulated time (False). EmulationError on a fault."""
        return self.m.run_until(self.m.now_ps + int(round(seconds * 1e12)), stop=stop)

    def u32(self, path: str) -> int:
        return int.from_bytes(self.m.read_field(path), "little")

    def floats(self, path: str) -> np.ndarray:
        return np.frombuffer(self.m.read_field(path), dtype="<f4").astype(float)

    @property
    def ticks(self) -> int:
        """Control ticks the image has run (its board_tick_count)."""
        return self.u32("board_tick_count")

    def boot(self) -> None:
        """Run from reset until the image has done its first control tick (EmulationError if it faults or never ticks)."""
        from stm32emu import EmulationError

        if not self.run(lambda: self.ticks >= 1, BOOT_TIMEOUT_S):
            raise EmulationError(f"{self.image.path.name}: no control tick within {BOOT_TIMEOUT_S:g} s of reset")

    def to_mid_period(self) -> None:
        """Run to half a control period after the last TIM4 update (where commands are exchanged)."""
        nxt = self.tim4.next_update_ps
        target = nxt - self.period_ps // 2
        if target <= self.m.now_ps:
            target += self.period_ps
        self.m.run_until(target)

    def tick(self) -> None:
        """Run one control period: through the next TIM4 tick to the middle of the following period."""
        before = self.ticks
        self.m.run_until(self.tim4.next_update_ps + self.period_ps // 2)
        if self.ticks != before + 1:
            from stm32emu import EmulationError

            raise EmulationError(f"{self.image.path.name}: {self.ticks - before} control ticks in one TIM4 period")

    # ---- the link ------------------------------------------------------------------------------------------
    def send(self, data: bytes) -> None:
        self.m.uart_send(data)

    def take(self) -> bytes:
        return self.m.uart_take()

    def exchange(self, frame: bytes, timeout_s: float = REPLY_TIMEOUT_S) -> bytes:
        """Send ``frame`` and run until its whole reply is out (or ``timeout_s``); returns the reply."""
        self.take()
        self.send(frame)
        log = self.m.uart4.tx_log

        def done():
            if not log or not self.m.uart4.rx_idle:
                return False
            want = protocol.reply_length(log[0][1]) if log[0][1] != protocol.NAK else 1
            return len(log) >= want

        self.run(done, timeout_s)
        return self.take()


class ImageController:
    """The firmware image as an episode controller (WalkScript interface, like FirmwareWalkScript)."""

    def __init__(self, elf=DEFAULT_IMAGE, robot: Robot | None = None, board=None, command_from_pwm: bool = False):
        from stm32emu import ImageError

        self.robot = robot
        self.command_from_pwm = command_from_pwm
        if command_from_pwm:
            from quadsim.model.servo import ServoBank, ServoParams

            self._bank = ServoBank.from_robot(robot, ServoParams.from_robot(robot))
        self.b = ImageBoard(elf, board)
        try:
            self.b.boot()
            self._belly = np.float32(self.b.floats("app.fw.ws.params.belly_y_mm")[0])
        except ImageError as exc:  # an ARM image, but not this firmware's (no board_tick_count, no app)
            raise InputError(exc.path, exc.field, f"{exc.problem} (not a quadsim board image?)") from None
        self.b.to_mid_period()
        self._ik_errors = self.b.u32("app.ik_errors") & 0xFF
        self.last_tick_status = 0

    # ---- commands (protocol frames over UART4) -------------------------------------------------------------
    def _command(self, frame: bytes, what: str) -> None:
        reply = self.b.exchange(frame)
        if reply != frame[:1]:
            raise OverflowError(f"{what}: the image answered {reply.hex() or 'nothing'} (nak: nothing queued)")

    def add_walk_straight(self, distance_dm: float) -> None:
        self._command(protocol.encode_walk_straight(distance_dm), "distance")

    def add_turn(self, angle_rad: float) -> None:
        self._command(protocol.encode_turn(angle_rad), "angle")

    def clear(self) -> None:
        self._command(protocol.encode_stop(), "stop")

    def feed(self, data: bytes, now_ms: int | None = None) -> bytes:
        """Send raw bytes; returns what the image sends back while they are handled."""
        return self.b.exchange(bytes(data))

    def update(self, dt: float) -> None:
        """One control tick of the image (TIM4); ``dt`` must be its period."""
        if abs(dt * self.b.board.control_tick_hz - 1.0) > 1e-9:
            raise ValueError(f"the image ticks every {1 / self.b.board.control_tick_hz} s, not {dt}")
        self.b.tick()
        errors = self.b.u32("app.ik_errors") & 0xFF
        self.last_tick_status = 1 if errors != self._ik_errors else 0
        self._ik_errors = errors

    # ---- state, read from RAM --------------------------------------------------------------------------------
    @property
    def feet_mm(self) -> np.ndarray:
        return self.b.floats("app.fw.ws.feet_mm").reshape(4, 3)

    @property
    def joints_rad(self) -> np.ndarray:
        """(4, 3) rad: the firmware's commanded angles (``app.fw.q_rad``), or with ``command_from_pwm``
        the angles its PWM compare values give (quantised to 1 us, 0.18 deg), as the real servos get them."""
        if self.command_from_pwm:
            from quadsim.model.servo import servo_command_from_ticks

            return servo_command_from_ticks(self.robot, self._bank, self.servo_ticks)
        return self.b.floats("app.fw.q_rad").reshape(4, 3)

    @property
    def servo_ticks(self) -> np.ndarray:
        return self.b.servo_ticks()

    def _i(self, path: str, signed_bytes: int | None = None) -> int:
        raw = self.b.m.read_field(path)
        return int.from_bytes(raw, "little", signed=signed_bytes is not None)

    @property
    def running(self) -> bool:
        return bool(self._i("app.fw.ws.running"))

    @property
    def moving(self) -> int:
        return self._i("app.fw.ws.action.who", 1) if self.running else WS_IDLE

    @property
    def step_index(self) -> int:
        return self._i("app.fw.ws.step_index", 4)

    @property
    def idle(self) -> bool:
        return (self._i("app.fw.ws.count") == 0 and self._i("app.fw.ws.pending_count") == 0
                and (not self.running or bool(self._i("app.fw.ws.action_done"))))

    @property
    def planned_stance(self) -> np.ndarray:
        """Every foot down except the stepping leg and a foot held up (walkscript.c ws_planned_stance)."""
        feet = self.b.m.read_field("app.fw.ws.feet_mm")
        y = np.frombuffer(feet, dtype="<f4").reshape(4, 3)[:, 1]
        held = y > (-self._belly + HELD_UP_TOL_MM)
        moving = self.moving
        return np.array([leg != moving and not held[leg] for leg in range(4)], dtype=bool)


class ServedImage(ImageController):
    """The image behind ``quadsim serve --image``: the link's bytes go into UART4 as they come, and each
    ``update`` runs one control period of emulated time, after which :meth:`take_replies` holds what the
    image sent in it (so a reply leaves within a period, as the robot's could)."""

    def feed(self, data: bytes, now_ms: int | None = None) -> bytes:
        self.b.send(bytes(data))
        return b""

    def take_replies(self) -> bytes:
        return self.b.take()

    def reset_parser(self) -> None:
        """A new client on the link: the bytes still on the wire and the replies not yet taken are dropped,
        and the image's parser forgets its partial frame (as after the 100 ms frame timeout of a quiet line)."""
        uart = self.b.m.uart4
        uart.rx_queue.clear()
        uart.rx_next_ps = None
        self.b.take()
        f = self.b.m.image.field("app.parser.len")
        self.b.m.uc.mem_write(f.address, bytes(f.size))

    @property
    def pulsing(self) -> bool:
        """The servo outputs are armed (after the first accepted set or motion command, or the arm button)."""
        return bool(self.b.u32("board_servos_on"))


# ---- images per gait parameter set ------------------------------------------------------------------------
def walk_header_for(params) -> str:
    """walk_params.h for a GaitParams (the macros ``quadsim firmware regen`` writes for the same parameters)."""
    from quadsim.firmware import codegen as fwgen

    return fwgen.walk_header_text(params, fwgen.banner("quadsim.firmware.image.walk_header_for", []), "gait params")


def image_for_params(params) -> Path:
    """The ARM image with ``params`` compiled in: firmware/build-arm/variants/<hash of its walk_params.h>/
    quadsim.elf, made with the arm Makefile (which rebuilds it when a firmware source changed)."""
    text = walk_header_for(params)
    out = VARIANT_IMAGES / hashlib.sha256(text.encode()).hexdigest()[:16]
    params_dir = out / "params"
    params_dir.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one make per directory at a time (parallel test workers)
        header = params_dir / "walk_params.h"
        if not header.is_file() or header.read_text() != text:
            header.write_text(text)
        res = subprocess.run(["make", "-s", "-C", str(ARM_DIR), f"OUT={out}", f"PARAMS_DIR={params_dir}",
                              f"{out}/quadsim.elf"], capture_output=True, text=True)
    elf = out / "quadsim.elf"
    if res.returncode != 0 or not elf.is_file():
        raise RuntimeError(f"building the image for these gait parameters failed:\n{res.stdout}{res.stderr}")
    return elf


def default_image() -> Path:
    """firmware/build-arm/quadsim.elf, built with the arm Makefile if it is missing (``make firmware-arm``
    builds it too; the Makefile rebuilds it when a source changed)."""
    BUILD_ARM.mkdir(parents=True, exist_ok=True)
    with open(BUILD_ARM / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one make at a time (parallel test workers)
        res = subprocess.run(["make", "-s", "-C", str(ARM_DIR), f"OUT={BUILD_ARM}", str(DEFAULT_IMAGE)],
                             capture_output=True, text=True)
    if res.returncode != 0 or not DEFAULT_IMAGE.is_file():
        raise RuntimeError(f"building {DEFAULT_IMAGE} failed:\n{res.stdout}{res.stderr}")
    return DEFAULT_IMAGE


def make_controller(params, robot: Robot, elf=None, command_from_pwm: bool = False) -> ImageController:
    """``run_episode(controller="image")``: the image built with ``params``, booted, commanded into its
    home stance with its own ``set positions`` (as :func:`quadsim.firmware.binding.boot_home` does), which
    also arms its servo outputs. ``command_from_pwm`` (controller "image_pwm"): the simulated servos get
    the angles of its PWM compare values instead of its float commands."""
    from quadsim.firmware.binding import check_geometry

    # The image and the host library compile the same robot_params.h: the host build checks it against
    # the robot file the episode simulates (InputError naming the regen step when they differ).
    check_geometry(robot)
    ctrl = ImageController(elf or image_for_params(params), robot, command_from_pwm=command_from_pwm)
    reply = ctrl.b.exchange(protocol.encode_set(protocol.SET_POSITIONS, ctrl.feet_mm))
    if reply != bytes([protocol.SET_POSITIONS]):
        raise RuntimeError(f"the image refused its own home stance (reply {reply.hex() or 'none'})")
    if command_from_pwm:
        # The compare registers take the stance at the image's next control tick (until then they are 0:
        # no pulses); an episode reads them from its first tick on.
        ctrl.b.tick()
    return ctrl
