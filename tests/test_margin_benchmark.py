"""benchmarks/margin_under_servo_errors.py: the nominal robot keeps its margin; a drawn servo error set
loses it only while four feet are planned down and one hangs, in the first cycle, never in the steady ones."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # the benchmark's two-scenario run takes about a minute

ROOT = Path(__file__).resolve().parent.parent


def test_two_scenarios_sort_the_low_margin_ticks_and_print_the_headline_last():
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "margin_under_servo_errors.py"), "--scenarios", "2"],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    rows = {int(line.split()[0]): line.split() for line in out if re.match(r"\s+\d+\s+\d+\s+\d+\s+\d+\s", line)}
    assert set(rows) == {0, 1}
    assert rows[0][1:5] == ["0", "0", "0", "-"]  # nominal: no tick under the bar
    assert rows[1][1] == "0" and int(rows[1][2]) > 0 and rows[1][3] == "0"  # scenario 1: rocking only ...
    assert rows[1][4] == "first"  # ... while stepping out of the square home stance
    assert float(rows[1][5]) >= 15.0 > float(rows[1][6])  # its lifts keep the bar, its minimum does not
    assert float(rows[1][7]) >= 15.0  # nor do the steady cycles lose it
    assert out[-2] == "share_of_low_margin_ticks_rocking: 1.000"
    assert re.fullmatch(r"min_margin_between_first_and_last_cycle_mm: \d+\.\d", out[-1])
    assert float(out[-1].split(": ")[1]) >= 15.0
