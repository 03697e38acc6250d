"""Firmware in the loop: a real episode driven by the C WalkScript and IK against the Python one."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from quadsim.model import kinematics
from quadsim.sim.episode import run_episode, summarize_episode
from quadsim.common.errors import InputError
from quadsim.gait.walk import GaitParams, load_gait_params
from quadsim.firmware.binding import FirmwareWalkScript, check_geometry, make_controller
from quadsim.model.robot import DEFAULT_ROBOT_FILE, default_robot, load_robot
from quadsim.gait.variants import resolve_params

pytestmark = pytest.mark.slow  # episodes with the C firmware in the loop

TOL_RAD = 1e-3
# float32 vs float64 commands (~1e-6 rad) must not change what the physics does by more than this.
YAW_TOL_DEG = 1.0


@pytest.mark.parametrize("gait, amount", [("straight", 1.0), ("turn", 360.0)])
def test_firmware_episode_commands_the_python_joints(gait, amount):
    py = run_episode(gait=gait, amount=amount, controller="python")
    fw = run_episode(gait=gait, amount=amount, controller="firmware")
    assert fw.meta["controller"] == "firmware" and fw.meta["unreachable_ticks"] == 0
    assert fw.q_cmd_rad.shape == py.q_cmd_rad.shape
    err = np.abs(fw.q_cmd_rad - py.q_cmd_rad).max(axis=(1, 2))
    assert err.max() < TOL_RAD, f"tick {int(err.argmax())}: {err.max():.2e} rad"
    # The C IK (float32) commands the servos, not Python's applied to the C feet: the two differ by rounding.
    assert err.max() > 0.0
    s_py, s_fw = summarize_episode(py), summarize_episode(fw)
    assert abs(s_fw["heading_change_deg"] - s_py["heading_change_deg"]) < YAW_TOL_DEG
    if gait == "turn":
        assert s_fw["heading_change_deg"] > 180.0  # it really turned


def test_the_same_firmware_in_the_loop_commands_the_same_joints_in_both_engines():
    """The C firmware's plan is open loop: the same commanded joints, bit for bit, whatever engine runs
    the physics; in MuJoCo too it turns as the Python controller does."""
    fw = {e: run_episode(gait="turn", amount=90.0, controller="firmware", engine=e) for e in ("pybullet", "mujoco")}
    np.testing.assert_array_equal(fw["pybullet"].q_cmd_rad, fw["mujoco"].q_cmd_rad)
    assert fw["mujoco"].meta["engine"] == "mujoco" and fw["mujoco"].meta["controller"] == "firmware"
    py = run_episode(gait="turn", amount=90.0, controller="python", engine="mujoco")
    assert np.abs(fw["mujoco"].q_cmd_rad - py.q_cmd_rad).max() < TOL_RAD
    yaw = {k: summarize_episode(v)["heading_change_deg"] for k, v in (("fw", fw["mujoco"]), ("py", py))}
    assert abs(yaw["fw"] - yaw["py"]) < YAW_TOL_DEG and yaw["fw"] > 45.0, yaw


# A tuned gait that uses the sag compensation (the brief's example).
SAG_GAIT = dict(body_shift_mm=22.0, speed_steps_per_s=1.0, belly_y_mm=55.0, leg_x_pos_mm=80.0,
                leg_z_retracted_mm=55.0, leg_lift_mm=12.0, max_turn_at_once_rad=math.radians(30.0),
                sag_compensation=1.0)


@pytest.fixture(scope="module")
def sag_gait_file(tmp_path_factory):
    params = GaitParams(**{**load_gait_params().__dict__, **SAG_GAIT})
    path = tmp_path_factory.mktemp("gait") / "sag.yaml"
    path.write_text(yaml.safe_dump(params.to_dict()))
    assert load_gait_params(path) == params
    return path


@pytest.mark.parametrize("gait, amount", [("turn", 90.0), ("straight", 0.5)])
def test_firmware_episode_commands_the_sag_compensated_python_joints(sag_gait_file, gait, amount):
    """With sag_compensation = 1 the C firmware commands what run_episode commands for the Python
    controller (its IK plus the planned sag) at every tick, the settle ticks of the home stance included."""
    py = run_episode(gait=gait, amount=amount, controller="python", params_file=sag_gait_file)
    fw = run_episode(gait=gait, amount=amount, controller="firmware", params_file=sag_gait_file)
    assert py.meta["params"]["sag_compensation"] == fw.meta["params"]["sag_compensation"] == 1.0
    assert fw.meta["unreachable_ticks"] == 0 and fw.q_cmd_rad.shape == py.q_cmd_rad.shape
    err = np.abs(fw.q_cmd_rad - py.q_cmd_rad).max(axis=(1, 2))
    assert err.max() < TOL_RAD, f"tick {int(err.argmax())}: {err.max():.2e} rad"
    # The compensation is really on: the commands are well away from the plain IK of the feet.
    q_plain = kinematics.servos_from_feet(default_robot(), fw.foot_target_mm)
    assert np.abs(fw.q_cmd_rad - q_plain).max() > 0.02
    s_py, s_fw = summarize_episode(py), summarize_episode(fw)
    assert abs(s_fw["heading_change_deg"] - s_py["heading_change_deg"]) < YAW_TOL_DEG


def test_make_controller_boots_into_the_home_stance():
    robot = default_robot()
    fw = make_controller(resolve_params("thesis", None), robot)
    assert isinstance(fw, FirmwareWalkScript) and fw.idle
    np.testing.assert_allclose(fw.joints_rad, kinematics.servos_from_feet(robot, fw.feet_mm), atol=1e-5)


def test_make_controller_refuses_another_geometry(tmp_path):
    text = DEFAULT_ROBOT_FILE.read_text()
    assert "d2_mm: 40.0" in text
    other = tmp_path / "robot.yaml"
    other.write_text(text.replace("d2_mm: 40.0", "d2_mm: 30.0", 1))  # the RF femur 10 mm shorter
    with pytest.raises(InputError, match="firmware library was built for another geometry"):
        check_geometry(load_robot(other))


def test_run_command_with_the_firmware_controller(cli):
    r = cli("run", "--gait", "straight", "--amount", "0.5", "--controller", "firmware")
    assert r.returncode == 0, r.stderr
    assert "controller firmware" in r.stdout


def test_a_run_from_a_params_file_is_named_after_it(tmp_path):
    gait = tmp_path / "mine.yaml"
    gait.write_text(yaml.safe_dump(load_gait_params().to_dict()))
    log = run_episode(gait="turn", amount=10.0, params_file=gait)
    assert log.meta["variant"] == str(gait.resolve())
    log = run_episode(gait="turn", amount=10.0, variant="small_turn", params_file=gait)
    assert log.meta["variant"] == f"small_turn over {gait.resolve()}"


def test_a_leveled_robot_runs_the_same_under_the_c_firmware(cli, tmp_path):
    """The leveling's offsets reach the servos whichever controller commands them: same summary, figure for figure."""
    import json

    summaries = []
    for controller in ("python", "firmware"):
        out = tmp_path / controller
        r = cli("report", "--gait", "turn", "--variant", "sweep_hold", "--scenario", 1, "--level-feet", 0.1, "--amount", 30,
                "--controller", controller, "--out", out)
        assert r.returncode == 0, r.stderr
        summaries.append(json.loads((out / "report.json").read_text())["summary"])
    assert summaries[0] == summaries[1]
