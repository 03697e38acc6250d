"""From a comparison's row to one episode's full report: `quadsim report --variants F --scenario K`
reruns exactly the episode `quadsim compare` ran as VARIANT#K, with the command summary.md prints."""
import json
import re
import shlex

import pytest
import yaml

from quadsim.studies.batch import EPISODES_FILE, read_results
from quadsim.model.scenarios import draw_scenarios, scenario_at

from .conftest import ROOT

pytestmark = pytest.mark.slow  # comparisons and tunes whose printed commands are rerun

AMOUNT = 15.0
VARIANTS = {"include": ["wave_turn"],
            "grids": [{"name": "shift", "base": "thesis", "params": {"body_shift_mm": [8.0, 12.0]}}]}
RANGES = {"assembly_error_deg": [-2.0, 2.0], "floor_bump_height_mm": [0.0, 1.0]}


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    """3 variants (one registered, a grid of two) x 2 scenarios, seed 3, narrowed ranges, pass criteria."""
    from .conftest import run_cli

    d = tmp_path_factory.mktemp("drill")
    f, ranges = d / "variants.yaml", d / "ranges.yaml"
    f.write_text(yaml.safe_dump(VARIANTS))
    ranges.write_text(yaml.safe_dump(RANGES))
    out = d / "out"
    r = run_cli("compare", f, "--gait", "turn", "--amount", AMOUNT, "--scenarios", 2, "--seed", 3,
                "--thresholds", "gaits/turn_pass.yaml", "--scenario-ranges", ranges, "--out", out, "--no-progress")
    assert r.returncode == 0, r.stderr
    return f, ranges, out


def _rerun_printed(cli, out, variant, k, dest):
    """Run the `quadsim report` command summary.md prints, for VARIANT#K, into ``dest``; its report.json."""
    md = (out / "summary.md").read_text()
    command = re.search(r"full report \(steps, events, explanations, plots\): `([^`]+)`", md).group(1)
    args = shlex.split(command)
    assert args[:3] == ["quadsim", "report", "turn"]
    args = [{"VARIANT": variant, "K": str(k), "DIR": str(dest)}.get(a, a) for a in args[2:]]
    r = cli("report", *args)
    assert r.returncode == 0, r.stderr
    return command, json.loads((dest / "report.json").read_text())


def test_scenario_at_is_the_drawn_scenario():
    drawn = draw_scenarios(6, seed=4)
    assert [scenario_at(k, seed=4) for k in range(6)] == drawn
    with pytest.raises(ValueError):
        scenario_at(-1)


@pytest.mark.parametrize("variant", ["shift[body_shift_mm=12.0]", "wave_turn"])
def test_the_printed_command_reproduces_the_episode_bit_for_bit(cli, comparison, tmp_path, variant):
    f, ranges, out = comparison
    _, rep = _rerun_printed(cli, out, variant, 1, tmp_path / "rep")
    episode = read_results(out / EPISODES_FILE)[f"{variant}#1"]
    assert rep["summary"] == episode["summary"]
    assert rep["variant"] == variant and rep["scenario"]["index"] == 1
    assert "Scenario 1 of the seed's draw: mu " in (tmp_path / "rep" / "report.md").read_text()


def test_a_different_scenario_is_a_different_episode(cli, comparison, tmp_path):
    f, ranges, out = comparison
    r = cli("report", "--gait", "turn", "--variants", f, "--variant", "wave_turn", "--scenario", 0, "--amount", AMOUNT,
            "--seed", 3, "--thresholds", "gaits/turn_pass.yaml", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    rep = json.loads((tmp_path / "report.json").read_text())
    episodes = read_results(out / EPISODES_FILE)
    assert rep["summary"] == episodes["wave_turn#0"]["summary"] != episodes["wave_turn#1"]["summary"]


def test_run_names_the_scenario(cli):
    r = cli("run", "--gait", "turn", "--amount", AMOUNT, "--variant", "wave_turn", "--scenario", 2, "--seed", 1)
    assert r.returncode == 0, r.stderr
    assert "scenario 2: mu " in r.stdout and "servo err <=" in r.stdout


@pytest.mark.parametrize("extra, field, problem", [
    (["--scenario", "-1"], "--scenario", "must be >= 0"),
    (["--variants", "{variants}", "--variant", "nosuch"], "variants.yaml", "unknown variant 'nosuch'"),
    (["--variants", "{variants}", "--params", "gaits/default.yaml"], "--params", "cannot be combined with --variants"),
    (["--scenario-ranges", "{ranges}"], "--scenario-ranges", "needs --scenario"),
    (["--from-log", "{variants}", "--scenario", "1"], "--scenario", "cannot be combined with --from-log"),
])
def test_bad_drill_down_arguments_are_one_line_and_exit_2(cli, comparison, tmp_path, extra, field, problem):
    f, ranges, _ = comparison
    extra = [a.format(variants=f, ranges=ranges) for a in extra]
    r = cli("report", "--gait", "turn", *extra, "--out", tmp_path / "rep")
    assert r.returncode == 2, r.stderr
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and field in line and problem in line and "Traceback" not in line
    assert not (tmp_path / "rep").exists()


def test_committed_summaries_print_a_command_that_names_their_inputs():
    md = (ROOT / "results" / "compare-turn-calibrated" / "summary.md").read_text()
    assert ("`quadsim report turn --variants gaits/variants.yaml --variant VARIANT --scenario K --amount 360 "
            "--seed 0 --thresholds gaits/turn_pass.yaml --scenario-ranges gaits/scenarios_calibrated.yaml "
            "--self-collision off --out DIR`") in md


def test_tune_from_a_variant_prints_commands_that_reproduce_its_episodes(cli, tmp_path):
    out = tmp_path / "tuned"
    # 500 Hz halves the physics, and the printed commands must carry the rate to reproduce the episodes.
    r = cli("tune", "--gait", "turn", "--out", out, "--budget", 1, "--scenarios", 2, "--amount", 5, "--seed", 2,
            "--variant", "wave_turn", "--physics-hz", 500, "--no-progress")
    assert r.returncode == 0, r.stderr
    rec = yaml.safe_load((out / "tuned.yaml").read_text())
    # Started from the wave: what the search does not set stays the wave's.
    assert rec["before"]["label"] == "wave_turn" and rec["params"]["turn_wave"] is True
    assert rec["params"]["deadband_compensation"] == 1.0
    md = (out / "report.md").read_text()
    assert "vs `wave_turn`" in md
    commands = re.findall(r"`(quadsim report turn [^`]+)`", md)
    assert len(commands) == 2 and f"--params {out / 'tuned.yaml'}" in commands[0] and "--variant wave_turn" in commands[1]
    assert all("--physics-hz 500" in c for c in commands)
    for command, figures in zip(commands, (rec["after"], rec["before"])):
        args = [{"K": "1", "DIR": str(tmp_path / "rep")}.get(a, a) for a in shlex.split(command)[2:]]
        rep = cli("report", *args)
        assert rep.returncode == 0, rep.stderr
        s = json.loads((tmp_path / "rep" / "report.json").read_text())["summary"]
        want = next(e for e in figures["episodes"] if e["scenario"] == 1)
        assert {k: s[k] for k in ("verdict", "min_stability_margin_mm", "max_slip_mm_per_stance_phase",
                                  "total_slip_mm", "belly_contact", "tipped", "yaw_error_deg")} == \
            {k: want[k] for k in ("verdict", "min_stability_margin_mm", "max_slip_mm_per_stance_phase",
                                  "total_slip_mm", "belly_contact", "tipped", "yaw_error_deg")}
        assert s["achieved"] == want["achieved_deg"]


def test_the_per_scenario_table_says_what_each_episode_failed(comparison):
    """Every (variant, scenario) cell of summary.md is `pass` exactly when the episode passed, and
    otherwise names each failed criterion with the episode's own figure."""
    f, ranges, out = comparison
    md = (out / "summary.md").read_text()
    table = md[md.index("## Per scenario"):].splitlines()
    head = next(line for line in table if line.startswith("| scenario |"))
    variants = [c.strip().strip("`") for c in head.strip("|").split("|")[1:]]
    assert sorted(variants) == sorted(["wave_turn", "shift[body_shift_mm=8.0]", "shift[body_shift_mm=12.0]"])
    episodes = read_results(out / EPISODES_FILE)
    rows = [line for line in table if re.match(r"\| \d+ \|", line)]
    assert len(rows) == 2
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        k = int(cells[0])
        for variant, cell in zip(variants, cells[1:]):
            s = episodes[f"{variant}#{k}"]["summary"]
            assert (cell == "pass") == (s["verdict"] == "pass")
            if s["verdict"] != "pass":
                if any("(min_stability_margin_mm)" in x for x in s["failures"]):
                    assert f"margin {s['min_stability_margin_mm']:.2f}" in cell
                if any("(max_slip_mm_per_stance_phase)" in x for x in s["failures"]):
                    assert f"slip {s['max_slip_mm_per_stance_phase']:.2f}" in cell
                both = sum("(max_slip_mm_per_step)" in x or "(max_slip_mm_per_stance_phase)" in x
                           for x in s["failures"]) == 2
                assert len(cell.split(", ")) == len(s["failures"]) - both  # a step's slip is its phase's


def test_failed_on_names_each_criterion_once_with_its_figure():
    from quadsim.studies.batch import _failed_on

    s = {"min_stability_margin_mm": 12.345, "max_slip_mm_per_stance_phase": 2.0, "max_slip_mm_per_step": 1.5,
         "total_slip_mm": 9.0, "max_friction_use": 1.0, "max_tilt_deg": 1.0, "yaw_error_deg": -6.04,
         "position_error_mm": 3.0,
         "failures": ["stability margin fell to 12.3 mm, below 15 mm (min_stability_margin_mm)",
                      "a stance foot slid 1.5 mm in one step, more than 1 mm (max_slip_mm_per_step)",
                      "a foot slid 2.0 mm in one stance phase, more than 1 mm (max_slip_mm_per_stance_phase)",
                      "the body touched the floor (allow_body_contact is false)",
                      "the body turned -6.0 deg off target, more than 5 deg (max_yaw_error_deg)"]}
    assert _failed_on(s) == ["margin 12.35", "slip 2.00", "belly", "yaw -6.04"]
    only_step = {**s, "failures": [s["failures"][1]]}
    assert _failed_on(only_step) == ["slip/step 1.50"]
    assert _failed_on({**s, "min_stability_margin_mm": None, "failures": [s["failures"][0]]}) == ["margin none"]
    unreachable = {**s, "unreachable_ticks": 155,
                   "failures": ["the plan put a foot out of reach for 155 ticks, where the controller held its last "
                                "reachable command: this is not the gait as planned (unreachable_ticks)"]}
    assert _failed_on(unreachable) == ["unreachable 155"]


def test_tune_refuses_an_unknown_starting_variant_before_searching(cli, tmp_path):
    r = cli("tune", "--gait", "turn", "--out", tmp_path / "t", "--variant", "nosuch", "--budget", 1, "--no-progress")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "variants.yaml: variant: unknown variant 'nosuch'" in r.stderr and not (tmp_path / "t").exists()


def test_a_comparison_under_the_other_contact_rule_runs_and_reruns_under_it(cli, tmp_path):
    """compare --contact-sampling reaches every episode, and the printed command carries it: the rerun
    reports that rule and the same summary, bit for bit."""
    from quadsim.sim.pybullet_engine import CONTACT_SAMPLING, DEFAULT_CONTACT_SAMPLING

    other = next(r for r in CONTACT_SAMPLING if r != DEFAULT_CONTACT_SAMPLING)
    f, out = tmp_path / "v.yaml", tmp_path / "out"
    f.write_text(yaml.safe_dump({"include": ["wave_turn"]}))
    r = cli("compare", f, "--gait", "turn", "--amount", AMOUNT, "--scenarios", 2, "--seed", 3,
            "--contact-sampling", other, "--out", out, "--no-progress")
    assert r.returncode == 0, r.stderr
    command, rep = _rerun_printed(cli, out, "wave_turn", 1, tmp_path / "rep")
    assert f"--contact-sampling {other}" in command
    assert rep["contact_sampling"] == other
    assert rep["summary"] == read_results(out / EPISODES_FILE)["wave_turn#1"]["summary"]
