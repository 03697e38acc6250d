"""README.md's figures come from committed results: each one is compared with the file it comes from,
no other number stands in its prose, its picture is current and its Python example runs."""
import csv
import json
import math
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


THESIS, HOLD = _summary("turn-thesis"), _summary("turn-sweep-wide")
BAR_MM = yaml.safe_load((ROOT / "gaits" / "turn_pass.yaml").read_text())["min_stability_margin_mm"]
MAKEFILE = (ROOT / "Makefile").read_text()
RECIPE_RANGES = yaml.safe_load((ROOT / re.search(r"RECIPE_RANGES := (\S+)", MAKEFILE).group(1)).read_text())
FLOOR_MU = RECIPE_RANGES["friction"][0]
SEEDS = re.search(r"VALIDATION_SEEDS := ([\d ]+)", MAKEFILE).group(1).split()
CROSS = json.loads((RESULTS / "crosscheck" / "summary.json").read_text())
DEV = CROSS["recipe"]
VALID = {e: json.loads((RESULTS / f"validate-recipe-{e}" / "summary.json").read_text())["pooled"]
         for e in ("pybullet", "mujoco")}
BANDS = {band: json.loads((RESULTS / f"friction-mujoco-{band}" / "summary.json").read_text())["pooled"]
         for band in re.search(r"FRICTION_BANDS := ([\d. -]+)", MAKEFILE).group(1).split()
         if (RESULTS / f"friction-mujoco-{band}").is_dir()}
MU = f"{FLOOR_MU:g}"


def _pct(x):
    return round(100 * x)


# (the phrase as README words it, each {} one figure, and the committed values it must show)
FIGURES = [
    ("the thesis' turn, {} deg: its feet drag", [THESIS["commanded"]]),
    ("`sweep_wide`, the recommended turn, {} deg", [HOLD["commanded"]]),
    ("the margin stays above the {} mm bar", [BAR_MM]),
    ("it turns {} deg of {} and its feet slide\n{} mm", [THESIS["achieved"], THESIS["commanded"],
                                                     THESIS["total_slip_mm"]]),
    ("no leg touches the body: it turns\n{} deg, its margin never falls\nbelow {} mm and no foot slides more than {} mm in a stance phase",
     [HOLD["achieved"], HOLD["min_stability_margin_mm"], HOLD["max_slip_mm_per_stance_phase"]]),
    ("(seed {}, every\nrobot and floor", [CROSS["seed"]]),
    ("it passes {} of {} robots in PyBullet\nand {} of {} in MuJoCo, every failure a foot sliding on a floor below friction {}.",
     [DEV["pybullet"]["passed"], DEV["pybullet"]["episodes"], DEV["mujoco"]["passed"], DEV["mujoco"]["episodes"], MU]),
    ("(seeds {} to {})", [int(SEEDS[0]), int(SEEDS[-1])]),
    ("passes\n{} of {} in PyBullet (Wilson 95 %: {} to {} %) and {} of {} in MuJoCo ({} to {} %)",
     [VALID["pybullet"]["passed"], VALID["pybullet"]["episodes"], _pct(VALID["pybullet"]["wilson95_low"]),
      _pct(VALID["pybullet"]["wilson95_high"]), VALID["mujoco"]["passed"], VALID["mujoco"]["episodes"],
      _pct(VALID["mujoco"]["wilson95_low"]), _pct(VALID["mujoco"]["wilson95_high"])]),
    ("same verdict in {} of {} episodes", [CROSS["agreement"]["agree"], CROSS["agreement"]["pairs"]]),
    ("within {} mm of the nominal robot's", [f"{RECIPE_RANGES['com_offset_mm'][1] / 2:g}"]),
    ("at {} deg or more (friction {})", [f"{math.degrees(math.atan(FLOOR_MU)):.1f}", MU]),
    ("on friction {} to {} it passes {} of {} balanced robots, on {} to {} {} of {} (MuJoCo)",
     [v for band, r in BANDS.items() for v in (*band.split("-"), r["passed"], r["episodes"])]),
]
# Numbers in the prose that are no result: the thesis' year, the command line's exit statuses.
NOT_FIGURES = ["of the 2018 thesis", "exit status 2", "exits 1"]
NUMBER = re.compile(r"(?<![\w.\-/])\d+(?:\.\d+)?(?![\w\-])")


def _shown(value):
    if isinstance(value, str):  # formatted where it is read, e.g. an angle to a tenth of a degree
        return value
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
