"""quadsim validate: the recipe on fresh draws; development seeds refused; pass rates with Wilson intervals."""
import json
import math
import re

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from analysis.passrate import overlap, percent_range, wilson_interval
from quadsim.common.errors import InputError
from quadsim.model.scenarios import RANGES, draw_scenarios
from quadsim.studies.seeds import load_seed_registry
from quadsim.studies.batch import EPISODES_FILE, read_results
from quadsim.studies.seeds import load_seed_registry
from quadsim.studies.validate import load_recipe, plan

from .conftest import ROOT
from .refusals import assert_refused

MAKEFILE = (ROOT / "Makefile").read_text()


def _closed_form_wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval written out (Wilson 1927), to check scipy's against."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@given(n=st.integers(1, 500), data=st.data())
def test_wilson_interval_holds_the_rate_and_is_the_closed_form(n, data):
    k = data.draw(st.integers(0, n))
    low, high = wilson_interval(k, n)
    assert 0.0 <= low <= k / n <= high <= 1.0
    ref = _closed_form_wilson(k, n)
    assert low == pytest.approx(max(ref[0], 0.0), abs=2e-6) and high == pytest.approx(min(ref[1], 1.0), abs=2e-6)


def test_the_fresh_draw_s_sixteen_of_twenty_reads_58_to_92_percent():
    assert percent_range(wilson_interval(16, 20)) == "58-92 %"
    assert percent_range(wilson_interval(19, 20)) == "76-99 %"
    assert overlap(wilson_interval(16, 20), wilson_interval(19, 20))
    assert not overlap(wilson_interval(4, 20), wilson_interval(19, 20))


def test_every_seed_a_committed_study_used_is_a_development_seed():
    """The Makefile's studies (their --seed, 0 by default) chose on their draws; the validation targets' seeds
    are registered for validation and chose nothing."""
    reg = load_seed_registry()
    results = MAKEFILE[MAKEFILE.index("\nresults:"):MAKEFILE.index("\n\n", MAKEFILE.index("\nresults:"))]
    used = {int(s) for s in re.findall(r"--seed (\d+)", results)} | {0}
    assert used <= set(reg.development)
    validation = {int(s) for s in re.search(r"VALIDATION_SEEDS := ([\d ]+)", MAKEFILE).group(1).split()}
    validation.add(int(re.search(r"FRICTION_SEED := (\d+)", MAKEFILE).group(1)))
    assert validation <= set(reg.validation) and not validation & set(reg.development)
    for folder in (ROOT / "results").glob("*/summary.md"):  # no committed comparison drew a validation seed
        assert not any(f"--seed {s} " in folder.read_text() for s in validation), folder


def test_the_recipe_file_is_the_readme_s_recipe():
    r = load_recipe()
    assert (r.variant, r.turn_deg, r.level_feet_mm, r.trim_turn_deg) == ("sweep_wide", 360.0, 0.1, 360.0)
    assert r.thresholds_file.name == "turn_pass.yaml"
    for page in ("README.md", "docs/on-the-robot.md", "docs/studies.md"):
        assert "gaits/recipe.yaml" in (ROOT / page).read_text(), page
    # The pages' step-by-step commands are the recipe's.
    readme, robot = (ROOT / "README.md").read_text(), (ROOT / "docs" / "on-the-robot.md").read_text()
    assert f"quadsim firmware regen --variant {r.variant}" in readme and f"quadsim level --variant {r.variant}" in readme
    assert f"quadsim trim-turn --variant {r.variant} --commanded-deg {r.trim_turn_deg:g}" in robot
    assert f"quadsim level --variant {r.variant}" in robot


def test_the_registry_and_the_recipe_refuse_what_is_wrong(tmp_path):
    f = tmp_path / "seeds.yaml"
    f.write_text(yaml.safe_dump({"development": [{"seed": 0, "scenarios": 20, "chose": "x"}],
                                 "validation": [{"seed": 0, "scenarios": 20, "use": "y"}]}))
    with pytest.raises(InputError, match=r"validation\[0\]\.seed: seed 0 is listed twice"):
        load_seed_registry(f)
    f.write_text(yaml.safe_dump({"development": [{"seed": -1, "scenarios": 20, "chose": "x"}]}))
    with pytest.raises(InputError, match=r"development\[0\]\.seed: must be an integer >= 0"):
        load_seed_registry(f)
    r = tmp_path / "recipe.yaml"
    r.write_text((ROOT / "gaits" / "recipe.yaml").read_text() + "gait: straight\n")
    with pytest.raises(InputError, match="gait: unknown key"):
        load_recipe(r)


def test_a_friction_band_redraws_only_the_friction():
    """Same seed, same uniform draws: each robot keeps its other imperfections, its friction moves into the band."""
    band = plan(load_recipe(), [9026], 6, friction_range=(0.2, 0.3))
    plain = draw_scenarios(7, 9026)[1:]
    assert band.ranges == {**RANGES, "friction": (0.2, 0.3)}
    for t, s in zip(band.tasks, plain):
        assert 0.2 <= t["scenario"]["friction"] <= 0.3
        assert {k: v for k, v in t["scenario"].items() if k != "friction"} == {k: v for k, v in s.items() if k != "friction"}
    assert [t["key"] for t in band.tasks] == [f"sweep_wide@9026#{i}" for i in range(1, 7)]


BAD_RECIPE = "variant: sweep_hold\nturn_deg: 360\nlevel_feet_mm: 0.1\ntrim_turn_deg: 0\nthresholds: null\n"


@pytest.mark.parametrize("args,message", [
    (("--seeds", 9026, 0), "--seeds: seeds: seed 0 is a development seed (gaits/seeds.yaml"),
    (("--seeds", 9026, 9026), "--seeds: seeds: seed 9026 is given twice"),
    (("--seeds", 9026, "--friction-range", 0.01, 0.3), "--friction-range: friction: [0.01, 0.3] is outside"),
    (("--seeds", 9026, "--scenarios", 0), "--scenarios: scenarios: must be >= 1"),
    (("--seeds", 9026, "--variant", "sweep_hol"), "variant: unknown variant 'sweep_hol'"),
    (("--seeds", 9026, "--recipe", "RECIPE"), "recipe.yaml: trim_turn_deg: trim_turn: a calibration turn of 0 deg"),
])
def test_refused_in_one_line_and_nothing_written(cli, tmp_path, args, message):
    out = tmp_path / "v"
    (tmp_path / "recipe.yaml").write_text(BAD_RECIPE)
    args = [tmp_path / "recipe.yaml" if a == "RECIPE" else a for a in args]
    for check in ((), ("--check",)):
        r = cli("validate", *args, "--out", out, *check)
        assert_refused(r, message)
        assert r.stdout == "" and not out.exists()


@pytest.mark.slow
def test_a_tiny_validation_end_to_end(cli, tmp_path):
    """One fresh seed, two robots, a 30 deg turn trimmed by a 30 deg calibration turn, leveled as the recipe
    says, through the real CLI: the summaries count the episodes on file, --check sees them current, a
    rerun runs nothing."""
    out = tmp_path / "v"
    args = ("validate", "--seeds", 9027, "--scenarios", 2, "--amount", 30, "--trim-turn", 30, "--no-progress",
            "--out", out)
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    episodes = read_results(out / EPISODES_FILE)
    assert sorted(episodes) == ["sweep_wide@9027#1", "sweep_wide@9027#2"]
    assert all(e["status"] == "ok" and "trim" in e and "level" in e for e in episodes.values())
    passed = sum(e["summary"]["verdict"] == "pass" for e in episodes.values())
    s = json.loads((out / "summary.json").read_text())
    assert s["pooled"]["passed"] == passed == s["per_seed"][0]["passed"] and s["pooled"]["episodes"] == 2
    assert (s["pooled"]["wilson95_low"], s["pooled"]["wilson95_high"]) == wilson_interval(passed, 2)
    assert s["development_seeds_avoided"] == sorted(load_seed_registry().development) and s["recipe"]["level_feet_mm"] == 0.1
    assert {f["key"] for f in s["failures"]} == {k for k, e in episodes.items() if e["summary"]["verdict"] != "pass"}
    md = (out / "summary.md").read_text()
    assert md.startswith("<!-- DO NOT EDIT: generated by `quadsim validate`")
    assert f"**Pooled: {passed}/2 pass, 95 % Wilson interval {percent_range(wilson_interval(passed, 2))}.**" in md
    avoided = ", ".join(map(str, sorted(load_seed_registry().development)))
    assert f"Development seeds avoided (`gaits/seeds.yaml`): {avoided}." in md
    assert f"pooled        pass {passed}/2" in r.stdout

    before = (out / EPISODES_FILE).read_bytes()
    assert cli(*args).returncode == 0 and (out / EPISODES_FILE).read_bytes() == before
    assert cli(*args, "--check").returncode == 0
    (out / "summary.md").write_text(md.replace("Pooled", "Pooled!"))
    r = cli(*args, "--check")
    assert r.returncode == 1 and "summary.md: differs from its episodes" in r.stderr
    r = cli(*args[:-2], "--scenarios", 3, "--out", out, "--check")
    assert r.returncode == 1 and "sweep_wide@9027#3 missing" in r.stderr


def test_the_ranking_says_which_neighbours_the_draw_does_not_tell_apart():
    from quadsim.studies.batch import _not_told_apart, _versus

    rows = [{"variant": v, "pass_rate_low": lo, "pass_rate_high": hi}
            for v, (lo, hi) in zip("abc", (wilson_interval(19, 20), wilson_interval(15, 20), wilson_interval(4, 20)))]
    assert [_versus(r, nxt) for r, nxt in zip(rows, [*rows[1:], None])] == ["overlaps", "apart", "-"]
    assert _not_told_apart(rows) == ["", "The draw does not tell `a` apart from `b` (their intervals overlap)."]
    assert _not_told_apart([rows[0], rows[2]]) == ["", "`a`'s interval overlaps no other variant's."]


@pytest.mark.slow
def test_a_stopped_validation_keeps_its_episodes_and_the_same_command_resumes(tmp_path):
    """SIGTERM while the first seed's robots run: one line, exit 143, the finished episodes kept and no
    summary; the same command then runs only the rest."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "v"
    args = ["validate", "--seeds", "9026", "9028", "--scenarios", "1", "--amount", "30", "--trim-turn", "30",
            "--level-feet", "0.3", "--workers", "1", "--no-progress", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "quadsim", *args], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    jsonl, deadline = out / EPISODES_FILE, time.monotonic() + 240
    while not (jsonl.exists() and jsonl.read_bytes().count(b"\n") >= 1):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.poll() is not None else ""
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143
    line, = err.strip().splitlines()
    assert line.startswith("quadsim: interrupted by SIGTERM: ") and "the same command runs the rest" in line
    kept = read_results(jsonl)
    assert len(kept) == 1 and not (out / "summary.md").exists()
    r = subprocess.run([sys.executable, "-m", "quadsim", *args], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    done = read_results(jsonl)
    assert sorted(done) == ["sweep_wide@9026#1", "sweep_wide@9028#1"] and all(done[k] == v for k, v in kept.items())
    assert json.loads((out / "summary.json").read_text())["pooled"]["episodes"] == 2


def test_the_recipe_runs_the_registry_s_recommended_turn():
    from quadsim.gait.variants import recommended_turn

    assert load_recipe().variant == recommended_turn()
