"""One simulated episode: spawn, settle, walk or turn, settle, and the :class:`EpisodeLog` of it.

Control runs at 50 Hz (dt = 0.02 s: the controller's update, inverse kinematics, one servo frame),
physics at ``physics_hz`` (default :data:`quadsim.sim.pybullet_engine.DEFAULT_PHYSICS_HZ`). The log samples at the
end of every control tick, from the spawn on: ``meta['command_tick']`` is the first tick after the
command was queued (the settling before it is part of the log, marked idle).

Same inputs -> the same log, bit for bit: a reset pybullet world per episode, fixed solver settings,
and a seeded numpy Generator for anything random.

``scenario`` (dict, all keys optional; the batch runner draws them):

    friction               floor lateral friction (the ``friction`` argument wins if both are given)
    mass_scale             every link's mass and inertia times this
    com_offset_mm          (3,) base_link CoM shift, thesis frame (X right, Y up, Z forward), mm
    assembly_error_rad     (4, 3) true assembly error per servo: joint = commanded + error
    offset_correction_rad  (4, 3) a calibration measured on that robot and added to the firmware's
                           servo offsets (foot leveling, quadsim.model.leveling): joint = commanded +
                           correction + error
    torque_scale           servo stall torque times this
    backlash_deg           servo backlash (overrides the robot file's)
    floor_bump_height_mm   > 0: a heightfield floor with smooth random bumps up to this height
    floor_seed             seed of the bumps (default: the episode seed)
    index                  which scenario of a draw this is (recorded in the log's meta, nothing else)
"""
from __future__ import annotations

import hashlib
import importlib
import math
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadsim.model import kinematics, sag
from quadsim.sim.log import ARRAY_FIELDS, SELF_CONTACT_FIELDS, EpisodeLog
from quadsim.common.errors import InputError
from quadsim.common.fileio import repo_relative, write_atomic
from quadsim.gait.walk import WalkScript, check_amount
from quadsim.model.robot import DEFAULT_ROBOT_FILE, default_robot, load_robot
from quadsim.model.servo import ServoBank, ServoParams
from quadsim.sim.engine import check_engine, make_sim
from quadsim.sim.pybullet_engine import (CONTACT_SAMPLING, DEFAULT_CONTACT_SAMPLING, DEFAULT_PHYSICS_HZ,
                                         DEFAULT_SELF_COLLISION, FloorSpec, Sim, quat_to_rpy)
from quadsim.gait.variants import resolve_params, variant_label

CONTROL_HZ = 50.0
CONTROL_DT_S = 1.0 / CONTROL_HZ
SETTLE_BEFORE_S = 0.8   # servos holding the home stance before the command
SETTLE_AFTER_S = 0.5    # after the controller is idle
MAX_EPISODE_S = 600.0
DEFAULT_AMOUNT = {"turn": 90.0, "straight": 1.0}  # degrees, decimetres
GIF_FPS = 10.0
GIF_SIZE = (320, 240)
# Divergence: a state beyond these is an exploded simulation, not a robot falling over.
MAX_LIN_VEL_M_S = 20.0
MAX_ANG_VEL_RAD_S = 300.0
MAX_JOINT_VEL_RAD_S = 300.0
MAX_BASE_DIST_M = 50.0

SCENARIO_KEYS = ("friction", "mass_scale", "com_offset_mm", "assembly_error_rad", "offset_correction_rad",
                 "torque_scale", "backlash_deg", "floor_bump_height_mm", "floor_seed", "index")


class EpisodeDiverged(RuntimeError):
    """The physics went non-finite or exploded. ``tick`` where it happened, ``log`` up to there."""

    def __init__(self, message: str, tick: int, log: EpisodeLog | None = None):
        super().__init__(message)
        self.tick = tick
        self.log = log


# ---- controllers: built by name; each has WalkScript's interface -------------------------------------
def _python_controller(params, robot):
    return WalkScript(params, robot)


def _firmware_controller(params, robot):
    # Provided by the firmware engineer: quadsim/firmware/binding.py, make_controller(params, robot).
    return importlib.import_module("quadsim.firmware.binding").make_controller(params, robot)


def _image_controller(params, robot):
    # The ARM image on the emulated STM32L476 (quadsim/firmware/image.py), built with these gait parameters.
    return importlib.import_module("quadsim.firmware.image").make_controller(params, robot)


def _image_pwm_controller(params, robot):
    # The same image, with the simulated servos commanded from its PWM compare values (1 us steps).
    return importlib.import_module("quadsim.firmware.image").make_controller(params, robot, command_from_pwm=True)


CONTROLLERS = {"python": _python_controller, "firmware": _firmware_controller, "image": _image_controller,
               "image_pwm": _image_pwm_controller}


def make_controller(name: str, params, robot):
    """A gait controller by name ("python": the WalkScript port, "firmware": the C port in the loop,
    "image": the ARM firmware image on the emulated board, "image_pwm": the same with the servos commanded
    from its PWM compare values)."""
    if name not in CONTROLLERS:
        raise InputError("run_episode", "controller", f"unknown controller {name!r}; known: {sorted(CONTROLLERS)}")
    return CONTROLLERS[name](params, robot)


# ---- scenario ------------------------------------------------------------------------------------
def _scenario_value(scn: dict, key: str, default, shape=None, positive=False):
    if key not in scn or scn[key] is None:
        return default
    try:
        v = np.asarray(scn[key], dtype=float)
    except (TypeError, ValueError):
        raise InputError("scenario", key, f"must be numeric, got {scn[key]!r}") from None
    if shape is not None:
        if v.size != int(np.prod(shape)):
            raise InputError("scenario", key, f"must have shape {shape}, got {v.shape}")
        v = v.reshape(shape)
    elif v.ndim != 0:
        raise InputError("scenario", key, f"must be a number, got {scn[key]!r}")
    if not np.all(np.isfinite(v)):
        raise InputError("scenario", key, "must be finite")
    if positive and np.any(v <= 0):
        raise InputError("scenario", key, f"must be > 0, got {scn[key]!r}")
    return v if shape is not None else float(v)


def _check_scenario(scenario: Any) -> dict:
    if scenario is None:
        return {}
    if not isinstance(scenario, dict):
        raise InputError("scenario", "(top level)", "must be a dict")
    unknown = sorted(set(scenario) - set(SCENARIO_KEYS))
    if unknown:
        raise InputError("scenario", unknown[0], f"unknown key; known: {list(SCENARIO_KEYS)}")
    return scenario


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    return x


# ---- the episode -----------------------------------------------------------------------------------
def steps_in_tick(tick: int, physics_hz: float) -> int:
    """Physics steps in control tick ``tick`` (rates that are not multiples of 50 Hz alternate)."""
    r = physics_hz / CONTROL_HZ
    return int(math.floor((tick + 1) * r + 0.5)) - int(math.floor(tick * r + 0.5))


@dataclass
class ControllerPlan:
    """What the controller does at every control tick of an episode (it is open loop: the WalkScript
    reads no sensors, so its whole output is known before the physics runs)."""

    feet_mm: np.ndarray         # (N, 4, 3) foot targets, thesis body frame
    moving: np.ndarray          # (N,) int
    step_index: np.ndarray      # (N,) int, -1 idle
    planned_stance: np.ndarray  # (N, 4) bool
    command_tick: int
    # (N, 4, 3) servo angles, rad, when the controller solves its own IK (the C firmware); else None.
    q_cmd_rad: np.ndarray | None = None
    unreachable_ticks: int = 0  # ticks where that IK failed (the controller held those legs)


def plan_controller(ctrl, gait: str, amount: float) -> ControllerPlan:
    """Run the controller alone: SETTLE_BEFORE_S holding the home stance, queue the command, update at
    50 Hz until idle, then SETTLE_AFTER_S more. Raises EpisodeDiverged if it never gets idle."""
    settle = int(round(SETTLE_BEFORE_S * CONTROL_HZ))
    after = int(round(SETTLE_AFTER_S * CONTROL_HZ))
    feet, moving, step, stance, joints = [], [], [], [], []
    own_ik = hasattr(ctrl, "joints_rad")  # firmware in the loop: its IK, not Python's, commands the servos
    tick, idle_since, ik_failed = 0, None, 0
    while True:
        if tick == settle:
            if gait == "turn":
                ctrl.add_turn(math.radians(amount))
            else:
                ctrl.add_walk_straight(amount)
        if tick >= settle:
            ctrl.update(CONTROL_DT_S)
            if own_ik and ctrl.last_tick_status != 0:
                ik_failed += 1
        idle = ctrl.idle
        if own_ik:
            joints.append(np.array(ctrl.joints_rad, dtype=float))
        feet.append(np.array(ctrl.feet_mm, dtype=float))
        moving.append(int(ctrl.moving))
        step.append(-1 if idle else int(ctrl.step_index))
        stance.append(np.array(ctrl.planned_stance, dtype=bool))
        tick += 1
        if tick > settle and idle:
            idle_since = tick if idle_since is None else idle_since
            if tick - idle_since >= after:
                break
        if tick >= MAX_EPISODE_S * CONTROL_HZ:
            raise EpisodeDiverged(f"controller not idle after {MAX_EPISODE_S:g} s", tick)
    return ControllerPlan(np.array(feet), np.array(moving), np.array(step), np.array(stance), settle,
                          np.array(joints) if own_ik else None, int(ik_failed))


def _plan_servos(robot, feet_mm: np.ndarray, q_home: np.ndarray) -> tuple[np.ndarray, int]:
    """Servo commands (N, 4, 3) for the planned feet: one vectorised IK call; if any target is
    unreachable, tick by tick, holding the last reachable command. Returns (q, unreachable ticks)."""
    try:
        return kinematics.servos_from_feet(robot, feet_mm), 0
    except kinematics.UnreachableError:
        pass
    q, last, bad = np.empty_like(feet_mm), q_home, 0
    for k, f in enumerate(feet_mm):
        try:
            last = kinematics.servos_from_feet(robot, f)
        except kinematics.UnreachableError:
            bad += 1
        q[k] = last
    return q, bad


@dataclass
class ControllerCommands:
    """Everything an episode commands, known before any physics (the controller is open loop)."""
    plan: ControllerPlan
    q_cmd_rad: np.ndarray   # (N, 4, 3) servo commands per control tick, rad
    unreachable_ticks: int
    q_home_rad: np.ndarray  # (4, 3) the home stance the robot spawns in, rad
    stand_z_m: float        # spawn height of the base, m


# The last few commands planned in this process: a batch worker's episodes of one variant (and the
# calibration turn before each) plan the same command again and again, and the plan is open loop.
_COMMANDS_CACHE: "OrderedDict[tuple, tuple]" = OrderedDict()
_COMMANDS_CACHE_SIZE = 8


def controller_commands(robot, params, gait: str, amount: float, controller: str = "python") -> ControllerCommands:
    """Plan one command with the named controller and turn it into servo commands, as run_episode does.
    A repeated command returns the same plan, its arrays read-only.

    Raises EpisodeDiverged if the controller never gets idle."""
    try:
        key = (id(robot), params, gait, float(amount), controller)
        hash(key)
    except TypeError:  # a parameter set that cannot be a key is planned every time
        return _plan_commands(robot, params, gait, amount, controller)
    hit = _COMMANDS_CACHE.get(key)
    if hit is not None and hit[0] is robot:
        _COMMANDS_CACHE.move_to_end(key)
        return hit[1]
    cmd = _plan_commands(robot, params, gait, amount, controller)
    for a in (cmd.q_cmd_rad, cmd.q_home_rad, *vars(cmd.plan).values()):
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    _COMMANDS_CACHE[key] = (robot, cmd)  # the robot is held, so its id is not reused while cached
    while len(_COMMANDS_CACHE) > _COMMANDS_CACHE_SIZE:
        _COMMANDS_CACHE.popitem(last=False)
    return cmd


def clear_plan_cache() -> None:
    """Forget the cached plans (a test that patches the planner in process calls this)."""
    _COMMANDS_CACHE.clear()


def _plan_commands(robot, params, gait: str, amount: float, controller: str) -> ControllerCommands:
    ctrl = make_controller(controller, params, robot)
    q_home, stand_z_m = home_stance(robot, ctrl.feet_mm)
    plan = plan_controller(ctrl, gait, amount)
    if plan.q_cmd_rad is None:
        q_plan, unreachable = _plan_servos(robot, plan.feet_mm, q_home)
        # Planned loads are known ahead, so each stance leg can be commanded past its sag.
        q_cmd = sag.compensate(robot, q_plan, plan.feet_mm, plan.planned_stance, params.sag_compensation)
        q_cmd = sag.deadband_compensate(robot, q_cmd, q_plan, params.deadband_compensation)
    else:
        q_cmd, unreachable = plan.q_cmd_rad, plan.unreachable_ticks
    return ControllerCommands(plan, q_cmd, int(unreachable), q_home, float(stand_z_m))


def commands_digest(robot_file, params, gait: str, amount: float, controller: str = "python") -> str:
    """A hex digest of everything the episode of this command will command and plan (servo commands,
    foot targets, stance, steps, home pose), so a batch notices when a code change alters a plan.
    Floats are digested to 1e-6 rad or mm (:data:`DIGEST_DECIMALS`), so the same plan digests the
    same on every processor. A plan that raises digests to its error, which the episode will then
    record as its failure."""
    h = hashlib.sha256()
    try:
        robot = default_robot() if robot_file is None else load_robot(robot_file)
        cmd = controller_commands(robot, params, gait, amount, controller)
    except Exception as exc:  # noqa: BLE001 - a batch records a failing episode, it does not stop
        h.update(f"{type(exc).__name__}: {exc}".encode())
        return h.hexdigest()[:16]
    p = cmd.plan
    for a in (cmd.q_cmd_rad, p.feet_mm, p.moving, p.step_index, p.planned_stance, cmd.q_home_rad):
        a = _digest_grid(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    h.update(repr((p.command_tick, cmd.unreachable_ticks, round(float(cmd.stand_z_m), 9))).encode())
    return h.hexdigest()[:16]


# Plans are digested on a grid of 1e-6 (rad, mm): numpy's BLAS picks its kernels by processor, and
# they differ in the last bit (1e-16), which must not make a committed episode look stale.
DIGEST_DECIMALS = 6


def _digest_grid(a) -> np.ndarray:
    """``a`` as digested: floats rounded to DIGEST_DECIMALS (and -0.0 made 0.0), other types as they are."""
    a = np.ascontiguousarray(a)
    return np.round(a, DIGEST_DECIMALS) + 0.0 if a.dtype.kind == "f" else a


def urdf_text_for(robot_file) -> str | None:
    """The URDF of a robot file other than the default one (None: the committed URDF serves)."""
    if robot_file is not None and Path(robot_file).resolve() != DEFAULT_ROBOT_FILE.resolve():
        from quadsim.model.urdfgen import render_urdf
        return render_urdf(robot_file)
    return None


def home_stance(robot, feet_mm) -> tuple[np.ndarray, float]:
    """Servo angles (4, 3) rad of the controller's idle feet ``feet_mm`` (4, 3), and the body origin's
    height (m) above the floor when standing on them."""
    q_home = kinematics.servos_from_feet(robot, feet_mm)
    feet_home = kinematics.feet_from_servos(robot, q_home)
    # Feet sphere bottoms on the floor: the body origin is one foot radius above the lowest tip point.
    stand_z_m = (-float(feet_home[:, 1].mean()) + robot.foot_radius_mm) / 1000.0
    return q_home, stand_z_m


def contact_rule(contact_sampling: str | None, source: str = "run_episode") -> str:
    """The contact rule an episode runs under: ``contact_sampling``, or the default for None; an unknown
    rule is an InputError naming ``source``."""
    rule = DEFAULT_CONTACT_SAMPLING if contact_sampling is None else contact_sampling
    if rule not in CONTACT_SAMPLING:
        raise InputError(source, "contact_sampling", f"must be one of {', '.join(CONTACT_SAMPLING)}, got {rule!r}")
    return rule


def self_collision_rule(self_collision, source: str = "run_episode") -> bool:
    """Whether an episode simulates link-link contact: ``self_collision``, or the default for None."""
    if self_collision is None:
        return DEFAULT_SELF_COLLISION
    if not isinstance(self_collision, (bool, np.bool_)):
        raise InputError(source, "self_collision", f"must be true or false, got {self_collision!r}")
    return bool(self_collision)


def run_episode(robot_file=None, gait="turn", amount=None, variant="thesis", params_file=None, friction=None,
                seed=0, physics_hz=None, controller="python", scenario=None, gui=False, record=None,
                params=None, contact_sampling=None, engine=None, engine_options=None, self_collision=None) -> EpisodeLog:
    """Simulate one command and return its :class:`EpisodeLog` (see :mod:`quadsim.sim.log`).

    ``gait``: "turn" (``amount`` degrees, positive = left, default 90) or "straight" (``amount``
    decimetres, default 1). ``friction``: floor lateral friction (default: the robot file's).
    ``record``: path of a GIF to write. ``params``: a :class:`~quadsim.gait.walk.GaitParams` to run instead of
    resolving ``variant`` over ``params_file`` (``variant`` then only names it). ``contact_sampling``:
    "instant" or "interval" (default: :data:`quadsim.sim.pybullet_engine.DEFAULT_CONTACT_SAMPLING`), see
    :meth:`quadsim.sim.pybullet_engine.Sim.contacts`. ``engine``: "pybullet" (None: the default) or "mujoco"
    (:mod:`quadsim.sim.engine`); ``engine_options``: more keywords for its adapter (solver settings, for
    the solver studies). ``self_collision``: links collide with each other (default
    :data:`quadsim.sim.pybullet_engine.DEFAULT_SELF_COLLISION`); the log then has the link-link contacts of every tick
    (``self_contact``, ``self_contact_depth_mm``, meta ``self_contact_pairs``). Raises
    :class:`EpisodeDiverged` if the physics explodes and :class:`InputError` on bad arguments.
    """
    if gait not in DEFAULT_AMOUNT:
        raise InputError("run_episode", "gait", f"must be 'turn' or 'straight', got {gait!r}")
    amount = check_amount(gait, DEFAULT_AMOUNT[gait] if amount is None else amount, "run_episode")
    robot = default_robot() if robot_file is None else load_robot(robot_file)
    if params is None:
        params = resolve_params(variant, params_file)
        label = variant_label(variant, params_file)
    else:
        label = variant
    scn = _check_scenario(scenario)
    physics_hz = float(DEFAULT_PHYSICS_HZ if physics_hz is None else physics_hz)
    if not (math.isfinite(physics_hz) and CONTROL_HZ <= physics_hz <= 20000.0):
        raise InputError("run_episode", "physics_hz", f"must be in [{CONTROL_HZ:g}, 20000], got {physics_hz}")
    contact_sampling = contact_rule(contact_sampling)
    engine = check_engine(engine, "run_episode")
    self_collision = self_collision_rule(self_collision)
    mu = friction if friction is not None else _scenario_value(scn, "friction", robot.floor_friction, positive=True)
    mu = float(mu)
    if not (math.isfinite(mu) and mu > 0):
        raise InputError("run_episode", "friction", f"must be > 0, got {mu}")
    rng = np.random.default_rng(int(seed))
    floor_seed = int(_scenario_value(scn, "floor_seed", float(rng.integers(0, 2**31 - 1))))
    floor = FloorSpec(mu, robot.floor_spinning_friction, robot.floor_rolling_friction,
                      bump_height_mm=_scenario_value(scn, "floor_bump_height_mm", 0.0), bump_seed=floor_seed)
    backlash = _scenario_value(scn, "backlash_deg", None)
    servo = ServoParams.from_robot(robot, torque_scale=_scenario_value(scn, "torque_scale", 1.0, positive=True),
                                   backlash_rad=None if backlash is None else math.radians(backlash))
    urdf_text = urdf_text_for(robot_file)

    cmd = controller_commands(robot, params, gait, amount, controller)
    plan, q_cmd, q_home, stand_z_m = cmd.plan, cmd.q_cmd_rad, cmd.q_home_rad, cmd.stand_z_m
    bank = ServoBank.from_robot(robot, servo, _scenario_value(scn, "assembly_error_rad", None, shape=(4, 3)),
                                _scenario_value(scn, "offset_correction_rad", None, shape=(4, 3)))

    sim = make_sim(engine, robot, urdf_text=urdf_text, physics_hz=physics_hz, floor=floor, gui=gui, servo=servo,
              mass_scale=_scenario_value(scn, "mass_scale", 1.0, positive=True),
              com_offset_mm=_scenario_value(scn, "com_offset_mm", np.zeros(3), shape=(3,)),
              contact_sampling=contact_sampling, self_collision=self_collision,
              **(engine_options or {}))
    meta = {
        "robot_file": repo_relative(robot_file or DEFAULT_ROBOT_FILE), "total_mass_kg": sim.total_mass_kg, "friction": mu,
        "engine": engine, "physics_hz": physics_hz, "contact_sampling": contact_sampling, "control_hz": CONTROL_HZ, "seed": int(seed), "gait": gait, "amount": amount,
        "variant": label, "params": params.to_dict(), "link_names": list(sim.other_link_names),
        "commanded": amount if gait == "turn" else amount * 100.0, "scenario": _jsonable(scenario) if scenario else None,
        "controller": controller, "settle_before_s": SETTLE_BEFORE_S, "settle_after_s": SETTLE_AFTER_S,
        "stand_height_mm": stand_z_m * 1000.0, "floor_seed": floor_seed, "foot_radius_mm": robot.foot_radius_mm,
    }
    if engine_options:
        meta["engine_options"] = _jsonable(dict(engine_options))
    if self_collision:
        # Only episodes that simulate link-link contact say so: a log without it reads as before.
        meta["self_collision"] = True
        meta["self_contact_pairs"] = [list(p) for p in sim.self_pair_names]
    rec = {k: [] for k in ARRAY_FIELDS}
    if self_collision:
        rec.update({k: [] for k in SELF_CONTACT_FIELDS})
    frames = []
    try:
        sim.reset_state([0.0, 0.0, stand_z_m + sim.floor_z_max_m], 0.0, bank.joint_from_command(q_home))
        meta["command_tick"] = plan.command_tick
        frame_every = max(1, int(round(CONTROL_HZ / GIF_FPS)))
        q_meas = sim.joint_state()[0]
        want = bank.joint_from_command(q_cmd)  # elementwise: tick by tick, the same bits
        for tick in range(len(plan.moving)):
            target, force = bank.hold(want[tick], q_meas)
            sim.command_servos(target, force)
            sim.step(steps_in_tick(tick, physics_hz))
            _sample(sim, rec, tick, q_cmd[tick], plan)
            q_meas = rec["q_meas_rad"][-1]
            bad = _diverged(rec)
            if bad:
                raise EpisodeDiverged(f"episode diverged at t = {(tick + 1) * CONTROL_DT_S:.2f} s: {bad}", tick,
                                      _finish(rec, meta))
            if record is not None and tick % frame_every == 0:
                frames.append(sim.render_rgb(*GIF_SIZE, target_m=rec["base_pos_m"][-1]))
        meta["unreachable_ticks"] = cmd.unreachable_ticks
    finally:
        sim.close()
    log = _finish(rec, meta)
    if record is not None:
        write_gif(record, frames, GIF_FPS)
    return log


def _sample(sim: Sim, rec: dict, tick: int, q_cmd, plan: "ControllerPlan") -> None:
    """Append the state at the end of control tick ``tick`` to the record lists."""
    rec["moving"].append(plan.moving[tick])
    rec["step_index"].append(plan.step_index[tick])
    rec["planned_stance"].append(plan.planned_stance[tick])
    rec["foot_target_mm"].append(plan.feet_mm[tick])
    pos, quat, lin, ang = sim.base_state()
    q, _qd, tau = sim.joint_state()
    com, feet, feet_vel, feet_quat = sim.link_states()
    fc, other = sim.contacts(feet)
    rec["t_s"].append((tick + 1) * CONTROL_DT_S)
    rec["q_cmd_rad"].append(np.array(q_cmd, dtype=float))
    rec["q_meas_rad"].append(q)
    rec["joint_torque_nm"].append(tau)
    rec["base_pos_m"].append(pos)
    rec["base_quat_xyzw"].append(quat)
    rec["base_rpy_rad"].append(quat_to_rpy(quat))
    rec["base_lin_vel_m_s"].append(lin)
    rec["base_ang_vel_rad_s"].append(ang)
    rec["com_m"].append(com)
    rec["foot_pos_m"].append(feet)
    rec["foot_vel_m_s"].append(feet_vel)
    rec["foot_quat_xyzw"].append(feet_quat)
    rec["foot_contact"].append(fc.contact)
    rec["foot_contact_point_m"].append(fc.point_m)
    rec["foot_touched"].append(fc.touched)
    rec["foot_touch_point_m"].append(fc.touch_point_m)
    rec["foot_normal_force_n"].append(fc.normal_force_n)
    rec["foot_floor_gap_m"].append(fc.floor_gap_m)
    rec["foot_friction_n"].append(fc.friction_n)
    rec["body_contact"].append(bool(other.any()))
    rec["body_contact_links"].append(other)
    if "self_contact" in rec:
        slot = rec.get("_self_slot")
        if slot is None:  # built once an episode: the pairs do not change
            slot = rec["_self_slot"] = {p: i for i, p in enumerate(sim.self_pair_names)}
        hit = np.zeros(len(slot), dtype=bool)
        depth = np.zeros(len(slot))
        for a, b, d in sim.self_contacts():
            hit[slot[(a, b)]], depth[slot[(a, b)]] = True, d
        rec["self_contact"].append(hit)
        rec["self_contact_depth_mm"].append(depth)
    rec.setdefault("_qd", []).append(_qd)


def _diverged(rec: dict) -> str:
    """'' if the last sample is sane, else what is wrong."""
    pos, lin, ang, qd = rec["base_pos_m"][-1], rec["base_lin_vel_m_s"][-1], rec["base_ang_vel_rad_s"][-1], rec["_qd"][-1]
    total = float(pos.sum() + lin.sum() + ang.sum() + qd.sum() + rec["q_meas_rad"][-1].sum() + rec["com_m"][-1].sum())
    if not math.isfinite(total):  # any NaN or inf makes the sum non-finite
        return "non-finite state"
    v, w, jv, r = float(lin @ lin), float(ang @ ang), float(np.abs(qd).max()), float(pos @ pos)
    if v > MAX_LIN_VEL_M_S**2:
        return f"base speed {math.sqrt(v):.3g} m/s"
    if w > MAX_ANG_VEL_RAD_S**2:
        return f"base angular speed {math.sqrt(w):.3g} rad/s"
    if jv > MAX_JOINT_VEL_RAD_S:
        return f"joint speed {jv:.3g} rad/s"
    if r > MAX_BASE_DIST_M**2:
        return f"base {math.sqrt(r):.3g} m from the origin"
    return ""


_DTYPES = {"self_contact": bool, "foot_contact": bool, "foot_touched": bool, "body_contact": bool, "body_contact_links": bool, "planned_stance": bool,
           "moving": np.int64, "step_index": np.int64}


def _finish(rec: dict, meta: dict) -> EpisodeLog:
    arrays = {}
    for k in ARRAY_FIELDS + tuple(k for k in SELF_CONTACT_FIELDS if k in rec):
        arrays[k] = np.array(rec[k], dtype=_DTYPES.get(k, float))
    if len(arrays["base_rpy_rad"]):
        arrays["base_rpy_rad"][:, 2] = np.unwrap(arrays["base_rpy_rad"][:, 2])
    return EpisodeLog(arrays=arrays, meta=dict(meta))


def write_gif(path, frames, fps: float) -> None:
    """Write RGB frames (H, W, 3) uint8 as a looping GIF, atomically."""
    import io

    from PIL import Image

    if not frames:
        return
    imgs = [Image.fromarray(f) for f in frames]
    buf = io.BytesIO()
    imgs[0].save(buf, format="GIF", save_all=True, append_images=imgs[1:], duration=int(round(1000 / fps)), loop=0)
    write_atomic(path, buf.getvalue())


# ---- what the command line prints --------------------------------------------------------------------
def summarize_episode(log: EpisodeLog) -> dict:
    """Commanded vs achieved motion, drifts and falls, measured from the command tick to the end.

    Distances mm, angles deg. ``forward_mm``/``lateral_mm``: base displacement along / across the
    heading at the command tick (lateral positive = left); ``heading_change_deg``: yaw change.
    For a turn, ``achieved`` is the yaw change and ``lateral_drift_mm`` the base's distance moved;
    for a straight walk, ``achieved`` is forward_mm, ``lateral_drift_mm`` lateral_mm and
    ``heading_drift_deg`` the yaw change.
    """
    m = log.meta
    k0 = max(0, int(m.get("command_tick", 0)) - 1)
    pos, rpy = log.base_pos_m, log.base_rpy_rad
    yaw0 = rpy[k0, 2]
    d = (pos[-1, :2] - pos[k0, :2]) * 1000.0
    c, s = math.cos(yaw0), math.sin(yaw0)
    fwd, lat = float(d[0] * c + d[1] * s), float(-d[0] * s + d[1] * c)
    dyaw = math.degrees(float(rpy[-1, 2] - yaw0))
    tilt = np.degrees(np.max(np.abs(rpy[k0:, :2]))) if len(rpy) else 0.0
    out = {
        "gait": m["gait"], "commanded": m["commanded"], "unit": "deg" if m["gait"] == "turn" else "mm",
        "forward_mm": fwd, "lateral_mm": lat, "heading_change_deg": dyaw,
        "body_contact_ticks": int(log.body_contact[k0:].sum()), "max_tilt_deg": float(tilt),
        "fell": bool(tilt > 45.0), "duration_s": float(log.t_s[-1]), "ticks": int(len(log.t_s)),
        "total_mass_kg": m["total_mass_kg"], "friction": m["friction"], "physics_hz": m["physics_hz"],
    }
    if m["gait"] == "turn":
        out.update(achieved=dyaw, lateral_drift_mm=float(math.hypot(*d)), heading_drift_deg=dyaw - m["commanded"])
    else:
        out.update(achieved=fwd, lateral_drift_mm=lat, heading_drift_deg=dyaw)
    return out
