"""benchmarks/feasibility.py: a small search still finds margin costing more slip than the turn's pass criteria allow."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_a_small_search_prints_its_headline_last_and_finds_no_passing_gait():
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "feasibility.py"), "--samples", "32",
                          "--maxiter", "1"], capture_output=True, text=True, check=True).stdout.splitlines()
    m = re.fullmatch(r"min_kinematic_slip_at_15mm_margin_mm: (\d+\.\d\d)", out[-1])
    assert m, out[-1]
    # The full search finds 1.89 mm; a small one finds more.
    assert float(m.group(1)) >= 1.89
    rows = {int(float(line.split()[0])): line for line in out if re.match(r"\s+\d+\s+\d+\s", line)}
    assert set(rows) == {0, 5, 10, 15, 20, 25}


def test_bad_sizes_are_one_line_and_exit_2():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "feasibility.py"), "--samples", "100"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1].endswith("must be a power of 2, at least 32 (a Sobol sequence)")
