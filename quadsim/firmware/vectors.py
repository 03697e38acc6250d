"""A Python model of the firmware's protocol handler, used to generate the committed frame vectors.

It applies the serial protocol (docs/spec.md, Serial protocol) to a firmware state (commanded servo angles, assembly offsets, a WalkScript
holding as many pending walks and turns as the firmware's) the way ``firmware/src/protocol.c`` does, with float32 storage. Frame timing: a
frame whose first byte came more than ``FRAME_TIMEOUT_MS`` before the current byte is dropped silently.
"""
from __future__ import annotations

import math
import re
import struct
from pathlib import Path

import numpy as np

from quadsim.model import kinematics
from quadsim.firmware import protocol as p
from quadsim.gait.walk import DEFAULT_GAIT_FILE, NOOP_TURN_RAD, NOOP_WALK_MM, WalkScript, load_gait_params
from quadsim.common.resources import REPO_ROOT
from quadsim.model.robot import DEFAULT_ROBOT_FILE, LEG_NAMES, Robot, load_robot

# Accepted ranges of the walk commands, as float32 like protocol.h, which holds the same numbers.
WALK_MAX_DM = float(np.float32(100.0))
TURN_MAX_RAD = float(np.float32(4.0 * math.pi))
# Assembly offsets beyond the servo's half range make no sense; protocol.h holds the same number.
OFFSET_MAX_RAD = float(np.float32(math.pi / 2))
FW_LIMIT_TOL_RAD = 1e-6
WALKSCRIPT_HEADER = REPO_ROOT / "firmware" / "include" / "walkscript.h"


def pending_capacity() -> int:
    """Walks and turns the firmware's WalkScript holds before planning them, WS_PENDING_CAPACITY in
    walkscript.h."""
    m = re.search(r"^#define WS_PENDING_CAPACITY (\d+)\s*$", WALKSCRIPT_HEADER.read_text(), re.MULTILINE)
    if not m:
        raise RuntimeError(f"{WALKSCRIPT_HEADER}: no WS_PENDING_CAPACITY define")
    return int(m.group(1))


class FirmwareModel:
    """The protocol-visible state of the firmware and its replies to whole frames.

    ``walk`` is the reference WalkScript (no ticks run here: the vectors only exercise queueing, so
    every walk or turn since the last stop is still pending in the firmware).
    """

    def __init__(self, robot: Robot):
        self.robot = robot
        self.q = np.zeros((4, 3), dtype=np.float32)
        self.offsets = np.array([robot.assembly[n].offset for n in LEG_NAMES], dtype=np.float32)
        self.walk = WalkScript(load_gait_params(DEFAULT_GAIT_FILE))
        self.pending_capacity = pending_capacity()
        self.pending = 0
        self._frame = bytearray()
        self._first_ms = 0

    def _in_limits(self, q32: np.ndarray) -> bool:
        lo = np.asarray(self.robot.servo.lower, dtype=np.float32).astype(float)
        hi = np.asarray(self.robot.servo.upper, dtype=np.float32).astype(float)
        q = q32.astype(float)
        return bool(np.all((q >= lo - FW_LIMIT_TOL_RAD) & (q <= hi + FW_LIMIT_TOL_RAD)))

    def _positions(self) -> np.ndarray:
        return kinematics.feet_from_servos(self.robot, self.q.astype(float))

    def handle(self, frame: bytes) -> bytes:
        """The reply to one complete frame."""
        cmd = frame[0]
        nak = bytes([p.NAK])
        if cmd == p.GET_JOINTS:
            return bytes([cmd]) + self.q.astype("<f4").tobytes()
        if cmd == p.GET_OFFSETS:
            return bytes([cmd]) + self.offsets.astype("<f4").tobytes()
        if cmd == p.GET_POSITIONS:
            return bytes([cmd]) + self._positions().astype("<f4").tobytes()
        if cmd in p.SETS:
            v = np.frombuffer(frame[1:], dtype="<f4").reshape(4, 3).copy()
            if not np.all(np.isfinite(v)):
                return nak
            if cmd == p.SET_JOINTS:
                if not self._in_limits(v):
                    return nak
                self.q = v
            elif cmd == p.SET_OFFSETS:
                if np.any(np.abs(v.astype(float)) > OFFSET_MAX_RAD):
                    return nak
                self.offsets = v
            else:
                try:
                    q = kinematics.servos_from_feet(self.robot, v.astype(float), knee="up")
                except kinematics.UnreachableError:
                    return nak
                self.q = q.astype(np.float32)
            return bytes([cmd])
        if cmd in (p.WALK_STRAIGHT, p.TURN):
            (x,) = struct.unpack("<f", frame[1:5])
            limit = WALK_MAX_DM if cmd == p.WALK_STRAIGHT else TURN_MAX_RAD
            if not math.isfinite(x) or abs(x) > limit:
                return nak
            # The firmware holds a fixed number of pending commands; a zero amount queues none.
            noop = abs(x) * 100.0 < NOOP_WALK_MM if cmd == p.WALK_STRAIGHT else abs(x) < NOOP_TURN_RAD
            if not noop and self.pending >= self.pending_capacity:
                return nak
            (self.walk.add_walk_straight if cmd == p.WALK_STRAIGHT else self.walk.add_turn)(x)
            self.pending += 0 if noop else 1
            return bytes([cmd])
        if cmd == p.STOP:
            self.walk.clear()
            self.pending = 0
            return bytes([cmd])
        return nak

    def feed(self, byte: int, now_ms: int) -> bytes:
        """Feed one byte received at ``now_ms``; returns the reply bytes it completes (maybe none)."""
        if self._frame and (now_ms - self._first_ms) % 2**32 > p.FRAME_TIMEOUT_MS:
            self._frame.clear()  # stale partial frame: resynchronise on this byte
        if not self._frame:
            self._first_ms = now_ms
        self._frame.append(byte)
        cmd = self._frame[0]
        need = 1 + p.PAYLOAD_BYTES.get(cmd, 0)
        if len(self._frame) < need:
            return b""
        frame = bytes(self._frame)
        self._frame.clear()
        return self.handle(frame)


def _f32(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float32)


def protocol_cases(robot: Robot):
    """Named sequences of (t_ms, request bytes); each starts from a freshly initialised firmware."""
    q_ok = _f32([[0.1, -0.2, 0.3], [-0.4, 0.5, -0.6], [0.7, -0.8, 0.9], [-1.0, 1.1, -1.2]])
    q_edge = _f32(np.tile([math.pi / 2, -math.pi / 2, 0.0], (4, 1)))
    q_out = q_ok.copy()
    q_out[2, 1] = 1.6
    nan_q = q_ok.copy()
    nan_q[1, 2] = np.nan
    inf_q = q_ok.copy()
    inf_q[3, 0] = np.inf
    stand = kinematics.feet_from_servos(robot, np.tile([0.0, 0.3, 0.4], (4, 1)))
    far = stand.copy()
    far[1] = [400.0, 0.0, -400.0]
    offsets = _f32(np.linspace(-0.1, 0.1, 12).reshape(4, 3))
    bad_offsets = offsets.copy()
    bad_offsets[0, 0] = 1.6
    g, s = p.encode_get, p.encode_set
    cases = {
        "initial_state": [(0, g(p.GET_JOINTS)), (1, g(p.GET_OFFSETS)), (2, g(p.GET_POSITIONS))],
        "set_get_joints": [(0, s(p.SET_JOINTS, q_ok)), (5, g(p.GET_JOINTS)), (6, g(p.GET_POSITIONS))],
        "joints_at_limits": [(0, s(p.SET_JOINTS, q_edge)), (1, g(p.GET_JOINTS))],
        "joints_out_of_range_nak": [(0, s(p.SET_JOINTS, q_ok)), (1, s(p.SET_JOINTS, q_out)), (2, g(p.GET_JOINTS))],
        "joints_nan_nak": [(0, s(p.SET_JOINTS, nan_q)), (1, g(p.GET_JOINTS))],
        "joints_inf_nak": [(0, s(p.SET_JOINTS, inf_q)), (1, g(p.GET_JOINTS))],
        "set_get_offsets": [(0, s(p.SET_OFFSETS, offsets)), (1, g(p.GET_OFFSETS))],
        "offsets_out_of_range_nak": [(0, s(p.SET_OFFSETS, bad_offsets)), (1, g(p.GET_OFFSETS))],
        "set_get_positions": [(0, s(p.SET_POSITIONS, stand)), (1, g(p.GET_POSITIONS)), (2, g(p.GET_JOINTS))],
        "positions_unreachable_nak": [(0, s(p.SET_JOINTS, q_ok)), (1, s(p.SET_POSITIONS, far)),
                                      (2, g(p.GET_JOINTS))],
        "walk_turn_stop": [(0, p.encode_walk_straight(1.0)), (1, p.encode_turn(math.pi / 2)),
                           (2, p.encode_stop())],
        # Any length within range fits (the firmware plans a gait cycle at a time), but it holds four
        # pending commands: the fifth is refused, and accepted after a stop.
        "walk_pending_full_nak": [(0, p.encode_walk_straight(99.0)), (1, p.encode_walk_straight(1.0)),
                                  (2, p.encode_turn(4 * math.pi)), (3, p.encode_turn(-1.0)),
                                  (4, p.encode_walk_straight(1.0)), (5, p.encode_stop()),
                                  (6, p.encode_turn(2 * math.pi))],
        "walk_bad_values_nak": [(0, p.encode_walk_straight(float("nan"))), (1, p.encode_walk_straight(1e6)),
                                (2, p.encode_turn(float("inf"))), (3, p.encode_turn(-100.0))],
        "unknown_commands_nak": [(0, bytes([0x03])), (1, bytes([0x7F])), (2, bytes([0xFF])),
                                 (3, bytes([0x83])), (4, g(p.GET_JOINTS))],
        # A frame split over several reads still completes when it ends within 100 ms of its first byte.
        "split_frame_in_time": [(0, s(p.SET_JOINTS, q_ok)[:10]), (60, s(p.SET_JOINTS, q_ok)[10:30]),
                                (100, s(p.SET_JOINTS, q_ok)[30:]), (101, g(p.GET_JOINTS))],
        # The rest of a frame 101 ms late starts a new frame: its first byte (0x99 here) is unknown -> NAK.
        "split_frame_timeout": [(0, s(p.SET_JOINTS, q_ok)[:10]), (101, s(p.SET_JOINTS, q_ok)[10:11]),
                                (102, g(p.GET_JOINTS))],
        # After noise and a timeout, a clean frame is understood again.
        "resync_after_timeout": [(0, bytes([p.SET_JOINTS, 1, 2, 3])), (500, s(p.SET_JOINTS, q_ok)),
                                 (501, g(p.GET_JOINTS))],
        # The millisecond clock wraps around; age is taken modulo 2^32.
        "clock_wraparound": [(2**32 - 30, s(p.SET_JOINTS, q_ok)[:5]), (20, s(p.SET_JOINTS, q_ok)[5:]),
                             (21, g(p.GET_JOINTS))],
        "back_to_back_frames": [(0, s(p.SET_JOINTS, q_ok) + g(p.GET_JOINTS) + g(p.GET_OFFSETS) + p.encode_stop())],
    }
    return cases


def render_protocol_vectors(robot_file: str | Path = DEFAULT_ROBOT_FILE) -> str:
    """The committed text file of request/reply byte sequences (see its header for the format)."""
    from quadsim.firmware.cformat import banner

    robot = load_robot(robot_file)
    lines = [banner("quadsim firmware vectors", [robot_file], comment="#")]
    lines.append("# Format: `case NAME` starts from a fresh firmware; `step T_MS REQUEST REPLY` feeds REQUEST\n"
                 "# (hex) one byte at a time at clock T_MS and expects REPLY (hex, `-` for none). Float payloads\n"
                 "# of replies compare within 1e-4 rad / 1e-3 mm, every other byte exactly.\n")
    for name, steps in protocol_cases(robot).items():
        model = FirmwareModel(robot)
        lines.append(f"case {name}\n")
        for t_ms, req in steps:
            t = t_ms % 2**32
            reply = b"".join(model.feed(b, t) for b in req)
            lines.append(f"step {t} {req.hex() or '-'} {reply.hex() or '-'}\n")
    return "".join(lines)


def parse_protocol_vectors(text: str) -> dict[str, list[tuple[int, bytes, bytes]]]:
    """Parse the vectors file back into {case: [(t_ms, request, reply)]}."""
    cases: dict[str, list] = {}
    current = None
    for line in text.splitlines():
        if not line or line.startswith("#"):
            continue
        parts = line.split()
        if parts[0] == "case":
            current = cases.setdefault(parts[1], [])
        elif parts[0] == "step" and current is not None:
            t, req, rep = int(parts[1]), parts[2], parts[3]
            current.append((t, bytes.fromhex("" if req == "-" else req), bytes.fromhex("" if rep == "-" else rep)))
        else:
            raise ValueError(f"bad line in protocol vectors: {line!r}")
    return cases
