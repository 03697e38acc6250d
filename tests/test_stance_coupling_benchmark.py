"""benchmarks/stance_coupling.py: every registered variant's sideways give, the measured standing
force ratio beside it where the committed friction study has one, and the headline last."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

from quadsim.model import kinematics, sag
from quadsim.studies.batch import VARIANTS_FILE, load_variants_file
from quadsim.gait.walk import plan_command
from quadsim.model.robot import default_robot

pytestmark = pytest.mark.slow  # the benchmark over every variant's plan takes seconds

ROOT = Path(__file__).resolve().parent.parent


def test_every_variant_is_listed_and_the_headline_is_wave_lifts_home_give():
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "stance_coupling.py")],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    variants = load_variants_file(VARIANTS_FILE)
    rows = {line.split()[0]: line.split() for line in out if line.split() and line.split()[0] in {v.name for v in variants}}
    assert set(rows) == {v.name for v in variants}
    for name in ("tuned", "wave_turn", "wave_lift", "body_shift"):  # the committed robustness study's variants
        assert 0.0 < float(rows[name][4]) < 1.0
    assert rows["thesis"][4] == "-"
    wave = next(v for v in variants if v.name == "wave_lift")
    feet, _ = plan_command(wave.params, "turn", 360.0)
    home = sag.horizontal_sag_mm_per_n(default_robot(), kinematics.servos_from_feet(default_robot(), feet[0])).max()
    assert re.fullmatch(r"wave_lift_horizontal_sag_mm_per_n: \d+\.\d\d", out[-1])
    assert float(out[-1].split(": ")[1]) == round(float(home), 2)
    # The square map: narrow stances give far less sideways than wide ones, at every height.
    grid = [line.split() for line in out if re.match(r"\s*(40|45|50|55)\s+\d", line)]
    assert len(grid) == 4
    for row in grid:
        values = [float(x) for x in row[1:]]
        assert values[0] < 0.6 < 2.0 < values[-1]
