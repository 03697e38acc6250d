"""Refuses robot files that load but describe no robot: unknown keys (anywhere), a direction that is not
exactly +1 or -1, values outside their plausible range, a number YAML read as text, and names that would
break the XML, Markdown or file names they reach. One line naming file and field, exit 2, no URDF."""
import pytest

from .refusals import ROBOT_TEXT, assert_refused, edited, write

CASES = {
    # unknown keys: refused where the gait and variants files already refuse them
    "colour": ((ROBOT_TEXT + "colour: red\n",), "colour", "unknown key"),
    "servo.mass_gg": (("  mass_g: 9.0 ", "  mass_gg: 9.0 "), "servo.mass_gg", "unknown key"),
    "legs.rf.d4_mm": (("d3x_mm: 4.0}", "d3x_mm: 4.0, d4_mm: 1.0}"), "legs.rf.d4_mm", "unknown key"),
    "masses.coxa.colour": (("    mass_g: 13.3 ", "    colour: red\n    mass_g: 13.3 "), "masses.coxa.colour", "unknown key"),
    "floor.ice": (("  rolling_friction: 0.0001", "  rolling_friction: 0.0001\n  ice: true"), "floor.ice", "unknown key"),
    "assembly.rf.offset": (("rf: {offset_deg: [0.0, 0.0, 0.0], dir: [1, 1, 1]}",
                            "rf: {offset_deg: [0.0, 0.0, 0.0], dir: [1, 1, 1], offset: 1}"), "assembly.rf.offset",
                           "unknown key"),
    "servo.joint_limits_deg.knee": (("    tibia: [-90.0, 90.0]", "    tibia: [-90.0, 90.0]\n    knee: [-1, 1]"),
                                    "servo.joint_limits_deg.knee", "unknown key"),
    # a direction is exactly +1 or -1 (1.7 was truncated to 1)
    "dir_1.7": (("dir: [1, 1, 1]", "dir: [1.7, 1, 1]"), "assembly.rf.dir[0]", "+1 or -1"),
    "dir_true": (("dir: [1, 1, 1]", "dir: [1, true, 1]"), "assembly.rf.dir[1]", "+1 or -1"),
    # plausibility bounds
    "d3_mm_1e300": (("d3_mm: 80.0", "d3_mm: 1.0e+300"), "legs.rf.d3_mm", "plausible range"),
    "mass_1e-300": (("mass_g: 0.5 ", "mass_g: 1.0e-300 "), "masses.foot.mass_g", "plausible range"),
    "mount_1e12": (("mount_mm: [35.0, 21.0, 40.0]", "mount_mm: [1.0e+12, 21.0, 40.0]"), "legs.rf.mount_mm[0]",
                   "plausible range"),
    "radius_500": (("radius_mm: 4.0 ", "radius_mm: 500 "), "foot.radius_mm", "plausible range"),
    "friction_50": (("  friction: 0.4 ", "  friction: 50.0 "), "floor.friction", "plausible range"),
    "stall_torque_1e6": (("stall_torque_nm: 0.18", "stall_torque_nm: 1.0e+6"), "servo.stall_torque_nm",
                         "plausible range"),
    # YAML 1.1 reads 1.0e300 (no exponent sign) as text: say so, and how to write it
    "d3_mm_1.0e300": (("d3_mm: 80.0", "d3_mm: 1.0e300"), "legs.rf.d3_mm", "write 1.0e+300"),
    # names reach an XML comment (-- ends it), Markdown and file names
    "name_dashdash": (("name: thesis_quadruped_2018", 'name: "quad--v2"'), "name", "A-Z a-z 0-9 _ . -"),
    "name_xml": (("name: thesis_quadruped_2018", 'name: "quad<v2>"'), "name", "A-Z a-z 0-9 _ . -"),
    "name_newline": (("name: thesis_quadruped_2018", 'name: "quad\\nv2"'), "name", "A-Z a-z 0-9 _ . -"),
    "name_slash": (("name: thesis_quadruped_2018", 'name: "../quad"'), "name", "A-Z a-z 0-9 _ . -"),
}


def _text(edit):
    return edit[0] if len(edit) == 1 else edited(ROBOT_TEXT, *edit)


@pytest.mark.parametrize("case", list(CASES))
def test_urdf_refuses_implausible_robot_file(cli, tmp_path, case):
    edit, field, problem = CASES[case]
    f = write(tmp_path, "robot.yaml", _text(edit))
    out = tmp_path / "out.urdf"
    assert_refused(cli("urdf", "--robot", f, "--out", out), f, f" {field}: ", problem)
    assert not out.exists()


def test_the_robot_command_refuses_them_too(cli, tmp_path):
    for case in ("colour", "dir_1.7", "radius_500", "name_dashdash"):
        edit, field, problem = CASES[case]
        f = write(tmp_path, f"{case}.yaml", _text(edit))
        assert_refused(cli("robot", "--robot", f), f, field, problem)


def test_the_committed_robot_lies_inside_every_bound():
    from quadsim.model.robot import BOUNDS, default_robot

    assert default_robot().name == "thesis_quadruped_2018"
    assert all(lo <= hi for lo, hi in BOUNDS.values())
