"""Loading the robot file validates it; bad files give one line, exit 2, and touch nothing."""
import json

import pytest
import yaml

from quadsim.common.errors import InputError
from quadsim.model.robot import DEFAULT_ROBOT_FILE, load_robot, parse_robot

BASE = yaml.safe_load(DEFAULT_ROBOT_FILE.read_text())


def _mutate(path, value):
    import copy

    d = copy.deepcopy(BASE)
    node = d
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


BAD = [
    (("legs", "rf", "d2_mm"), KeyError, "legs.rf.d2_mm", "missing"),
    (("legs", "lb", "d3_mm"), "eighty", "legs.lb.d3_mm", "must be a number"),
    (("legs", "rb", "d3_mm"), -80.0, "legs.rb.d3_mm", "> 0"),
    (("legs", "rb", "d1_mm"), -1.0, "legs.rb.d1_mm", ">= 0"),
    (("legs", "lf", "d2_mm"), float("nan"), "legs.lf.d2_mm", "finite"),
    (("legs", "lf", "mount_mm"), [1.0, float("inf"), 2.0], "legs.lf.mount_mm[1]", "finite"),
    (("servo", "joint_limits_deg", "femur"), [90.0, -90.0], "servo.joint_limits_deg.femur", "must be <"),
    (("servo", "joint_limits_deg", "tibia"), [10.0, 10.0], "servo.joint_limits_deg.tibia", "must be <"),
    (("servo", "stall_torque_nm"), True, "servo.stall_torque_nm", "must be a number"),
    (("masses", "tibia", "mass_g"), 0.0, "masses.tibia.mass_g", "> 0"),
    (("assembly", "lf", "dir"), [1, 0, 1], "assembly.lf.dir[1]", "+1 or -1"),
    (("servo",), KeyError, "servo", "missing"),
]


@pytest.mark.parametrize("path,value,field,problem", BAD, ids=[b[2] for b in BAD])
def test_bad_robot_file_names_field(path, value, field, problem):
    with pytest.raises(InputError) as exc:
        parse_robot(_mutate(path, value), "bad.yaml")
    msg = str(exc.value)
    assert msg.startswith(f"bad.yaml: {field}: ")
    assert problem in msg
    assert "\n" not in msg


@pytest.mark.parametrize("path,value,field,problem", BAD[:4], ids=[b[2] for b in BAD[:4]])
def test_cli_refuses_bad_robot_file(cli, tmp_path, path, value, field, problem):
    bad = tmp_path / "robot.yaml"
    bad.write_text(yaml.safe_dump(_mutate(path, value)))
    out = tmp_path / "out.urdf"
    for args in (["urdf", "--robot", bad, "--out", out], ["robot", "--robot", bad]):
        r = cli(*args)
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.stderr
        assert str(bad) in lines[0] and field in lines[0]
    assert not out.exists()


def test_unreadable_and_invalid_yaml(cli, tmp_path):
    r = cli("robot", "--robot", tmp_path / "nope.yaml")
    assert r.returncode == 2 and "cannot read" in r.stderr
    bad = tmp_path / "broken.yaml"
    bad.write_text("legs: [1, 2\n")
    r = cli("robot", "--robot", bad)
    assert r.returncode == 2 and "invalid YAML" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_default_file_loads_and_mass_is_sane():
    robot = load_robot()
    assert 0.2 < robot.total_mass_kg < 0.4
    assert robot.servo.stall_torque_nm == pytest.approx(0.18)


def test_robot_summary_text_and_json(cli):
    r = cli("robot")
    assert r.returncode == 0
    assert "total mass: 291.0 g" in r.stdout and "RF" in r.stdout and "servo limits" in r.stdout
    j = json.loads(cli("robot", "--json").stdout)
    assert j["total_mass_kg"] == pytest.approx(0.291)
    assert set(j["legs"]) == {"rf", "rb", "lf", "lb"}
    assert j["servo_limits_deg"]["coxa"] == [-90.0, 90.0]
    assert j["stand_height_mm"] == pytest.approx(35.5685 + 4.0, abs=1e-3)
