"""The adapters in both real engines: the robot stands at the height kinematics predicts."""
from pathlib import Path

import numpy as np
import pytest

from quadsim.model import kinematics, sag
from quadsim.sim.episode import steps_in_tick
from quadsim.gait.walk import home_stance
from quadsim.model.robot import default_robot
from quadsim.model.servo import ServoBank
from quadsim.sim.engine import ENGINES, make_sim
from quadsim.sim.pybullet_engine import DEFAULT_PHYSICS_HZ, NO_FLOOR_GAP_M, FloorSpec, heightfield_heights
from quadsim.gait.variants import load_variants, resolve_params

ROOT = Path(__file__).resolve().parent.parent


def _stand(q, seconds=1.0, hz=DEFAULT_PHYSICS_HZ, engine="pybullet", **kw):
    """Spawn at the rigid kinematic height with the servos holding q (4, 3); state after ``seconds``.

    The predicted height is forward kinematics of the joints the servos settle at under the weight
    (quadsim.model.sag: holding torque / stiffness + half the deadband): an SG-90 yields a few degrees.
    """
    robot = default_robot()
    feet = kinematics.feet_from_servos(robot, q)
    rigid_mm = -feet[:, 1].mean() + robot.foot_radius_mm
    sagged = kinematics.feet_from_servos(robot, q - sag.expected_sag_rad(robot, q, feet, np.ones(4, dtype=bool)))
    predicted_mm = -sagged[:, 1].mean() + robot.foot_radius_mm
    sim = make_sim(engine, robot, physics_hz=hz, **kw)
    try:
        sim.reset_state([0.0, 0.0, rigid_mm / 1000.0], 0.0, q)
        bank = ServoBank.from_robot(robot, sim.servo)
        for tick in range(int(seconds * 50)):
            target, force = bank.update(q, sim.joint_state()[0])
            sim.command_servos(target, force)
            sim.step(steps_in_tick(tick, hz))
        pos, quat, lin, ang = sim.base_state()
        com, feet_w, _, _ = sim.link_states()
        fc, other = sim.contacts(feet_w)
        return dict(predicted_mm=predicted_mm, rigid_mm=rigid_mm, z_mm=pos[2] * 1000.0, pos=pos, lin=lin, fc=fc, other=other,
                    com=com, feet=feet_w, mass=sim.total_mass_kg, names=sim.other_link_names)
    finally:
        sim.close()


def _check_standing(s):
    assert s["fc"].contact.all(), s["fc"].contact
    assert not s["other"].any(), [n for n, c in zip(s["names"], s["other"]) if c]
    assert abs(s["z_mm"] - s["predicted_mm"]) < 3.0, (s["z_mm"], s["predicted_mm"])
    # Quasi-static: the floor carries the weight, the body is at rest.
    assert s["fc"].normal_force_n.sum() == pytest.approx(s["mass"] * 9.81, rel=0.02)
    assert np.linalg.norm(s["lin"]) < 1e-3


@pytest.mark.parametrize("engine", ENGINES)
def test_stands_with_servos_centred(engine):
    s = _stand(np.zeros((4, 3)), engine=engine)
    _check_standing(s)
    # The servos yield, so the body sits below the rigid prediction, by a few millimetres only.
    assert 0.5 < s["rigid_mm"] - s["z_mm"] < 8.0
    # Feet stand on their sphere bottoms: centres one radius above the floor.
    np.testing.assert_allclose(s["feet"][:, 2] * 1000.0, default_robot().foot_radius_mm, atol=0.3)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("variant", sorted(load_variants()))
def test_stands_in_the_home_stance(variant, engine):
    robot = default_robot()
    q = kinematics.servos_from_feet(robot, home_stance(resolve_params(variant)))
    s = _stand(q, engine=engine)
    _check_standing(s)
    # Symmetric robot, symmetric stance: the CoM is over the body centre.
    assert np.hypot(*(s["com"][:2] - s["pos"][:2])) * 1000.0 < 1.0


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("hz", [1000.0, 2000.0])
def test_stand_height_at_other_rates(hz, engine):
    _check_standing(_stand(np.zeros((4, 3)), seconds=0.6, hz=hz, engine=engine))


@pytest.mark.parametrize("engine", ENGINES)
def test_contacts_report_floor_friction_forces_and_points(engine):
    s = _stand(np.zeros((4, 3)), engine=engine)
    fc = s["fc"]
    # Contact points lie on the floor under the feet; friction stays inside the Coulomb cone.
    np.testing.assert_allclose(fc.point_m[:, 2], 0.0, atol=2e-4)
    np.testing.assert_allclose(fc.point_m[:, :2], s["feet"][:, :2], atol=5e-4)
    lateral = np.linalg.norm(fc.friction_n[:, :2], axis=1)
    assert np.all(lateral <= default_robot().floor_friction * fc.normal_force_n + 1e-6)


@pytest.mark.parametrize("engine", ENGINES)
def test_mass_scale_and_com_offset(engine):
    robot = default_robot()
    s = _stand(np.zeros((4, 3)), seconds=0.3, mass_scale=1.5, com_offset_mm=(0.0, 0.0, 10.0), engine=engine)
    assert s["mass"] == pytest.approx(1.5 * robot.total_mass_kg)
    base_share = 1.5 * robot.link_masses_g["base_link"] / 1000.0 / s["mass"]
    # Thesis Z forward = world x: the CoM moves forward by the base's share of 10 mm.
    assert (s["com"][0] - s["pos"][0]) * 1000.0 == pytest.approx(10.0 * base_share, abs=0.5)


@pytest.mark.parametrize("engine", ENGINES)
def test_two_sims_coexist_in_one_process(engine):
    robot = default_robot()
    a, b = make_sim(engine, robot), make_sim(engine, robot)
    try:
        if engine == "pybullet":
            assert a.cid != b.cid
        a.reset_state([0, 0, 0.3], 0.0, np.zeros((4, 3)))
        b.reset_state([1.0, 0, 0.3], 0.0, np.zeros((4, 3)))
        a.step(10)
        assert b.base_state()[0][2] == pytest.approx(0.3)  # b did not move when a stepped
        assert a.base_state()[0][2] < 0.3
    finally:
        a.close()
        b.close()


def test_heightfield_floor_is_bumpy_and_seeded():
    h1, h2, h3 = (heightfield_heights(8.0, seed, 50) for seed in (1, 1, 2))
    np.testing.assert_array_equal(h1, h2)
    assert not np.array_equal(h1, h3)
    assert h1.min() == 0.0 and h1.max() == pytest.approx(0.008)
    for engine in ENGINES:
        sim = make_sim(engine, default_robot(), floor=FloorSpec(0.4, 0.001, 0.0001, bump_height_mm=8.0, bump_seed=1))
        try:
            assert sim.floor_z_max_m == pytest.approx(0.008)
        finally:
            sim.close()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("gap_mm, touching", [(-0.02, True), (0.01, False), (0.05, False), (0.1, False), (1.0, False)])
def test_a_foot_just_above_the_floor_is_not_in_contact(gap_mm, touching, engine):
    # pybullet reports contact points up to a fraction of a mm above the floor, with no force (MuJoCo's
    # feet do so by construction); the adapter must not read those as contact (a lifting foot's
    # motion would count as slip).
    robot = default_robot()
    q = np.zeros((4, 3))
    z_mm = -kinematics.feet_from_servos(robot, q)[:, 1].mean() + robot.foot_radius_mm + gap_mm
    sim = make_sim(engine, robot, fixed_base=True, base_pos_m=(0.0, 0.0, z_mm / 1000.0))
    try:
        sim.reset_state([0.0, 0.0, z_mm / 1000.0], 0.0, q)
        sim.step(1)
        fc, other = sim.contacts()
    finally:
        sim.close()
    assert fc.contact.tolist() == [touching] * 4
    assert (fc.normal_force_n > 0).tolist() == [touching] * 4
    assert not other.any()
    # The gap pybullet reports is kept for the support polygon (a hover within the contact gap supports).
    if gap_mm < 0.5:
        np.testing.assert_allclose(fc.floor_gap_m * 1000.0, gap_mm, atol=0.005)
    else:
        assert (fc.floor_gap_m == NO_FLOOR_GAP_M).all()


def test_a_closed_sims_client_builds_the_next_world_bit_for_bit(monkeypatch):
    from quadsim.sim import pybullet_engine as pe
    from quadsim.sim.episode import run_episode
    from quadsim.sim.log import ARRAY_FIELDS

    monkeypatch.setattr(pe, "_idle_clients", [])
    scn = {"floor_bump_height_mm": 3.0, "mass_scale": 1.1, "backlash_deg": 1.0}
    monkeypatch.setattr(pe, "MAX_IDLE_CLIENTS", 0)
    fresh = run_episode(gait="turn", amount=20.0, scenario=scn)  # a new client, disconnected after
    assert pe._idle_clients == []
    monkeypatch.setattr(pe, "MAX_IDLE_CLIENTS", 2)
    run_episode(gait="straight", amount=0.3, physics_hz=2000.0)  # another world leaves its client idle
    (cid,) = pe._idle_clients
    sim = pe.Sim(default_robot())
    assert sim.cid == cid and pe._idle_clients == []
    sim.close()
    reused = run_episode(gait="turn", amount=20.0, scenario=scn)
    assert pe._idle_clients == [cid]
    for k in ARRAY_FIELDS:
        assert np.array_equal(fresh.arrays[k], reused.arrays[k]), k
