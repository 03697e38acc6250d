"""The control panel's parts without a browser: what it refuses and how it words a refusal, its calibration
against `quadsim level` and `quadsim trim-turn`, its replay of logs and report folders, its link (a real
in-process simulated robot) and its command line."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadsim.sim.log import ARRAY_FIELDS, EpisodeLog
from quadsim.common.errors import InputError
from quadsim.gait.walk import home_stance
from quadsim.panel import checks
from quadsim.panel.calibrate import leveling, turn_trim
from quadsim.panel.replay import load_replay
from quadsim.model.robot import default_robot
from quadsim.gait.variants import resolve_params

from .conftest import ROOT, run_cli

ROBOT = default_robot()
LO_DEG, HI_DEG = checks.servo_limits_deg(ROBOT)
EPISODE = ROOT / "docs" / "panel_episode.npz"
EPISODE_ARGS = ("run", "--gait", "turn", "--amount", "45", "--log")  # what made docs/panel_episode.npz


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 3), st.integers(0, 2), st.floats(0.01, 200.0), st.booleans())
def test_a_joint_beyond_its_servo_limit_is_refused_naming_it(leg, joint, beyond_deg, above):
    q = np.zeros((4, 3))
    q[leg, joint] = HI_DEG[leg, joint] + beyond_deg if above else LO_DEG[leg, joint] - beyond_deg
    why = checks.check_table(ROBOT, "joints", q)
    assert why is not None and why.startswith(f"{('RF', 'RB', 'LF', 'LB')[leg]} {checks.JOINT_NAMES[joint]}: ")
    assert "outside the servo limits" in why
    q[leg, joint] = np.clip(q[leg, joint], LO_DEG[leg, joint], HI_DEG[leg, joint])  # at the limit: allowed
    assert checks.check_table(ROBOT, "joints", q) is None


def test_what_the_table_refuses_before_sending():
    assert "not a number" in checks.check_table(ROBOT, "joints", [[math.nan, 0, 0]] + [[0, 0, 0]] * 3)
    assert "beyond +-90 deg" in checks.check_table(ROBOT, "offsets", [[0, 0, 0], [0, 91, 0], [0, 0, 0], [0, 0, 0]])
    # The robot judges a position's reach itself: the panel sends it as typed.
    assert checks.check_table(ROBOT, "positions", np.full((4, 3), 500.0)) is None
    assert checks.check_amount("walk", 100.5).startswith("walk: 100.5 dm is beyond")
    assert checks.check_amount("turn", 721.0).startswith("turn: 721 deg is beyond")
    assert checks.check_amount("turn", -45.0) is None


def test_a_refusal_is_put_in_words_with_the_rule_it_broke():
    feet = home_stance(resolve_params("thesis"))
    feet[2] = (-300.0, -45.0, 300.0)
    text = checks.explain_refusal(ROBOT, "set positions", feet)
    assert text.startswith("The robot refused set positions: the LF foot at (-300, -45, 300) mm is out of")
    assert "RF" not in text and "RB" not in text and "LB" not in text
    assert text.endswith("nothing changed on the robot.")
    assert "queue of walks and turns is full" in checks.explain_refusal(ROBOT, "walk", 1.0)
    assert "1000 dm is beyond" in checks.explain_refusal(ROBOT, "walk", 1000.0)
    assert "does not know the command" in checks.explain_refusal(ROBOT, "stop")


def test_the_leveling_writes_and_prints_what_quadsim_level_does(tmp_path):
    heights = (0.8, -1.25, 0.0, 2.5)
    out = tmp_path / "level.yaml"
    r = run_cli("level", "--heights", *heights, "--variant", "sweep_hold", "--out", out)
    assert r.returncode == 0, r.stderr
    lv = leveling(heights, variant="sweep_hold")
    assert lv.robot_text == out.read_text()
    assert lv.lines() == r.stdout.splitlines()
    assert np.any(np.abs(lv.correction_deg) > 0.1)  # real heights give a real correction
    with pytest.raises(InputError, match="heights.rb"):
        leveling((0.0, 99.0, 0.0, 0.0))


def test_the_turn_trim_writes_what_quadsim_trim_turn_does(tmp_path):
    out = tmp_path / "trim.yaml"
    r = run_cli("trim-turn", "--variant", "sweep_hold", "--commanded-deg", 360, "--measured-deg", 348.5, "--out", out)
    assert r.returncode == 0, r.stderr
    text, scale = turn_trim(360.0, 348.5, "sweep_hold")
    assert text == out.read_text()
    assert f"turn_scale {scale:g}" in r.stderr
    with pytest.raises(InputError):
        turn_trim(360.0, 0.0)


def test_a_report_folder_replays_without_a_pose_and_a_log_with_one():
    rep = load_replay(ROOT / "results" / "turn-thesis")
    assert not rep.has_pose and rep.n == len(rep.support_xy_mm) == len(rep.margin_mm) > 100
    assert rep.slip_trail_mm(rep.n - 1, 0).shape == (0, 2, 2)
    log = load_replay(EPISODE)
    assert log.has_pose and log.q_rad.shape == (log.n, 4, 3)
    k = log.n - 1
    trail = log.slip_trail_mm(k, 1)
    assert trail.shape[1:] == (2, 2) and len(trail) > 10
    # A trail joins consecutive touches only: a step's jump through the air is no slip.
    steps_mm = np.linalg.norm(trail[:, 1] - trail[:, 0], axis=-1)
    assert steps_mm.max() < 10.0
    assert log.margin_colour(int(np.nanargmin(log.margin_mm))) == (220, 40, 40)
    assert [r.split()[1] for r in log.step_rows()] == [s["moving"] for s in log.steps]


def test_a_bad_replay_path_is_one_line_naming_it(tmp_path):
    with pytest.raises(InputError, match="no such episode log or report folder"):
        load_replay(tmp_path / "missing")
    (tmp_path / "x.npz").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="not a quadsim episode log"):
        load_replay(tmp_path / "x.npz")
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "report.json").write_text('{"samples": {}}')
    with pytest.raises(InputError, match="not a quadsim report"):
        load_replay(tmp_path / "d")


@pytest.mark.slow
def test_the_committed_episode_log_is_what_quadsim_run_makes(tmp_path):
    fresh = tmp_path / "episode.npz"
    r = run_cli(*EPISODE_ARGS, fresh)
    assert r.returncode == 0, r.stderr
    a, b = EpisodeLog.load(EPISODE), EpisodeLog.load(fresh)
    for name in ARRAY_FIELDS:
        # Equal bit for bit on one machine; across CPUs numpy's vectorised sums may round the CoM apart by 1e-17 m.
        np.testing.assert_allclose(a.arrays[name], b.arrays[name], rtol=0, atol=1e-12,
                                   err_msg=f"{name}: regenerate with `quadsim {' '.join(EPISODE_ARGS)} {EPISODE.name}`")
    assert a.meta == b.meta


def test_the_link_to_an_in_process_robot_and_to_a_port_that_cannot_open():
    from quadsim.panel.link import RobotLink
    from quadsim.link.client import LinkError

    link = RobotLink()
    with pytest.raises(LinkError, match="/dev/quadsim-no-such-port"):
        link.connect("/dev/quadsim-no-such-port")
    assert not link.connected and link.lost is None
    try:
        url = link.connect(None)
        assert url.startswith("socket://127.0.0.1:") and link.simulated and link.connected
        q = link.get("joints")
        link.set("joints", q + 0.01)
        np.testing.assert_allclose(link.get("joints"), q + 0.01, atol=1e-6)
    finally:
        link.close()
    assert not link.connected
    with pytest.raises(LinkError, match="not connected"):
        link.get("joints")


def test_the_command_line_refuses_bad_arguments_in_one_line():
    for args, field in ((("--http-port", "70000"), "--http-port"), (("--check",), "--check"),
                        (("--replay", "no/such/log.npz"), "no such episode log or report folder")):
        r = run_cli("panel", *args)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and field in r.stderr, r.stderr
