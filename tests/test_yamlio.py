"""The strict YAML reader reads every committed input file as plain YAML does, and keeps YAML's
legitimate features (anchors, merge keys overriding what they merge)."""
import pytest
import yaml

from quadsim.common import yamlio
from quadsim.common.errors import InputError

from .conftest import ROOT

COMMITTED = sorted(p for p in ROOT.glob("**/*.yaml") if ".venv" not in p.parts and ".git" not in p.parts)


@pytest.mark.parametrize("loader", ["StrictLoader", "LOADER"])
def test_committed_yaml_files_read_as_plain_yaml_reads_them(loader, monkeypatch):
    monkeypatch.setattr(yamlio, "LOADER", getattr(yamlio, loader))
    assert len(COMMITTED) > 10
    for f in COMMITTED:
        assert yamlio.read_yaml(f) == yaml.safe_load(f.read_text()), f


def test_anchors_and_merge_keys_are_kept():
    text = b"base: &b {leg_lift_mm: 10, belly_y_mm: 45}\nmine:\n  <<: *b\n  leg_lift_mm: 12\nagain: [*b, *b]\n"
    data = yamlio.load_yaml_text(text, "f.yaml")
    assert data["mine"] == {"leg_lift_mm": 12, "belly_y_mm": 45}
    assert data["again"] == [data["base"]] * 2


def test_limits_sit_at_their_stated_values():
    ok = b"x: [" + b", ".join([b"1"] * (yamlio.MAX_NODES - 10)) + b"]\n"
    assert len(yamlio.load_yaml_text(ok, "f.yaml")["x"]) == yamlio.MAX_NODES - 10
    with pytest.raises(InputError, match="alias bomb"):
        yamlio.load_yaml_text(b"a: &a [" + b", ".join([b"1"] * 1000) + b"]\nb: [" + b", ".join([b"*a"] * 200) + b"]\n",
                              "f.yaml")
    assert yamlio.load_yaml_text(b"x: " + b"[" * 60 + b"]" * 60 + b"\n", "f.yaml")
    assert yamlio.load_yaml_text(f"x: {2**63 - 1}\ny: {-2**63}\n".encode(), "f.yaml") == {"x": 2**63 - 1, "y": -2**63}
    with pytest.raises(InputError, match="64 bits"):
        yamlio.load_yaml_text(f"x: {2**63}\n".encode(), "f.yaml")


@pytest.mark.parametrize("text,fixed", [("1.0e300", "1.0e+300"), ("1e300", "1.0e+300"), ("1e+5", "1.0e+5"),
                                        ("-3.e7", "-3.0e+7")])
def test_a_number_yaml_read_as_text_is_named_with_its_fix(text, fixed):
    assert isinstance(yaml.safe_load(f"x: {text}")["x"], str)  # YAML 1.1 wants a point and a signed exponent
    assert isinstance(yaml.safe_load(f"x: {fixed}")["x"], float)
    assert f"write {fixed}" in yamlio.number_problem(text)


def test_shown_cuts_to_200_characters():
    assert len(yamlio.shown("x" * 10_000)) <= 200
    assert len(yamlio.shown([list(range(1000))] * 1000)) <= 200
