"""The MuJoCo adapter: the ONE module that imports mujoco (the ``[mujoco]`` extra). Same named
quantities as :class:`quadsim.sim.pybullet_engine.Sim` (the :class:`quadsim.sim.engine.Engine` protocol).

The model is the same robot file's URDF, read by MuJoCo's own URDF importer with a ``<mujoco>``
compiler block (no visuals, no fused bodies: the base keeps its own mass), then completed with
:class:`mujoco.MjSpec`: a free joint on the base, the floor (a plane or the heightfield of
:func:`quadsim.sim.engine.heightfield_heights`), the floor's friction (lateral, torsional = pybullet's
spinning, rolling) on an elliptic cone, the servos' reflected inertia as joint armature, the scenario's
mass scale and base CoM shift. Self-collision is on between bodies that are not parent and child.

The SG-90 law (:func:`quadsim.model.servo.servo_torque_nm`, deadband included) is applied as joint forces
at every physics step by a small C loop (``mujoco_tick.c``, built on first use with the system C
compiler against the wheel's headers), which also probes the contacts of every step and reads the
tick-end quantities: Python runs once per control tick, not once per physics step.

World frame, units and array shapes as in :mod:`quadsim.sim.engine`.
"""
from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

# Headless rendering (GIF frames) by default, as pybullet's TinyRenderer: EGL needs no display.
os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np
from cffi import FFI  # noqa: E402

from quadsim.sim.world import (CONTACT_SAMPLING, DEFAULT_CONTACT_SAMPLING, HEIGHTFIELD_CELL_M, HEIGHTFIELD_SIZE_M,
                                NO_FLOOR_GAP_M, FloorSpec, FootContacts, heightfield_heights, shift_base_com)
from quadsim.common.errors import InputError
from quadsim.common.resources import IN_CHECKOUT, REPO_ROOT
from quadsim.model.robot import JOINT_NAMES, LEG_NAMES, Robot
from quadsim.model.servo import ServoParams, proportional_band_rad
from quadsim.model.urdfgen import URDF_FILE

DEFAULT_PHYSICS_HZ = 1000.0
SOLVER_ITERATIONS = 100
SOLVER_TOLERANCE = 1e-10
# Contact softness: solref time constant (s) and damping ratio, solimp (d0, dwidth, width m, midpoint, power).
SOLREF = (0.002, 1.0)
SOLIMP = (0.95, 0.99, 0.0005, 0.5, 2.0)
IMPRATIO = 100.0
NOSLIP_ITERATIONS = 0
# Feet report the floor within this distance (m) without force (the pair's gap), as pybullet reports
# its near points (up to ~0.1 mm): beyond the analysis' contact gap (0.2 mm), short of NO_FLOOR_GAP_M.
FOOT_PROBE_M = 0.5e-3
HEIGHTFIELD_BASE_M = 0.01  # the heightfield's solid thickness below its lowest point

TICK_SOURCE = Path(__file__).with_name("mujoco_tick.c")
# The compiled loop: in a checkout under its build/, else in the user's cache.
BUILD_DIR = (REPO_ROOT / "build" / "mujoco" if IN_CHECKOUT
             else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "quadsim" / "mujoco")
COMPILER_BLOCK = ('<mujoco><compiler discardvisual="true" fusestatic="false" balanceinertia="true" '
                  'angle="radian" strippath="false"/></mujoco>')
_CONSTANTS = {"QS_NJ": 12, "QS_NFOOT": 4, "QS_MAXOTHER": 64, "QS_MAXPAIR": 256}

_ffi = FFI()
_declared = False
_lib = None


def _cdef() -> str:
    """The qs_tick_t struct and the functions, read from the C source (macros replaced by their values)."""
    src = TICK_SOURCE.read_text()
    struct = re.search(r"^typedef struct \{.*?\} qs_tick_t;", src, re.S | re.M).group(0)
    struct = re.sub(r"/\*.*?\*/", "", struct, flags=re.S)
    for k, v in _CONSTANTS.items():
        struct = struct.replace(k, str(v))
    return struct + """
double qs_servo_torque(const qs_tick_t *s, double target, double q, double w, double tau_max);
void qs_advance(void *m, void *d, qs_tick_t *s, int n);
void qs_step(void *m, void *d, qs_tick_t *s, int n);
void qs_read(void *m, void *d, qs_tick_t *s);
"""


def _mujoco_library() -> Path:
    pkg = Path(mujoco.__file__).parent
    libs = sorted(pkg.glob("libmujoco.so*"))
    if not libs:
        raise RuntimeError(f"no libmujoco.so in {pkg}")
    return libs[0]


def build_tick_library() -> Path:
    """Compile mujoco_tick.c against the installed mujoco (once per source and mujoco version)."""
    pkg = Path(mujoco.__file__).parent
    src = TICK_SOURCE.read_bytes()
    tag = hashlib.sha256(src + mujoco.__version__.encode() + sys.version.encode()).hexdigest()[:12]
    out = BUILD_DIR / f"libqs_mjtick-{tag}.so"
    if out.exists():
        return out
    BUILD_DIR.mkdir(parents=True, exist_ok=True)
    lib = _mujoco_library()
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=str(BUILD_DIR))
    os.close(fd)
    cc = os.environ.get("CC", "cc")
    cmd = [cc, "-O2", "-shared", "-fPIC", "-I", str(pkg / "include"), str(TICK_SOURCE), "-o", tmp,
           str(lib), f"-Wl,-rpath,{pkg}", "-lm"]
    try:
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        os.replace(tmp, out)  # atomic: parallel workers may build it at once
    except FileNotFoundError:
        raise InputError("mujoco", "engine", f"the MuJoCo adapter builds {TICK_SOURCE.name} with a C compiler, "
                         f"and there is none ({cc!r}; set CC)") from None
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"building {TICK_SOURCE.name} failed: {exc.stderr.strip()}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out


def tick_library():
    """The loaded C loop (built first if needed) and its cffi handle."""
    global _declared, _lib
    if not _declared:
        _ffi.cdef(_cdef())
        _declared = True
    if _lib is None:
        _lib = _ffi.dlopen(str(build_tick_library()))
    return _lib, _ffi


def _view(ffi, field) -> np.ndarray:
    """A float64/int32 numpy view of a struct array field (live: it changes as the C loop writes)."""
    dtype = np.float64 if ffi.typeof(field).item.cname == "double" else np.int32
    return np.frombuffer(ffi.buffer(field), dtype=dtype)


class MujocoSim:
    """One robot on one floor in MuJoCo (the "mujoco" :class:`quadsim.sim.engine.Engine`).

    Parameters as :class:`quadsim.sim.pybullet_engine.Sim`'s; ``gui`` is refused (no viewer here).
    """

    def __init__(self, robot: Robot, *, urdf_text: str | None = None, physics_hz: float = DEFAULT_PHYSICS_HZ,
                 floor: FloorSpec | None = None, gui: bool = False, fixed_base: bool = False,
                 mass_scale: float = 1.0, com_offset_mm=(0.0, 0.0, 0.0), servo: ServoParams | None = None,
                 base_pos_m=(0.0, 0.0, 0.5), solver_iterations: int = SOLVER_ITERATIONS,
                 contact_sampling: str = DEFAULT_CONTACT_SAMPLING, solref=SOLREF, solimp=SOLIMP,
                 impratio: float = IMPRATIO, noslip_iterations: int = NOSLIP_ITERATIONS, contact_dims=None,
                 self_collision: bool = True):
        if contact_sampling not in CONTACT_SAMPLING:
            raise ValueError(f"contact_sampling must be one of {CONTACT_SAMPLING}, got {contact_sampling!r}")
        if gui:
            raise InputError("mujoco", "gui", "the mujoco engine has no viewer here; use --engine pybullet for --gui")
        self.robot = robot
        self.engine = "mujoco"
        self.self_collision = bool(self_collision)
        self.contact_sampling = contact_sampling
        self.physics_hz = float(physics_hz)
        self.dt = 1.0 / self.physics_hz
        self.floor = floor or FloorSpec(robot.floor_friction, robot.floor_spinning_friction,
                                        robot.floor_rolling_friction)
        self.servo = servo or ServoParams.from_robot(robot)
        self._lib, self._ffi = tick_library()
        spec = self._spec(urdf_text, com_offset_mm, base_pos_m, fixed_base, mass_scale, solver_iterations,
                          solref, solimp, impratio, noslip_iterations, contact_dims, self_collision)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._index(fixed_base)
        self._renderer = None

    # ---- construction --------------------------------------------------------------------------
    def _spec(self, urdf_text, com_offset_mm, base_pos_m, fixed_base, mass_scale, iterations, solref, solimp,
              impratio, noslip_iterations, contact_dims, self_collision) -> "mujoco.MjSpec":
        text = urdf_text if urdf_text is not None else URDF_FILE.read_text()
        off = np.asarray(com_offset_mm, dtype=float)
        if np.any(off != 0.0):
            text = shift_base_com(text, off)
        text, n = re.subn(r"(<robot\b[^>]*>)", lambda mt: mt.group(1) + COMPILER_BLOCK, text, count=1)
        if n != 1:
            raise ValueError("no <robot> element in the URDF")
        spec = mujoco.MjSpec.from_string(text)
        opt = spec.option
        opt.timestep = self.dt
        opt.gravity = [0.0, 0.0, -9.81]
        opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        opt.impratio = float(impratio)
        opt.iterations = int(iterations)
        opt.tolerance = SOLVER_TOLERANCE
        opt.noslip_iterations = int(noslip_iterations)
        opt.integrator = mujoco.mjtIntegrator.mjINT_EULER  # the law is explicit, as in pybullet
        base = spec.body("base_link")
        base.pos = list(base_pos_m)
        if not fixed_base:
            base.add_freejoint(name="base_free")
        if mass_scale != 1.0:
            for b in spec.bodies:
                if b.name == "world":
                    continue
                b.mass = b.mass * mass_scale
                b.inertia = np.asarray(b.inertia) * mass_scale
                b.fullinertia = np.asarray(b.fullinertia) * mass_scale
        arm = self.servo.armature_kgm2
        for j in spec.joints:
            if j.type == mujoco.mjtJoint.mjJNT_HINGE:
                j.armature = arm
        f = self.floor
        condim = (6 if f.rolling_friction > 0 else (4 if f.spinning_friction > 0 else 3)) if contact_dims is None else contact_dims
        for g in spec.geoms:
            g.solref = list(solref)
            g.solimp = list(solimp)
            if not self_collision:  # robot geoms meet the floor only: contype 2 & conaffinity 1 is 0
                g.contype, g.conaffinity = 2, 1
        feet = []
        for leg in LEG_NAMES:
            (g,) = spec.body(f"{leg}_foot").geoms
            g.name = f"{leg}_foot_sphere"
            feet.append(g.name)
        # A link never touches its parent (their shapes meet at the joint by construction). MuJoCo's own
        # filter misses that when the base is fixed to the world, so every such pair is excluded by name.
        for b in spec.bodies:
            if b.name not in ("world", "base_link"):
                spec.add_exclude(bodyname1=b.parent.name, bodyname2=b.name)
        world = spec.worldbody
        if f.bump_height_mm > 0.0:
            n = int(round(HEIGHTFIELD_SIZE_M / HEIGHTFIELD_CELL_M)) + 1
            h = heightfield_heights(f.bump_height_mm, f.bump_seed, n)
            hmax = float(h.max())
            half = 0.5 * HEIGHTFIELD_CELL_M * (n - 1)
            spec.add_hfield(name="floor_bumps", nrow=n, ncol=n, size=[half, half, hmax, HEIGHTFIELD_BASE_M],
                            userdata=(h / hmax).reshape(-1).tolist())
            floor_geom = world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="floor_bumps")
            self.floor_z_max_m = hmax
        else:
            floor_geom = world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0])
            self.floor_z_max_m = 0.0
        # The floor's friction governs every contact with it (priority), as pybullet's combination
        # with friction-1 feet does.
        floor_geom.rgba = [0.75, 0.75, 0.72, 1.0]
        world.add_light(pos=[0.0, 0.0, 2.0], dir=[0.0, 0.0, -1.0])  # for GIF frames only
        floor_geom.friction = [f.friction, f.spinning_friction, f.rolling_friction]
        floor_geom.condim = condim
        floor_geom.priority = 1
        floor_geom.solref = list(solref)
        floor_geom.solimp = list(solimp)
        # Foot-floor contacts are explicit pairs: detected up to FOOT_PROBE_M away (gap, MuJoCo's extra
        # detection buffer), force-free until they touch (margin 0), as pybullet's near points are.
        for leg, name in zip(LEG_NAMES, feet):
            spec.add_exclude(bodyname1="world", bodyname2=f"{leg}_foot")
            spec.add_pair(geomname1="floor", geomname2=name, condim=condim, margin=0.0, gap=FOOT_PROBE_M,
                          friction=[f.friction, f.friction, f.spinning_friction, f.rolling_friction, f.rolling_friction],
                          solref=list(solref), solimp=list(solimp))
        return spec

    def _index(self, fixed_base: bool) -> None:
        m, ffi = self.model, self._ffi
        bid = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)  # noqa: E731
        self.base_id = bid("base_link")
        robot_bodies = list(range(self.base_id, m.nbody))  # the robot is the world's only subtree
        names = {b: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in robot_bodies}
        self.link_names = names  # {body id: link name}, base first, URDF order
        self.link_masses_kg = np.array([m.body_mass[b] for b in robot_bodies])
        self.total_mass_kg = float(self.link_masses_kg.sum())
        self.foot_bodies = [bid(f"{leg}_foot") for leg in LEG_NAMES]
        others = [b for b in robot_bodies if b not in self.foot_bodies]
        self.other_link_names = [names[b] for b in others]
        # Link pairs that may touch: every pair but a link and its parent, in link order (base first).
        parent = {b: int(m.body_parentid[b]) for b in robot_bodies}
        self.self_pairs = [(a, b) for i, a in enumerate(robot_bodies) for b in robot_bodies[i + 1:]
                           if parent[b] != a and parent[a] != b]
        self.self_pair_names = [(names[a], names[b]) for a, b in self.self_pairs]
        if len(self.self_pairs) > _CONSTANTS["QS_MAXPAIR"]:
            raise ValueError(f"{len(self.self_pairs)} link pairs: the C loop holds {_CONSTANTS['QS_MAXPAIR']}")
        if len(others) > _CONSTANTS["QS_MAXOTHER"]:
            raise ValueError(f"{len(others)} links: the C loop holds {_CONSTANTS['QS_MAXOTHER']}")
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{leg}_{jn}_joint")
                  for leg in LEG_NAMES for jn in JOINT_NAMES]
        s = ffi.new("qs_tick_t *")
        for k, j in enumerate(joints):
            s.qadr[k] = int(m.jnt_qposadr[j])
            s.dadr[k] = int(m.jnt_dofadr[j])
        for k, b in enumerate(self.foot_bodies):
            s.foot_body[k] = b
        s.base_body = self.base_id
        s.ngeom = m.ngeom
        foot_of = {b: k for k, b in enumerate(self.foot_bodies)}
        other_of = {b: k for k, b in enumerate(others)}
        body = m.geom_bodyid
        self._geom_foot = ffi.new("int[]", [foot_of.get(int(b), -1) for b in body])
        self._geom_other = ffi.new("int[]", [other_of.get(int(b), -1) for b in body])
        self._geom_floor = ffi.new("int[]", [1 if int(b) == 0 else 0 for b in body])
        s.geom_foot, s.geom_other, s.geom_floor = self._geom_foot, self._geom_other, self._geom_floor
        slot = np.full((m.nbody, m.nbody), -1, dtype=np.int32)
        for k, (a, b) in enumerate(self.self_pairs):
            slot[a, b] = slot[b, a] = k
        self._pair_slot = ffi.new("int[]", slot.reshape(-1).tolist())
        s.pair_slot, s.nbody, s.npair = self._pair_slot, m.nbody, len(self.self_pairs)
        sv = self.servo
        s.td = sv.derivative_time_s
        s.hdb = 0.5 * sv.deadband_rad
        s.ib = 1.0 / proportional_band_rad(sv)
        s.iw = 1.0 / sv.no_load_speed_rad_s
        s.probe = 1 if self.contact_sampling == "interval" else 0
        s.law_on = 0
        self._s = s
        self._n_other = len(others)
        self._maddr = ffi.cast("void *", m._address)
        self._daddr = ffi.cast("void *", self.data._address)
        v = lambda name: _view(ffi, getattr(s, name))  # noqa: E731
        self._v = {name: v(name) for name in (
            "target", "tau_max", "seen_foot", "seen_point", "seen_other", "last_tau", "q", "qd", "base_pos",
            "base_quat", "base_lin", "base_ang", "com", "foot_pos", "foot_vel", "foot_quat", "contact", "point",
            "normal_force", "friction", "gap", "other", "seen_self", "self_now")}
        self._v["seen_self"][:] = -1.0
        self._free = not fixed_base
        mujoco.mj_forward(m, self.data)
        self._lib.qs_read(self._maddr, self._daddr, s)

    # ---- state setting -------------------------------------------------------------------------
    def reset_state(self, base_pos_m, base_yaw_rad: float, q, base_lin_vel_m_s=(0.0, 0.0, 0.0)) -> None:
        """Place base_link's origin at ``base_pos_m`` with yaw, joints at ``q`` (4, 3) at rest, the base
        moving at ``base_lin_vel_m_s`` (3,) m/s without turning."""
        m, d, s = self.model, self.data, self._s
        mujoco.mj_resetData(m, d)
        if self._free:
            adr = int(m.jnt_qposadr[0])
            half = 0.5 * float(base_yaw_rad)
            d.qpos[adr:adr + 3] = np.asarray(base_pos_m, dtype=float)
            d.qpos[adr + 3:adr + 7] = [np.cos(half), 0.0, 0.0, np.sin(half)]
        qa = [s.qadr[k] for k in range(12)]
        d.qpos[qa] = np.asarray(q, dtype=float).reshape(-1)
        d.qvel[:] = 0.0
        if self._free:
            d.qvel[int(m.jnt_dofadr[0]):int(m.jnt_dofadr[0]) + 3] = np.asarray(base_lin_vel_m_s, dtype=float)
        self._v["last_tau"][:] = 0.0
        self._v["seen_foot"][:] = 0
        self._v["seen_other"][:] = 0
        self._v["seen_self"][:] = -1.0
        mujoco.mj_forward(m, d)
        self._lib.qs_read(self._maddr, self._daddr, s)

    def command_servos(self, target_rad, max_torque_nm) -> None:
        """Servo targets (4, 3) rad and torque limits (4, 3) N m, held until the next call (50 Hz)."""
        self._v["target"][:] = np.asarray(target_rad, dtype=float).reshape(-1)
        self._v["tau_max"][:] = np.asarray(max_torque_nm, dtype=float).reshape(-1)
        self._s.law_on = 1

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps, :func:`quadsim.model.servo.servo_torque_nm` recomputed at each (in C)."""
        if n > 0:
            self._lib.qs_step(self._maddr, self._daddr, self._s, int(n))

    # ---- named quantities ----------------------------------------------------------------------
    def base_state(self):
        """(base_link origin (3,) m, quaternion xyzw (4,), CoM linear velocity (3,) m/s, angular (3,) rad/s)."""
        v = self._v
        return v["base_pos"].copy(), v["base_quat"].copy(), v["base_lin"].copy(), v["base_ang"].copy()

    def joint_state(self):
        """(angles (4, 3) rad, velocities (4, 3) rad/s, servo torques of the last step (4, 3) N m)."""
        v = self._v
        return v["q"].reshape(4, 3).copy(), v["qd"].reshape(4, 3).copy(), v["last_tau"].reshape(4, 3).copy()

    def link_states(self):
        """(whole-robot CoM (3,) m, foot origins (4, 3) m, foot velocities (4, 3) m/s, foot orientations
        (4, 4) quaternion xyzw), world frame."""
        v = self._v
        return (v["com"].copy(), v["foot_pos"].reshape(4, 3).copy(), v["foot_vel"].reshape(4, 3).copy(),
                v["foot_quat"].reshape(4, 4).copy())

    def contacts(self, foot_pos_m=None):
        """Per-foot contacts and the (L,) bool floor contact flags of the other links (order
        ``other_link_names``), with the rules of :meth:`quadsim.sim.pybullet_engine.Sim.contacts`: a contact touches when
        it penetrates or carries force; the feet report the floor up to FOOT_PROBE_M away without force."""
        v = self._v
        touched = v["contact"].astype(bool)
        point = np.zeros((4, 3))
        if foot_pos_m is not None:
            point[:, :2] = np.asarray(foot_pos_m)[:, :2]
        pts = v["point"].reshape(4, 3)
        point[touched] = pts[touched]
        gap = v["gap"].copy()
        gap[gap < -0.5] = NO_FLOOR_GAP_M  # -1: no point reported
        other = v["other"][:self._n_other].astype(bool)
        seen, seen_point = touched.copy(), point.copy()
        if self.contact_sampling == "interval":
            extra = v["seen_foot"].astype(bool) & ~touched
            seen |= extra
            seen_point[extra] = v["seen_point"].reshape(4, 3)[extra]
            other = other | v["seen_other"][:self._n_other].astype(bool)
        fc = FootContacts(touched, point, v["normal_force"].copy(), v["friction"].reshape(4, 3).copy(), gap,
                          seen, seen_point)
        return fc, other

    def self_contacts(self) -> list:
        """Link-link contacts: [(link_a, link_b, depth_mm)], one per touching pair, in ``self_pair_names``
        order, depth the deepest penetration (mm, >= 0). With ``contact_sampling`` "interval", a pair
        that touched at any physics step of the last :meth:`step` call, at its deepest; with "instant",
        at the last physics step. Empty without ``self_collision``."""
        n, v = len(self.self_pairs), self._v
        depth = v["self_now"][:n]
        if self.contact_sampling == "interval":
            depth = np.maximum(depth, v["seen_self"][:n])
        return [(*self.self_pair_names[k], 1000.0 * float(depth[k])) for k in np.flatnonzero(depth >= 0.0)]

    def self_clearance_mm(self, within_mm: float = 20.0) -> np.ndarray:
        """(P,) least distance (mm) between the collision shapes of each pair of ``self_pair_names`` at
        the current state (< 0: penetration depth), ``within_mm`` where they are farther apart than
        that. A geometric query: it works whether or not ``self_collision`` simulates the contacts."""
        m, d, lim = self.model, self.data, float(within_mm) / 1000.0
        geoms = {b: [g for g in range(m.ngeom) if m.geom_bodyid[g] == b] for b in self.link_names}
        out = np.full(len(self.self_pairs), float(within_mm))
        for i, (a, b) in enumerate(self.self_pairs):
            best = min((mujoco.mj_geomDistance(m, d, ga, gb, lim, None) for ga in geoms[a] for gb in geoms[b]),
                       default=lim)
            if best < lim:
                out[i] = 1000.0 * best
        return out

    def set_pose(self, base_pos_m, base_quat_xyzw, q) -> None:
        """Put the robot in a pose without stepping: base_link origin (3,) m, orientation (4,) xyzw,
        joints ``q`` (4, 3) rad (URDF joint positions), for geometric queries of a logged state."""
        m, d, s = self.model, self.data, self._s
        if self._free:
            adr = int(m.jnt_qposadr[0])
            x, y, z, w = (float(v) for v in base_quat_xyzw)
            d.qpos[adr:adr + 3] = np.asarray(base_pos_m, dtype=float)
            d.qpos[adr + 3:adr + 7] = [w, x, y, z]
        d.qpos[[s.qadr[k] for k in range(12)]] = np.asarray(q, dtype=float).reshape(-1)
        mujoco.mj_kinematics(m, d)

    def render_rgb(self, width: int = 320, height: int = 240, target_m=None) -> np.ndarray:
        """(H, W, 3) uint8 frame from MuJoCo's renderer (needs an OpenGL context: EGL or OSMesa)."""
        if self._renderer is None:
            try:
                self._renderer = mujoco.Renderer(self.model, height, width)
            except Exception as exc:  # noqa: BLE001 - no GL on this machine: one clear line
                raise InputError("mujoco", "record", f"no OpenGL context for MuJoCo's renderer ({exc}); "
                                 "set MUJOCO_GL=egl or osmesa, or record with --engine pybullet") from None
        cam = mujoco.MjvCamera()
        cam.lookat[:] = list(target_m) if target_m is not None else [0.0, 0.0, 0.0]
        cam.distance, cam.azimuth, cam.elevation = 0.55, 45.0 + 90.0, -30.0
        self._renderer.update_scene(self.data, cam)
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.model = self.data = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
