"""Refuses bad command-line arguments before anything runs: a negative seed, a walk or turn no float32
or protocol limit allows (nothing sent), an output path that cannot be written (named as given, checked
before any simulation), a gait the robot cannot stand in. One line, exit 2, nothing written."""
import os
import select
import tty

import pytest

from .refusals import GAIT_TEXT, assert_refused, edited, write

UNREACHABLE = edited(edited(edited(GAIT_TEXT, "leg_x_pos_mm: 85.0", "leg_x_pos_mm: 140"),
                            "leg_z_retracted_mm: 60.0", "leg_z_retracted_mm: 120"), "belly_y_mm: 45.0", "belly_y_mm: 90")


@pytest.mark.parametrize("argv", [
    ["run", "--amount", 10],
    ["report", "--gait", "turn", "--amount", 10, "--out", "{tmp}/rep"],
    ["compare", "gaits/robustness.yaml", "--amount", 10, "--out", "{tmp}/cmp", "--no-progress"],
    ["tune", "--gait", "turn", "--out", "{tmp}/tune", "--budget", 2],
], ids=["run", "report", "compare", "tune"])
@pytest.mark.parametrize("seed", ["-1", str(2**64)])
def test_seed_out_of_range(cli, tmp_path, argv, seed):
    args = [str(a).format(tmp=tmp_path) for a in argv]
    assert_refused(cli(*args, "--seed", seed, timeout=300), "--seed", seed)
    assert not any(tmp_path.iterdir())


@pytest.fixture
def pty_port():
    """A pty for the client's --port, and a function returning whatever reached its far end."""
    master, slave = os.openpty()
    tty.setraw(slave)

    def received() -> bytes:
        got = b""
        while select.select([master], [], [], 0.2)[0]:
            got += os.read(master, 4096)
        return got

    yield os.ttyname(slave), received
    os.close(slave)
    os.close(master)


@pytest.mark.parametrize("argv", [["turn", "1e40"], ["walk", "1e39"], ["turn", "13"], ["walk", "-101"],
                                  ["set", "joints", "1e39", *["0"] * 11]],
                         ids=["turn_1e40", "walk_1e39", "turn_beyond_limit", "walk_beyond_limit", "set_1e39"])
def test_client_value_no_frame_can_carry(cli, pty_port, argv):
    port, received = pty_port
    assert_refused(cli("client", "--port", port, "--timeout", "0.5", *argv), argv[-1] if argv[0] != "set" else "1e39",
                   "nothing sent")
    assert received() == b""


@pytest.mark.parametrize("argv,flag", [
    (["run", "--amount", 10, "--log", "{bad}/x.npz"], "--log"),
    (["run", "--amount", 10, "--record", "{bad}/x.gif"], "--record"),
    (["level", "--heights", 0, 0, 0, 0, "--out", "{bad}/robot.yaml"], "--out"),
    (["trim-turn", "--commanded-deg", 360, "--measured-deg", 350, "--out", "{bad}/t.yaml"], "--out"),
    (["report", "--gait", "turn", "--amount", 10, "--out", "{file}"], "--out"),
    (["report", "--gait", "turn", "--amount", 10, "--out", "{file}/sub"], "--out"),
    (["compare", "gaits/robustness.yaml", "--amount", 10, "--out", "{file}", "--no-progress"], "--out"),
    (["run", "--amount", 10, "--log", "{tmp}"], "--log"),
], ids=["run_log", "run_record", "level_out", "trim_out", "report_out_file", "report_out_under_file",
        "compare_out_file", "run_log_folder"])
def test_unwritable_output_refused_before_anything_runs(cli, tmp_path, argv, flag):
    """/proc takes no new files, even from root; a file is no folder. The line names the path as given."""
    blocker = write(tmp_path, "a_file", "x")
    args = [str(a).format(bad="/proc/quadsim-no-such", file=blocker, tmp=tmp_path) for a in argv]
    given = args[args.index(flag) + 1]
    line = assert_refused(cli(*args, timeout=300), given, flag)
    assert ".tmp" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"] and blocker.read_text() == "x"


@pytest.mark.parametrize("argv", [
    ["run", "--params", "{f}", "--amount", 10],
    ["report", "--gait", "turn", "--params", "{f}", "--amount", 10, "--out", "{tmp}/rep"],
    ["serve", "--tcp", 0, "--params", "{f}", "--no-realtime"],
    ["level", "--heights", 0, 0, 0, 0, "--params", "{f}", "--out", "{tmp}/robot.yaml"],
], ids=["run", "report", "serve", "level"])
def test_gait_the_robot_cannot_stand_in(cli, tmp_path, argv):
    f = write(tmp_path, "far.yaml", UNREACHABLE)
    args = [str(a).format(f=f, tmp=tmp_path) for a in argv]
    r = cli(*args, timeout=120)
    assert_refused(r, f, "leg_x_pos_mm", "belly_y_mm", "cannot stand")
    assert r.stdout == ""  # serve: refused before it announced a port
    assert sorted(p.name for p in tmp_path.iterdir()) == ["far.yaml"]


@pytest.mark.parametrize("argv,flag", [
    (["compare", "gaits/robustness.yaml", "--amount", 10, "--physics-hz", "nan", "--out", "{tmp}/c", "--no-progress"],
     "--physics-hz"),
    (["robustness", "gaits/robustness.yaml", "--amount", 10, "--physics-hz", 10, "--scenarios", 1, "--out", "{tmp}/r",
      "--no-progress"], "--physics-hz"),
    (["run", "--amount", 10, "--scenario", 10**20], "--scenario"),
    (["serve", "--tcp", 0, "--physics-hz", "nan", "--no-realtime"], "--physics-hz"),
    (["tune", "--out", "{tmp}/t", "--physics-hz", 30, "--budget", 1, "--no-progress"], "--physics-hz"),
    (["report", "turn", "--gait", "straight", "--out", "{tmp}/rep"], "--gait"),
], ids=["compare_physics_nan", "robustness_physics_10", "run_scenario_1e20", "serve_physics_nan", "tune_physics_30",
        "report_gait_given_twice"])
def test_batch_or_scenario_argument_no_episode_can_take(cli, tmp_path, argv, flag):
    """Refused at once, not recorded as failed episodes or drawn for hours."""
    args = [str(a).format(tmp=tmp_path) for a in argv]
    assert_refused(cli(*args, timeout=60), flag)
    assert not any(tmp_path.iterdir())


def test_generator_output_that_cannot_be_written_is_named_as_given(cli, tmp_path):
    """A generator (no simulation first) fails at its write: the line names the path given, not the
    temporary file beside it."""
    out = "/proc/quadsim-no-such.urdf"
    line = assert_refused(cli("urdf", "--out", out), out)
    assert ".tmp" not in line
