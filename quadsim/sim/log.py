"""The episode log: what one simulated episode recorded, at the control rate (50 Hz).

This is the contract between the simulation (``quadsim.sim.pybullet_engine`` / ``quadsim.sim.episode``) and the analysis
(``analysis``). It is plain numpy arrays, so the analysis is tested on synthetic logs without pybullet.

Frames and units (names carry the unit):
- world frame: URDF/REP-103 world, x forward at the start, y left, z up; the robot starts at the
  origin with yaw 0, so ground-plane coordinates (mm) are ``1000 * world[..., :2]``.
- ``*_m`` metres, ``*_m_s`` m/s, ``*_rad`` rad, ``*_n`` newtons, ``*_nm`` newton metres.
- leg axis of length 4 is always RF, RB, LF, LB.

Arrays (N = number of control ticks; sample k is taken at the end of tick k, time ``t_s[k]``):

    t_s                    (N,)       s
    q_cmd_rad              (N,4,3)    servo angles the controller commanded (firmware angles)
    q_meas_rad             (N,4,3)    measured URDF joint positions
    joint_torque_nm        (N,4,3)    applied joint motor torque
    base_pos_m             (N,3)      base_link origin, world
    base_quat_xyzw         (N,4)      base_link orientation, world
    base_rpy_rad           (N,3)      roll, pitch, yaw of base_link (yaw unwrapped over time)
    base_lin_vel_m_s       (N,3)
    base_ang_vel_rad_s     (N,3)
    com_m                  (N,3)      whole-robot centre of mass from the link masses, world
    foot_pos_m             (N,4,3)    foot link origin (= foot sphere centre), world
    foot_vel_m_s           (N,4,3)    foot link origin velocity, world
    foot_quat_xyzw         (N,4,4)    foot link orientation, world (how far the round tip has rolled)
    foot_contact           (N,4)      bool, the foot touches the floor
    foot_contact_point_m   (N,4,3)    normal-force weighted mean of its contact points on the floor
                                      (world); the foot position projected on z=0 when no contact
    foot_touched           (N,4)      bool, ``foot_contact``, or (meta ``contact_sampling`` "interval") the foot
                                      touched the floor at any physics step of the tick: what slip counts
    foot_touch_point_m     (N,4,3)    ``foot_contact_point_m``, or the point of its last touching physics step
                                      when only ``foot_touched``
    foot_normal_force_n    (N,4)      sum of contact normal forces (>= 0)
    foot_floor_gap_m       (N,4)      least contactDistance pybullet reports for the foot (m; < 0 in the floor,
                                      > 0 a hover of up to ~0.1 mm that is no contact); 1e-3 when none
    foot_friction_n        (N,4,3)    sum of both lateral friction force vectors, world
    body_contact           (N,)       bool, any non-foot link touches the floor
    body_contact_links     (N,L)      bool, per link in ``meta['link_names']`` (non-foot links)
    self_contact           (N,P)      bool, the pair of links ``meta['self_contact_pairs'][p]`` touch each other
                                      (same sampling as ``body_contact``); only in logs of episodes with
                                      meta ``self_collision`` true
    self_contact_depth_mm  (N,P)      that pair's deepest penetration, mm (0 where no contact); same logs
    moving                 (N,)       int: -1 idle, 0..3 the leg that is stepping, 4 the whole body
    step_index             (N,)       int: index of the gait step (action) being executed, -1 idle
    planned_stance         (N,4)      bool, the controller's stance feet (not stepping)
    foot_target_mm         (N,4,3)    controller's foot targets, thesis frame, body-relative

``meta`` (JSON-serialisable dict): ``robot_file``, ``total_mass_kg``, ``friction``, ``engine`` ("pybullet" or
"mujoco"; a log without it is pybullet's), ``physics_hz``,
``contact_sampling`` ("instant" or "interval"), ``control_hz``, ``seed``, ``gait`` ("turn"/"straight"),
``amount`` (deg or dm), ``variant``, ``params`` (gait parameters dict), ``link_names`` (the L non-foot links), ``commanded`` (deg for
turn, mm for straight), ``scenario`` (dict or None), ``controller`` ("python" or "firmware"),
``foot_radius_mm`` (the round tip's radius, for telling rolling from slip); with link-link contact
simulated, ``self_collision`` (true) and ``self_contact_pairs`` (the P pairs [link_a, link_b]: every
pair of links but a link and its parent). A log without ``self_collision`` says nothing about it.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadsim.common.fileio import write_atomic

ARRAY_FIELDS = (
    "t_s", "q_cmd_rad", "q_meas_rad", "joint_torque_nm", "base_pos_m", "base_quat_xyzw", "base_rpy_rad",
    "base_lin_vel_m_s", "base_ang_vel_rad_s", "com_m", "foot_pos_m", "foot_vel_m_s", "foot_quat_xyzw", "foot_contact",
    "foot_contact_point_m", "foot_touched", "foot_touch_point_m", "foot_normal_force_n", "foot_floor_gap_m", "foot_friction_n", "body_contact", "body_contact_links",
    "moving", "step_index", "planned_stance", "foot_target_mm",
)
# Only in logs of episodes that simulated link-link contact (meta "self_collision").
SELF_CONTACT_FIELDS = ("self_contact", "self_contact_depth_mm")


@dataclass
class EpisodeLog:
    """Arrays of the module docstring in ``arrays`` and the run's ``meta``."""

    arrays: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __getattr__(self, name):
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def save(self, path: str | Path) -> None:
        """Write an ``.npz`` (atomically); meta goes in as JSON."""
        import io

        buf = io.BytesIO()
        np.savez_compressed(buf, __meta__=np.frombuffer(json.dumps(self.meta, sort_keys=True).encode(), dtype=np.uint8),
                            **self.arrays)
        write_atomic(path, buf.getvalue())

    @classmethod
    def load(cls, path: str | Path) -> "EpisodeLog":
        with np.load(path) as z:
            meta = json.loads(bytes(z["__meta__"]).decode())
            arrays = {k: z[k] for k in z.files if k != "__meta__"}
        return cls(arrays=arrays, meta=meta)
