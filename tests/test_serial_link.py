"""The serial link end to end: quadsim.link.client and `quadsim client` against a real `quadsim serve`
subprocess (the C firmware's own protocol handler in the loop), over a pty and over TCP.

The protocol vectors (Python encoder and model vs the C dispatcher, every byte) are checked in
test_firmware_vectors.py; here the same firmware answers through the real serve loop.
"""
from __future__ import annotations

import json
import math
import os
import select
import signal
import subprocess
import sys
import threading
import time
import tty

import numpy as np
import pytest

from quadsim.model import kinematics
from quadsim.firmware import protocol as p
from quadsim.gait.walk import WalkScript
from quadsim.model.robot import default_robot
from quadsim.link.client import BadReply, Client, Nak, NoReply, ShortReply
from quadsim.gait.variants import resolve_params

from .conftest import ROOT

pytestmark = pytest.mark.slow  # the simulated robot and the C firmware behind a pty

STARTUP_LIMIT_S = 60.0  # a hung server fails the test instead of hanging it
FRAME_TIMEOUT_WAIT_S = 0.15  # the protocol drops a partial frame after 100 ms; wait past that
ROBOT = default_robot()
PULSE_STEP_RAD = math.pi / 1000  # 1 us of the 1-2 ms servo pulse


def _start_server(tmp_path, *where, pacing="--no-realtime"):
    status = tmp_path / "status.json"
    proc = subprocess.Popen([sys.executable, "-m", "quadsim", "serve", *where, pacing,
                             "--status-file", str(status)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ, PYTHONHASHSEED="0"))
    ready, _, _ = select.select([proc.stdout], [], [], STARTUP_LIMIT_S)
    if not ready:
        proc.kill()
        pytest.fail("quadsim serve printed nothing")
    url = proc.stdout.readline().strip()
    if not url:
        proc.wait()
        pytest.fail(f"quadsim serve exited: {proc.stderr.read()}")
    return proc, url, status


def _stop_server(proc, sig=signal.SIGINT) -> str:
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=STARTUP_LIMIT_S)
    assert proc.returncode == 0, err
    return out


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    proc, url, status = _start_server(tmp_path_factory.mktemp("serve"), "--pty")
    assert url.startswith("/dev/")
    yield url, status
    out = _stop_server(proc)
    assert out.strip().startswith("served "), out


@pytest.fixture
def client(server):
    with Client(server[0], timeout_s=5.0) as c:
        yield c


def _home_joints():
    """The servo angles of the gait's idle stance, where the server spawns the robot."""
    return kinematics.servos_from_feet(ROBOT, WalkScript(resolve_params("thesis", None)).feet_mm)


def _f32(x):
    return np.asarray(x, dtype=np.float32).astype(float)


def _read_status(path, after_tick: int = 0, predicate=lambda s: True) -> dict:
    """The first status snapshot (written after each tick) past ``after_tick`` that satisfies ``predicate``."""
    deadline = time.monotonic() + STARTUP_LIMIT_S
    while time.monotonic() < deadline:
        try:
            s = json.loads(path.read_text())
        except FileNotFoundError:
            s = None
        if s and s["tick"] > after_tick and predicate(s):
            return s
        time.sleep(0.005)
    pytest.fail("the server's status never got there")


def _status_after_ack(path) -> dict:
    """A snapshot of a tick that began after the last acknowledged request took effect."""
    return _read_status(path, _read_status(path)["tick"])


# ---- round trips -----------------------------------------------------------------------------------------
def test_boots_standing_in_the_home_stance(client):
    client.stop()
    np.testing.assert_allclose(client.get_joints(), _home_joints(), atol=1e-5)
    np.testing.assert_array_equal(client.get_offsets(), np.zeros((4, 3)))


def test_set_get_joints_and_positions_are_their_forward_kinematics(client, server):
    client.stop()
    q = _home_joints() + np.array([[0.1, -0.05, 0.02], [-0.1, 0.05, 0.0], [0.2, 0.0, -0.1], [0.0, 0.1, 0.1]])
    client.set_joints(q)
    np.testing.assert_array_equal(client.get_joints(), _f32(q))
    np.testing.assert_allclose(client.get_positions(), kinematics.feet_from_servos(ROBOT, _f32(q)), atol=1e-3)
    # The servos follow: their command is the PWM pulse the firmware writes, rounded to 1 us.
    s = _status_after_ack(server[1])
    np.testing.assert_allclose(s["servo_command_rad"], q, atol=PULSE_STEP_RAD / 2 + 1e-6)


def test_set_get_positions_round_trip(client):
    client.stop()
    q = _home_joints() + 0.05
    feet = kinematics.feet_from_servos(ROBOT, q)
    client.set_positions(feet)
    np.testing.assert_allclose(client.get_positions(), feet, atol=1e-3)
    np.testing.assert_allclose(client.get_joints(), q, atol=1e-4)  # knee up: the same solution


def test_set_get_offsets_round_trip_moves_the_servo(client, server):
    client.stop()
    client.set_joints(_home_joints())
    offsets = np.zeros((4, 3))
    offsets[2, 1] = 0.1
    client.set_offsets(offsets)
    try:
        np.testing.assert_array_equal(client.get_offsets(), _f32(offsets))
        # The same joint command, a different pulse: the simulated servo is told 0.1 rad more.
        s = _status_after_ack(server[1])
        np.testing.assert_allclose(np.array(s["servo_command_rad"]) - offsets, _home_joints(),
                                   atol=PULSE_STEP_RAD / 2 + 1e-6)
    finally:
        client.set_offsets(np.zeros((4, 3)))


# ---- refusals leave the state alone ----------------------------------------------------------------------
@pytest.mark.parametrize("case", ["unknown_byte", "nan_joint", "out_of_range_joint", "unreachable_position",
                                  "nan_offset", "huge_walk"])
def test_nak_changes_nothing(client, case):
    client.stop()
    client.set_joints(_home_joints() + 0.03)
    before = {k: client.get(k) for k in ("joints", "offsets", "positions")}
    bad = _home_joints() + 0.03
    if case == "unknown_byte":
        frame = bytes([0x03])
    elif case == "nan_joint":
        bad[1, 2] = math.nan
        frame = p.encode_set(p.SET_JOINTS, bad)
    elif case == "out_of_range_joint":
        bad[2, 1] = 1.6  # beyond the servo's pi/2
        frame = p.encode_set(p.SET_JOINTS, bad)
    elif case == "unreachable_position":
        feet = kinematics.feet_from_servos(ROBOT, bad)
        feet[1] = [400.0, 0.0, -400.0]
        frame = p.encode_set(p.SET_POSITIONS, feet)
    elif case == "nan_offset":
        frame = p.encode_set(p.SET_OFFSETS, np.full((4, 3), math.nan))
    else:
        frame = p.encode_walk_straight(1e6)
    with pytest.raises(Nak):
        client.request(frame)
    for k, v in before.items():
        np.testing.assert_array_equal(client.get(k), v, err_msg=k)


# ---- resynchronisation -----------------------------------------------------------------------------------
def test_recovers_after_garbage_bytes(client):
    client.stop()
    q_old = client.get_joints()
    client.port.write(bytes([0x03, 0x7F, 0xFF, 0x42]))
    assert client.port.read(4) == bytes([p.NAK]) * 4  # each unknown byte is a frame of its own
    np.testing.assert_array_equal(client.get_joints(), q_old)
    client.stop()


def test_recovers_after_a_frame_cut_short(server, client):
    client.stop()
    q_old = client.get_joints()
    frame = p.encode_set(p.SET_JOINTS, _home_joints() + 0.07)
    client.port.write(frame[:20])
    client.port.flush()
    # The 100 ms run from when the server reads the bytes, which a busy machine can delay by more than
    # the wait's slack: the second tick after the write polled the link after it, so they are read.
    _read_status(server[1], _read_status(server[1])["tick"] + 1)
    time.sleep(FRAME_TIMEOUT_WAIT_S)  # protocol requirement: the partial frame expires after 100 ms
    np.testing.assert_array_equal(client.get_joints(), q_old)  # understood, and the cut frame did nothing
    client.set_joints(_home_joints() + 0.07)  # a whole frame after that works
    np.testing.assert_array_equal(client.get_joints(), _f32(_home_joints() + 0.07))


# ---- the command line ------------------------------------------------------------------------------------
def test_cli_get_set_and_errors(server, cli):
    url = server[0]
    q = _f32(_home_joints() + 0.02)
    r = cli("client", "--port", url, "set", "joints", *[repr(float(v)) for v in q.ravel()])
    assert (r.returncode, r.stdout.strip()) == (0, "ok"), r.stderr
    r = cli("client", "--port", url, "get", "joints")
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stdout.splitlines() if not line.startswith("#")]
    assert [row[0] for row in rows] == ["rf", "rb", "lf", "lb"]
    np.testing.assert_allclose(np.array([row[1:] for row in rows], dtype=float), q, atol=1e-6)
    for argv in (["set", "joints", *["0"] * 11], ["set", "joints", *["0"] * 11, "x"], ["walk", "far"]):
        r = cli("client", "--port", url, *argv)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, (argv, r.stderr)
    r = cli("client", "--port", url, "set", "joints", *["0"] * 11, "nan")
    assert r.returncode == 1 and "NAK" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = cli("client", "--port", url, "get", "joints")
    np.testing.assert_allclose(np.array([line.split()[1:] for line in r.stdout.splitlines()[1:]], dtype=float), q,
                               atol=1e-6)


@pytest.mark.parametrize("argv", [["--tcp", "70000"], ["--pty", "--friction", "0"], ["--pty", "--variant", "nope"]])
def test_serve_bad_arguments_one_line(cli, argv):
    r = cli("serve", *argv, "--no-realtime")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert r.stdout == ""  # refused before it announced a port


# ---- over TCP: a turn turns the simulated robot ----------------------------------------------------------
@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_turn_over_tcp_turns_the_simulated_robot(tmp_path, engine):
    proc, url, status = _start_server(tmp_path, "--tcp", "0", "--engine", engine)
    try:
        assert url.startswith("socket://127.0.0.1:")
        with Client(url, timeout_s=5.0) as c:
            s0 = _read_status(status)
            c.turn(math.pi / 2)
            s1 = _read_status(status, _read_status(status)["tick"], lambda s: s["idle"])
            np.testing.assert_allclose(c.get_joints(), _home_joints(), atol=1e-3)  # back on the square
    finally:
        out = _stop_server(proc, signal.SIGTERM)  # a clean exit on SIGTERM too
    assert abs(s0["base_yaw_rad"]) < math.radians(2.0)
    yaw_deg = math.degrees(s1["base_yaw_rad"] - s0["base_yaw_rad"])
    assert 45.0 < yaw_deg < 100.0, yaw_deg  # commanded 90 deg; the thesis gait slips some
    assert "yaw" in out


def test_real_time_server_answers_and_ticks(tmp_path):
    proc, url, status = _start_server(tmp_path, "--pty", pacing="--realtime")
    try:
        with Client(url, timeout_s=5.0) as c:
            np.testing.assert_allclose(c.get_joints(), _home_joints(), atol=1e-5)
            assert _read_status(status)["idle"]
    finally:
        _stop_server(proc)


# ---- the client's own failures, against a scripted fake robot on a pty ---------------------------------
@pytest.fixture
def fake_robot():
    """A pty whose far end answers each request with a scripted reply (or nothing)."""
    master, slave = os.openpty()
    tty.setraw(slave)
    script = []
    stop = threading.Event()

    def answer():
        while not stop.is_set():
            if not select.select([master], [], [], 0.05)[0]:
                continue
            try:
                os.read(master, 64)  # one request (the client sends each in one write)
            except OSError:
                return
            if script:
                os.write(master, script.pop(0))

    thread = threading.Thread(target=answer, daemon=True)
    thread.start()
    yield os.ttyname(slave), script
    # Stop the reader before closing: the next test's pty may reuse these fd numbers, and a reader
    # left blocked on them would swallow that test's request (a NoReply seen on a loaded machine).
    stop.set()
    thread.join(timeout=5.0)
    os.close(slave)
    os.close(master)


@pytest.mark.parametrize("reply, error", [(b"", NoReply), (b"\x00" + bytes(10), ShortReply),
                                          (b"\x05", BadReply), (b"\x7f", Nak)])
def test_client_errors(fake_robot, reply, error):
    path, script = fake_robot
    script.append(reply)
    # Only silence needs the short timeout; a reply gets time to arrive on a loaded machine.
    with Client(path, timeout_s=0.2 if error is NoReply else 2.0) as c, pytest.raises(error):
        c.get_joints()


def test_client_checks_its_arguments():
    with Client("loop://", timeout_s=0.2) as c:
        with pytest.raises(ValueError):
            c.set_joints(np.zeros(11))
        with pytest.raises(ValueError):
            c.get("legs")
