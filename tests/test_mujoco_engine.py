"""The second engine in real MuJoCo: the same robot, floor, servo law and named quantities as the
PyBullet adapter's, the engine interface of both, and how an engine is chosen or refused."""
import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadsim.common.errors import InputError
from quadsim.model.robot import default_robot
from quadsim.model.servo import ServoParams, proportional_band_rad, servo_torque_nm
from quadsim.sim import mujoco_engine
from quadsim.sim.engine import (ENGINES, MUJOCO_EXTRA_HINT, Engine, FloorSpec, check_engine, heightfield_heights,
                                make_sim)
from tests.conftest import ROOT, run_cli

ROBOT = default_robot()


@pytest.fixture(scope="module")
def pair():
    sims = {e: make_sim(e, ROBOT) for e in ENGINES}
    yield sims
    for s in sims.values():
        s.close()


def test_both_adapters_are_engines_with_the_same_links(pair):
    a, b = pair["pybullet"], pair["mujoco"]
    for name, s in pair.items():
        assert isinstance(s, Engine) and s.engine == name
    assert list(a.link_names.values()) == list(b.link_names.values())
    assert a.other_link_names == b.other_link_names
    assert a.self_pair_names == b.self_pair_names
    assert len(b.self_pair_names) == 17 * 16 // 2 - 16  # every pair but a link and its parent


@pytest.mark.parametrize("mass_scale", [1.0, 1.3])
def test_masses_are_pybullets_link_by_link(mass_scale):
    sims = [make_sim(e, ROBOT, mass_scale=mass_scale) for e in ENGINES]
    try:
        a, b = ({n: m for n, m in zip(s.link_names.values(), s.link_masses_kg)} for s in sims)
        assert a == pytest.approx(b, rel=1e-12)
        assert sims[1].total_mass_kg == pytest.approx(mass_scale * ROBOT.total_mass_kg, rel=1e-12)
        assert b["base_link"] == pytest.approx(mass_scale * ROBOT.link_masses_g["base_link"] / 1000.0)
        # Inertia scales with the mass (the URDF's, principal axes in MuJoCo).
        m = sims[1].model
        base = sims[1].base_id
        unscaled = make_sim("mujoco", ROBOT)
        try:
            np.testing.assert_allclose(m.body_inertia[base], mass_scale * unscaled.model.body_inertia[base], rtol=1e-12)
        finally:
            unscaled.close()
    finally:
        for s in sims:
            s.close()


def test_the_servos_reflected_inertia_is_joint_armature(pair):
    m = pair["mujoco"].model
    hinge = m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE
    np.testing.assert_array_equal(m.dof_armature[m.jnt_dofadr[hinge]], ROBOT.servo.armature_kgm2)
    assert int(hinge.sum()) == 12


def test_floor_friction_is_the_robot_files_on_an_elliptic_cone(pair):
    m = pair["mujoco"].model
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    f = ROBOT
    np.testing.assert_allclose(m.pair_friction, [[f.floor_friction, f.floor_friction, f.floor_spinning_friction,
                                                  f.floor_rolling_friction, f.floor_rolling_friction]] * 4)


@settings(max_examples=300)
@given(target=st.floats(-2.0, 2.0), q=st.floats(-2.0, 2.0), w=st.floats(-12.0, 12.0), tau=st.floats(0.0, 0.5),
       deadband=st.sampled_from([0.0, math.radians(1.0), math.radians(3.0)]))
def test_the_c_law_is_servo_torque_nm(target, q, w, tau, deadband):
    lib, ffi = mujoco_engine.tick_library()
    p = ServoParams(**{**ServoParams.from_robot(ROBOT).__dict__, "deadband_rad": deadband})
    s = ffi.new("qs_tick_t *")
    s.td, s.hdb, s.ib, s.iw = p.derivative_time_s, 0.5 * p.deadband_rad, 1.0 / proportional_band_rad(p), 1.0 / p.no_load_speed_rad_s
    got = lib.qs_servo_torque(s, target, q, w, tau)
    want = float(servo_torque_nm(target, q, w, tau, proportional_band_rad(p), p.no_load_speed_rad_s,
                                 p.derivative_time_s, p.deadband_rad))
    assert got == pytest.approx(want, rel=1e-12, abs=1e-15)


def test_the_heightfield_is_pybullets_heights_laid_the_same_way():
    floor = FloorSpec(0.4, 0.001, 0.0001, bump_height_mm=8.0, bump_seed=3)
    sim = make_sim("mujoco", ROBOT, floor=floor)
    try:
        h = heightfield_heights(8.0, 3, 201)
        assert sim.floor_z_max_m == pytest.approx(h.max())
        for i, j in [(100, 100), (130, 70), (20, 180), (199, 1)]:
            x, y = -1.0 + 0.01 * j, -1.0 + 0.01 * i  # row i is y, column j is x
            geom = np.zeros(1, dtype=np.int32)
            dist = mujoco.mj_ray(sim.model, sim.data, np.array([x, y, 0.1]), np.array([0.0, 0.0, -1.0]), None, 1,
                                 sim.base_id, geom)
            assert 0.1 - dist == pytest.approx(h[i, j], abs=1e-6)  # MuJoCo keeps heights in float32
    finally:
        sim.close()


def test_legs_pressed_together_report_their_self_contact():
    """Base held in the air, the right legs swung towards each other until their femurs meet."""
    sim = make_sim("mujoco", ROBOT, fixed_base=True, base_pos_m=(0.0, 0.0, 0.3))
    try:
        q = np.zeros((4, 3))
        q[0, 0], q[1, 0] = 1.2, -1.2  # the RF and RB coxae swung towards each other
        sim.reset_state([0.0, 0.0, 0.3], 0.0, np.zeros((4, 3)))
        sim.command_servos(q, np.full((4, 3), ROBOT.servo.stall_torque_nm))
        sim.step(300)
        touching = {(a, b) for a, b, d in sim.self_contacts()}
        assert ("rf_foot", "rb_foot") in touching, touching  # the feet meet first
        assert all(a.startswith("rf_") and b.startswith("rb_") for a, b in touching), touching
        assert all(d >= 0.0 for _, _, d in sim.self_contacts())
        clearance = dict(zip(sim.self_pair_names, sim.self_clearance_mm()))
        assert min(clearance[p] for p in touching) <= 0.0
    finally:
        sim.close()
    # Without self-collision the same legs pass through each other and report nothing.
    sim = make_sim("mujoco", ROBOT, fixed_base=True, base_pos_m=(0.0, 0.0, 0.3), self_collision=False)
    try:
        sim.reset_state([0.0, 0.0, 0.3], 0.0, np.zeros((4, 3)))
        sim.command_servos(q, np.full((4, 3), ROBOT.servo.stall_torque_nm))
        sim.step(300)
        assert sim.self_contacts() == []
    finally:
        sim.close()


def test_an_unknown_engine_is_refused_naming_the_known_ones():
    with pytest.raises(InputError, match="unknown engine 'ode'; known: pybullet, mujoco"):
        check_engine("ode")
    assert check_engine(None) == "pybullet"


def test_without_mujoco_the_engine_is_refused_naming_the_extra(monkeypatch):
    import quadsim.sim

    monkeypatch.setitem(sys.modules, "mujoco", None)  # what `import mujoco` meets without the extra
    monkeypatch.delitem(sys.modules, "quadsim.sim.mujoco_engine")  # so that the adapter is imported afresh
    monkeypatch.delattr(quadsim.sim, "mujoco_engine")
    with pytest.raises(InputError, match=r"mujoco is not installed; pip install 'quadsim\[mujoco\]'"):
        check_engine("mujoco")
    assert MUJOCO_EXTRA_HINT == "pip install 'quadsim[mujoco]'"


def test_cli_without_mujoco_says_so_in_one_line():
    code = ("import sys; sys.modules['mujoco'] = None\n"
            "from quadsim.cli.main import main\n"
            "sys.exit(main(['run', '--engine', 'mujoco', '--amount', '10']))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install 'quadsim[mujoco]'" in lines[0], r.stderr


def test_the_gui_is_refused_in_one_line():
    with pytest.raises(InputError, match="no viewer"):
        make_sim("mujoco", ROBOT, gui=True)


def test_same_inputs_same_mujoco_log_bit_for_bit():
    from quadsim.sim.episode import run_episode

    a, b = (run_episode(gait="turn", amount=15.0, engine="mujoco") for _ in range(2))
    assert a.meta == b.meta and a.meta["engine"] == "mujoco"
    for k, v in a.arrays.items():
        np.testing.assert_array_equal(v, b.arrays[k], err_msg=k)


def test_a_batch_task_names_its_engine_only_when_not_pybullet():
    from quadsim.gait.variants import Variant, resolve_params
    from quadsim.studies.batch import make_tasks

    v = [Variant("thesis", "", resolve_params("thesis"), {})]
    scn = [{"index": 0}]
    plain, pyb, mj = (make_tasks(v, scn, "turn", 10.0, 0, engine=e)[0] for e in (None, "pybullet", "mujoco"))
    assert "engine" not in plain and plain == pyb
    assert mj["engine"] == "mujoco" and mj["hash"] != plain["hash"]
    # The task runs in its engine, and its rerun command names it.
    from quadsim.studies.batch import report_command, run_task

    ran = {k: run_task(t) for k, t in (("pybullet", plain), ("mujoco", mj))}
    assert ran["mujoco"]["status"] == ran["pybullet"]["status"] == "ok"
    assert ran["mujoco"]["summary"] != ran["pybullet"]["summary"]  # another engine, other figures
    assert report_command("turn", 10.0, 0, "--variant thesis", engine="mujoco").endswith("--engine mujoco --out DIR")
    assert "--engine" not in report_command("turn", 10.0, 0, "--variant thesis", engine="pybullet")


@pytest.mark.slow
def test_cli_run_in_mujoco_names_the_engine_and_records_a_gif(tmp_path):
    gif = tmp_path / "turn.gif"
    r = run_cli("run", "--engine", "mujoco", "--amount", "10", "--record", gif)
    assert r.returncode == 0, r.stderr
    assert "mujoco at 1000 Hz" in r.stdout
    from PIL import Image

    with Image.open(gif) as im:
        assert im.size == (320, 240) and im.n_frames > 10


def test_without_a_c_compiler_the_engine_says_so_in_one_line(tmp_path, monkeypatch):
    monkeypatch.setattr(mujoco_engine, "BUILD_DIR", tmp_path)  # nothing built there yet
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(InputError, match="a C compiler, and there is none"):
        mujoco_engine.build_tick_library()


def test_on_a_bumpy_floor_the_feet_stand_on_the_heightfield():
    from quadsim.sim.episode import run_episode

    log = run_episode(gait="turn", amount=20.0, engine="mujoco", scenario={"floor_bump_height_mm": 3.0, "floor_seed": 5})
    k0 = log.meta["command_tick"] - 1
    assert log.foot_contact[k0].all()
    # The gap is the engine's own to the floor under the foot: touching, a few micrometres in.
    assert np.all(np.abs(log.foot_floor_gap_m[k0]) < 5e-5), log.foot_floor_gap_m[k0]
    assert log.foot_pos_m[k0, :, 2].max() > 4.2e-3  # some foot stands on a bump, above a flat floor's 4 mm
