"""The simulation adapter: the ONE module that calls pybullet. Everything else gets named quantities.

World frame: URDF/REP-103 (x forward at the start, y left, z up), metres, kilograms, seconds, newtons.
Joint angles are URDF joint positions (the servo angles q of docs/spec.md, Frames and units), shape (4, 3) in leg order
RF RB LF LB, joint order coxa, femur, tibia.

Each :class:`Sim` owns a private pybullet client (DIRECT unless ``gui``), so several can coexist in one
process. Construction is deterministic: a client (new, or one a closed Sim left), ``resetSimulation``,
fixed solver settings.
"""
from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass

import numpy as np


def _import_pybullet_quietly():
    """pybullet prints its build time on stderr at import; keep one-line CLI errors one line."""
    try:
        saved = os.dup(2)
    except OSError:
        import pybullet
        return pybullet
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


pb = _import_pybullet_quietly()

from quadsim.model.robot import JOINT_NAMES, LEG_NAMES, Robot
from quadsim.model.servo import ServoParams, proportional_band_rad
from quadsim.model.urdfgen import URDF_FILE

# Default physics rate, Hz: chosen as the lowest rate whose turn figures were within 5 % of the finest
# rate's (benchmarks/timestep_study.py); since RESULTS_VERSION 3 the study's slip is not (docs/physics.md).
DEFAULT_PHYSICS_HZ = 1000.0
SUPPORTED_PHYSICS_HZ = (1000.0, 2000.0, 4000.0)  # the explicit servo law needs <= 1 ms steps
SOLVER_ITERATIONS = 100
# The contact rules, the floor, the contact record and the heightfield are the engines' common ones.
from quadsim.sim.world import (CONTACT_SAMPLING, DEFAULT_CONTACT_SAMPLING, HEIGHTFIELD_CELL_M, HEIGHTFIELD_SIZE_M,  # noqa: E402
                     NO_FLOOR_GAP_M, FloorSpec, FootContacts, heightfield_heights, shift_base_com)
# Link-link contact (a leg against the body or another leg) is simulated by default; only a link and
# its parent are never tested (their shapes meet at the joint by construction).
DEFAULT_SELF_COLLISION = True
# A closed Sim's DIRECT client waits here for the next Sim, which resets it (resetSimulation) and builds its
# world in it: a new client and its first body cost 10-30 ms, a used client's reset under 1 ms, and the
# world is the same bit for bit (tests/test_sim_stand.py). At most this many wait; GUI clients never do.
MAX_IDLE_CLIENTS = 2
_idle_clients: list[int] = []
# A forked child's copies of the parent's idle clients are the parent's to reuse, not the child's.
os.register_at_fork(after_in_child=_idle_clients.clear)


def _touches(cp) -> bool:
    """A pybullet contact point is contact when it penetrates the floor or carries force; the near
    points the manifold keeps up to ~0.1 mm above it (positive contactDistance, no force) are not.
    (Sim.contacts tests it inline: it runs on every point of every physics step.)"""
    return cp[8] <= 0.0 or cp[9] > 0.0


def _force_weighted_point(cps) -> list:
    """Normal-force weighted mean point (3,) of one foot's touching contact points ``cps`` at one physics
    step (m, world); their first point when none carries force."""
    fn, w = 0.0, [0.0, 0.0, 0.0]
    for cp in cps:
        n, x = cp[9], cp[6]
        fn += n
        w = [w[0] + n * x[0], w[1] + n * x[1], w[2] + n * x[2]]
    return [v / fn for v in w] if fn > 0.0 else list(cps[0][6])


class Sim:
    """One robot on one floor in a private pybullet client (the "pybullet" :class:`quadsim.sim.engine.Engine`).

    Parameters: ``robot`` (the robot file), ``urdf_text`` (the URDF of that robot file; None: the
    generated ``urdf/quadruped.urdf``), ``physics_hz``, ``floor``, ``gui``, ``fixed_base`` (legs in
    the air, for servo tests), ``mass_scale`` (every link's mass and inertia), ``com_offset_mm``
    (base_link CoM shift, thesis frame X right, Y up, Z forward), ``servo`` (motor limits),
    ``self_collision`` (links collide with each other, except a link with its parent; see
    :meth:`self_contacts`).
    """

    def __init__(self, robot: Robot, *, urdf_text: str | None = None, physics_hz: float = DEFAULT_PHYSICS_HZ,
                 floor: FloorSpec | None = None, gui: bool = False, fixed_base: bool = False,
                 mass_scale: float = 1.0, com_offset_mm=(0.0, 0.0, 0.0), servo: ServoParams | None = None,
                 base_pos_m=(0.0, 0.0, 0.5), solver_iterations: int = SOLVER_ITERATIONS,
                 contact_sampling: str = DEFAULT_CONTACT_SAMPLING, self_collision: bool = DEFAULT_SELF_COLLISION):
        if contact_sampling not in CONTACT_SAMPLING:
            raise ValueError(f"contact_sampling must be one of {CONTACT_SAMPLING}, got {contact_sampling!r}")
        self.robot = robot
        self.engine = "pybullet"
        self.contact_sampling = contact_sampling
        self.self_collision = bool(self_collision)
        self.physics_hz = float(physics_hz)
        self.dt = 1.0 / self.physics_hz
        self.floor = floor or FloorSpec(robot.floor_friction, robot.floor_spinning_friction,
                                        robot.floor_rolling_friction)
        self.servo = servo or ServoParams.from_robot(robot)
        self._reusable = not gui
        self.cid = _idle_client() if self._reusable else None
        if self.cid is None:
            self.cid = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self.cid < 0:
            if gui:  # no display, or one pybullet cannot draw on: bad input, one line
                from quadsim.common.errors import InputError

                raise InputError("--gui", "DISPLAY", "pybullet cannot open its GUI on this display")
            raise RuntimeError("pybullet.connect failed")
        c = self.cid
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSolverIterations=int(solver_iterations),
                                     numSubSteps=0, deterministicOverlappingPairs=1, enableConeFriction=1,
                                     physicsClientId=c)
        if gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=c)
        self.floor_id, self.floor_z_max_m = self._make_floor()
        self.body = self._load_robot(urdf_text, com_offset_mm, base_pos_m, fixed_base)
        self._index_links()
        self._vmax = self.servo.no_load_speed_rad_s
        self._band = proportional_band_rad(self.servo)
        self._derivative_s = self.servo.derivative_time_s
        self._target = None
        self._tau_max = None
        self._last_torque = np.zeros(12)
        self._set_dynamics(mass_scale)
        # contact_sampling "interval": the floor's and (self_collision) the link-link contact points of each
        # physics step of the last step() call but its last (contacts() and self_contacts() query that one
        # themselves); None: "instant", or no step yet.
        self._earlier_points = None
        self._earlier_self_points = None

    # ---- construction --------------------------------------------------------------------------
    def _make_floor(self) -> tuple[int, float]:
        c, f = self.cid, self.floor
        if f.bump_height_mm > 0.0:
            n = int(round(HEIGHTFIELD_SIZE_M / HEIGHTFIELD_CELL_M)) + 1
            h = heightfield_heights(f.bump_height_mm, f.bump_seed, n)
            shape = pb.createCollisionShape(pb.GEOM_HEIGHTFIELD, meshScale=[HEIGHTFIELD_CELL_M, HEIGHTFIELD_CELL_M, 1.0],
                                            heightfieldData=h.reshape(-1).tolist(), numHeightfieldRows=n,
                                            numHeightfieldColumns=n, physicsClientId=c)
            # pybullet centres a heightfield on the middle of its height range.
            zc = 0.5 * (float(h.min()) + float(h.max()))
            fid = pb.createMultiBody(0, shape, basePosition=[0, 0, zc], physicsClientId=c)
            zmax = float(h.max())
        else:
            shape = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
            fid = pb.createMultiBody(0, shape, physicsClientId=c)
            zmax = 0.0
        pb.changeDynamics(fid, -1, lateralFriction=f.friction, spinningFriction=f.spinning_friction,
                          rollingFriction=f.rolling_friction, restitution=0.0, physicsClientId=c)
        return fid, zmax

    def _load_robot(self, urdf_text, com_offset_mm, base_pos_m, fixed_base) -> int:
        off = np.asarray(com_offset_mm, dtype=float)
        text = urdf_text
        if np.any(off != 0.0):
            text = shift_base_com(text if text is not None else URDF_FILE.read_text(), off)
        flags = pb.URDF_USE_INERTIA_FROM_FILE
        if self.self_collision:
            flags |= pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
        kw = dict(basePosition=list(base_pos_m), useFixedBase=bool(fixed_base), flags=flags, physicsClientId=self.cid)
        if text is None:
            return pb.loadURDF(str(URDF_FILE), **kw)
        # pybullet loads URDFs from files only; a temporary one, removed at once.
        fd, path = tempfile.mkstemp(suffix=".urdf", dir=str(URDF_FILE.parent))
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            return pb.loadURDF(path, **kw)
        finally:
            os.unlink(path)

    def _index_links(self) -> None:
        c, b = self.cid, self.body
        by_joint, by_link = {}, {}
        for j in range(pb.getNumJoints(b, physicsClientId=c)):
            info = pb.getJointInfo(b, j, physicsClientId=c)
            by_joint[info[1].decode()] = j
            by_link[info[12].decode()] = j
        self.joint_indices = [by_joint[f"{leg}_{jn}_joint"] for leg in LEG_NAMES for jn in JOINT_NAMES]
        self.foot_links = [by_link[f"{leg}_foot"] for leg in LEG_NAMES]
        self._foot_slot = {li: i for i, li in enumerate(self.foot_links)}
        self.all_links = [-1] + list(range(pb.getNumJoints(b, physicsClientId=c)))
        # Non-foot links (the "body" for contact purposes), base first.
        self.other_links = [li for li in self.all_links if li not in self._foot_slot]
        names = {v: k for k, v in by_link.items()}
        names[-1] = "base_link"
        self.other_link_names = [names[li] for li in self.other_links]
        self._other_slot = {li: i for i, li in enumerate(self.other_links)}
        self._child_links = list(range(pb.getNumJoints(b, physicsClientId=c)))
        # Link pairs that may touch: every pair but a link and its parent, in link order (base first).
        self.link_names = {li: names[li] for li in self.all_links}
        parent = {j: pb.getJointInfo(b, j, physicsClientId=c)[16] for j in self._child_links}
        self.self_pairs = [(a, bb) for i, a in enumerate(self.all_links) for bb in self.all_links[i + 1:]
                           if parent.get(bb) != a and parent.get(a) != bb]
        self.self_pair_names = [(names[a], names[bb]) for a, bb in self.self_pairs]
        self._pair_slot = {p: i for i, p in enumerate(self.self_pairs)}

    def _set_dynamics(self, mass_scale: float) -> None:
        c, b = self.cid, self.body
        masses = []
        for li in self.all_links:
            info = pb.getDynamicsInfo(b, li, physicsClientId=c)
            m, inertia = info[0], info[2]
            if mass_scale != 1.0:
                pb.changeDynamics(b, li, mass=m * mass_scale,
                                  localInertiaDiagonal=[v * mass_scale for v in inertia], physicsClientId=c)
                m *= mass_scale
            masses.append(m)
            # Links have no artificial air damping; joints have none either (the servo model is the damper).
            pb.changeDynamics(b, li, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, physicsClientId=c)
        # Bullet combines lateral friction as mu_a * mu_b, spinning/rolling as r_a * mu_b + r_b * mu_a:
        # feet with mu 1 and r 0 make every combined coefficient exactly the floor's.
        for li in self.foot_links:
            pb.changeDynamics(b, li, lateralFriction=1.0, spinningFriction=0.0, rollingFriction=0.0,
                              restitution=0.0, physicsClientId=c)
        self.link_masses_kg = np.array(masses)
        self.total_mass_kg = float(self.link_masses_kg.sum())
        self._base_local_com = np.array(pb.getDynamicsInfo(b, -1, physicsClientId=c)[3])
        self._base_com_shifted = bool(self._base_local_com.any())
        # The servo's gear train: rotor inertia reflected to the output (armature) about each joint axis.
        arm = self.servo.armature_kgm2
        for li in self.joint_indices:
            info = pb.getDynamicsInfo(b, li, physicsClientId=c)
            axis = np.abs(np.asarray(pb.getJointInfo(b, li, physicsClientId=c)[13]))
            inertia = np.asarray(info[2]) + arm * axis
            pb.changeDynamics(b, li, localInertiaDiagonal=inertia.tolist(), physicsClientId=c)
        # Free joints: disable pybullet's default velocity motors so only our servo torque acts.
        pb.setJointMotorControlArray(b, self._child_links, pb.VELOCITY_CONTROL,
                                     forces=[0.0] * len(self._child_links), physicsClientId=c)

    # ---- state setting -------------------------------------------------------------------------
    def reset_state(self, base_pos_m, base_yaw_rad: float, q, base_lin_vel_m_s=(0.0, 0.0, 0.0)) -> None:
        """Place base_link's origin at ``base_pos_m`` with yaw, joints at ``q`` (4, 3) at rest, the base
        moving at ``base_lin_vel_m_s`` (3,) m/s without turning."""
        quat = pb.getQuaternionFromEuler([0.0, 0.0, float(base_yaw_rad)])
        rot = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
        # pybullet's base position is its inertial frame (CoM), not the URDF link origin.
        com = np.asarray(base_pos_m, dtype=float) + rot @ self._base_local_com
        pb.resetBasePositionAndOrientation(self.body, com.tolist(), quat, physicsClientId=self.cid)
        pb.resetBaseVelocity(self.body, [float(v) for v in base_lin_vel_m_s], [0, 0, 0], physicsClientId=self.cid)
        for j, v in zip(self.joint_indices, np.asarray(q, dtype=float).reshape(-1)):
            pb.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.cid)

    def command_servos(self, target_rad, max_torque_nm) -> None:
        """Servo targets (4, 3) rad and torque limits (4, 3) N m, held until the next call (50 Hz)."""
        self._target = np.asarray(target_rad, dtype=float).reshape(-1).copy()
        self._tau_max = np.asarray(max_torque_nm, dtype=float).reshape(-1).copy()

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps, the servo torques recomputed at each.

        The torque is :func:`quadsim.model.servo.servo_torque_nm`: the SG-90 as a DC motor behind a
        proportional controller with a deadband. With the band e_b = omega_0 / gain a free joint runs at
        the no-load speed and closes the last e_b of error at ``position_gain_per_s``; a loaded joint
        yields with stiffness tau_max / e_b. The rotor's reflected inertia (armature, added in
        _set_dynamics) keeps this explicit law stable at 1 kHz and above.
        """
        b, c, J = self.body, self.cid, self.joint_indices
        if n <= 0:
            return
        # "interval" keeps each step's points and leaves the touch rule to contacts() and self_contacts():
        # a physics step pays for the queries alone, and a tick's last step, which those read anyway, not
        # even for them.
        interval = self.contact_sampling == "interval"
        earlier = [] if interval else None
        # With link-link contact, one query a step gets the robot's points with the floor and with itself
        # (pybullet puts the robot first in both), and the readers tell them apart by the other body.
        self._earlier_points, self._earlier_self_points = earlier, earlier if self.self_collision else None
        last = n - 1
        with_other = {"bodyA": b, "physicsClientId": c} if self.self_collision else \
            {"bodyA": b, "bodyB": self.floor_id, "physicsClientId": c}
        step_sim, points_of = pb.stepSimulation, pb.getContactPoints
        if self._target is None:
            for i in range(n):
                step_sim(physicsClientId=c)
                if earlier is not None and i < last:
                    earlier.append(points_of(**with_other))
            return
        # servo_torque_nm, inlined in plain Python (twelve floats: cheaper than numpy's call overhead)
        # because it runs at every physics step; tests check that both agree.
        td, hdb, ib, iw = self._derivative_s, 0.5 * self.servo.deadband_rad, 1.0 / self._band, 1.0 / self._vmax
        law = list(zip(self._target.tolist(), self._tau_max.tolist()))
        joint_states, set_motors, torque_control = pb.getJointStates, pb.setJointMotorControlArray, pb.TORQUE_CONTROL
        for i in range(n):
            tau = []
            for (q, w, _f, _m), (t, m) in zip(joint_states(b, J, physicsClientId=c), law):
                e = t - q - td * w
                d = (abs(e) - hdb) * ib
                d = 0.0 if d <= 0.0 else (1.0 if d >= 1.0 else d)
                tau.append(m * ((d if e >= 0.0 else -d) - w * iw))
            set_motors(b, J, torque_control, forces=tau, physicsClientId=c)
            step_sim(physicsClientId=c)
            if earlier is not None and i < last:
                earlier.append(points_of(**with_other))
        self._last_torque = np.array(tau)

    def _self_touches(self, points=None) -> dict:
        """{(link a, link b) in self_pairs order: deepest penetration (m, >= 0)} of the touching
        link-link points ``points`` (one physics step's; None: now), contact rule of :meth:`contacts`:
        penetrating or carrying force."""
        out = {}
        if points is None:
            points = pb.getContactPoints(bodyA=self.body, bodyB=self.body, physicsClientId=self.cid)
        body = self.body
        for cp in points:
            if cp[2] != body or not _touches(cp):
                continue
            a, b = cp[3], cp[4]
            pair = (a, b) if (a, b) in self._pair_slot else (b, a)
            depth = max(0.0, -cp[8])
            if depth > out.get(pair, -1.0):
                out[pair] = depth
        return out

    # ---- named quantities ----------------------------------------------------------------------
    def base_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(base_link origin (3,) m, quaternion xyzw (4,), linear velocity (3,) m/s, angular (3,) rad/s)."""
        com, quat = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        lin, ang = pb.getBaseVelocity(self.body, physicsClientId=self.cid)
        pos = np.array(com)
        if self._base_com_shifted:
            rot = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
            pos = pos - rot @ self._base_local_com
        return pos, np.array(quat), np.array(lin), np.array(ang)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angles (4, 3) rad, velocities (4, 3) rad/s, applied motor torques (4, 3) N m)."""
        st = pb.getJointStates(self.body, self.joint_indices, physicsClientId=self.cid)
        a = np.array([(s[0], s[1]) for s in st])
        # Torque control: the applied torque is the servo model's own output of the last step.
        return a[:, 0].reshape(4, 3), a[:, 1].reshape(4, 3), self._last_torque.reshape(4, 3).copy()

    def link_states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(whole-robot CoM (3,) m, foot origins (4, 3) m, foot velocities (4, 3) m/s, foot orientations
        (4, 4) quaternion xyzw), world frame; one pybullet query for all links."""
        c, b = self.cid, self.body
        ls = pb.getLinkStates(b, self._child_links, computeLinkVelocity=1, physicsClientId=c)
        com_base = pb.getBasePositionAndOrientation(b, physicsClientId=c)[0]
        coms = np.array([com_base] + [s[0] for s in ls])
        com = self.link_masses_kg @ coms / self.total_mass_kg
        feet = np.array([ls[li][4] for li in self.foot_links])
        vel = np.array([ls[li][6] for li in self.foot_links])
        quat = np.array([ls[li][5] for li in self.foot_links])
        return com, feet, vel, quat

    def contacts(self, foot_pos_m: np.ndarray | None = None) -> tuple[FootContacts, np.ndarray]:
        """Per-foot contacts and the (L,) bool contact flags of the other links with the floor
        (order ``other_link_names``). ``foot_pos_m`` (4, 3) gives the no-contact points.

        A link touches the floor when one of its contact points penetrates it or carries force.
        pybullet also reports points up to a fraction of a millimetre *above* the floor (positive
        contactDistance, zero normal force: the manifold keeps near points); those are not contact.

        ``contact``, ``point_m``, the forces and the floor gaps are those of the last physics step. With
        ``contact_sampling`` "interval", ``touched`` also holds the feet that touched at any physics step
        of the last :meth:`step` call (``touch_point_m``: the point of a foot's last touching step), and
        a non-foot link that did is in contact: what slid or hit the floor during the tick, whatever the
        state at its end. With "instant", ``touched`` and ``touch_point_m`` equal ``contact`` and
        ``point_m``.
        """
        # Plain Python floats (a handful of points, every tick), in the order numpy's elementwise ops took.
        gap = [NO_FLOOR_GAP_M] * 4
        fn = [0.0] * 4
        fp = [[0.0, 0.0, 0.0] for _ in range(4)]
        ff = [[0.0, 0.0, 0.0] for _ in range(4)]
        first = [None] * 4  # a touching foot's first point: its contact point when it carries no force
        other = [False] * len(self.other_links)
        slot_of, other_slot = self._foot_slot, self._other_slot
        for cp in pb.getContactPoints(bodyA=self.body, bodyB=self.floor_id, physicsClientId=self.cid):
            li, dist = cp[3], cp[8]
            k = slot_of.get(li)
            if k is not None and dist < gap[k]:
                gap[k] = dist
            if not (dist <= 0.0 or cp[9] > 0.0):  # the touch rule
                continue
            if k is None:
                other[other_slot[li]] = True
                continue
            x, n = cp[6], cp[9]
            if first[k] is None:
                first[k] = x
            fn[k] += n
            s = fp[k]
            fp[k] = [s[0] + n * x[0], s[1] + n * x[1], s[2] + n * x[2]]
            f1, d1, f2, d2, r = cp[10], cp[11], cp[12], cp[13], ff[k]  # both lateral frictions, their directions
            ff[k] = [r[0] + (f1 * d1[0] + f2 * d2[0]), r[1] + (f1 * d1[1] + f2 * d2[1]), r[2] + (f1 * d1[2] + f2 * d2[2])]
        touched = [f is not None for f in first]
        under = [[0.0, 0.0]] * 4 if foot_pos_m is None else np.asarray(foot_pos_m, dtype=float)[:, :2].tolist()
        point = [([v / fn[k] for v in fp[k]] if fn[k] > 0.0 else list(first[k])) if touched[k]
                 else [under[k][0], under[k][1], 0.0] for k in range(4)]
        seen, seen_point = list(touched), list(point)
        if self.contact_sampling == "interval" and self._earlier_points:
            # Latest step first: a foot's point is that of its last touching step; other links, any step.
            # The feet read already (at the last step, or a later one) are skipped first: most points are theirs.
            done = {li for li, k in slot_of.items() if touched[k]}
            floor = self.floor_id
            for pts in reversed(self._earlier_points):
                found = {}
                for cp in pts:
                    li = cp[3]
                    if li in done or cp[2] != floor or not (cp[8] <= 0.0 or cp[9] > 0.0):
                        continue
                    k = slot_of.get(li)
                    if k is None:
                        other[other_slot[li]] = True
                    else:
                        found.setdefault(k, []).append(cp)
                for k, cps in found.items():
                    seen[k] = True
                    seen_point[k] = _force_weighted_point(cps)
                    done.add(self.foot_links[k])
        fc = FootContacts(np.array(touched), np.array(point), np.array(fn), np.array(ff), np.array(gap),
                          np.array(seen), np.array(seen_point))
        return fc, np.array(other)

    def self_contacts(self) -> list[tuple[str, str, float]]:
        """Link-link contacts: [(link_a, link_b, depth_mm)], one per touching pair, in ``self_pair_names``
        order, depth the deepest penetration (mm, >= 0; 0 for a touch that only carries force). With
        ``contact_sampling`` "interval", a pair that touched at any physics step of the last :meth:`step`
        call, at its deepest; with "instant", at the last physics step. Empty without ``self_collision``."""
        if not self.self_collision:
            return []
        touch = self._self_touches()
        if self.contact_sampling == "interval" and self._earlier_self_points:
            # The deepest over the tick's steps (max is exact: the order of the steps does not matter).
            for points in self._earlier_self_points:
                for pair, depth in self._self_touches(points).items():
                    touch[pair] = max(depth, touch.get(pair, -1.0))
        order = sorted(touch, key=self._pair_slot.__getitem__)
        return [(self.link_names[a], self.link_names[b], 1000.0 * touch[(a, b)]) for a, b in order]

    def self_clearance_mm(self, within_mm: float = 20.0) -> np.ndarray:
        """(P,) least distance (mm) between the collision shapes of each pair of ``self_pair_names`` at
        the current state (< 0: penetration depth), ``within_mm`` where they are farther apart than
        that. A geometric query: it works whether or not ``self_collision`` simulates the contacts."""
        c, b, d = self.cid, self.body, float(within_mm) / 1000.0
        out = np.full(len(self.self_pairs), float(within_mm))
        for i, (la, lb) in enumerate(self.self_pairs):
            pts = pb.getClosestPoints(b, b, d, linkIndexA=la, linkIndexB=lb, physicsClientId=c)
            if pts:
                out[i] = 1000.0 * min(p[8] for p in pts)
        return out

    def floor_clearance_mm(self, within_mm: float = 20.0) -> np.ndarray:
        """(L,) least distance (mm) of each link of ``other_link_names`` (the non-foot links) to the
        floor at the current state (< 0: in it), ``within_mm`` where farther."""
        c, b, d = self.cid, self.body, float(within_mm) / 1000.0
        out = np.full(len(self.other_links), float(within_mm))
        for i, li in enumerate(self.other_links):
            pts = pb.getClosestPoints(b, self.floor_id, d, linkIndexA=li, physicsClientId=c)
            if pts:
                out[i] = 1000.0 * min(p[8] for p in pts)
        return out

    def set_pose(self, base_pos_m, base_quat_xyzw, q) -> None:
        """Put the robot in a pose without stepping: base_link origin (3,) m, orientation (4,) xyzw,
        joints ``q`` (4, 3) rad (URDF joint positions), for geometric queries of a logged state."""
        rot = np.array(pb.getMatrixFromQuaternion(list(base_quat_xyzw))).reshape(3, 3)
        com = np.asarray(base_pos_m, dtype=float) + rot @ self._base_local_com
        pb.resetBasePositionAndOrientation(self.body, com.tolist(), list(base_quat_xyzw), physicsClientId=self.cid)
        for j, v in zip(self.joint_indices, np.asarray(q, dtype=float).reshape(-1)):
            pb.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.cid)
        pb.performCollisionDetection(physicsClientId=self.cid)

    def render_rgb(self, width: int = 320, height: int = 240, target_m=None) -> np.ndarray:
        """(H, W, 3) uint8 frame from pybullet's TinyRenderer, camera looking at ``target_m``."""
        target = list(target_m) if target_m is not None else [0.0, 0.0, 0.0]
        view = pb.computeViewMatrixFromYawPitchRoll(target, 0.55, 45.0, -30.0, 0.0, 2, physicsClientId=self.cid)
        proj = pb.computeProjectionMatrixFOV(50.0, width / height, 0.02, 5.0, physicsClientId=self.cid)
        img = pb.getCameraImage(width, height, view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=self.cid)
        rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (height, width, 4))
        return rgba[:, :, :3].copy()

    def close(self) -> None:
        """Done with this world: its client goes back to the idle ones (the next Sim resets it) or is
        disconnected."""
        if self.cid is not None and self.cid >= 0:
            if self._reusable and len(_idle_clients) < MAX_IDLE_CLIENTS and pb.isConnected(self.cid):
                _idle_clients.append(self.cid)
            else:
                try:
                    pb.disconnect(physicsClientId=self.cid)
                except pb.error:
                    pass
            self.cid = -1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _idle_client() -> int | None:
    """A connected client a closed Sim left (see MAX_IDLE_CLIENTS), or None."""
    while _idle_clients:
        cid = _idle_clients.pop()
        if pb.isConnected(cid):
            return cid
    return None


def quat_to_rpy(quat) -> np.ndarray:
    """Roll, pitch, yaw (rad) of a quaternion xyzw (pybullet's convention)."""
    return np.array(pb.getEulerFromQuaternion(list(quat)))


__all__ = ["Sim", "FloorSpec", "FootContacts", "DEFAULT_PHYSICS_HZ", "DEFAULT_SELF_COLLISION", "SUPPORTED_PHYSICS_HZ", "quat_to_rpy",
           "shift_base_com", "heightfield_heights", "NO_FLOOR_GAP_M"]
