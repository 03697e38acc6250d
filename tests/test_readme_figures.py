"""README.md's figures come from committed results: each one is compared with the file it comes from,
no other number stands in its prose, its picture is current and its Python example runs."""
import csv
import json
import re
import subprocess
import sys

import pytest
import yaml

from .conftest import ROOT

README = (ROOT / "README.md").read_text()
RESULTS = ROOT / "results"


def _summary(folder):
    return json.loads((RESULTS / folder / "report.json").read_text())["summary"]


def _passed(folder, variant):
    rows = {r["variant"]: r for r in csv.DictReader((RESULTS / folder / "summary.csv").open())}
    return int(rows[variant]["passed"]), int(rows[variant]["episodes"])


def _prose(text):
    """README without its code blocks and code spans, where commands and formulas live."""
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    return re.sub(r"`[^`]*`", " ", text)


THESIS, HOLD = _summary("turn-thesis"), _summary("turn-sweep-clearance")
BAR_MM = yaml.safe_load((ROOT / "gaits" / "turn_pass.yaml").read_text())["min_stability_margin_mm"]
AS_DRAWN, DRAWN = _passed("compare-turn", "sweep_hold")
LEVELED, _ = _passed("compare-turn-leveled-trimmed", "sweep_hold")
VALIDATION = json.loads((RESULTS / "validate-turn-mujoco" / "summary.json").read_text())["pooled"]
TRIM_DEG = float(re.search(r"TRIM_ARGS := .*--trim-turn (\d+)", (ROOT / "Makefile").read_text()).group(1))

# (the phrase as README words it, each {} one figure, and the committed values it must show)
FIGURES = [
    ("the thesis' turn, {} deg: its feet drag", [THESIS["commanded"]]),
    ("`sweep_clearance`, the recommended turn, {} deg", [HOLD["commanded"]]),
    ("the margin stays above the {} mm bar", [BAR_MM]),
    ("it turns {} deg of {} and its feet slide\n{} mm", [THESIS["achieved"], THESIS["commanded"],
                                                     THESIS["total_slip_mm"]]),
    ("no leg touches the body: it turns\n{} deg, its margin never falls\nbelow {} mm and no foot slides more than {} mm in a stance phase",
     [HOLD["achieved"], HOLD["min_stability_margin_mm"], HOLD["max_slip_mm_per_stance_phase"]]),
    ("`sweep_hold`: on {} robots drawn with the\nreal robot's imperfections it passes {} as they are, and {} once",
     [DRAWN, AS_DRAWN, LEVELED]),
    ("command {} deg, measure the yaw", [TRIM_DEG]),
    ("passes {} of {} robots nothing was chosen on (Wilson 95 %: {} to\n{} %)",
     [VALIDATION["passed"], VALIDATION["episodes"], round(100 * VALIDATION["wilson95_low"]),
      round(100 * VALIDATION["wilson95_high"])]),
]
# Numbers in the prose that are no result: the thesis' year, the command line's exit statuses.
NOT_FIGURES = ["of the 2018 thesis", "exit status 2", "exits 1"]
NUMBER = re.compile(r"(?<![\w.\-/])\d+(?:\.\d+)?(?![\w\-])")


def _shown(value):
    return f"{value:g}" if float(value) == int(value) else f"{value:.2f}"


@pytest.mark.parametrize("phrase,values", FIGURES, ids=[p.split("{}")[0][:30] for p, _ in FIGURES])
def test_each_readme_figure_is_the_committed_one(phrase, values):
    want = phrase.format(*(_shown(v) for v in values))
    assert want in README, f"README should say {want!r} (from the committed results)"


def test_no_other_number_stands_in_the_readme_prose():
    prose = README
    for phrase, values in FIGURES:
        prose = prose.replace(phrase.format(*(_shown(v) for v in values)), " ")
    for phrase in NOT_FIGURES:
        prose = prose.replace(phrase, " ")
    prose = re.sub(r"^\d+\. ", " ", _prose(prose), flags=re.M)  # a numbered list's markers
    stray = NUMBER.findall(prose)
    assert not stray, f"figures in README.md with no committed result behind them: {stray}"


def test_the_readme_picture_is_current():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "readme_figure.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "docs/turn.png" in README and "benchmarks/readme_figure.py" in README
    assert r.stdout.splitlines()[-1].startswith("slip_ratio_thesis_over_sweep_wide: ")


@pytest.mark.slow
def test_the_readme_python_example_runs_and_prints_the_committed_figures(tmp_path):
    code = re.search(r"```python\n(.*?)```", README, flags=re.S).group(1)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    last = r.stdout.splitlines()[-1].split()
    assert last == [HOLD["verdict"], *(str(HOLD[k]) for k in ("min_stability_margin_mm",
                                                               "max_slip_mm_per_stance_phase", "achieved"))]
