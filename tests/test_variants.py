"""The variant registry: overrides, complete gait files, bad entries."""
import pytest
import yaml

from quadsim.common.errors import InputError
from quadsim.gait.walk import GaitParams, load_gait_params
from quadsim.gait.variants import VARIANTS_FILE, load_variants, resolve_params

from .conftest import ROOT


def _registry(tmp_path, variants):
    f = tmp_path / "v.yaml"
    f.write_text(yaml.safe_dump({"variants": variants}))
    return f


def test_registered_variants_are_what_the_issue_asks_for():
    reg = load_variants()
    assert list(reg)[0] == "thesis" and reg["thesis"]["params"] == {}
    assert {"thesis", "body_shift", "diagonal_order", "small_turn"} <= set(reg)
    assert resolve_params("thesis") == GaitParams()
    assert resolve_params("body_shift").body_shift_mm > 0
    assert resolve_params("small_turn").max_turn_at_once_rad < GaitParams().max_turn_at_once_rad
    assert resolve_params("diagonal_order").turn_leg_order != GaitParams().turn_leg_order


def test_tuned_variant_is_the_committed_tuned_gait():
    reg = yaml.safe_load(VARIANTS_FILE.read_text())["variants"]
    if "tuned" not in reg:
        pytest.fail("gaits/variants.yaml registers no `tuned` variant")
    tuned_file = ROOT / reg["tuned"]["params_from"]
    assert resolve_params("tuned") == load_gait_params(tuned_file)


def test_params_from_a_gait_file(tmp_path):
    f = _registry(tmp_path, {"mine": {"params_from": "gaits/default.yaml"}})
    assert load_variants(f)["mine"]["params"] == GaitParams().to_dict()


def test_base_starts_from_a_registered_variant(tmp_path):
    f = _registry(tmp_path, {"a": {"params": {"leg_lift_mm": 12.0, "body_shift_mm": 5.0}},
                             "b": {"base": "a", "params": {"body_shift_mm": 7.0}}})
    assert load_variants(f)["b"]["params"] == {"leg_lift_mm": 12.0, "body_shift_mm": 7.0}


def test_registered_sweep_steep_is_sweep_turn_plus_its_two_keys():
    reg = load_variants()
    assert reg["sweep_steep"]["params"] == {**reg["sweep_turn"]["params"], "swing_lift_exponent": 4.0,
                                            "turn_scale": 0.986}


def test_registered_sweep_trim_is_sweep_merged_with_only_its_turn_trimmed():
    reg = load_variants()
    assert reg["sweep_trim"]["params"] == {**reg["sweep_merged"]["params"], "turn_scale": 0.982}


def test_registered_sweep_rest_is_sweep_trim_resting_on_its_last_tripod():
    reg = load_variants()
    assert reg["sweep_rest"]["params"] == {**reg["sweep_trim"]["params"], "turn_rest_hover_mm": 8.0}


def test_registered_sweep_clear_is_sweep_rest_turning_while_clear_and_retrimmed():
    reg = load_variants()
    assert reg["sweep_clear"]["params"] == {**reg["sweep_rest"]["params"], "turn_body_while_clear": True,
                                            "turn_scale": 1.002}


def test_registered_sweep_hold_is_sweep_rest_holding_each_step_a_tick():
    reg = load_variants()
    assert reg["sweep_hold"]["params"] == {**reg["sweep_rest"]["params"], "swing_hold_fraction": 0.014}
    # One control tick (0.02 s) of its step.
    assert 0.014 * (1.0 / reg["sweep_hold"]["params"]["speed_steps_per_s"]) == pytest.approx(0.02, abs=0.001)


@pytest.mark.parametrize("spec,field,problem", [
    ({"base": "nope"}, "variants.x.base", "unknown variant 'nope'"),
    ({"params_from": "gaits/nope.yaml"}, "variants.x.params_from", "no such gait file"),
    ({"parms": {}}, "variants.x.parms", "unknown key"),
    ({"params": {"leg_lift_mm": -1}}, "variants.x.params.leg_lift_mm", "outside its bounds"),
    ({"params": {"turn_sweep_margin_mm": 20.0, "body_shift_mm": 20.0, "turn_sweep_merge_ends": True}},
     "variants.x.params.turn_sweep_merge_ends", "below turn_sweep_margin_mm"),
])
def test_bad_registry_entries(tmp_path, spec, field, problem):
    f = _registry(tmp_path, {"x": spec})
    with pytest.raises(InputError) as exc:
        load_variants(f)
    assert str(exc.value).startswith(f"{f}: {field}: ") and problem in str(exc.value)


def test_every_variants_file_in_gaits_loads():
    """The study files beside the registry (compare inputs) name only known variants and keys."""
    from quadsim.studies.batch import load_variants_file

    for f in sorted((ROOT / "gaits").glob("*.yaml")):
        if "variants" in yaml.safe_load(f.read_text()) or "include" in yaml.safe_load(f.read_text()):
            assert load_variants_file(f), f
    merged = {v.name: v for v in load_variants_file(ROOT / "gaits" / "variants.yaml")}["sweep_merged"]
    assert merged.params.turn_sweep_merge_ends and merged.params.swing_lift_exponent == 4.0
