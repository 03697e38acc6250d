"""Testbed overhead: the full episode against raw pybullet stepping of the same world.

(a) raw: the same URDF and floor (built by quadsim.sim.pybullet_engine.Sim), driven directly with pybullet: each 50 Hz
    physics step, the same joint read and torque call with the bare servo law inline (replaying the
    testbed's commanded servo angles), then the step. (b) the testbed: run_episode (controller, IK, servo model, state queries,
    contacts, CoM, logging) over the same simulated time. Prints physics steps/s for both and the
    ratio of wall times b/a (goal <= 1.25). Best of several repeats. Last line ``testbed_over_raw: R``.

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


def main() -> int:
    hz = DEFAULT_PHYSICS_HZ
    log = run_episode(gait="turn", amount=90.0, physics_hz=hz)
    steps = sum(steps_in_tick(k, hz) for k in range(len(log.t_s)))
    best_a = best_b = float("inf")
    # Interleaved, best of each: other load on the machine hits both alike.
    for _ in range(REPEATS):
        best_a = min(best_a, raw(log.q_cmd_rad, hz, log.q_cmd_rad[0]))
        t0 = time.perf_counter()
        run_episode(gait="turn", amount=90.0, physics_hz=hz)
        best_b = min(best_b, time.perf_counter() - t0)
    sim_s = float(log.t_s[-1])
    print(f"default turn, {sim_s:.2f} s simulated at {hz:g} Hz ({steps} physics steps, {len(log.t_s)} control ticks)")
    print(f"(a) raw pybullet:   {steps / best_a:9.0f} steps/s  ({best_a:.3f} s wall)")
    print(f"(b) full testbed:   {steps / best_b:9.0f} steps/s  ({best_b:.3f} s wall, incl. setup)")
    print(f"real-time factor of the testbed: {sim_s / best_b:.1f}x")
    print(f"testbed_over_raw: {best_b / best_a:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
