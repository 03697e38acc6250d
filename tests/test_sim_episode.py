"""Whole episodes in real pybullet: walking and turning results, determinism, the log contract, CLI."""
import numpy as np
import pytest

from quadsim.sim.episode import (CONTROL_HZ, EpisodeDiverged, _diverged, make_controller, run_episode,
                             steps_in_tick, summarize_episode)
from quadsim.sim.log import ARRAY_FIELDS, SELF_CONTACT_FIELDS, EpisodeLog
from quadsim.common.errors import InputError
from quadsim.model.robot import default_robot

HIGH_MU = 1.1


@pytest.fixture(scope="module")
def episodes():
    """The four reference episodes (thesis variant, default physics rate), run once."""
    return {(g, mu): run_episode(gait=g, friction=mu) for g in ("straight", "turn") for mu in (HIGH_MU, None)}


@pytest.mark.slow
def test_high_friction_straight_walks_one_decimetre(episodes):
    s = summarize_episode(episodes[("straight", HIGH_MU)])
    assert 80.0 <= s["achieved"] <= 120.0, s
    assert abs(s["heading_drift_deg"]) < 5.0, s
    assert not s["fell"] and s["body_contact_ticks"] == 0


@pytest.mark.slow
def test_high_friction_turn_achieves_90_deg(episodes):
    s = summarize_episode(episodes[("turn", HIGH_MU)])
    assert 75.0 <= s["achieved"] <= 105.0, s
    assert not s["fell"] and s["body_contact_ticks"] == 0


# Pinned at the default friction (0.4) and rate (1 kHz), so a regression shows. Measured with the
# compliant servo model with its deadband: straight 103.6 mm; turn 78.8 deg (the feet slip: the thesis' turn
# under-turns).
@pytest.mark.slow
@pytest.mark.parametrize("gait,value,tol", [("straight", 103.6, 3.0), ("turn", 78.8, 3.0)])
def test_default_friction_results_are_pinned(episodes, gait, value, tol):
    s = summarize_episode(episodes[(gait, None)])
    assert s["achieved"] == pytest.approx(value, abs=tol), s
    assert not s["fell"] and s["body_contact_ticks"] == 0


@pytest.mark.slow
def test_log_fills_every_array_of_the_contract(episodes):
    log = episodes[("turn", None)]
    n = len(log.t_s)
    L = len(log.meta["link_names"])
    shapes = {"t_s": (n,), "q_cmd_rad": (n, 4, 3), "q_meas_rad": (n, 4, 3), "joint_torque_nm": (n, 4, 3),
              "base_pos_m": (n, 3), "base_quat_xyzw": (n, 4), "base_rpy_rad": (n, 3), "base_lin_vel_m_s": (n, 3),
              "base_ang_vel_rad_s": (n, 3), "com_m": (n, 3), "foot_pos_m": (n, 4, 3), "foot_vel_m_s": (n, 4, 3), "foot_quat_xyzw": (n, 4, 4),
              "foot_contact": (n, 4), "foot_contact_point_m": (n, 4, 3), "foot_touched": (n, 4),
              "foot_touch_point_m": (n, 4, 3), "foot_normal_force_n": (n, 4),
              "foot_floor_gap_m": (n, 4), "foot_friction_n": (n, 4, 3), "body_contact": (n,), "body_contact_links": (n, L), "moving": (n,),
              "step_index": (n,), "planned_stance": (n, 4), "foot_target_mm": (n, 4, 3)}
    # Link-link contact is simulated by default: its two arrays, one column per pair of links.
    P = len(log.meta["self_contact_pairs"])
    shapes.update(self_contact=(n, P), self_contact_depth_mm=(n, P))
    assert set(log.arrays) == set(ARRAY_FIELDS) | set(SELF_CONTACT_FIELDS) == set(shapes)
    for k, shape in shapes.items():
        assert log.arrays[k].shape == shape, k
        assert np.all(np.isfinite(log.arrays[k].astype(float))), k
    np.testing.assert_allclose(np.diff(log.t_s), 1.0 / CONTROL_HZ)
    assert log.foot_contact.dtype == bool and log.foot_touched.dtype == bool and log.body_contact_links.dtype == bool
    assert "base_link" in log.meta["link_names"] and not any(n.endswith("_foot") for n in log.meta["link_names"])
    # A stepping foot is in the air at mid-step; a standing robot has four contacts.
    k0 = log.meta["command_tick"]
    assert log.foot_contact[:k0].all()
    assert set(np.unique(log.moving[k0:])) == {-1, 0, 1, 2, 3, 4}
    assert log.step_index[k0 - 1] == -1 and log.step_index.max() == 9
    np.testing.assert_array_equal(log.planned_stance[log.moving == 1, 1], False)
    # Yaw is unwrapped and the weight is carried by the feet when standing.
    assert log.base_rpy_rad[-1, 2] > 1.0
    assert log.foot_normal_force_n[k0 - 1].sum() == pytest.approx(log.meta["total_mass_kg"] * 9.81, rel=0.03)
    for key in ("robot_file", "total_mass_kg", "friction", "physics_hz", "contact_sampling", "control_hz", "seed", "gait", "amount",
                "variant", "params", "link_names", "commanded", "scenario", "controller"):
        assert key in log.meta, key
    assert log.meta["commanded"] == 90.0 and log.meta["friction"] == default_robot().floor_friction


def test_same_seed_same_log_bit_for_bit(tmp_path):
    a = run_episode(gait="turn", amount=45.0, seed=3)
    b = run_episode(gait="turn", amount=45.0, seed=3)
    assert a.meta == b.meta
    for k in ARRAY_FIELDS:
        assert np.array_equal(a.arrays[k], b.arrays[k]), k
    a.save(tmp_path / "a.npz")
    c = EpisodeLog.load(tmp_path / "a.npz")
    assert c.meta == a.meta and all(np.array_equal(c.arrays[k], a.arrays[k]) for k in ARRAY_FIELDS)


@pytest.mark.slow
def test_scenario_knobs_apply_and_are_deterministic():
    scn = {"friction": 0.6, "mass_scale": 1.2, "com_offset_mm": [3.0, 0.0, 5.0],
           "assembly_error_rad": np.full((4, 3), 0.02).tolist(), "torque_scale": 0.9, "backlash_deg": 1.0,
           "floor_bump_height_mm": 3.0, "floor_seed": 7}
    a = run_episode(gait="turn", amount=45.0, scenario=scn)
    b = run_episode(gait="turn", amount=45.0, scenario=scn)
    assert all(np.array_equal(a.arrays[k], b.arrays[k]) for k in ARRAY_FIELDS)
    assert a.meta["friction"] == 0.6
    assert a.meta["total_mass_kg"] == pytest.approx(1.2 * default_robot().total_mass_kg)
    assert a.meta["scenario"]["floor_seed"] == 7
    # The assembly error shows in the measured joints of the settled stance.
    k0 = a.meta["command_tick"]
    err = a.q_meas_rad[k0 - 1] - a.q_cmd_rad[k0 - 1]
    assert np.median(err) == pytest.approx(0.02, abs=0.01)
    nominal = run_episode(gait="turn", amount=45.0)
    assert not np.array_equal(nominal.base_pos_m, a.base_pos_m)


def test_bad_arguments_are_input_errors():
    with pytest.raises(InputError, match="gait"):
        run_episode(gait="hop")
    with pytest.raises(InputError, match="friction"):
        run_episode(friction=-1.0)
    with pytest.raises(InputError, match="scenario"):
        run_episode(scenario={"gravity": 3})
    with pytest.raises(InputError, match="assembly_error_rad"):
        run_episode(scenario={"assembly_error_rad": [0.1, 0.2]})
    with pytest.raises(InputError, match="controller"):
        make_controller("matlab", None, None)
    # Beyond the firmware's range (4 pi rad, 100 dm): refused before a plan of millions of actions.
    with pytest.raises(InputError, match="720 deg"):
        run_episode(gait="turn", amount=1e9)
    with pytest.raises(InputError, match="100 dm"):
        run_episode(gait="straight", amount=-100.5)


@pytest.mark.parametrize("args, says", [
    (("run", "--gait", "turn", "--amount", "1e9"), "--amount: amount: must be finite and within +-720 deg"),
    (("compare", "gaits/variants.yaml", "--out", "{tmp}/c", "--amount", "nan"), "--amount: amount:"),
    (("report", "--gait", "turn", "--amount", "5", "--out", "{tmp}/file/report"), "{tmp}/file/report: --out: cannot write"),
])
def test_cli_bad_amount_or_output_is_one_line(cli, tmp_path, args, says):
    (tmp_path / "file").write_text("a file, not a folder")
    r = cli(*[a.format(tmp=tmp_path) for a in args])
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and says.format(tmp=tmp_path) in r.stderr, r.stderr


def test_divergence_is_detected():
    rec = {"base_pos_m": [np.zeros(3)], "base_lin_vel_m_s": [np.zeros(3)], "base_ang_vel_rad_s": [np.zeros(3)],
           "_qd": [np.zeros((4, 3))], "q_meas_rad": [np.zeros((4, 3))], "com_m": [np.zeros(3)]}
    assert _diverged(rec) == ""
    rec["base_lin_vel_m_s"] = [np.array([0.0, np.nan, 0.0])]
    assert "non-finite" in _diverged(rec)
    rec["base_lin_vel_m_s"] = [np.array([0.0, 100.0, 0.0])]
    assert "speed" in _diverged(rec)
    assert issubclass(EpisodeDiverged, RuntimeError)


def test_physics_steps_per_tick_add_up():
    for hz in (240.0, 500.0, 1000.0, 333.0):
        n = [steps_in_tick(k, hz) for k in range(500)]
        assert sum(n) == round(500 * hz / CONTROL_HZ) and max(n) - min(n) <= 1


@pytest.mark.slow
def test_cli_run_prints_summary_and_writes_log_and_gif(cli, tmp_path):
    r = cli("run", "--gait", "turn", "--amount", "30", "--log", tmp_path / "e.npz", "--record", tmp_path / "e.gif")
    assert r.returncode == 0, r.stderr
    assert "yaw: commanded 30.0 deg, achieved" in r.stdout
    assert "falls: no" in r.stdout
    log = EpisodeLog.load(tmp_path / "e.npz")
    assert log.meta["commanded"] == 30.0
    from PIL import Image
    with Image.open(tmp_path / "e.gif") as im:
        assert im.n_frames > 10 and im.size == (320, 240)
    r = cli("run", "--gait", "straight", "--friction", "0")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
