"""Synthetic episode logs with known answers, for testing the analysis and reports without physics.

:class:`SyntheticEpisode` scripts a quadruped on flat ground at the control rate: the feet are points
on the floor (mm, world ground plane: x forward, y left), the CoM moves on straight lines, and each
gait step is one call. Normal forces share the robot's weight equally between the feet down; friction
forces are zero unless a step asks for a given friction-cone use. Nothing here is physics: it is a
way to write down an episode whose margins, slips and intervals can be worked out by hand.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from quadsim.sim.log import EpisodeLog

from analysis.support import LEG_LABELS

G_M_S2 = 9.81
FOOT_RADIUS_MM = 4.0
SQUARE_FEET_MM = ((60.0, -60.0), (-60.0, -60.0), (60.0, 60.0), (-60.0, 60.0))  # RF, RB, LF, LB


def _leg_index(leg) -> int:
    if isinstance(leg, int):
        return leg
    return LEG_LABELS.index(str(leg).upper())


class SyntheticEpisode:
    """Build an :class:`EpisodeLog` tick by tick. All positions mm, angles deg, times in ticks."""

    def __init__(self, feet_xy_mm=SQUARE_FEET_MM, com_xy_mm=(0.0, 0.0), com_height_mm=60.0,
                 base_height_mm=60.0, mass_kg=0.3, mu=0.4, control_hz=50.0, gait="turn",
                 variant="synthetic", amount=0.0, commanded=0.0, params=None,
                 link_names=("base_link", "rf_tibia")):
        self.feet = np.array(feet_xy_mm, dtype=float).reshape(4, 2)
        self.com = np.array([*com_xy_mm, com_height_mm], dtype=float)
        self.base_z = float(base_height_mm)
        self.rpy = np.zeros(3)  # deg
        self.mass_kg = float(mass_kg)
        self.mu = float(mu)
        self.dt = 1.0 / control_hz
        self.link_names = list(link_names)
        self.meta = {
            "robot_file": "synthetic", "total_mass_kg": self.mass_kg, "friction": self.mu,
            "physics_hz": 240.0, "control_hz": float(control_hz), "seed": 0, "gait": gait,
            "amount": amount, "variant": variant, "params": dict(params or {"speed": 1.0}),
            "link_names": self.link_names, "commanded": commanded, "scenario": None,
            "controller": "python",
        }
        self.rows: list[dict] = []
        self.n_steps = 0

    # -- one tick -------------------------------------------------------------------------------
    def _tick(self, moving, step, stance, contact, foot_z_mm, friction_use, body_contact):
        contact = np.asarray(contact, dtype=bool)
        n_down = int(contact.sum())
        fn = np.where(contact, self.mass_kg * G_M_S2 / max(n_down, 1), 0.0)
        fr = np.zeros((4, 3))
        for f, use in friction_use.items():
            fr[f, 0] = use * self.mu * fn[f]
        bcl = np.zeros(len(self.link_names), dtype=bool)
        if body_contact:
            bcl[0] = True
        self.rows.append(dict(
            t_s=(len(self.rows) + 1) * self.dt, moving=moving, step_index=step,
            planned_stance=np.asarray(stance, dtype=bool), foot_contact=contact,
            feet=self.feet.copy(), foot_z_mm=np.asarray(foot_z_mm, dtype=float), com=self.com.copy(),
            base_z=self.base_z, rpy=self.rpy.copy(), fn=fn, fr=fr, body_contact=bool(body_contact), bcl=bcl,
        ))

    # -- script ---------------------------------------------------------------------------------
    def stand(self, ticks: int, friction_use=None):
        """All four feet down, nothing moves, no step (idle)."""
        for _ in range(ticks):
            self._tick(-1, -1, np.ones(4, bool), np.ones(4, bool), np.full(4, FOOT_RADIUS_MM),
                       {_leg_index(k): v for k, v in (friction_use or {}).items()}, False)
        return self

    def _step(self, moving, ticks, to_xy_mm, com_to_xy_mm, com_to_height_mm, slide_mm, friction_use,
              body_contact, rpy_to_deg, base_to_height_mm, yaw_by_deg, airborne_ticks):
        step = self.n_steps
        self.n_steps += 1
        start_feet = self.feet.copy()
        end_feet = self.feet.copy()
        if moving < 4 and to_xy_mm is not None:
            end_feet[moving] = to_xy_mm
        for k, d in (slide_mm or {}).items():
            end_feet[_leg_index(k)] += np.asarray(d, dtype=float)
        start_com = self.com.copy()
        end_com = self.com.copy()
        if com_to_xy_mm is not None:
            end_com[:2] = com_to_xy_mm
        if com_to_height_mm is not None:
            end_com[2] = com_to_height_mm
        start_rpy = self.rpy.copy()
        end_rpy = self.rpy.copy()
        if rpy_to_deg is not None:
            end_rpy[:2] = rpy_to_deg
        end_rpy[2] += yaw_by_deg
        start_z = self.base_z
        end_z = start_z if base_to_height_mm is None else float(base_to_height_mm)
        fu = {_leg_index(k): v for k, v in (friction_use or {}).items()}
        stance = np.ones(4, bool)
        if moving < 4:
            stance[moving] = False
        air = ticks - 1 if airborne_ticks is None else airborne_ticks
        for i in range(ticks):
            s = (i + 1) / ticks
            self.feet = start_feet + s * (end_feet - start_feet)
            self.com = start_com + s * (end_com - start_com)
            self.rpy = start_rpy + s * (end_rpy - start_rpy)
            self.base_z = start_z + s * (end_z - start_z)
            contact = stance.copy()
            foot_z = np.full(4, FOOT_RADIUS_MM)
            if moving < 4:
                # The moving foot is in the air for the first ``air`` ticks and touches down after.
                contact[moving] = i >= air
                if i < air:
                    foot_z[moving] += 20.0 * (1.0 - (2.0 * s - 1.0) ** 2)
            bc = body_contact if isinstance(body_contact, bool) else (i in body_contact)
            self._tick(moving, step, stance, contact, foot_z, fu, bc)
        return self

    def leg_step(self, leg, ticks: int, to_xy_mm=None, com_to_xy_mm=None, com_to_height_mm=None,
                 slide_mm=None, friction_use=None, body_contact=False, rpy_to_deg=None,
                 base_to_height_mm=None, airborne_ticks=None):
        """Leg ``leg`` ("RF".. or 0..3) steps to ``to_xy_mm`` over ``ticks`` ticks (in the air for
        ``airborne_ticks``, default all but the last). ``slide_mm`` {leg: (dx, dy)} drags stance feet
        linearly over the step; ``friction_use`` {leg: use} sets |F_t| / (mu F_n) of stance feet;
        ``body_contact`` is a bool or a set of tick offsets within the step."""
        return self._step(_leg_index(leg), ticks, to_xy_mm, com_to_xy_mm, com_to_height_mm, slide_mm,
                          friction_use, body_contact, rpy_to_deg, base_to_height_mm, 0.0, airborne_ticks)

    def body_step(self, ticks: int, com_to_xy_mm=None, yaw_by_deg=0.0, slide_mm=None, friction_use=None,
                  body_contact=False, rpy_to_deg=None, base_to_height_mm=None, com_to_height_mm=None):
        """The whole body moves (all feet down): CoM to ``com_to_xy_mm``, yaw by ``yaw_by_deg``."""
        return self._step(4, ticks, None, com_to_xy_mm, com_to_height_mm, slide_mm, friction_use,
                          body_contact, rpy_to_deg, base_to_height_mm, yaw_by_deg, 0)

    # -- result ---------------------------------------------------------------------------------
    def build(self) -> EpisodeLog:
        r = self.rows
        n = len(r)
        feet = np.array([x["feet"] for x in r]) / 1000.0
        foot_z = np.array([x["foot_z_mm"] for x in r]) / 1000.0
        foot_pos = np.concatenate([feet, foot_z[..., None]], axis=-1)
        contact_pt = np.concatenate([feet, np.zeros((n, 4, 1))], axis=-1)
        com = np.array([x["com"] for x in r]) / 1000.0
        rpy = np.radians(np.array([x["rpy"] for x in r]))
        base_pos = np.concatenate([com[:, :2], np.array([x["base_z"] for x in r])[:, None] / 1000.0], axis=1)
        quat = Rotation.from_euler("xyz", rpy).as_quat() if n else np.zeros((0, 4))
        t = np.array([x["t_s"] for x in r])

        def vel(p):
            v = np.zeros_like(p)
            if n > 1:
                v[1:] = np.diff(p, axis=0) / self.dt
            return v

        arrays = dict(
            t_s=t,
            q_cmd_rad=np.zeros((n, 4, 3)), q_meas_rad=np.zeros((n, 4, 3)), joint_torque_nm=np.zeros((n, 4, 3)),
            base_pos_m=base_pos, base_quat_xyzw=quat, base_rpy_rad=rpy,
            base_lin_vel_m_s=vel(base_pos), base_ang_vel_rad_s=vel(rpy), com_m=com,
            foot_pos_m=foot_pos, foot_vel_m_s=vel(foot_pos),
            foot_quat_xyzw=np.array([x.get("foot_quat", [[0.0, 0.0, 0.0, 1.0]] * 4) for x in r]).reshape(n, 4, 4),
            foot_contact=np.array([x["foot_contact"] for x in r], dtype=bool).reshape(n, 4),
            foot_contact_point_m=contact_pt,
            foot_normal_force_n=np.array([x["fn"] for x in r]).reshape(n, 4),
            foot_friction_n=np.array([x["fr"] for x in r]).reshape(n, 4, 3),
            body_contact=np.array([x["body_contact"] for x in r], dtype=bool),
            body_contact_links=np.array([x["bcl"] for x in r], dtype=bool).reshape(n, len(self.link_names)),
            moving=np.array([x["moving"] for x in r], dtype=int),
            step_index=np.array([x["step_index"] for x in r], dtype=int),
            planned_stance=np.array([x["planned_stance"] for x in r], dtype=bool).reshape(n, 4),
            foot_target_mm=np.zeros((n, 4, 3)),
        )
        return EpisodeLog(arrays=arrays, meta=dict(self.meta))


def thesis_like_turn_log() -> EpisodeLog:
    """A small synthetic 'turn' with the thesis' flaws, used by the golden report test.

    Square stance, RB lifts with the CoM on the diagonal (margin 0) and the body sags onto it so the
    CoM ends 2 mm outside; LF slides 6 mm outwards while RF steps; RF and LF step; the body rotates
    30 deg of the 45 commanded, the belly touches the floor during the body move.
    """
    ep = SyntheticEpisode(gait="turn", amount=45.0, commanded=45.0, variant="synthetic_thesis",
                          params={"speed": 2.0, "maxTurnAtOnce_deg": 45.0})
    ep.stand(3)
    # RB lifts: CoM starts on the RF-LB diagonal and drifts 2 mm (perpendicular) towards RB.
    drift = 2.0 / np.sqrt(2.0)
    ep.leg_step("RB", 8, to_xy_mm=(-75.0, -40.0), com_to_xy_mm=(-drift, -drift), rpy_to_deg=(4.0, 3.0))
    ep.leg_step("RF", 8, to_xy_mm=(75.0, -40.0), com_to_xy_mm=(0.0, 0.0), slide_mm={"LF": (6.0, 0.0)},
                friction_use={"LF": 0.95}, rpy_to_deg=(0.0, 0.0))
    ep.leg_step("LF", 8, to_xy_mm=(40.0, 75.0))
    ep.leg_step("LB", 8, to_xy_mm=(-40.0, 75.0))
    ep.body_step(6, yaw_by_deg=30.0, body_contact={2, 3}, base_to_height_mm=45.0)
    ep.stand(3)
    return ep.build()
