"""Refuses pass thresholds outside their plausible range (a tilt past 180 deg, a typo's extra digits):
one line naming the file (or --threshold) and the name, exit 2, before the simulation."""
import pytest

from .refusals import assert_refused, write


@pytest.mark.slow
@pytest.mark.parametrize("how,name,value", [
    ("file", "max_tilt_deg", "1000"),
    ("file", "min_stability_margin_mm", "5000"),
    ("flag", "fall_tilt_deg", "500"),
    ("flag", "contact_gap_mm", "1e9"),
])
def test_report_refuses_implausible_threshold(cli, tmp_path, how, name, value):
    if how == "file":
        f = write(tmp_path, "pass.yaml", f"{name}: {value}\n")
        args, where = ["--thresholds", f], f
    else:
        args, where = ["--threshold", f"{name}={value}"], "--threshold"
    r = cli("report", "--gait", "turn", "--amount", 5, *args, "--out", tmp_path / "rep", timeout=300)
    assert_refused(r, where, name, "plausible range")
    assert not (tmp_path / "rep").exists()
