"""The serial wire format of docs/spec.md, Serial protocol: encode requests, decode replies. Pure bytes, no I/O.

Binary, little-endian; a message is one command byte and its payload. Angle payloads are servo angles
(rad), position payloads foot x, y, z (mm, thesis frame), both 12 float32 in leg order RF, RB, LF, LB.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

GET_JOINTS = 0x00
GET_OFFSETS = 0x01
GET_POSITIONS = 0x02
SET_JOINTS = 0x80
SET_OFFSETS = 0x81
SET_POSITIONS = 0x82
WALK_STRAIGHT = 0x10
TURN = 0x11
STOP = 0x12
NAK = 0x7F

GETS = (GET_JOINTS, GET_OFFSETS, GET_POSITIONS)
SETS = (SET_JOINTS, SET_OFFSETS, SET_POSITIONS)
ARRAY_BYTES = 48  # 12 float32
# Payload length (bytes) after the command byte, for every known command.
PAYLOAD_BYTES = {
    GET_JOINTS: 0, GET_OFFSETS: 0, GET_POSITIONS: 0,
    SET_JOINTS: ARRAY_BYTES, SET_OFFSETS: ARRAY_BYTES, SET_POSITIONS: ARRAY_BYTES,
    WALK_STRAIGHT: 4, TURN: 4, STOP: 0,
}
# A frame not completed within this long after its first byte is dropped (ms).
FRAME_TIMEOUT_MS = 100


class ProtocolError(ValueError):
    """A reply that does not fit the request it answers."""


def _array(values) -> bytes:
    a = np.asarray(values, dtype="<f4").reshape(-1)
    if a.size != 12:
        raise ValueError(f"expected 12 values (4 legs x 3), got {a.size}")
    return a.tobytes()


def encode_get(cmd: int) -> bytes:
    """A get request (GET_JOINTS, GET_OFFSETS or GET_POSITIONS)."""
    if cmd not in GETS:
        raise ValueError(f"not a get command: {cmd:#04x}")
    return bytes([cmd])


def encode_set(cmd: int, values) -> bytes:
    """A set request: servo angles (rad) or foot positions (mm), shape (4, 3) or (12,)."""
    if cmd not in SETS:
        raise ValueError(f"not a set command: {cmd:#04x}")
    return bytes([cmd]) + _array(values)


def encode_walk_straight(distance_dm: float) -> bytes:
    return bytes([WALK_STRAIGHT]) + struct.pack("<f", distance_dm)


def encode_turn(angle_rad: float) -> bytes:
    return bytes([TURN]) + struct.pack("<f", angle_rad)


def encode_stop() -> bytes:
    return bytes([STOP])


def reply_length(cmd: int) -> int:
    """Bytes of the reply to an accepted request ``cmd`` (a NAK is always 1 byte)."""
    return 1 + ARRAY_BYTES if cmd in GETS else 1


@dataclass(frozen=True)
class Reply:
    """A decoded reply: ``ok`` is False for a NAK; ``values`` (4, 3) float for a get, else None."""

    cmd: int
    ok: bool
    values: np.ndarray | None = None


def decode_reply(request_cmd: int, data: bytes) -> Reply:
    """Decode the reply to a request whose command byte was ``request_cmd``; raises ProtocolError."""
    data = bytes(data)
    if data == bytes([NAK]):
        return Reply(request_cmd, False)
    if not data or data[0] != request_cmd:
        raise ProtocolError(f"reply {data[:1].hex() or '(empty)'} does not answer {request_cmd:#04x}")
    if len(data) != reply_length(request_cmd):
        raise ProtocolError(f"reply to {request_cmd:#04x} has {len(data)} bytes, expected {reply_length(request_cmd)}")
    if request_cmd in GETS:
        values = np.frombuffer(data[1:], dtype="<f4").astype(float).reshape(4, 3)
        return Reply(request_cmd, True, values)
    return Reply(request_cmd, True)
