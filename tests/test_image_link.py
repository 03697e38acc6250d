"""The ARM image over emulated UART4 against the host build (libquadsim_fw) fed the same bytes: every
request of the serial protocol, bad and cut frames, and the twelve compare values tick for tick over a
walk and a turn."""
from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from quadsim.firmware import protocol
from quadsim.firmware.binding import FirmwareWalkScript
from quadsim.firmware.image import ImageBoard, ImageController, default_image

pytestmark = pytest.mark.slow  # the ARM image behind the link

@pytest.fixture(scope="module")
def elf():
    return default_image()


def assert_same_reply(got: bytes, want: bytes, frame: bytes) -> None:
    # The core computes its sines, arctangents, exps and logs itself (fmath.c), so every reply,
    # foot positions included, is the host build's byte for byte.
    assert got == want, f"request {frame.hex()}: {got.hex()} != {want.hex()}"


def requests(home_feet):
    nan = struct.pack("<f", math.nan)
    joints = np.linspace(-0.5, 0.5, 12).reshape(4, 3)
    return [
        protocol.encode_get(protocol.GET_JOINTS), protocol.encode_get(protocol.GET_OFFSETS),
        protocol.encode_get(protocol.GET_POSITIONS),
        protocol.encode_set(protocol.SET_JOINTS, joints), protocol.encode_get(protocol.GET_JOINTS),
        protocol.encode_set(protocol.SET_OFFSETS, np.full((4, 3), 0.02)), protocol.encode_get(protocol.GET_OFFSETS),
        protocol.encode_set(protocol.SET_POSITIONS, home_feet), protocol.encode_get(protocol.GET_POSITIONS),
        protocol.encode_set(protocol.SET_JOINTS, np.full((4, 3), 3.0)),            # out of servo range: nak
        protocol.encode_set(protocol.SET_POSITIONS, np.full((4, 3), 900.0)),       # unreachable: nak
        bytes([protocol.SET_OFFSETS]) + nan * 12,                                   # non-finite: nak
        bytes([protocol.WALK_STRAIGHT]) + nan, bytes([protocol.TURN]) + struct.pack("<f", math.inf),
        bytes([0x55]), bytes([0xFF]), bytes([0x7F]),                                # unknown commands: nak
        protocol.encode_walk_straight(0.5), protocol.encode_turn(0.3), protocol.encode_stop(),
        protocol.encode_get(protocol.GET_JOINTS),
    ]


def test_every_request_is_answered_like_the_host_build(elf):
    b = ImageBoard(elf)
    b.boot()
    b.to_mid_period()
    host = FirmwareWalkScript(None)
    naks = 0
    for frame in requests(host.feet_mm):
        got = b.exchange(frame)
        want = host.feed(frame, 0)
        assert_same_reply(got, want, frame)
        naks += want == bytes([protocol.NAK])
    assert naks == 8


def test_a_cut_frame_is_dropped_after_100_ms_of_emulated_time(elf):
    b = ImageBoard(elf)
    b.boot()
    b.to_mid_period()
    joints = protocol.encode_set(protocol.SET_JOINTS, np.full((4, 3), 0.25))
    # The first half, a 50 ms pause, the rest: still one frame (accepted).
    b.send(joints[:20])
    b.run_for(0.05)
    assert b.exchange(joints[20:]) == bytes([protocol.SET_JOINTS])
    # The first half, then 150 ms of silence: dropped, so the next byte starts a new frame.
    b.send(protocol.encode_set(protocol.SET_JOINTS, np.zeros((4, 3)))[:20])
    b.run_for(0.15)
    assert b.take() == b""
    reply = b.exchange(protocol.encode_get(protocol.GET_JOINTS))
    assert reply[:1] == bytes([protocol.GET_JOINTS])
    assert np.allclose(np.frombuffer(reply[1:], dtype="<f4"), 0.25)


def test_compare_values_equal_the_host_build_tick_for_tick_over_a_walk_and_a_turn():
    img = ImageController(default_image())
    host = FirmwareWalkScript(None)
    home = protocol.encode_set(protocol.SET_POSITIONS, host.feet_mm)
    assert img.feed(home) == host.feed(home, 0) == bytes([protocol.SET_POSITIONS])
    ticks, moved = 0, 0
    for command in (lambda c: c.add_walk_straight(0.5), lambda c: c.add_turn(math.radians(-45))):
        command(img)
        command(host)
        for _ in range(2000):
            img.update(0.02)
            host.update(0.02)
            ticks += 1
            assert np.array_equal(img.servo_ticks, host.servo_ticks), f"tick {ticks}"
            assert (img.moving, img.step_index, img.idle) == (host.moving, host.step_index, host.idle)
            assert np.array_equal(img.planned_stance, host.planned_stance)
            assert np.array_equal(img.joints_rad, host.joints_rad), f"tick {ticks}"
            moved += host.moving != -1
            if host.idle:
                break
        else:
            pytest.fail("the walk or turn never ended")
    assert moved > 50 and ticks > 100
