"""Refuses a key given twice in any input file (YAML would keep the last one silently): the line names
the file, the key and both lines; exit 2; nothing written."""
import pytest

from .refusals import GAIT_TEXT, ROBOT_TEXT, assert_refused, edited, write

FLOOR = "floor:\n  friction: 0.9\n  spinning_friction: 0.001\n  rolling_friction: 0.0001\n"
ROBOT_CASES = {
    # A second mass_g: a 5134 g robot on main.
    "mass_g": (edited(ROBOT_TEXT, "    mass_g: 157.0\n", "    mass_g: 157.0\n    mass_g: 5000.0\n"),
               "masses.base_link.mass_g"),
    "floor_section": (ROBOT_TEXT + FLOOR, "floor"),
    "leg_in_flow_mapping": (edited(ROBOT_TEXT, "d3x_mm: 4.0}", "d3x_mm: 4.0, d3_mm: 90.0}"), "legs.rf.d3_mm"),
    "top_level_name": (ROBOT_TEXT + "name: other\n", "name"),
}


@pytest.mark.parametrize("case", list(ROBOT_CASES))
def test_robot_file_key_given_twice(cli, tmp_path, case):
    text, field = ROBOT_CASES[case]
    f = write(tmp_path, "robot.yaml", text)
    out = tmp_path / "out.urdf"
    line = assert_refused(cli("urdf", "--robot", f, "--out", out), f, field, "duplicate key")
    assert "line" in line
    assert not out.exists()


def test_gait_file_key_given_twice(cli, tmp_path):
    f = write(tmp_path, "gait.yaml", GAIT_TEXT + "leg_lift_mm: 30.0\n")
    out = tmp_path / "trimmed.yaml"
    r = cli("trim-turn", "--params", f, "--commanded-deg", 360, "--measured-deg", 350, "--out", out)
    assert_refused(r, f, "leg_lift_mm", "duplicate key")
    assert not out.exists()


def test_variant_defined_twice(cli, tmp_path):
    f = write(tmp_path, "variants.yaml", "variants:\n  a: {params: {leg_lift_mm: 10}}\n  a: {params: {leg_lift_mm: 30}}\n")
    out = tmp_path / "trimmed.yaml"
    r = cli("trim-turn", "--variants", f, "--variant", "a", "--commanded-deg", 360, "--measured-deg", 350, "--out", out)
    assert_refused(r, f, "variants.a", "duplicate key")
    assert not out.exists()


def test_variant_param_given_twice(cli, tmp_path):
    f = write(tmp_path, "variants.yaml", "variants:\n  a:\n    params:\n      leg_lift_mm: 10\n      leg_lift_mm: 30\n")
    r = cli("trim-turn", "--variants", f, "--variant", "a", "--commanded-deg", 360, "--measured-deg", 350,
            "--out", tmp_path / "t.yaml")
    assert_refused(r, f, "variants.a.params.leg_lift_mm", "duplicate key")


def test_scenario_ranges_factor_given_twice(cli, tmp_path):
    f = write(tmp_path, "ranges.yaml", "friction: [0.3, 0.5]\nfriction: [0.1, 0.9]\n")
    r = cli("run", "--scenario", 1, "--scenario-ranges", f, "--log", tmp_path / "e.npz")
    assert_refused(r, f, "friction", "duplicate key")
    assert not (tmp_path / "e.npz").exists()


@pytest.mark.slow
def test_thresholds_name_given_twice(cli, tmp_path):
    f = write(tmp_path, "pass.yaml", "max_tilt_deg: 5\nmax_tilt_deg: 50\n")
    assert_refused(cli("report", "--gait", "turn", "--thresholds", f, "--out", tmp_path / "rep"), f, "max_tilt_deg",
                   "duplicate key")
    assert not (tmp_path / "rep").exists()
