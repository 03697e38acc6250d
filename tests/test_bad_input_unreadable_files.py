"""Refuses input files it cannot read as text: binary, Latin-1, a device, a FIFO, too large.

Each: exit 2, one line naming the file, no traceback, nothing written; a FIFO never blocks.
"""
import os

import pytest

from .refusals import GAIT_TEXT, ROBOT_TEXT, assert_refused, nothing_in, write

LATIN1_ROBOT = ("# longueur du fémur\n" + ROBOT_TEXT).encode("latin-1")


def _input(tmp_path, kind):
    if kind == "binary":
        return write(tmp_path, "robot.yaml", b"\xff\xfe")
    if kind == "latin1":
        return write(tmp_path, "robot.yaml", LATIN1_ROBOT)
    if kind == "fifo":
        f = tmp_path / "robot.yaml"
        os.mkfifo(f)
        return f
    if kind == "too_large":
        return write(tmp_path, "robot.yaml", ROBOT_TEXT + "#" * (1 << 20) + "\n")
    if kind == "device":
        return "/dev/zero"
    raise AssertionError(kind)


KINDS = ["binary", "latin1", "fifo", "too_large", "device"]


@pytest.mark.parametrize("kind", KINDS)
def test_robot_command_refuses_unreadable_robot_file(cli, tmp_path, kind):
    f = _input(tmp_path, kind)
    assert_refused(cli("robot", "--robot", f, timeout=20), f)


@pytest.mark.parametrize("kind", ["binary", "latin1", "device"])
def test_urdf_refuses_unreadable_robot_file_and_writes_nothing(cli, tmp_path, kind):
    f = _input(tmp_path, kind)
    before = {p.name for p in tmp_path.iterdir()}
    assert_refused(cli("urdf", "--robot", f, "--out", tmp_path / "out.urdf", timeout=20), f)
    nothing_in(tmp_path, before)


@pytest.mark.parametrize("kind", ["latin1_gait", "fifo_gait", "device_gait"])
def test_gait_file_that_is_no_text_file_is_refused(cli, tmp_path, kind):
    if kind == "latin1_gait":
        f = write(tmp_path, "gait.yaml", ("# pas de mouvement: élevé\n" + GAIT_TEXT).encode("latin-1"))
    elif kind == "fifo_gait":
        f = tmp_path / "gait.yaml"
        os.mkfifo(f)
    else:
        f = "/dev/zero"
    out = tmp_path / "trimmed.yaml"
    r = cli("trim-turn", "--params", f, "--commanded-deg", 360, "--measured-deg", 350, "--out", out, timeout=20)
    assert_refused(r, f)
    assert not out.exists()


def test_report_refuses_a_fifo_as_episode_log(cli, tmp_path):
    f = tmp_path / "episode.npz"
    os.mkfifo(f)
    assert_refused(cli("report", "--gait", "turn", "--from-log", f, "--out", tmp_path / "rep", timeout=20), f, "--from-log")
    assert not (tmp_path / "rep").exists()
