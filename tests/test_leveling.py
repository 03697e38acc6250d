"""Foot leveling: the law of quadsim.model.leveling, `quadsim level`, and `compare/report --level-feet` on real pybullet."""
import json

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from quadsim.model import kinematics
from quadsim.studies.batch import EPISODES_FILE, read_results
from quadsim.firmware.codegen import render_robot_header
from quadsim.gait.walk import rest_stance
from quadsim.model.leveling import (foot_heights_mm, level_offsets_rad, level_scenario, measurement_noise_mm,
                              non_planarity_mm, robot_text_with_offsets)
from quadsim.model.robot import DEFAULT_ROBOT_FILE, LEG_NAMES, default_robot, load_robot
from quadsim.model.servo import ServoBank, ServoParams
from quadsim.gait.variants import resolve_params

from .conftest import compare_runs, run_cli

ROBOT = default_robot()
STANCE = rest_stance(resolve_params("sweep_hold"))
AMOUNT = 30.0  # a few seconds an episode
SMALL = {"include": ["sweep_hold"]}

errors_rad = arrays(float, (4, 3), elements=st.floats(-np.radians(3.0), np.radians(3.0)))
heights_mm = arrays(float, (4,), elements=st.floats(-4.0, 4.0))


@settings(max_examples=60, deadline=None)
@given(heights_mm)
def test_the_correction_moves_each_foot_straight_down_by_its_height(h):
    """On the robot's own geometry the corrected servos put each foot exactly height lower, nowhere else."""
    c = level_offsets_rad(ROBOT, STANCE, h)
    q = kinematics.servos_from_feet(ROBOT, STANCE)
    moved = kinematics.feet_from_servos(ROBOT, q + c) - STANCE
    np.testing.assert_allclose(moved, np.stack([np.zeros(4), -h, np.zeros(4)], axis=1), atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(errors_rad)
def test_leveling_a_robot_with_servo_errors_puts_its_feet_on_one_plane(err):
    """Measured and corrected, the +-3 deg robot's feet stand within 0.06 mm of their height (a few mm before)."""
    h = foot_heights_mm(ROBOT, STANCE, err)
    c = level_offsets_rad(ROBOT, STANCE, h)
    q = kinematics.servos_from_feet(ROBOT, STANCE)
    after = kinematics.feet_from_servos(ROBOT, q + c + err)[:, 1] - STANCE[:, 1]
    assert np.max(np.abs(after)) <= 0.06 + 0.02 * np.max(np.abs(h))


def test_no_height_no_correction_and_the_heights_are_the_errors_own():
    assert np.array_equal(level_offsets_rad(ROBOT, STANCE, np.zeros(4)), np.zeros((4, 3)))
    assert np.allclose(foot_heights_mm(ROBOT, STANCE, np.zeros((4, 3))), 0.0, atol=1e-9)
    femur_up = np.zeros((4, 3))
    femur_up[0, 1] = np.radians(2.0)
    h = foot_heights_mm(ROBOT, STANCE, femur_up)
    assert abs(h[0]) > 0.5 and np.allclose(h[1:], 0.0, atol=1e-9)


def test_the_measurement_is_seeded_by_scenario():
    a, b = measurement_noise_mm(0.1, 0, 3), measurement_noise_mm(0.1, 0, 3)
    assert np.array_equal(a, b) and np.all(np.abs(a) <= 0.1)
    assert not np.array_equal(a, measurement_noise_mm(0.1, 0, 4))
    assert not np.array_equal(a, measurement_noise_mm(0.1, 1, 3))


def test_the_servo_bank_adds_the_correction_to_the_firmware_offsets_only():
    params = ServoParams.from_robot(ROBOT)
    err = np.full((4, 3), 0.01)
    corr = np.full((4, 3), -0.004)
    q = np.full((4, 3), 0.2)
    bank = ServoBank(params, offset=np.full((4, 3), 0.05), true_error=err, correction=corr)
    np.testing.assert_allclose(bank.joint_from_command(q), q + corr + err, atol=1e-15)
    # The correction is part of what the PWM asks, so the servo's range clips it.
    top = np.full((4, 3), np.pi / 2)
    np.testing.assert_allclose(bank.joint_from_command(top), np.pi / 2 - 0.05 + err, atol=1e-15)


def test_level_scenario_records_what_quadsim_level_reproduces():
    err = np.radians(np.arange(12).reshape(4, 3) * 0.4 - 2.2)
    scn = {"index": 5, "assembly_error_rad": err.tolist(), "friction": 0.3}
    leveled, info = level_scenario(ROBOT, STANCE, scn, 0, 0.1)
    assert leveled["friction"] == 0.3 and leveled["index"] == 5 and "offset_correction_rad" not in scn
    h = np.array(info["heights_mm"])
    assert np.array_equal(h, np.round(h, 2))
    assert np.all(np.abs(h - foot_heights_mm(ROBOT, STANCE, err)) <= 0.1 + 0.005)
    np.testing.assert_allclose(leveled["offset_correction_rad"], level_offsets_rad(ROBOT, STANCE, h), atol=1e-9)


def test_quadsim_level_writes_the_corrected_offsets_and_keeps_the_rest(tmp_path):
    out = tmp_path / "robot.yaml"
    heights = [0.8, -1.2, 0.3, 0.0]
    r = run_cli("level", "--heights", *heights, "--variant", "sweep_hold", "--out", out)
    assert r.returncode == 0, r.stderr
    before = open(DEFAULT_ROBOT_FILE).read().splitlines()
    after = out.read_text().splitlines()
    changed = [i for i, (a, b) in enumerate(zip(before, after)) if a != b]
    assert len(before) == len(after) and all("offset_deg" in before[i] for i in changed) and len(changed) == 4
    robot = load_robot(out)
    want = np.degrees(level_offsets_rad(ROBOT, STANCE, np.array(heights)))
    got = np.degrees([robot.assembly[n].offset for n in LEG_NAMES])
    np.testing.assert_allclose(got, want, atol=5e-4)
    assert "RF: foot +0.80 mm -> offsets" in r.stdout
    # The firmware generator reads it: its offsets table is the corrected one.
    line = next(x for x in render_robot_header(out).splitlines() if x.startswith("#define ROBOT_ASSEMBLY_OFFSET_RAD"))
    table = np.array([float(v.strip(" {}f")) for v in line.split(None, 2)[2].split(",")]).reshape(4, 3)
    np.testing.assert_allclose(table, np.radians(got), atol=1e-8)
    regen = run_cli("firmware", "regen", "--robot", out, "--check")
    assert regen.returncode == 1 and "robot_params.h: stale" in regen.stdout + regen.stderr
    assert f"set offsets {' '.join(f'{round(float(v), 6) + 0.0:g}' for v in np.radians(got).ravel())}" in r.stderr


@pytest.mark.parametrize("args,problem", [
    (("--heights", 0.1, "nan", 0, 0), "--heights: heights.rb: must be a finite height within +-15 mm"),
    (("--heights", 0.1, 0, 40, 0), "--heights: heights.lf: must be a finite height within +-15 mm"),
    (("--heights", 0, 0, 0, 0, "--variant", "nope"), "gaits/variants.yaml: variant: unknown variant 'nope'"),
])
def test_bad_heights_are_one_line_exit_2_and_write_nothing(tmp_path, args, problem):
    out = tmp_path / "robot.yaml"
    r = run_cli("level", *args, "--out", out)
    assert r.returncode == 2 and not out.exists()
    assert problem in r.stderr and r.stderr.startswith("quadsim: error: ") and r.stderr.count("\n") == 1, r.stderr


def test_a_robot_file_without_one_line_offsets_is_refused(tmp_path):
    text = open(DEFAULT_ROBOT_FILE).read().replace("  rb: {offset_deg: [0.0, 0.0, 0.0], dir: [1, 1, 1]}",
                                                   "  rb:\n    offset_deg: [0.0, 0.0, 0.0]\n    dir: [1, 1, 1]")
    with pytest.raises(Exception, match="assembly.rb.offset_deg: not found as a one-line list"):
        robot_text_with_offsets(text, "mine.yaml", np.zeros((4, 3)))


@pytest.fixture(scope="module")
def leveled_and_not(tmp_path_factory):
    """sweep_hold on 2 scenarios of the default draw, without and with the leveling, through the real CLI."""
    return compare_runs(tmp_path_factory.mktemp("level"), SMALL, AMOUNT,
                        {"plain": (), "leveled": ("--level-feet", 0.1)})


@pytest.mark.slow
def test_compare_levels_each_robot_from_its_own_feet(leveled_and_not):
    f, common, plain_dir, level_dir = leveled_and_not
    plain, leveled = read_results(plain_dir / EPISODES_FILE), read_results(level_dir / EPISODES_FILE)
    assert sorted(leveled) == ["sweep_hold#0", "sweep_hold#1"]
    nominal, drawn = leveled["sweep_hold#0"]["level"], leveled["sweep_hold#1"]["level"]
    assert max(abs(h) for h in nominal["heights_mm"]) <= 0.1  # a perfect robot measures only the reading error
    assert max(abs(h) for h in drawn["heights_mm"]) > 0.5 and drawn["resolution_mm"] == 0.1
    assert leveled["sweep_hold#1"]["summary"] != plain["sweep_hold#1"]["summary"]
    assert "level" not in plain["sweep_hold#1"]
    md = (level_dir / "summary.md").read_text()
    assert "## Per-robot foot leveling" in md and f"{drawn['heights_mm'][0]:+.2f}" in md
    assert "--level-feet 0.1" in md
    assert "## Per-robot foot leveling" not in (plain_dir / "summary.md").read_text()


@pytest.mark.slow
def test_a_leveled_comparison_checks_as_such(leveled_and_not):
    f, common, plain_dir, level_dir = leveled_and_not
    assert run_cli(*common, "--out", level_dir, "--level-feet", 0.1, "--check").returncode == 0
    assert run_cli(*common, "--out", level_dir, "--level-feet", 0.2, "--check").returncode == 1
    assert run_cli(*common, "--out", level_dir, "--check").returncode == 1


@pytest.mark.slow
def test_report_with_level_feet_reproduces_a_leveled_episode(leveled_and_not, tmp_path):
    f, common, plain_dir, level_dir = leveled_and_not
    episode = read_results(level_dir / EPISODES_FILE)["sweep_hold#1"]
    r = run_cli("report", "--gait", "turn", "--variants", f, "--variant", "sweep_hold", "--scenario", 1, "--amount", AMOUNT,
                "--seed", 0, "--level-feet", 0.1, "--out", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "rep" / "report.json").read_text())["summary"] == episode["summary"]


@pytest.mark.parametrize("value", ["-0.1", "6", "nan"])
def test_a_bad_resolution_is_refused_before_anything_runs(tmp_path, value):
    f = tmp_path / "small.yaml"
    f.write_text(yaml.safe_dump(SMALL))
    r = run_cli("compare", f, "--gait", "turn", "--out", tmp_path / "out", "--level-feet", value)
    assert r.returncode == 2 and not (tmp_path / "out").exists()
    assert r.stderr.startswith("quadsim: error: --level-feet: level_feet: must be in [0, 5] mm")
    assert r.stderr.count("\n") == 1, r.stderr


def test_non_planarity_is_the_fourth_foot_s_miss_of_the_others_plane():
    square = np.array([[80.0, -48.0, 80.0], [80.0, -48.0, -80.0], [-80.0, -48.0, 80.0], [-80.0, -48.0, -80.0]])
    tilted = square.copy()
    tilted[:, 1] += 0.01 * square[:, 0] - 0.02 * square[:, 2] + 3.0  # a plane: no miss
    assert np.allclose(non_planarity_mm(np.stack([square, tilted])), 0.0, atol=1e-12)
    raised = square.copy()
    raised[0, 1] += 2.0  # one foot 2 mm up: the plane through all four misses each by 0.5 mm
    assert non_planarity_mm(raised) == pytest.approx(0.5, abs=1e-12)
