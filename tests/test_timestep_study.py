"""benchmarks/timestep_study.py --check: the committed study is what the study gives now."""
import subprocess
import sys

import pytest

from .conftest import ROOT, load_benchmark


def _study():
    return load_benchmark("timestep_study")


@pytest.mark.slow
def test_committed_timestep_study_is_current():
    """Reruns the study (8 thesis 90 deg turns, 500-4000 Hz, both contact rules) and compares the text."""
    r = subprocess.run([sys.executable, "benchmarks/timestep_study.py", "--check"], cwd=ROOT, capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1].startswith("lowest_physics_hz_within_5pct: ")


def test_check_catches_a_changed_study_and_writes_nothing(tmp_path, monkeypatch, capsys):
    """With canned figures (no physics): a file from other figures is stale and stays as it was."""
    mod = _study()
    base = {"yaw_deg": 79.0, "slip_mm": 230.0, "total_slip_mm": 225.0, "phase_slip_mm": 60.0,
            "contact_ticks": 870, "peak_torque_nm": 0.09, "p995_torque_nm": 0.076}
    monkeypatch.setattr(mod, "measure", lambda hz, s: {"hz": hz, "sampling": s, **base})
    monkeypatch.setattr(mod, "OUT", tmp_path / "results" / "timestep_study.md")
    monkeypatch.setattr(mod, "ROOT", tmp_path)
    assert mod.main([]) == 0 and mod.main(["--check"]) == 0
    good = mod.OUT.read_text()
    base["slip_mm"] = 260.0
    assert mod.main(["--check"]) == 1
    assert mod.OUT.read_text() == good
    assert "stale" in capsys.readouterr().err
    assert mod.main(["--bogus"]) == 2
