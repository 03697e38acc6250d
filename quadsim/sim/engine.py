"""The physics engines' common face: what an adapter provides, and how one is made by name.

Two adapters, one module each, own their engine's calls: :class:`quadsim.sim.pybullet_engine.Sim` (PyBullet, the
default) and :class:`quadsim.sim.mujoco_engine.MujocoSim` (MuJoCo, the ``[mujoco]`` extra, imported only
when asked for). Everything else (episode, serve, benchmarks, tests) uses only what :class:`Engine`
names, so every verdict can be checked in both.

The floor, the contact record and the rest both adapters share are in :mod:`quadsim.sim.world`
(also importable from here).

World frame: URDF/REP-103 (x forward at the start, y left, z up), metres, kilograms, seconds, newtons.
Joint arrays are (4, 3): leg order RF RB LF LB, joint order coxa, femur, tibia. Quaternions x y z w.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from quadsim.common.errors import InputError
from quadsim.sim.world import (CONTACT_SAMPLING, DEFAULT_CONTACT_SAMPLING, HEIGHTFIELD_CELL_M,  # noqa: F401 - shared names
                               HEIGHTFIELD_SIZE_M, NO_FLOOR_GAP_M, FloorSpec, FootContacts, heightfield_heights,
                               shift_base_com)

ENGINES = ("pybullet", "mujoco")
DEFAULT_ENGINE = "pybullet"
MUJOCO_EXTRA_HINT = "pip install 'quadsim[mujoco]'"


@runtime_checkable
class Engine(Protocol):
    """One robot on one floor in one engine: what the episode, the link server, the benchmarks and
    the tests use. Construction: ``make_sim(engine, robot, urdf_text=, physics_hz=, floor=, gui=,
    fixed_base=, mass_scale=, com_offset_mm=, servo=, base_pos_m=, contact_sampling=, self_collision=)``
    (``self_collision``: links collide with each other, a link and its parent excepted; default on)."""

    engine: str               # "pybullet" or "mujoco"
    physics_hz: float
    dt: float                 # physics step, s
    contact_sampling: str
    total_mass_kg: float
    link_masses_kg: np.ndarray  # (L+1,) base first, then the links in URDF joint order
    link_names: dict           # {engine's link index: name}, in link_masses_kg's order
    other_link_names: list     # the non-foot links, base first (order of contacts()' second value)
    self_pair_names: list      # [(link_a, link_b)]: the link pairs that may touch (not parent and child)
    floor_z_max_m: float       # the floor's highest point (0 on a plane)

    def reset_state(self, base_pos_m, base_yaw_rad: float, q, base_lin_vel_m_s=(0.0, 0.0, 0.0)) -> None:
        """base_link's origin at ``base_pos_m`` (3,) m with yaw (rad), joints at ``q`` (4, 3) rad at rest,
        the base moving at ``base_lin_vel_m_s`` (3,) m/s without turning."""

    def command_servos(self, target_rad, max_torque_nm) -> None:
        """Servo targets (4, 3) rad and torque limits (4, 3) N m, held until the next call (50 Hz)."""

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps with :func:`quadsim.model.servo.servo_torque_nm` at every one."""

    def base_state(self) -> tuple:
        """(base_link origin (3,) m, quaternion xyzw (4,), CoM linear velocity (3,) m/s, angular (3,) rad/s)."""

    def joint_state(self) -> tuple:
        """(angles (4, 3) rad, velocities (4, 3) rad/s, servo torques of the last step (4, 3) N m)."""

    def link_states(self) -> tuple:
        """(whole-robot CoM (3,) m, foot origins (4, 3) m, foot velocities (4, 3) m/s, foot quaternions (4, 4))."""

    def contacts(self, foot_pos_m=None) -> tuple:
        """(:class:`FootContacts`, (L,) bool floor contact of each of ``other_link_names``)."""

    def self_contacts(self) -> list:
        """Link-link contacts: [(link_a, link_b, depth_mm)], one per touching pair in ``self_pair_names``
        order, the deepest penetration (mm, >= 0) of the tick (its last step with "instant" sampling)."""

    def render_rgb(self, width: int = 320, height: int = 240, target_m=None) -> np.ndarray:
        """(H, W, 3) uint8 frame of the robot, camera looking at ``target_m``."""

    def close(self) -> None:
        """Free the engine's resources; the object is unusable afterwards."""

    def __enter__(self): ...

    def __exit__(self, *exc): ...


def check_engine(engine, source: str = "engine") -> str:
    """``engine`` if it is one of :data:`ENGINES` (None: the default), else an InputError naming ``source``."""
    name = DEFAULT_ENGINE if engine is None else engine
    if name not in ENGINES:
        raise InputError(source, "engine", f"unknown engine {name!r}; known: {', '.join(ENGINES)}")
    if name == "mujoco":
        mujoco_module(source)
    return name


def mujoco_module(source: str = "engine"):
    """The MuJoCo adapter module, imported now; InputError naming the extra when mujoco is missing."""
    try:
        from quadsim.sim import mujoco_engine
    except ImportError as exc:
        if exc.name != "mujoco":
            raise
        raise InputError(source, "engine", f"mujoco is not installed; {MUJOCO_EXTRA_HINT}") from None
    return mujoco_engine


def make_sim(engine, robot, **kw) -> Engine:
    """The adapter of ``engine`` ("pybullet" or "mujoco"; None: pybullet) for ``robot`` (keywords: see :class:`Engine`)."""
    name = check_engine(engine)
    if name == "mujoco":
        return mujoco_module().MujocoSim(robot, **kw)
    from quadsim.sim.pybullet_engine import Sim
    return Sim(robot, **kw)
