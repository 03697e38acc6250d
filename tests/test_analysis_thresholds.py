"""Pass thresholds: defaults, YAML and command-line overrides, and one-line errors."""
import dataclasses

import pytest

from analysis.thresholds import Thresholds, load_thresholds, parse_assignments, with_overrides
from quadsim.common.errors import InputError


def test_defaults_are_frozen():
    th = Thresholds()
    with pytest.raises(dataclasses.FrozenInstanceError):
        th.max_tilt_deg = 1.0  # type: ignore[misc]


def test_yaml_overrides_only_what_it_names(tmp_path):
    f = tmp_path / "th.yaml"
    f.write_text("min_stability_margin_mm: 2\nallow_body_contact: true\n")
    th = load_thresholds(f)
    assert th.min_stability_margin_mm == 2.0
    assert th.allow_body_contact is True
    assert th.max_tilt_deg == Thresholds().max_tilt_deg


def test_empty_yaml_is_the_defaults(tmp_path):
    f = tmp_path / "th.yaml"
    f.write_text("")
    assert load_thresholds(f) == Thresholds()


@pytest.mark.parametrize("text, field, words", [
    ("max_slip_mm: 3\n", "max_slip_mm", "unknown threshold"),
    ("max_tilt_deg: steep\n", "max_tilt_deg", "must be a number"),
    ("max_tilt_deg: -1\n", "max_tilt_deg", ">= 0"),
    ("max_tilt_deg: .nan\n", "max_tilt_deg", "finite"),
    ("allow_body_contact: 3\n", "allow_body_contact", "true or false"),
    ("- 1\n- 2\n", "(top level)", "mapping"),
    ("a: [1,\n", "line", "invalid YAML"),
])
def test_bad_files_name_the_file_and_field(tmp_path, text, field, words):
    f = tmp_path / "th.yaml"
    f.write_text(text)
    with pytest.raises(InputError) as e:
        load_thresholds(f)
    msg = str(e.value)
    assert str(f) in msg and field in msg and words in msg
    assert "\n" not in msg


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        load_thresholds(tmp_path / "nope.yaml")


def test_command_line_assignments():
    th = with_overrides(Thresholds(), parse_assignments(["max_tilt_deg=12.5", "allow_body_contact=yes"]),
                        from_text=True)
    assert th.max_tilt_deg == 12.5 and th.allow_body_contact is True
    with pytest.raises(InputError, match="NAME=VALUE"):
        parse_assignments(["max_tilt_deg"])
    with pytest.raises(InputError, match="--threshold: bogus: unknown threshold"):
        with_overrides(Thresholds(), {"bogus": "1"}, from_text=True)


def test_cli_bad_thresholds_file_is_one_line_and_exit_2(tmp_path, cli):
    f = tmp_path / "th.yaml"
    f.write_text("min_margin: 3\n")
    r = cli("report", "--gait", "turn", "--out", tmp_path / "out", "--thresholds", f)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert str(f) in lines[0] and "min_margin" in lines[0]
    assert not (tmp_path / "out").exists()


def test_cli_bad_threshold_flag_exit_2(tmp_path, cli):
    r = cli("report", "--gait", "turn", "--out", tmp_path / "out", "--threshold", "max_tilt_deg=abc")
    assert r.returncode == 2
    assert "max_tilt_deg" in r.stderr and "must be a number" in r.stderr
