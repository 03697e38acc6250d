"""A host-side client of the robot's serial protocol (docs/spec.md, Serial protocol), on pyserial.

Any pyserial URL works (``serial.serial_for_url``): a device path (``/dev/ttyUSB0``, the pty of
``quadsim serve --pty``), ``socket://127.0.0.1:PORT`` (``quadsim serve --tcp PORT``), ``loop://``.
Angles are servo angles in rad, positions foot x, y, z in mm (thesis frame), arrays (4, 3) in leg order
RF RB LF LB. One request at a time; every failure is a :class:`LinkError` subclass.
"""
from __future__ import annotations

import numpy as np
import serial

from quadsim.firmware import protocol as p

DEFAULT_TIMEOUT_S = 1.0
DEFAULT_BAUD = 115200

KINDS = {"joints": (p.GET_JOINTS, p.SET_JOINTS), "offsets": (p.GET_OFFSETS, p.SET_OFFSETS),
         "positions": (p.GET_POSITIONS, p.SET_POSITIONS)}


class LinkError(RuntimeError):
    """The robot did not answer a request as the protocol says."""


class NoReply(LinkError):
    """Nothing came back within the timeout."""


class ShortReply(LinkError):
    """The reply started but ended before its last byte (within the timeout)."""


class BadReply(LinkError):
    """The reply does not answer the request (wrong first byte)."""


class Nak(LinkError):
    """The robot refused the request (0x7F): unknown command, or a value non-finite, out of range or
    unreachable. Its state is unchanged."""


class Client:
    """Talks to the firmware over one pyserial port; use as a context manager or call :meth:`close`."""

    def __init__(self, url: str, timeout_s: float = DEFAULT_TIMEOUT_S, baudrate: int = DEFAULT_BAUD):
        self.url = url
        self.timeout_s = float(timeout_s)
        try:
            self.port = serial.serial_for_url(url, baudrate=baudrate, timeout=self.timeout_s,
                                              write_timeout=self.timeout_s)
        except (serial.SerialException, ValueError) as exc:
            raise LinkError(f"cannot open {url}: {exc}") from None

    def close(self) -> None:
        self.port.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---- one exchange -------------------------------------------------------------------------------
    def request(self, frame: bytes) -> p.Reply:
        """Send one request frame and read its whole reply; raises NoReply, ShortReply, BadReply or Nak."""
        frame = bytes(frame)
        cmd = frame[0]
        self.port.reset_input_buffer()  # bytes left over from an earlier exchange answer nothing now
        try:
            self.port.write(frame)
            self.port.flush()
        except serial.SerialTimeoutException:
            raise NoReply(f"{self.url}: writing {cmd:#04x} timed out after {self.timeout_s:g} s") from None
        first = self.port.read(1)
        if not first:
            raise NoReply(f"{self.url}: no reply to {cmd:#04x} within {self.timeout_s:g} s")
        if first[0] == p.NAK:
            raise Nak(f"{self.url}: request {cmd:#04x} refused (NAK)")
        if first[0] != cmd:
            raise BadReply(f"{self.url}: reply byte {first[0]:#04x} does not answer {cmd:#04x}")
        need = p.reply_length(cmd) - 1
        rest = self.port.read(need) if need else b""
        if len(rest) < need:
            raise ShortReply(f"{self.url}: reply to {cmd:#04x} has {1 + len(rest)} of {need + 1} bytes "
                             f"after {self.timeout_s:g} s")
        return p.decode_reply(cmd, first + rest)

    # ---- the commands -------------------------------------------------------------------------------
    def get(self, kind: str) -> np.ndarray:
        """``kind`` "joints" (rad), "offsets" (rad) or "positions" (mm): the firmware's state, (4, 3)."""
        return self.request(p.encode_get(_kind(kind)[0])).values

    def set(self, kind: str, values) -> None:
        """Set joints (rad), offsets (rad) or positions (mm) from (4, 3) or 12 values; Nak if refused."""
        self.request(p.encode_set(_kind(kind)[1], _twelve(values)))

    def get_joints(self) -> np.ndarray:
        return self.get("joints")

    def get_offsets(self) -> np.ndarray:
        return self.get("offsets")

    def get_positions(self) -> np.ndarray:
        return self.get("positions")

    def set_joints(self, q_rad) -> None:
        self.set("joints", q_rad)

    def set_offsets(self, offsets_rad) -> None:
        self.set("offsets", offsets_rad)

    def set_positions(self, feet_mm) -> None:
        self.set("positions", feet_mm)

    def walk(self, distance_dm: float) -> None:
        """Queue a straight creep walk of ``distance_dm`` decimetres (negative = backwards)."""
        self.request(p.encode_walk_straight(float(distance_dm)))

    def turn(self, angle_rad: float) -> None:
        """Queue a turn in place by ``angle_rad`` (positive = left)."""
        self.request(p.encode_turn(float(angle_rad)))

    def stop(self) -> None:
        """Stop walking and clear the firmware's script."""
        self.request(p.encode_stop())


def _kind(kind: str) -> tuple[int, int]:
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}; expected one of {sorted(KINDS)}")
    return KINDS[kind]


def _twelve(values) -> np.ndarray:
    a = np.asarray(values, dtype=float).reshape(-1)
    if a.size != 12:
        raise ValueError(f"expected 12 values (4 legs x 3), got {a.size}")
    return a
