"""The simulated robot behind a serial port, answered by the C firmware itself (firmware in the loop).

With ``image`` (``quadsim serve --image ELF``) the ARM firmware image runs on the emulated STM32L476
instead (:class:`quadsim.firmware.image.ServedImage`): the link's bytes go into its UART4, its replies come
back after the control period they were sent in, and its PWM compare registers drive the servos. Its
outputs give no pulses until armed (the first accepted set or motion command); until then the simulated
robot, spawned standing, is held in that stance.

``quadsim serve`` runs :class:`Server`: the robot spawned standing in the home stance (as
:func:`quadsim.sim.episode.run_episode` spawns it), and the firmware (``libquadsim_fw`` through
:class:`quadsim.firmware.binding.FirmwareWalkScript`: its protocol parser and dispatcher, WalkScript and IK)
behind a :class:`PtyLink` (a pseudo-terminal, so any serial program can open it) or a :class:`TcpLink`
(``socket://host:port`` for pyserial). The loop mirrors the firmware's main loop (``firmware/src/app.c``):

- every byte that arrives is fed to the protocol handler at once, stamped with the firmware clock (ms of
  wall time since start: the 100 ms frame timeout is about the wire, which runs in wall time), and its
  reply written back;
- every 20 ms control tick: the firmware tick (WalkScript, IK), then the simulated servos get what the
  firmware's PWM compare values say (so ``set offsets`` over the wire moves them too), then 20 ms of physics.

Real-time pacing by default (a person can watch with ``gui``); without it the ticks run back to back, so the
simulated robot moves faster than the wall clock. ``status_file``: a JSON snapshot of the simulated robot
written (atomically) after every tick, for tests and tools; it is not part of the wire protocol.
"""
from __future__ import annotations

import json
import math
import os
import select
import socket
import time
import tty
from pathlib import Path

import numpy as np

from quadsim.sim.episode import CONTROL_DT_S, home_stance, steps_in_tick, urdf_text_for
from quadsim.common.errors import InputError
from quadsim.common.fileio import write_atomic
from quadsim.firmware.binding import make_controller
from quadsim.model.robot import default_robot, load_robot
from quadsim.model.servo import ServoBank, ServoParams, servo_command_from_ticks
from quadsim.sim.engine import check_engine, make_sim
from quadsim.sim.pybullet_engine import DEFAULT_PHYSICS_HZ, FloorSpec, quat_to_rpy
from quadsim.gait.variants import resolve_params

# A real-time loop more than this far behind (a paused GUI, a slow machine) restarts its schedule
# instead of running a burst of ticks to catch up.
MAX_LAG_S = 0.2
READ_CHUNK_BYTES = 4096
# Replies wait for the client to read them; after this long without a byte taken, the line counts as
# dead and what waits is dropped (a UART's TX into a dead line).
WRITE_TIMEOUT_S = 5.0
# With this much reply waiting, requests are left unread until the client reads (it sees the back-pressure
# as a slow line) instead of replies piling up without bound.
MAX_PENDING_BYTES = 1 << 20


class _Outbox:
    """Replies that wait for room on the link, sent in order as the client reads: none is lost while
    the client reads within :data:`WRITE_TIMEOUT_S`. Subclasses give ``_send(view) -> bytes sent``."""

    def __init__(self):
        self._out = bytearray()
        self._stuck_since_s: float | None = None
        self.dropped_bytes = 0
        # Bumped whenever the peer changes (a TCP client comes or goes): the parser starts afresh.
        self.generation = 0

    def write(self, data: bytes) -> None:
        self._out += data
        self.flush()

    def pending(self) -> int:
        """Reply bytes waiting for room."""
        return len(self._out)

    def flush(self) -> None:
        """Send what the link takes now, without blocking; drop it all after WRITE_TIMEOUT_S without progress."""
        if not self._out:
            return
        try:
            n = self._send(memoryview(self._out))
        except (BlockingIOError, InterruptedError):
            n = 0
        except OSError:
            self._drop()
            return
        if n:
            del self._out[:n]
            self._stuck_since_s = None
        elif self._stuck_since_s is None:
            self._stuck_since_s = time.monotonic()
        elif time.monotonic() - self._stuck_since_s > WRITE_TIMEOUT_S:
            self._drop()

    def _drop(self) -> None:
        self.dropped_bytes += len(self._out)
        self._out.clear()
        self._stuck_since_s = None

    def write_fds(self) -> list:
        """What to wait on for room: the link while replies wait."""
        return self._write_fds() if self._out else []


class PtyLink(_Outbox):
    """A pseudo-terminal: the server holds the master, clients open :attr:`path` (the slave) as a serial port."""

    def __init__(self):
        super().__init__()
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line editing: bytes pass through untouched
        os.set_blocking(self._master, False)
        self.path = os.ttyname(self._slave)
        self.url = self.path

    def fds(self) -> list[int]:
        return [self._master]

    def _write_fds(self) -> list[int]:
        return [self._master]

    def read(self) -> bytes:
        try:
            return os.read(self._master, READ_CHUNK_BYTES)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError:  # EIO: no client has the slave open just now
            return b""

    def _send(self, view) -> int:
        return os.write(self._master, view)

    def close(self) -> None:
        os.close(self._master)
        os.close(self._slave)


class TcpLink(_Outbox):
    """A TCP socket, one client at a time (a newer connection replaces the older one). Each connection
    starts afresh: nothing of an earlier client's frames or replies reaches it."""

    def __init__(self, port: int, host: str = "127.0.0.1"):
        super().__init__()
        try:
            self._server = socket.create_server((host, int(port)))
        except (OSError, OverflowError) as exc:  # OverflowError: a port outside 0-65535
            raise InputError("serve", "--tcp", f"cannot listen on {host}:{port}: {getattr(exc, 'strerror', None) or exc}") from None
        self._server.setblocking(False)
        self._conn: socket.socket | None = None
        self.host, self.port = self._server.getsockname()[:2]
        self.url = f"socket://{self.host}:{self.port}"

    def fds(self) -> list:
        return [self._server] + ([self._conn] if self._conn else [])

    def _write_fds(self) -> list:
        return [self._conn] if self._conn else []

    def _hang_up(self) -> None:
        """Forget the client: its replies still waiting and (through :attr:`generation`) its partial frame."""
        if self._conn:
            self._conn.close()
            self._conn = None
        self._out.clear()
        self._stuck_since_s = None
        self.generation += 1

    def read(self) -> bytes:
        try:
            conn, _ = self._server.accept()
        except (BlockingIOError, InterruptedError):
            pass
        else:
            self._hang_up()
            conn.setblocking(False)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # replies are tiny: send them now
            self._conn = conn
        if not self._conn:
            return b""
        try:
            data = self._conn.recv(READ_CHUNK_BYTES)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError:
            data = b""
        if not data:  # the client hung up
            self._hang_up()
        return data

    def _send(self, view) -> int:
        if not self._conn:
            raise OSError("no client")
        return self._conn.send(view)

    def close(self) -> None:
        if self._conn:
            self._conn.close()
        self._server.close()


def _pending(link) -> int:
    return link.pending() if hasattr(link, "pending") else 0


class Server:
    """The simulated robot and its firmware; :meth:`serve` answers ``link`` until told to stop."""

    def __init__(self, link, robot_file=None, variant: str = "thesis", params_file=None, friction=None,
                 gui: bool = False, physics_hz: float | None = None, status_file=None, image=None, engine=None):
        self.link = link
        self.robot = default_robot() if robot_file is None else load_robot(robot_file)
        robot = self.robot
        mu = robot.floor_friction if friction is None else float(friction)
        if not (math.isfinite(mu) and mu > 0):
            raise InputError("serve", "--friction", f"must be > 0, got {friction}")
        self.physics_hz = float(DEFAULT_PHYSICS_HZ if physics_hz is None else physics_hz)
        self.status_file = None if status_file is None else Path(status_file)
        if image is None:
            self.fw = make_controller(resolve_params(variant, params_file), robot)
        else:  # the ARM image on the emulated board answers instead (its own compiled-in gait)
            from quadsim.firmware.image import ServedImage

            self.fw = ServedImage(image, robot)
        servo = ServoParams.from_robot(robot)
        self.bank = ServoBank.from_robot(robot, servo)
        q_home, stand_z_m = home_stance(robot, self.fw.feet_mm)
        floor = FloorSpec(mu, robot.floor_spinning_friction, robot.floor_rolling_friction)
        self.sim = make_sim(check_engine(engine, "serve"), robot, urdf_text=urdf_text_for(robot_file),
                            physics_hz=self.physics_hz, floor=floor, gui=gui, servo=servo)
        self.sim.reset_state([0.0, 0.0, stand_z_m + self.sim.floor_z_max_m], 0.0,
                             self.bank.joint_from_command(q_home))
        self.q_meas_rad = self.sim.joint_state()[0]
        self.q_servo_cmd_rad = q_home
        self.q_home_rad = q_home
        self.tick = 0
        self.ik_error_ticks = 0
        self.yaw_rad = 0.0  # unwrapped: a full turn reads 2 pi, not 0
        self._t0_s = time.monotonic()
        self._link_generation = getattr(link, "generation", 0)
        self._write_status()  # an unwritable status file is refused now, before the link is announced

    # ---- the firmware's main loop --------------------------------------------------------------------
    def now_ms(self) -> int:
        """The firmware's millisecond clock (wall time since start, 32-bit like the MCU's)."""
        return int((time.monotonic() - self._t0_s) * 1000.0) % 2**32

    def poll_link(self) -> int:
        """Feed the bytes waiting on the link to the firmware, write its replies; returns bytes read. A new
        peer on the link (another TCP client) meets a fresh protocol parser."""
        data = self.link.read()
        generation = getattr(self.link, "generation", 0)
        if generation != self._link_generation:
            self.fw.reset_parser()
            self._link_generation = generation
        if data:
            reply = self.fw.feed(data, self.now_ms())
            if reply:
                self.link.write(reply)
        return len(data)

    def control_tick(self) -> None:
        """One 20 ms tick: firmware tick, the servos commanded from its PWM, physics, status."""
        self.fw.update(CONTROL_DT_S)
        if self.fw.last_tick_status != 0:
            self.ik_error_ticks += 1
        take_replies = getattr(self.fw, "take_replies", None)  # the image answers in emulated time
        if take_replies is not None:
            reply = take_replies()
            if reply:
                self.link.write(reply)
        if getattr(self.fw, "pulsing", True):
            ticks = np.asarray(self.fw.servo_ticks)
            # A compare value of 0 gives no pulse: that servo holds what it was last told.
            self.q_servo_cmd_rad = np.where(ticks == 0, self.q_servo_cmd_rad,
                                            servo_command_from_ticks(self.robot, self.bank, ticks))
        else:
            # An image's outputs give no pulses until armed: an SG-90 without pulses is limp, and the
            # simulated robot is held in the stance it spawned in (as a builder holds it up) until then.
            self.q_servo_cmd_rad = self.q_home_rad
        target, force = self.bank.update(self.q_servo_cmd_rad, self.q_meas_rad)
        self.sim.command_servos(target, force)
        self.sim.step(steps_in_tick(self.tick, self.physics_hz))
        self.tick += 1
        self.q_meas_rad = self.sim.joint_state()[0]
        _, quat, _, _ = self.sim.base_state()
        yaw = float(quat_to_rpy(quat)[2])
        self.yaw_rad += math.remainder(yaw - self.yaw_rad, 2.0 * math.pi)
        self._write_status()

    def _write_status(self) -> None:
        if self.status_file is None:
            return
        try:
            write_atomic(self.status_file, json.dumps(self.status()))
        except OSError as exc:
            raise InputError(str(self.status_file), "--status-file", f"cannot write: {exc.strerror or exc}") from None

    def status(self) -> dict:
        """The simulated robot now: base pose (world frame, m, rad), servo commands and joints (rad)."""
        pos, quat, _, _ = self.sim.base_state()
        rpy = quat_to_rpy(quat)
        return {
            "tick": self.tick, "sim_time_s": self.tick * CONTROL_DT_S, "base_pos_m": [float(v) for v in pos],
            "base_roll_rad": float(rpy[0]), "base_pitch_rad": float(rpy[1]), "base_yaw_rad": self.yaw_rad,
            "idle": self.fw.idle, "moving": self.fw.moving, "ik_error_ticks": self.ik_error_ticks,
            "servo_command_rad": np.asarray(self.q_servo_cmd_rad).tolist(), "joint_rad": self.q_meas_rad.tolist(),
        }

    def serve(self, should_stop, realtime: bool = True) -> None:
        """Answer the link and tick until ``should_stop()`` is true (checked at least every 20 ms)."""
        next_tick_s = time.monotonic()
        while not should_stop():
            # A TCP link's set changes as clients come and go; with too much reply waiting, requests wait.
            fds = self.link.fds() if _pending(self.link) < MAX_PENDING_BYTES else []
            out_fds = self.link.write_fds() if hasattr(self.link, "write_fds") else []
            wait_s = max(0.0, next_tick_s - time.monotonic()) if realtime else 0.0
            # Wait for bytes (or room for replies) until the tick is due: replies go out as soon as a
            # frame is complete and the client has room for them.
            ready, room, _ = select.select(fds, out_fds, [], wait_s)
            if room or out_fds:
                self.link.flush()  # also when no room came: the write timeout counts from here
            if ready:
                self.poll_link()
            now_s = time.monotonic()
            if realtime and now_s < next_tick_s:
                continue
            self.control_tick()
            next_tick_s += CONTROL_DT_S
            if now_s - next_tick_s > MAX_LAG_S:
                next_tick_s = now_s

    def close(self) -> None:
        self.sim.close()
        self.link.close()

    def summary(self) -> str:
        """One line about where the simulated robot ended up."""
        s = self.status()
        x, y, _ = s["base_pos_m"]
        return (f"served {self.tick} ticks ({s['sim_time_s']:.2f} s simulated); base at x {x * 1000:+.1f} mm, "
                f"y {y * 1000:+.1f} mm, yaw {math.degrees(self.yaw_rad):+.1f} deg")
