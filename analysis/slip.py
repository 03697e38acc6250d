"""Foot slip and friction use from an episode log.

Slip is measured on the floor: the motion of a foot's contact point (``foot_contact_point_m``, the
normal-force weighted mean of its contact points) while the foot stays in contact. That is what a
robot builder sees as "the feet slid apart". The rounded tip also rolls as the leg changes its
angle (r * dphi, 0.07 mm per degree for the 4 mm tip), which moves the contact point without any
sliding; when the log has the feet's orientations and radius, that rolling is taken out first
(:func:`rolling_corrected_xy_mm`).

Noise floor: the contact point of a foot standing still jitters by micrometres from tick to tick.
Summing |dp| over ticks would turn that jitter into distance, and dropping ticks with |dp| below a
floor would lose a slow drag entirely. We use a dead-band odometer instead: an anchor sits at the
touchdown point; when the contact point is more than ``noise_floor_mm`` from the anchor, the distance
from the anchor is added to the slip and the anchor moves to the point. A foot jittering inside the
floor reads zero; a foot dragged D mm in a straight line reads D mm minus at most the floor, however
slowly it is dragged.

Units: mm, mm/s, N; ground-plane coordinates as in :mod:`analysis.support`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.support import ground_xy_mm

DEFAULT_NOISE_FLOOR_MM = 0.05
DEFAULT_MIN_NORMAL_FORCE_N = 0.02


@dataclass(frozen=True)
class StancePhase:
    """One contiguous run of contact of one foot, ticks ``start..end`` inclusive."""

    foot: int
    start: int
    end: int
    slip_mm: float          # dead-band odometer distance over the phase
    drift_mm: float         # |contact point at the end - at touchdown|
    max_drift_mm: float     # largest |contact point - touchdown point| during the phase
    max_friction_use: float


def runs(mask) -> list[tuple[int, int]]:
    """Contiguous runs of True in a 1-D bool array, as (start, end) inclusive index pairs."""
    m = np.asarray(mask, dtype=bool).astype(np.int8)
    edges = np.diff(np.concatenate([[0], m, [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


def rolling_corrected_xy_mm(contact_xy_mm, foot_quat_xyzw, contact, radius_mm: float) -> np.ndarray:
    """Contact points (N, F, 2) mm with the rolling of the round tips taken out.

    A sphere of radius r that turns by the rotation vector dphi without slipping moves its contact
    point by (dphi x r z)_xy over the floor; that is rolling, not slip. Subtracting the accumulated
    rolling over each stance phase leaves the material slip, which the odometer then measures.
    """
    from scipy.spatial.transform import Rotation

    p = np.asarray(contact_xy_mm, dtype=float).copy()
    q = np.asarray(foot_quat_xyzw, dtype=float)
    c = np.asarray(contact, dtype=bool)
    n, nf = c.shape
    if n < 2:
        return p
    rot = Rotation.from_quat(q.reshape(-1, 4))
    r = rot.as_matrix().reshape(n, nf, 3, 3)
    # World rotation vector of each foot from tick k to k + 1: R_{k+1} R_k^T.
    rel = np.einsum("kfij,kflj->kfil", r[1:], r[:-1])
    dphi = Rotation.from_matrix(rel.reshape(-1, 3, 3)).as_rotvec().reshape(n - 1, nf, 3)
    roll = np.stack([dphi[..., 1] * radius_mm, -dphi[..., 0] * radius_mm], axis=-1)  # dphi x (0, 0, r)
    for f in range(nf):
        for start, end in runs(c[:, f]):
            if end > start:
                p[start + 1:end + 1, f] -= np.cumsum(roll[start:end, f], axis=0)
    return p


def slip_increments_mm(contact_xy_mm, contact, noise_floor_mm: float = DEFAULT_NOISE_FLOOR_MM) -> np.ndarray:
    """Slip distance credited at each tick (mm), shape (N, F), by the dead-band odometer.

    contact_xy_mm: (N, F, 2) contact points (mm); contact: (N, F) bool. The anchor resets at each
    touchdown, so motion in the air is never counted.
    """
    p = np.asarray(contact_xy_mm, dtype=float)
    c = np.asarray(contact, dtype=bool)
    inc = np.zeros(c.shape)
    for f in range(c.shape[1]):
        for start, end in runs(c[:, f]):
            anchor = p[start, f]
            for k in range(start + 1, end + 1):
                step = float(np.hypot(*(p[k, f] - anchor)))
                if step > noise_floor_mm:
                    inc[k, f] = step
                    anchor = p[k, f]
    return inc


def slip_speed_mm_s(contact_xy_mm, contact, dt_s: float) -> np.ndarray:
    """Tangential speed of the contact point over the floor (mm/s), (N, F); 0 unless the foot was in
    contact at both ends of the tick. Raw finite difference, no noise floor."""
    p = np.asarray(contact_xy_mm, dtype=float)
    c = np.asarray(contact, dtype=bool)
    v = np.zeros(c.shape)
    both = c[1:] & c[:-1]
    v[1:] = np.where(both, np.hypot(*(p[1:] - p[:-1]).transpose(2, 0, 1)) / dt_s, 0.0)
    return v


def friction_use(friction_n, normal_n, mu: float, contact=None,
                 min_normal_force_n: float = DEFAULT_MIN_NORMAL_FORCE_N) -> np.ndarray:
    """Friction-cone use |F_t| / (mu F_n), (N, F); 0 where the foot is not in contact or F_n is below
    ``min_normal_force_n`` (a grazing contact's ratio is noise). 1 means sliding (Coulomb); pybullet's
    two independent friction directions allow up to sqrt(2) at the cone's corners.

    friction_n: (N, F, 3) friction force vectors (N); normal_n: (N, F) normal force (N).
    """
    ft = np.linalg.norm(np.asarray(friction_n, dtype=float), axis=-1)
    fn = np.asarray(normal_n, dtype=float)
    ok = fn >= min_normal_force_n
    if contact is not None:
        ok &= np.asarray(contact, dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore"):
        use = np.where(ok, ft / (mu * np.where(ok, fn, 1.0)), 0.0)
    return use


def stance_phases(contact_xy_mm, contact, increments_mm, use) -> list[StancePhase]:
    """Every stance phase of every foot, ordered by (start tick, foot)."""
    p = np.asarray(contact_xy_mm, dtype=float)
    c = np.asarray(contact, dtype=bool)
    out = []
    for f in range(c.shape[1]):
        for start, end in runs(c[:, f]):
            rel = p[start:end + 1, f] - p[start, f]
            drift = np.hypot(rel[:, 0], rel[:, 1])
            out.append(StancePhase(
                foot=f, start=start, end=end,
                slip_mm=float(increments_mm[start:end + 1, f].sum()),
                drift_mm=float(drift[-1]), max_drift_mm=float(drift.max()),
                max_friction_use=float(use[start:end + 1, f].max()),
            ))
    return sorted(out, key=lambda s: (s.start, s.foot))


@dataclass(frozen=True)
class SlipAnalysis:
    """Slip of all four feet over an episode. Arrays (N, 4)."""

    increments_mm: np.ndarray
    cumulative_mm: np.ndarray
    speed_mm_s: np.ndarray
    friction_use: np.ndarray
    phases: list


def analyse_slip(log, mu: float, noise_floor_mm: float = DEFAULT_NOISE_FLOOR_MM,
                 min_normal_force_n: float = DEFAULT_MIN_NORMAL_FORCE_N) -> SlipAnalysis:
    """Slip and friction use of an :class:`~quadsim.sim.log.EpisodeLog` with floor friction ``mu``.

    A foot slides while it touches the floor: ``foot_touched`` and ``foot_touch_point_m`` when the log
    has them (with "interval" contact sampling they include the feet that touched during the tick but
    not at its end), else ``foot_contact`` and ``foot_contact_point_m``.
    """
    touch = "foot_touched" in log.arrays and "foot_touch_point_m" in log.arrays
    xy = ground_xy_mm(log.foot_touch_point_m if touch else log.foot_contact_point_m)
    contact = np.asarray(log.foot_touched if touch else log.foot_contact, dtype=bool)
    radius = float(log.meta.get("foot_radius_mm", 0.0) or 0.0)
    if radius > 0.0 and "foot_quat_xyzw" in log.arrays:
        xy = rolling_corrected_xy_mm(xy, log.foot_quat_xyzw, contact, radius)
    t = np.asarray(log.t_s, dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.02
    inc = slip_increments_mm(xy, contact, noise_floor_mm)
    use = friction_use(log.foot_friction_n, log.foot_normal_force_n, mu, contact, min_normal_force_n)
    return SlipAnalysis(
        increments_mm=inc,
        cumulative_mm=np.cumsum(inc, axis=0),
        speed_mm_s=slip_speed_mm_s(xy, contact, dt),
        friction_use=use,
        phases=stance_phases(xy, contact, inc, use),
    )
