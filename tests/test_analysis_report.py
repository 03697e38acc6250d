"""End-to-end report building on synthetic episodes (no physics): numbers, determinism, golden file.

Regenerate the golden files after an intended change with
    QUADSIM_REGEN_GOLDEN=1 .venv/bin/python -m pytest -q tests/test_analysis_report.py
and review the diff before committing it.
"""
import json
import math
import os
from pathlib import Path

import pytest

from analysis.report import (GENERATOR, PLOT_FILES, build_report, render_plots, report_json, report_markdown,
                             write_report)
from analysis.testing import SyntheticEpisode, thesis_like_turn_log
from analysis.thresholds import Thresholds

GOLDEN = Path(__file__).parent / "golden"
REGEN = os.environ.get("QUADSIM_REGEN_GOLDEN") == "1"


def _standing(ticks=20, **kw):
    return SyntheticEpisode(**kw).stand(ticks).build()


def test_standing_square_passes_with_half_the_side_as_margin():
    r = build_report(_standing())
    s = r["summary"]
    assert s["min_stability_margin_mm"] == 60.0
    assert s["total_slip_mm"] == 0.0 and s["max_slip_mm_per_step"] == 0.0
    assert s["verdict"] == "pass" and s["failures"] == []
    assert r["steps"] == [] and r["events"] == []
    # NESM of a CoM 60 mm from every edge and 60 mm high: 60 (sqrt 2 - 1)
    assert s["min_nesm_mm"] == pytest.approx(60.0 * (math.sqrt(2.0) - 1.0), abs=0.01)


def test_analysis_starts_when_three_feet_support_the_robot():
    """Servo errors make one foot touch first at spawn; that landing is not a tip over that foot."""
    log = _standing(30)
    c, z = log.arrays["foot_contact"], log.arrays["foot_pos_m"]
    c[:4] = [True, False, False, False]
    z[:4, 1:, 2] += 0.004
    s = build_report(log)["summary"]
    assert s["min_stability_margin_mm"] == 60.0 and s["com_outside_support_s"] == 0.0
    c[:] = False  # never landed: no margin at all
    c[:, 0] = True
    assert build_report(log)["summary"]["min_stability_margin_mm"] < 0.0


def test_analysis_starts_once_the_spawn_drop_is_over():
    """Three feet down while the body still falls onto the fourth is the landing, not a lean."""
    log = _standing(30)
    c, v = log.arrays["foot_contact"], log.arrays["base_lin_vel_m_s"]
    c[:3, 3] = False  # the fourth foot comes down at tick 3: the CoM is on the others' diagonal
    z = log.arrays["foot_pos_m"]
    z[:3, 3, 2] += 0.004
    assert build_report(log)["summary"]["min_stability_margin_mm"] == 0.0  # standing still on three: counted
    v[:3, 2] = -0.02  # falling at 20 mm/s until the fourth foot lands
    assert build_report(log)["summary"]["min_stability_margin_mm"] == 60.0


def test_lift_from_the_square_stance_has_zero_margin_at_lift():
    ep = SyntheticEpisode()
    ep.stand(2).leg_step("RF", 6, to_xy_mm=(70.0, -50.0))
    r = build_report(ep.build())
    st = r["steps"][0]
    assert st["moving"] == "RF" and st["lift_t_s"] == pytest.approx(0.06)
    assert st["margin_at_lift_mm"] == 0.0
    assert r["summary"]["verdict"] == "fail"
    assert any("min_stability_margin_mm" in f for f in r["summary"]["failures"])
    assert [e["kind"] for e in r["events"]] == ["low_margin_at_lift"]


def test_a_body_shift_into_the_triangle_gives_the_distance_to_the_diagonal():
    ep = SyntheticEpisode()
    ep.stand(2).body_step(5, com_to_xy_mm=(-5.0, 5.0)).leg_step("RF", 6, to_xy_mm=(70.0, -50.0))
    r = build_report(ep.build(), Thresholds(min_stability_margin_mm=5.0))
    lift = r["steps"][1]
    assert lift["margin_at_lift_mm"] == pytest.approx(10.0 / math.sqrt(2.0), abs=0.01)  # |x - y| / sqrt 2
    assert r["steps"][0]["moving"] == "body" and r["steps"][0]["margin_at_lift_mm"] is None
    assert r["summary"]["verdict"] == "pass"


def _rocking_log(hover_mm: float):
    """The CoM moves from (-20, -20) to the centre of the square stance while LF hovers hover_mm."""
    ep = SyntheticEpisode(com_xy_mm=(-20.0, -20.0))
    log = ep.stand(2).body_step(10, com_to_xy_mm=(0.0, 0.0)).build()
    lf = 2
    log.arrays["foot_contact"][2:, lf] = hover_mm <= 0
    log.arrays["foot_pos_m"][2:, lf, 2] += hover_mm / 1000.0
    return log


def test_four_feet_planned_down_on_a_tripod_is_rocking_and_the_report_says_so():
    """With LF 1 mm up the robot stands on RF RB LB, whose long edge is the RF-LB diagonal through the
    centre: the margin falls from 28.3 mm to 0 as the CoM reaches it, under the 15 mm bar for the
    last 6 of the 10 ticks (28.3 (1 - s) < 15 for s = 0.5 .. 1.0)."""
    th = Thresholds(min_stability_margin_mm=15.0)
    r = build_report(_rocking_log(1.0), th)
    loss = r["margin_loss"]
    assert loss["ticks_below_bar"] == {"leg_up": 0, "rocking": 6, "four_feet": 0}
    assert loss["rocking_s"] == pytest.approx(0.2) and loss["four_feet_planned_s"] == pytest.approx(0.24)
    assert loss["min_margin_rocking_mm"] == 0.0 and loss["min_margin_leg_up_mm"] is None
    assert loss["rocking_below_bar_standing"] == 0 and loss["rocking_below_bar_steps"] == [0]
    md = report_markdown(r)
    assert "**The robot rocks on three of its four feet.** For 0.20 s of the 0.24 s" in md
    assert "6 ticks under the 15 mm bar (in step 0), down to 0.00 mm" in md
    # A foot within contact_gap_mm of the floor still supports: the square stance keeps 60 mm.
    flat = build_report(_rocking_log(0.1), th)
    assert flat["margin_loss"]["ticks_below_bar"] == {"leg_up": 0, "rocking": 0, "four_feet": 0}
    assert flat["summary"]["min_stability_margin_mm"] == 40.0 and "rocks" not in report_markdown(flat)


def test_rocking_in_the_square_stance_is_named_as_standing_still():
    """Standing on the square with the CoM at its centre, on both diagonals: a hovering foot leaves 0 mm."""
    log = SyntheticEpisode().stand(6).build()
    log.arrays["foot_contact"][3:, 2] = False
    log.arrays["foot_pos_m"][3:, 2, 2] += 0.001
    r = build_report(log, Thresholds(min_stability_margin_mm=15.0))
    loss = r["margin_loss"]
    assert loss["ticks_below_bar"]["rocking"] == 3 and loss["rocking_below_bar_standing"] == 3
    assert loss["rocking_below_bar_steps"] == [] and loss["min_margin_rocking_mm"] == 0.0
    assert "3 ticks under the 15 mm bar (3 standing still before or after the command), down to 0.00 mm" in \
        report_markdown(r)


def test_margin_loss_with_a_leg_up_is_not_rocking():
    ep = SyntheticEpisode()
    ep.stand(2).leg_step("RF", 6, to_xy_mm=(70.0, -50.0))
    loss = build_report(ep.build())["margin_loss"]
    assert loss["ticks_below_bar"]["rocking"] == 0 and loss["ticks_below_bar"]["leg_up"] > 0
    assert loss["rocking_s"] == 0.0 and loss["min_margin_leg_up_mm"] <= 0.0


def test_the_thesis_like_turn_reports_its_flaws():
    r = build_report(thesis_like_turn_log())
    s = r["summary"]
    assert s["verdict"] == "fail"
    assert s["slip_per_foot_mm"]["LF"] == pytest.approx(6.0, abs=0.1)
    assert r["steps"][1]["slip_mm"]["LF"] == pytest.approx(6.0, abs=0.1)
    assert s["max_friction_use"] == pytest.approx(0.95)
    assert s["belly_contact"] is True and s["body_contact_s"] == pytest.approx(0.04)
    assert s["commanded"] == 45.0 and s["achieved"] == pytest.approx(30.0) and s["yaw_error_deg"] == pytest.approx(-15.0)
    # The CoM drifts 2 mm past the diagonal over the 8 ticks; RB is down again on the 8th.
    assert r["steps"][0]["min_planned_margin_mm"] == pytest.approx(-2.0, abs=0.01)
    assert r["steps"][0]["min_margin_mm"] == pytest.approx(-1.75, abs=0.01)
    kinds = {e["kind"] for e in r["events"]}
    assert {"low_margin_at_lift", "com_outside", "slip", "friction", "body_contact"} <= kinds
    ticks = [e["tick"] for e in r["events"]]
    assert ticks == sorted(ticks)
    fails = " ".join(s["failures"])
    for key in ("min_stability_margin_mm", "max_slip_mm_per_step", "max_friction_use", "allow_body_contact",
                "max_yaw_error_deg"):
        assert key in fails


# The square stance lifts with the CoM on the diagonal (margin 0), so only slip is judged here.
ONLY_PHASE_BAR = dict(max_slip_mm_per_step=1.0, max_slip_mm_per_stance_phase=1.0, min_stability_margin_mm=-1.0)


def test_slip_over_the_stance_phase_bar_alone_is_explained_and_listed():
    """LF slides 0.6 mm in each of two steps: under the per-step bar, over the stance-phase bar. The
    report must say why it failed (it once said 'all thresholds were met') and list where."""
    log = (SyntheticEpisode().stand(10).leg_step("RB", 10, slide_mm={"LF": (0.6, 0.0)})
           .leg_step("RF", 10, slide_mm={"LF": (0.6, 0.0)}).stand(10).build())
    r = build_report(log, Thresholds(**ONLY_PHASE_BAR))
    s = r["summary"]
    assert s["max_slip_mm_per_step"] == pytest.approx(0.6, abs=0.01)
    assert s["max_slip_mm_per_stance_phase"] == pytest.approx(1.2, abs=0.01)
    assert s["verdict"] == "fail" and len(s["failures"]) == 1 and "max_slip_mm_per_stance_phase" in s["failures"][0]
    ev = [e for e in r["events"] if e["kind"] == "stance_slip"]
    assert len(ev) == 1 and ev[0]["text"].split(": ", 1)[1].startswith("LF slid 1.20 mm over its stance phase")
    md = report_markdown(r)
    why = md[md.index("## Why"):]
    assert "All thresholds were met" not in why
    assert "The worst stance phase: LF slid 1.20 mm" in why


def test_a_step_that_already_names_the_slide_gets_no_stance_phase_event():
    log = SyntheticEpisode().stand(10).leg_step("RB", 10, slide_mm={"LF": (3.0, 0.0)}).stand(10).build()
    r = build_report(log, Thresholds(**ONLY_PHASE_BAR))
    kinds = [e["kind"] for e in r["events"]]
    assert "slip" in kinds and "stance_slip" not in kinds


@pytest.mark.parametrize("step, handover_mm", [("body", 0.0), ("leg", 1.2)])
def test_slip_at_handover_counts_the_ticks_around_a_lift_or_landing(step, handover_mm):
    """A slide in a body move on four feet is none of it at a handover; one in a two-tick leg step is
    all of it (a tick before the stance changes to three after)."""
    ep = SyntheticEpisode().stand(10)
    if step == "body":
        ep.body_step(10, slide_mm={"LF": (1.2, 0.0)})
    else:
        ep.leg_step("RB", 2, slide_mm={"LF": (1.2, 0.0)})
    r = build_report(ep.stand(10).build(), Thresholds(**ONLY_PHASE_BAR))
    lf = [p for p in r["stance_phases"] if p["foot"] == "LF"]
    assert len(lf) == 1 and lf[0]["slip_mm"] == pytest.approx(1.2, abs=0.01)
    assert lf[0]["slip_at_handover_mm"] == pytest.approx(handover_mm, abs=0.01)


def test_an_unreachable_plan_fails_and_says_so():
    """An episode whose plan put a foot out of reach (the controller held its last reachable command)
    fails whatever the thresholds; a reachable one's summary has no such key."""
    log = _standing()
    assert "unreachable_ticks" not in build_report(log)["summary"]
    log.meta["unreachable_ticks"] = 155
    s = build_report(log)["summary"]
    assert s["unreachable_ticks"] == 155 and s["verdict"] == "fail"
    assert s["failures"] == ["the plan put a foot out of reach for 155 ticks, where the controller held its last "
                             "reachable command: this is not the gait as planned (unreachable_ticks)"]


def test_thresholds_change_the_verdict():
    log = thesis_like_turn_log()
    lenient = Thresholds(min_stability_margin_mm=-20.0, max_slip_mm_per_step=10.0, max_friction_use=1.0,
                         max_slip_mm_per_stance_phase=20.0,
                         allow_body_contact=True, max_yaw_error_deg=20.0)
    assert build_report(log, lenient)["summary"]["verdict"] == "pass"


def test_tilt_and_fall():
    ep = SyntheticEpisode()
    ep.stand(2).body_step(5, rpy_to_deg=(20.0, 0.0)).body_step(5, rpy_to_deg=(60.0, 0.0), base_to_height_mm=10.0)
    s = build_report(ep.build())["summary"]
    assert s["tipped"] and s["fell"]
    assert s["max_tilt_deg"] == pytest.approx(60.0)
    assert s["fall_t_s"] is not None


def test_straight_goal_is_forward_mm():
    ep = SyntheticEpisode(gait="straight", amount=0.5, commanded=50.0)
    ep.stand(2).body_step(10, com_to_xy_mm=(40.0, 3.0))
    s = build_report(ep.build())["summary"]
    assert s["goal_unit"] == "mm"
    assert s["achieved"] == pytest.approx(40.0)
    assert s["position_error_mm"] == pytest.approx(math.hypot(10.0, 3.0), abs=0.01)


def test_samples_are_per_tick():
    log = thesis_like_turn_log()
    r = build_report(log)
    n = len(log.t_s)
    sm = r["samples"]
    for key in ("t", "com_xy_mm", "support_xy_mm", "margin_mm", "slip_cumulative_mm", "roll_deg"):
        assert len(sm[key]) == n, key
    assert len(sm["support_xy_mm"][0]) == 4  # standing: the square
    assert sm["com_xy_mm"][0] == [0.0, 0.0]


def test_report_json_is_byte_identical_for_identical_input(tmp_path):
    a = report_json(build_report(thesis_like_turn_log()))
    b = report_json(build_report(thesis_like_turn_log()))
    assert a == b
    log = thesis_like_turn_log()
    log.save(tmp_path / "ep.npz")
    from quadsim.sim.log import EpisodeLog
    assert report_json(build_report(EpisodeLog.load(tmp_path / "ep.npz"))) == a
    json.loads(a)  # valid JSON, no NaN


def test_golden_report():
    log = thesis_like_turn_log()
    r = build_report(log)
    for name, text in (("report_synthetic.json", report_json(r)), ("report_synthetic.md", report_markdown(r))):
        path = GOLDEN / name
        if REGEN:
            path.write_text(text)
        assert path.exists(), f"{path} missing; regenerate with QUADSIM_REGEN_GOLDEN=1"
        assert text == path.read_text(), f"{name} drifted; if intended, regenerate with QUADSIM_REGEN_GOLDEN=1"


def test_markdown_banner_verdict_first():
    md = report_markdown(build_report(thesis_like_turn_log()))
    lines = md.splitlines()
    assert "DO NOT EDIT" in lines[0] and GENERATOR in lines[0]
    assert "**FAIL**" in lines[2]
    assert md.index("## Steps") < md.index("## Events") < md.index("## Why")
    assert "t = 0.24 s, step 1 (RF lifts): LF slid 6.00 mm" in md


@pytest.mark.slow
def test_write_report_writes_everything_and_plots_are_deterministic(tmp_path):
    log = thesis_like_turn_log()
    r = build_report(log)
    paths = write_report(r, log, tmp_path / "out")
    names = sorted(p.name for p in paths)
    assert names == sorted(["report.json", "report.md", *PLOT_FILES])
    for p in paths:
        assert p.stat().st_size > 0
    for name in PLOT_FILES:
        assert (tmp_path / "out" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert render_plots(r, log) == render_plots(r, log)
    assert not list((tmp_path / "out").glob(".*tmp"))


@pytest.mark.slow
def test_cli_from_log(tmp_path, cli):
    log = thesis_like_turn_log()
    log.save(tmp_path / "ep.npz")
    r = cli("report", "--gait", "turn", "--from-log", tmp_path / "ep.npz", "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    assert "FAIL" in r.stdout
    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert rep["summary"]["verdict"] == "fail"
    assert (tmp_path / "out" / "report.json").read_text() == report_json(build_report(log))
    strict = cli("report", "--gait", "turn", "--from-log", tmp_path / "ep.npz", "--out", tmp_path / "o2", "--strict")
    assert strict.returncode == 1
    bad = cli("report", "--gait", "turn", "--from-log", tmp_path / "nope.npz", "--out", tmp_path / "o3")
    assert bad.returncode == 2 and "nope.npz" in bad.stderr


def test_analysis_never_imports_pybullet():
    import subprocess
    import sys

    code = ("import sys, analysis.report, analysis.support, analysis.stability, analysis.slip, analysis.tipping, "
            "analysis.thresholds, analysis.testing, analysis.consistency; print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _table_value(md: str, quantity: str) -> str:
    row = next(line for line in md.splitlines() if line.startswith(f"| {quantity} |"))
    return row.split("|")[2].split()[0]


def test_every_figure_is_rounded_once_so_list_table_and_events_agree():
    """A yaw error of -11.2549 deg and a slide of 3.9549 mm: rounded twice (to 0.01, then to 0.1) they
    read -11.2 and 4.0 in one place and -11.3 and 4.0 in another; rounded once they read the same
    everywhere, and what report.json holds."""
    log = (SyntheticEpisode(commanded=11.2549).stand(10).leg_step("RB", 10, slide_mm={"LF": (3.9549, 0.0)})
           .stand(10).build())
    r = build_report(log)
    s, md = r["summary"], report_markdown(r)
    assert s["yaw_error_deg"] == -11.25 and _table_value(md, "yaw error") == "-11.25"
    yaw_line = next(f for f in s["failures"] if "max_yaw_error_deg" in f)
    assert "turned -11.25 deg off target" in yaw_line and f"- {yaw_line}" in md
    step_slip = r["steps"][0]["slip_mm"]["LF"]
    assert step_slip == 3.95
    slide = next(e["text"] for e in r["events"] if e["kind"] == "slip")
    assert "LF slid 3.95 mm" in slide
    row = next(line for line in md.splitlines() if line.startswith("| 0 | RB |"))
    assert "| 3.95 |" in row
    phase_line = next(f for f in s["failures"] if "max_slip_mm_per_step" in f)
    assert "slid 3.95 mm in one step" in phase_line and _table_value(md, "max slip in one step") == "3.95"
