"""The link survives a pipelining client and a change of client: 10,000 `get joints` sent in one write
are all answered, byte for byte, over the pty and over TCP; a new TCP client meets a fresh protocol
parser; an unwritable status file is refused before the server announces its link.

A real `quadsim serve` subprocess (the C firmware's protocol handler in the loop), a real pty and a
real TCP socket.
"""
from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys
import time
import tty

import pytest

from quadsim.firmware import protocol as p
from quadsim.firmware.binding import make_controller
from quadsim.model.robot import default_robot
from quadsim.gait.variants import resolve_params

from .conftest import ROOT

pytestmark = pytest.mark.slow  # the simulated robot and the C firmware behind a pty

STARTUP_LIMIT_S = 60.0
GETS = 10_000
REPLY_BYTES = 1 + 48  # GET_JOINTS: the command byte, then 12 float32
READ_LIMIT_S = 60.0


def _start(*where, realtime=False):
    pace = [] if realtime else ["--no-realtime"]
    proc = subprocess.Popen([sys.executable, "-m", "quadsim", "serve", *where, *pace], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready, _, _ = select.select([proc.stdout], [], [], STARTUP_LIMIT_S)
    url = proc.stdout.readline().strip() if ready else ""
    if not url:
        proc.kill()
        pytest.fail(f"quadsim serve did not start: {proc.communicate()[1]}")
    return proc, url


@pytest.fixture(scope="module")
def pty_server():
    proc, url = _start("--pty")
    yield url
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=STARTUP_LIMIT_S)


@pytest.fixture(scope="module")
def tcp_server():
    proc, url = _start("--tcp", "0")
    host, port = url.removeprefix("socket://").rsplit(":", 1)
    yield host, int(port)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=STARTUP_LIMIT_S)


@pytest.fixture(scope="module")
def home_reply():
    """What the firmware answers `get joints` with, booted in the home stance as the server boots it."""
    fw = make_controller(resolve_params("thesis", None), default_robot())
    reply = fw.feed(bytes([p.GET_JOINTS]), 0)
    assert len(reply) == REPLY_BYTES and reply[0] == p.GET_JOINTS
    return reply


def _read_exactly(read, n: int) -> bytes:
    """``n`` bytes from ``read(max) -> bytes`` (b"" when nothing came in 0.1 s), or fewer if none come
    for 5 s."""
    got = bytearray()
    deadline = time.monotonic() + READ_LIMIT_S
    quiet_since = time.monotonic()
    while len(got) < n and time.monotonic() < deadline and time.monotonic() - quiet_since < 5.0:
        chunk = read(n - len(got))
        if chunk:
            got += chunk
            quiet_since = time.monotonic()
    return bytes(got)


def test_10000_gets_in_one_write_over_the_pty_are_all_answered_byte_for_byte(pty_server, home_reply):
    fd = os.open(pty_server, os.O_RDWR | os.O_NOCTTY)
    try:
        tty.setraw(fd)
        assert os.write(fd, bytes([p.GET_JOINTS]) * GETS) == GETS  # one blocking write, nothing read meanwhile

        def read(n):
            ready, _, _ = select.select([fd], [], [], 0.1)
            return os.read(fd, min(n, 65536)) if ready else b""

        got = _read_exactly(read, GETS * REPLY_BYTES) + read(1)  # and nothing more
    finally:
        os.close(fd)
    assert len(got) == GETS * REPLY_BYTES, f"{len(got) // REPLY_BYTES} replies of {GETS}"
    assert got == home_reply * GETS


def _connect(host, port, rcvbuf=None) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)  # before connect: a slow, small reader
    s.connect((host, port))
    s.settimeout(0.1)
    return s


def _recv(s):
    def read(n):
        try:
            return s.recv(min(n, 65536))
        except socket.timeout:
            return b""
    return read


def test_10000_gets_in_one_write_over_tcp_to_a_slow_reader_are_all_answered(tcp_server, home_reply):
    """The client's receive buffer is small and it reads only once all is sent: the server's replies
    wait for room instead of being dropped with the connection."""
    with _connect(*tcp_server, rcvbuf=4096) as s:
        s.sendall(bytes([p.GET_JOINTS]) * GETS)
        time.sleep(0.5)  # replies pile up meanwhile
        got = _read_exactly(_recv(s), GETS * REPLY_BYTES) + _recv(s)(1)  # and nothing more
    assert len(got) == GETS * REPLY_BYTES, f"{len(got) // REPLY_BYTES} replies of {GETS}"
    assert got == home_reply * GETS


def _get_after_a_cut_turn(server, first_leaves: bool, settle_s: float) -> bytes:
    """A first client sends four of a turn's five bytes and hangs up (or stays, replaced); what a second
    client's `get joints` then brings back."""
    first = _connect(*server)
    first.sendall(bytes.fromhex("11000080"))
    time.sleep(0.02)  # the server has read them
    if first_leaves:
        first.close()
    try:
        with _connect(*server) as second:
            time.sleep(settle_s)
            second.sendall(bytes([p.GET_JOINTS]))
            return _read_exactly(_recv(second), REPLY_BYTES) + _recv(second)(1)
    finally:
        first.close()


@pytest.mark.parametrize("first_leaves", [True, False], ids=["hung-up", "replaced"])
def test_a_new_tcp_client_meets_a_fresh_parser(first_leaves, tcp_server, home_reply):
    """The second client's `get joints` is answered as a get, not taken as the turn's last byte (whose
    acknowledgement is 0x11)."""
    assert _get_after_a_cut_turn(tcp_server, first_leaves, 0.02) == home_reply


@pytest.mark.parametrize("where", [("--pty",), ("--tcp", "0")])
def test_an_unwritable_status_file_is_refused_before_the_link_is_announced(where):
    r = subprocess.run([sys.executable, "-m", "quadsim", "serve", *where, "--no-realtime", "--status-file",
                        "/proc/x.json"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    line, = r.stderr.strip().splitlines()
    assert "/proc/x.json: --status-file: cannot write" in line and "Traceback" not in line


@pytest.fixture(scope="module")
def tcp_image_server():
    # Real-time pacing: the image's clock then runs with the wall's, so a cut frame outlives the hand-over
    # (without it, the emulated 100 ms frame timeout would pass before the second client connects).
    proc, url = _start("--tcp", "0", "--image", str(ROOT / "firmware" / "build-arm" / "quadsim.elf"), realtime=True)
    host, port = url.removeprefix("socket://").rsplit(":", 1)
    yield host, int(port)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=STARTUP_LIMIT_S)


@pytest.mark.parametrize("first_leaves", [True, False], ids=["hung-up", "replaced"])
def test_a_new_tcp_client_of_the_served_image_meets_a_fresh_parser(first_leaves, tcp_image_server):
    """As above, with the emulated board image answering: the second client's `get joints` gets a
    get's reply (the command byte and 48 bytes), not the turn's acknowledgement."""
    got = _get_after_a_cut_turn(tcp_image_server, first_leaves, 0.01)
    assert len(got) == REPLY_BYTES and got[0] == p.GET_JOINTS, got.hex()
