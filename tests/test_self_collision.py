"""Link-link contact: pybullet sees a leg that meets the body (and not one that stands), an episode
without any stays bit for bit what it was without self-collision, the report names the contact and
fails on it, and a log without self-collision data reads as before."""
import numpy as np
import pytest

from analysis.report import build_report, report_markdown
from analysis.testing import SyntheticEpisode
from analysis.thresholds import Thresholds
from quadsim.model.robot import default_robot
from quadsim.model.servo import ServoBank
from quadsim.sim.episode import run_episode
from quadsim.sim.log import ARRAY_FIELDS
from quadsim.sim.pybullet_engine import Sim
from quadsim.studies.batch import make_tasks, report_command
from quadsim.gait.variants import load_variants_file

from .conftest import ROOT
from .refusals import assert_refused

ROBOT = default_robot()


def _drive_rf_coxa(self_collision: bool, coxa_deg: float = -90.0, seconds: float = 1.0):
    """Body held in the air, every servo at 0 but RF's coxa commanded to ``coxa_deg``: its femur swings
    in over the front of the body. Returns (RF coxa angle deg reached, self_contacts, clearances)."""
    with Sim(ROBOT, fixed_base=True, base_pos_m=(0.0, 0.0, 0.3), self_collision=self_collision) as sim:
        q = np.zeros((4, 3))
        sim.reset_state([0.0, 0.0, 0.3], 0.0, q)
        bank = ServoBank.from_robot(ROBOT, sim.servo)
        target = q.copy()
        target[0, 0] = np.radians(coxa_deg)
        for _ in range(int(seconds * 50)):
            t, f = bank.update(target, sim.joint_state()[0])
            sim.command_servos(t, f)
            sim.step(20)
        reached = float(np.degrees(sim.joint_state()[0][0, 0]))
        return reached, sim.self_contacts(), dict(zip(sim.self_pair_names, sim.self_clearance_mm()))


def test_a_coxa_driven_into_the_body_stops_on_it():
    reached, contacts, clear = _drive_rf_coxa(True)
    assert [(a, b) for a, b, _ in contacts] == [("base_link", "rf_femur")]
    assert 0.0 <= contacts[0][2] < 0.5  # the solver holds it at the surface
    assert -85.0 < reached < -60.0
    assert clear[("base_link", "rf_femur")] < 0.1
    # Without self-collision the same command goes through the body.
    reached_off, contacts_off, clear_off = _drive_rf_coxa(False)
    assert contacts_off == [] and reached_off < -89.0
    assert clear_off[("base_link", "rf_femur")] < -3.0


def test_no_self_contact_in_the_stand():
    from quadsim.gait.walk import WalkScript
    from quadsim.sim.episode import home_stance, steps_in_tick
    from quadsim.gait.variants import resolve_params

    q, z_m = home_stance(ROBOT, WalkScript(resolve_params("thesis"), ROBOT).feet_mm)
    with Sim(ROBOT) as sim:
        sim.reset_state([0.0, 0.0, z_m], 0.0, q)
        bank = ServoBank.from_robot(ROBOT, sim.servo)
        for tick in range(25):
            t, f = bank.update(q, sim.joint_state()[0])
            sim.command_servos(t, f)
            sim.step(steps_in_tick(tick, sim.physics_hz))
            assert sim.self_contacts() == []
        clear = sim.self_clearance_mm()
        assert clear.min() > 1.0, sim.self_pair_names[int(np.argmin(clear))]
        # The leg links stay off the floor: only the feet touch it.
        floor = dict(zip(sim.other_link_names, sim.floor_clearance_mm()))
        assert min(floor.values()) > 5.0, floor


def test_every_pair_but_a_link_and_its_parent():
    with Sim(ROBOT, fixed_base=True) as sim:
        pairs = set(sim.self_pair_names)
    links = 1 + 4 * 4
    assert len(pairs) == links * (links - 1) // 2 - (links - 1)
    assert ("base_link", "rf_coxa") not in pairs and ("rf_coxa", "rf_femur") not in pairs
    assert ("base_link", "rf_femur") in pairs and ("rf_femur", "rb_femur") in pairs


@pytest.mark.slow
def test_an_episode_without_link_contact_is_bit_identical_with_self_collision():
    off = run_episode(variant="thesis", amount=45.0, self_collision=False)
    on = run_episode(variant="thesis", amount=45.0, self_collision=True)
    for k in ARRAY_FIELDS:
        assert np.array_equal(off.arrays[k], on.arrays[k]), k
    assert not on.self_contact.any() and on.self_contact.shape == (len(on.t_s), len(on.meta["self_contact_pairs"]))
    assert "self_collision" not in off.meta and "self_contact" not in off.arrays
    assert {k: v for k, v in on.meta.items() if k not in ("self_collision", "self_contact_pairs")} == off.meta


def _synthetic(contact_ticks=(), depth_mm=0.4):
    ep = SyntheticEpisode(gait="turn", amount=45.0, commanded=45.0)
    ep.stand(5)
    ep.body_step(6, yaw_by_deg=45.0)
    ep.stand(5)
    log = ep.build()
    if contact_ticks is None:
        return log
    pairs = [["base_link", "rf_femur"], ["rf_femur", "rb_femur"]]
    n = len(log.t_s)
    hit = np.zeros((n, 2), dtype=bool)
    depth = np.zeros((n, 2))
    for k in contact_ticks:
        hit[k, 0] = True
        depth[k, 0] = depth_mm * (1 + k - contact_ticks[0]) / len(contact_ticks)
    log.arrays["self_contact"], log.arrays["self_contact_depth_mm"] = hit, depth
    log.meta.update(self_collision=True, self_contact_pairs=pairs)
    return log


def test_report_names_the_contact_and_fails_on_it():
    log = _synthetic(contact_ticks=(7, 8, 9))
    rep = build_report(log)
    s = rep["summary"]
    assert s["self_collision_ticks"] == 3 and s["self_collision_max_depth_mm"] == 0.4
    assert s["self_collision_pairs"] == ["base_link/rf_femur"]
    assert s["verdict"] == "fail"
    assert any("allow_self_collision" in f for f in s["failures"])
    ev = [e for e in rep["events"] if e["kind"] == "self_contact"]
    assert len(ev) == 1 and ev[0]["tick"] == 7 and ev[0]["links"] == ["base_link", "rf_femur"]
    assert ev[0]["depth_mm"] == 0.4 and "up to 0.40 mm deep" in ev[0]["text"]
    md = report_markdown(rep)
    assert "| link-link contact | yes (3 ticks, max 0.40 mm) | none |" in md
    # Allowed, it is still reported but no longer fails the episode.
    allowed = build_report(log, Thresholds(allow_self_collision=True))["summary"]
    assert not any("allow_self_collision" in f for f in allowed["failures"])
    assert allowed["self_collision_ticks"] == 3


def test_no_contact_passes_that_criterion_and_old_logs_read_as_before():
    clean = build_report(_synthetic(contact_ticks=()))
    assert clean["summary"]["self_collision_ticks"] == 0 and clean["summary"]["self_collision_pairs"] == []
    assert not any("allow_self_collision" in f for f in clean["summary"]["failures"])
    assert "| link-link contact | no (0 ticks, max 0.00 mm) | none |" in report_markdown(clean)
    old = build_report(_synthetic(contact_ticks=None))
    assert not any(k.startswith("self_collision") for k in old["summary"])
    assert "allow_self_collision" not in old["thresholds"]
    assert "link-link" not in report_markdown(old)
    # The rest of the report is the same whether or not the log had (empty) self-collision data.
    strip = {k: v for k, v in clean["summary"].items() if not k.startswith("self_collision")}
    assert strip == old["summary"] and clean["events"] == old["events"]


def test_threshold_left_out_at_its_default():
    assert "allow_self_collision" not in Thresholds().as_dict()
    assert Thresholds(allow_self_collision=True).as_dict()["allow_self_collision"] is True


def test_tasks_name_self_collision_only_when_on():
    variants = load_variants_file(ROOT / "gaits" / "robustness.yaml")[:1]
    scn = [{"index": 0}]
    th = Thresholds().as_dict()
    off = make_tasks(variants, scn, "turn", 10.0, 0, thresholds=th, self_collision=False)[0]
    on = make_tasks(variants, scn, "turn", 10.0, 0, thresholds=th)[0]
    assert "self_collision" not in off and on["self_collision"] is True and on["hash"] != off["hash"]
    # A thresholds dict of before the threshold existed hashes the same as today's default one.
    th_old = {k: v for k, v in th.items() if k != "allow_self_collision"}
    assert make_tasks(variants, scn, "turn", 10.0, 0, thresholds={**th_old, "allow_self_collision": False},
                      self_collision=False)[0]["hash"] == off["hash"]
    assert "--self-collision off" in report_command("turn", 10.0, 0, "--variant V", self_collision=False)
    assert "--self-collision" not in report_command("turn", 10.0, 0, "--variant V", self_collision=True)


def test_refuses_a_self_collision_that_is_not_on_or_off(cli, tmp_path):
    r = cli("report", "turn", "--self-collision", "maybe", "--out", tmp_path / "rep")
    assert_refused(r, "--self-collision", "maybe")
    assert not any(tmp_path.iterdir())
