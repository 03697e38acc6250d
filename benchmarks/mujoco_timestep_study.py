"""MuJoCo solver study: the physics rate and the solver settings of the MuJoCo adapter.

Two parts, each with the figures of benchmarks/timestep_study.py (the thesis 90 deg turn, `interval`
contacts: achieved yaw, total foot slip, the report's total slip and worst stance phase, the p99.5
joint torque) plus the stand's foot penetration (um, before the command), the slip of a robot only
standing (the report's total slip of a 0 deg turn: soft friction lets feet creep) and a slide: the robot
standing in the home stance, launched at 0.8 m/s, decelerates at its friction; the figure is the
fitted deceleration over mu g, at mu 0.4 and 0.8 (1 is Coulomb's).

1. The rate: 500, 1000, 2000 and 4000 Hz with the adapter's solver settings; the rule picks the
   lowest rate whose yaw, foot slip and p99.5 torque are within 5 % of 4000 Hz's (as PyBullet's study).
2. The solver at that rate, one setting changed at a time from the adapter's: solver iterations,
   impratio (friction-to-normal impedance: how hard sticking is), the contact time constant
   (solref[0]: how soft contact is), noslip iterations.

Writes results/mujoco_timestep_study.md; ``--check`` writes nothing and exits 1 when that file is not
what the study gives now. Last line: ``lowest_mujoco_physics_hz_within_5pct: HZ``.

    .venv/bin/python benchmarks/mujoco_timestep_study.py [--check]
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.report import build_report  # noqa: E402
from quadsim.common.fileio import check_or_write  # noqa: E402
from quadsim.gait.variants import resolve_params  # noqa: E402
from quadsim.gait.walk import home_stance  # noqa: E402
from quadsim.model import kinematics  # noqa: E402
from quadsim.model.robot import default_robot  # noqa: E402
from quadsim.model.servo import ServoBank  # noqa: E402
from quadsim.sim import mujoco_engine as mj  # noqa: E402
from quadsim.sim.engine import FloorSpec, make_sim  # noqa: E402
from quadsim.sim.episode import EpisodeDiverged, run_episode, steps_in_tick, summarize_episode  # noqa: E402
# The same acceptance rule and slip measure as PyBullet's study, so the two studies read alike.
sys.path.insert(0, str(ROOT / "benchmarks"))
from timestep_study import TOLERANCE, foot_slip_mm, pick  # noqa: E402

STUDY_HZ = (500.0, 1000.0, 2000.0, 4000.0)
SLIDE_MU = (0.4, 0.8)
SLIDE_SPEED_M_S = 0.8
# One setting at a time, from the adapter's defaults.
VARIATIONS = (
    ("solver_iterations", (10, 30)),
    ("impratio", (1.0, 10.0)),
    ("solref", ((0.004, 1.0), (0.01, 1.0))),
    ("noslip_iterations", (10,)),
)
OUT = ROOT / "results" / "mujoco_timestep_study.md"


def slide_ratio(mu: float, engine: str = "mujoco", hz: float = 1000.0, **options) -> float:
    """The standing robot (home stance, servos holding) launched forward at SLIDE_SPEED_M_S on a floor of
    friction ``mu``: its CoM's deceleration, fitted over the slide (0.1 to 0.6 m/s), over mu g."""
    robot = default_robot()
    q = kinematics.servos_from_feet(robot, home_stance(resolve_params("thesis")))
    z = (-kinematics.feet_from_servos(robot, q)[:, 1].mean() + robot.foot_radius_mm) / 1000.0
    floor = FloorSpec(mu, robot.floor_spinning_friction, robot.floor_rolling_friction)
    sim = make_sim(engine, robot, physics_hz=hz, floor=floor, **options)
    try:
        sim.reset_state([0.0, 0.0, z], 0.0, q)
        bank = ServoBank.from_robot(robot, sim.servo)
        for tick in range(25):  # settle for 0.5 s
            target, force = bank.update(q, sim.joint_state()[0])
            sim.command_servos(target, force)
            sim.step(steps_in_tick(tick, hz))
        sim.reset_state(sim.base_state()[0], 0.0, q, base_lin_vel_m_s=(SLIDE_SPEED_M_S, 0.0, 0.0))
        every = max(1, int(round(hz / 500.0)))  # sample at 500 Hz
        t, x = [], []
        for k in range(150):
            sim.step(every)
            t.append((k + 1) * every / hz)
            x.append(sim.link_states()[0][0])
    finally:
        sim.close()
    t, x = np.array(t), np.array(x)
    v = np.gradient(x, t)
    window = (v > 0.1) & (v < 0.6) & (t < 0.3)
    decel = -2.0 * np.polyfit(t[window], x[window], 2)[0]
    return float(decel / (mu * 9.81))


def measure(hz: float, **options) -> dict:
    """The thesis 90 deg turn at ``hz`` with ``options`` (MujocoSim keywords), and the slides."""
    t0 = time.perf_counter()
    r = {"hz": hz, "options": options}
    try:
        log = run_episode(gait="turn", amount=90.0, variant="thesis", physics_hz=hz, engine="mujoco",
                          engine_options=options or None)
    except EpisodeDiverged as exc:
        print(f"{hz:6.0f} Hz {options}: diverged ({exc})", flush=True)
        return {**r, "diverged": str(exc)}
    wall = time.perf_counter() - t0
    k0 = log.meta["command_tick"]
    rep = build_report(log)["summary"]
    tau = np.abs(log.joint_torque_nm[k0:])
    radius_m = log.meta["foot_radius_mm"] / 1000.0
    r.update(yaw_deg=summarize_episode(log)["achieved"], slip_mm=foot_slip_mm(log),
             total_slip_mm=rep["total_slip_mm"], phase_slip_mm=rep["max_slip_mm_per_stance_phase"],
             p995_torque_nm=float(np.percentile(tau, 99.5)),
             penetration_um=float((radius_m - log.foot_pos_m[k0 - 1, :, 2].mean()) * 1e6), wall_s=wall)
    stand = run_episode(gait="turn", amount=0.0, physics_hz=hz, engine="mujoco", engine_options=options or None)
    r["standing_slip_mm"] = build_report(stand)["summary"]["total_slip_mm"]
    for mu in SLIDE_MU:
        r[f"slide_{mu:g}"] = slide_ratio(mu, hz=hz, **options)
    print(f"{hz:6.0f} Hz {options}: yaw {r['yaw_deg']:.2f} deg, slip {r['slip_mm']:.1f} mm, p99.5 torque "
          f"{r['p995_torque_nm']:.4f} N m, penetration {r['penetration_um']:.1f} um, standing slip "
          f"{r['standing_slip_mm']:.2f} mm, slide "
          + ", ".join(f"{r[f'slide_{mu:g}']:.3f}" for mu in SLIDE_MU) + f" ({wall:.1f} s wall)", flush=True)
    return r


def _setting(options: dict) -> str:
    if not options:
        return "the adapter's"
    (k, v), = options.items()
    return f"`{k}` {v}" if not isinstance(v, tuple) else f"`{k}` ({', '.join(f'{x:g}' for x in v)})"


def _row(first: str, r: dict) -> str:
    if "diverged" in r:
        return f"| {first} | diverged | | | | | | | " + "| " * len(SLIDE_MU) + "|"
    return (f"| {first} | {r['yaw_deg']:.2f} | {r['slip_mm']:.1f} | {r['total_slip_mm']:.1f} | {r['phase_slip_mm']:.2f} | "
            f"{r['p995_torque_nm']:.4f} | {r['penetration_um']:.1f} | {r['standing_slip_mm']:.2f} | "
            + " | ".join(f"{r[f'slide_{mu:g}']:.3f}" for mu in SLIDE_MU) + " |")


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if set(args) - {"--check"}:
        print(f"usage: mujoco_timestep_study.py [--check] (got {' '.join(args)})", file=sys.stderr)
        return 2
    rates = [measure(hz) for hz in STUDY_HZ]
    chosen = pick(rates)
    variations = [(k, v, measure(chosen, **{k: v})) for k, values in VARIATIONS for v in values]
    head = ("| {} | yaw (deg) | foot slip (mm) | report total slip (mm) | worst stance phase (mm) | p99.5 torque (N m) | "
            "penetration (um) | standing slip (mm) | " + " | ".join(f"slide mu {mu:g}" for mu in SLIDE_MU) + " |")
    rule = "|---|" + "---:|" * (7 + len(SLIDE_MU))
    lines = [
        "<!-- DO NOT EDIT: generated by benchmarks/mujoco_timestep_study.py. Regenerate with "
        "`.venv/bin/python benchmarks/mujoco_timestep_study.py`. -->",
        "# MuJoCo solver study",
        "",
        "The MuJoCo engine (`--engine mujoco`), default turn (variant `thesis`, 90 deg, default friction, `interval`",
        "contacts), control at 50 Hz: the figures of `results/timestep_study.md` (PyBullet's), plus the feet's",
        "penetration into the floor while standing before the command, the slip of a robot only standing (a 0 deg",
        "turn: MuJoCo's friction is soft, and a low impratio lets loaded feet creep), and a slide: the robot standing in the",
        f"home stance, launched forward at {SLIDE_SPEED_M_S:g} m/s, its CoM's deceleration over mu g (1: Coulomb).",
        f"The adapter's settings: {mj.SOLVER_ITERATIONS} iterations (tolerance {mj.SOLVER_TOLERANCE:g}), elliptic "
        f"cone, impratio {mj.IMPRATIO:g}, solref ({', '.join(f'{v:g}' for v in mj.SOLREF)}), solimp "
        f"({', '.join(f'{v:g}' for v in mj.SOLIMP)}), noslip iterations {mj.NOSLIP_ITERATIONS}, Euler integration.",
        "",
        "## The physics rate",
        "",
        f"A rate is acceptable when yaw, foot slip and the p99.5 torque are all within {TOLERANCE:.0%} of the finest",
        "rate's. MuJoCo stiffens no contact beyond a time constant of two steps, so at 500 Hz solref[0] is 4 ms.",
        "",
        head.format("physics Hz") + " within 5 % |",
        rule + ":---:|",
    ]
    lines += [_row(f"{r['hz']:.0f}", r) + f" {'yes' if r['within'] else 'no'} |" for r in rates]
    lines += ["", f"The rule picks **{chosen:.0f} Hz**; the adapter's default, "
              f"`quadsim.sim.mujoco_engine.DEFAULT_PHYSICS_HZ`, is {mj.DEFAULT_PHYSICS_HZ:.0f} Hz"
              f" ({'the same' if chosen == mj.DEFAULT_PHYSICS_HZ else 'not the same: see docs/physics.md'}).",
              "", f"## The solver at {chosen:.0f} Hz, one setting at a time", "",
              head.format("setting"), rule]
    base = next(r for r in rates if r["hz"] == chosen)
    lines += [_row("the adapter's", base)]
    lines += [_row(_setting({k: v}), r) for k, v, r in variations]
    lines.append("")
    text = "\n".join(lines)
    status = check_or_write(OUT, text, "--check" in args, str(OUT.relative_to(ROOT)),
                            ".venv/bin/python benchmarks/mujoco_timestep_study.py")
    print(f"lowest_mujoco_physics_hz_within_5pct: {chosen:.0f}")
    return status


if __name__ == "__main__":
    sys.exit(main())
