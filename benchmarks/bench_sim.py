"""Testbed overhead in both engines, and the engines against each other, on the same episode.

PyBullet: (a) raw: the same URDF and floor (built by quadsim.sim.pybullet_engine.Sim), driven directly
with pybullet: each physics step, the same joint read and torque call with the bare servo law inline
(replaying the testbed's commanded servo angles), then the step. (b) the testbed: run_episode
(controller, IK, servo model, state queries, contacts, CoM, logging) over the same simulated time.
MuJoCo: (a) raw: the same model (built by quadsim.sim.mujoco_engine.MujocoSim) stepped by the
adapter's compiled loop alone (the law and mj_step at each physics step, no contact probe, no
tick-end reads), replaying the same servo targets; (b) the testbed: run_episode with engine="mujoco".
Prints physics steps/s for each, the ratios of wall times b/a per engine (goal <= 1.25 for PyBullet)
and PyBullet's testbed wall over MuJoCo's (goal >= 2). Best of several repeats, interleaved.
Last lines: ``testbed_over_raw: R``, ``mujoco_testbed_over_raw: R``, ``pybullet_over_mujoco: R``.

    .venv/bin/python benchmarks/bench_sim.py
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pybullet as pb  # the raw baseline talks to pybullet itself, on purpose

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from quadsim.model import kinematics  # noqa: E402
from quadsim.sim.episode import run_episode, steps_in_tick  # noqa: E402
from quadsim.model.robot import default_robot  # noqa: E402
from quadsim.model.servo import proportional_band_rad  # noqa: E402
from quadsim.sim.mujoco_engine import MujocoSim  # noqa: E402
from quadsim.sim.pybullet_engine import DEFAULT_PHYSICS_HZ, Sim  # noqa: E402

REPEATS = 5


def raw(targets: np.ndarray, hz: float, stand_q: np.ndarray) -> float:
    """Wall seconds to step the same world with plain pybullet calls, replaying (N, 4, 3) servo targets.

    The testbed's servo model reads the joints and sets twelve torques at every physics step; this
    loop makes the same pybullet calls with the bare servo law inline (no controller, IK, deadband,
    state queries or logging), so the robot moves alike and the contact load is the same.
    """
    robot = default_robot()
    sim = Sim(robot, physics_hz=hz)
    try:
        feet = kinematics.feet_from_servos(robot, stand_q)
        sim.reset_state([0, 0, (-feet[:, 1].mean() + robot.foot_radius_mm) / 1000.0], 0.0, stand_q)
        c, b, joints = sim.cid, sim.body, sim.joint_indices
        sv = sim.servo
        f, td = sv.stall_torque_nm, sv.derivative_time_s
        hdb, ib, iw = 0.5 * sv.deadband_rad, 1.0 / proportional_band_rad(sv), 1.0 / sv.no_load_speed_rad_s
        plan = [(t.reshape(-1).tolist(), steps_in_tick(k, hz)) for k, t in enumerate(targets)]
        t0 = time.perf_counter()
        for tgt, n in plan:
            for _ in range(n):
                tau = []
                for (q, w, _f, _m), t in zip(pb.getJointStates(b, joints, physicsClientId=c), tgt):
                    e = t - q - td * w
                    d = (abs(e) - hdb) * ib
                    d = 0.0 if d <= 0.0 else (1.0 if d >= 1.0 else d)
                    tau.append(f * ((d if e >= 0.0 else -d) - w * iw))
                pb.setJointMotorControlArray(b, joints, pb.TORQUE_CONTROL, forces=tau, physicsClientId=c)
                pb.stepSimulation(physicsClientId=c)
        return time.perf_counter() - t0
    finally:
        sim.close()


def raw_mujoco(targets: np.ndarray, hz: float, stand_q: np.ndarray) -> float:
    """Wall seconds to step the same MuJoCo world with the adapter's compiled loop alone, replaying
    (N, 4, 3) servo targets at full stall torque: the law and mj_step at each physics step, nothing else."""
    robot = default_robot()
    sim = MujocoSim(robot, physics_hz=hz, contact_sampling="instant")
    try:
        feet = kinematics.feet_from_servos(robot, stand_q)
        sim.reset_state([0, 0, (-feet[:, 1].mean() + robot.foot_radius_mm) / 1000.0], 0.0, stand_q)
        lib, s, m, d = sim._lib, sim._s, sim._maddr, sim._daddr  # the loop itself, on purpose
        force = np.full((4, 3), sim.servo.stall_torque_nm)
        plan = [(t, steps_in_tick(k, hz)) for k, t in enumerate(targets)]
        t0 = time.perf_counter()
        for tgt, n in plan:
            sim.command_servos(tgt, force)
            lib.qs_advance(m, d, s, n)
        return time.perf_counter() - t0
    finally:
        sim.close()


def _testbed(hz: float, engine: str) -> float:
    t0 = time.perf_counter()
    run_episode(gait="turn", amount=90.0, physics_hz=hz, engine=engine)
    return time.perf_counter() - t0


def main() -> int:
    hz = DEFAULT_PHYSICS_HZ
    log = run_episode(gait="turn", amount=90.0, physics_hz=hz)
    mj_log = run_episode(gait="turn", amount=90.0, physics_hz=hz, engine="mujoco")
    steps = sum(steps_in_tick(k, hz) for k in range(len(log.t_s)))
    best = dict.fromkeys(("raw", "testbed", "mj_raw", "mj_testbed"), float("inf"))
    # Interleaved, best of each: other load on the machine hits all alike.
    for _ in range(REPEATS):
        best["raw"] = min(best["raw"], raw(log.q_cmd_rad, hz, log.q_cmd_rad[0]))
        best["testbed"] = min(best["testbed"], _testbed(hz, "pybullet"))
        best["mj_raw"] = min(best["mj_raw"], raw_mujoco(mj_log.q_cmd_rad, hz, mj_log.q_cmd_rad[0]))
        best["mj_testbed"] = min(best["mj_testbed"], _testbed(hz, "mujoco"))
    sim_s = float(log.t_s[-1])
    print(f"default turn, {sim_s:.2f} s simulated at {hz:g} Hz ({steps} physics steps, {len(log.t_s)} control ticks)")
    for label, key in (("(a) raw pybullet:  ", "raw"), ("(b) pybullet testbed:", "testbed"),
                       ("(a) raw mujoco:    ", "mj_raw"), ("(b) mujoco testbed:", "mj_testbed")):
        print(f"{label:22s} {steps / best[key]:9.0f} steps/s  ({best[key]:.3f} s wall"
              + (", incl. setup)" if "testbed" in key else ")"))
    print(f"real-time factor of the testbed: pybullet {sim_s / best['testbed']:.1f}x, mujoco {sim_s / best['mj_testbed']:.1f}x")
    print(f"testbed_over_raw: {best['testbed'] / best['raw']:.3f}")
    print(f"mujoco_testbed_over_raw: {best['mj_testbed'] / best['mj_raw']:.3f}")
    print(f"pybullet_over_mujoco: {best['testbed'] / best['mj_testbed']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
