"""The report on real episodes (both engines): short runs, checked against what the geometry predicts."""
import pytest

from analysis.report import PLOT_FILES, build_report

pytestmark = pytest.mark.slow  # full episodes in pybullet

episode = pytest.importorskip("quadsim.sim.episode")


@pytest.fixture(scope="module", params=("pybullet", "mujoco"))
def standing(request):
    return build_report(episode.run_episode(gait="turn", amount=0.0, engine=request.param))


@pytest.fixture(scope="module", params=("pybullet", "mujoco"))
def thesis_turn_45(request):
    return build_report(episode.run_episode(gait="turn", amount=45.0, variant="thesis", engine=request.param))


def test_a_standing_robot_has_a_margin_and_no_slip(standing):
    s = standing["summary"]
    assert s["steps"] == 0
    assert s["min_stability_margin_mm"] > 0
    # Feet on a square of half-side leg_x_pos_mm around a centred CoM: the margin is that half-side.
    assert s["min_stability_margin_mm"] == pytest.approx(standing["params"]["leg_x_pos_mm"], abs=3.0)
    assert s["total_slip_mm"] == 0.0
    assert not s["belly_contact"] and not s["tipped"]
    assert abs(s["achieved"]) < 0.5


def test_thesis_turn_reports_the_margin_at_each_lift(thesis_turn_45):
    steps = thesis_turn_45["steps"]
    legs = [st["moving"] for st in steps]
    assert legs == ["RB", "RF", "LF", "LB", "body"]  # thesis order, one 45 deg cycle
    for st in steps[:4]:
        assert st["margin_at_lift_mm"] is not None and st["lift_t_s"] is not None
    # RB lifts from the square stance: the three feet left down put the body centre on the edge of
    # their triangle (the square's diagonal), so the margin at that lift is about zero.
    assert abs(steps[0]["margin_at_lift_mm"]) < 10.0
    # ... and the thesis turn fails on balance.
    assert thesis_turn_45["summary"]["verdict"] == "fail"
    assert thesis_turn_45["summary"]["min_stability_margin_mm"] < 5.0


def test_the_same_command_twice_gives_identical_files(tmp_path, cli):
    outs = []
    for name in ("a", "b"):
        r = cli("report", "--gait", "turn", "--amount", "45", "--out", tmp_path / name)
        assert r.returncode == 0, r.stderr
        outs.append(tmp_path / name)
    for f in ("report.json", "report.md", *PLOT_FILES):
        assert (outs[0] / f).read_bytes() == (outs[1] / f).read_bytes(), f
