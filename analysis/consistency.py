"""Kinematic slip: how far the stance feet must slide because the legs are not where the plan says.

A gait plan moves the stance feet rigidly with the body (a leg step leaves them still, a body move
translates and turns them together), so on perfect servos no foot needs to slide. With per-servo
assembly errors ``d`` the feet are at ``FK(q + d)`` instead of ``FK(q)``; as the joints turn, those
offsets change from foot to foot, and the stance feet no longer move as one rigid body. Whatever
the body does, some foot must then slide over the floor.

:func:`kinematic_slip_mm` measures that from the plan and the errors alone (no physics): between
consecutive ticks it fits the rigid ground-plane motion that best carries the stance feet along
(least squares, every stance foot weighted alike: Kabsch), and credits each foot with its residual.
Summed over a foot's stance phase this is the slip that rigid legs would force on it. Compliant
servos take up part of it; a foot carrying little load takes more than its share. So it is an
estimate of what the errors demand, not a prediction of the simulator's slip, and it scales with
the error (twice the error, about twice the slip), which gives the calibration a gait needs.

Frames and units: thesis body frame (X right, Y up, Z forward), mm; the ground plane is (X, Z).
Angles rad. Arrays over ticks first, legs in the order RF, RB, LF, LB.
"""
from __future__ import annotations

import numpy as np

from quadsim import kinematics

from .slip import runs


def rigid_residuals_mm(prev_xz: np.ndarray, cur_xz: np.ndarray) -> np.ndarray:
    """Residuals (K,) mm of the best rigid 2-D motion taking ``cur_xz`` (K, 2) onto ``prev_xz``.

    The motion is the least-squares rotation and translation (Kabsch); with fewer than 2 points any
    motion fits and the residuals are 0."""
    a = np.asarray(cur_xz, dtype=float)
    b = np.asarray(prev_xz, dtype=float)
    if len(a) < 2:
        return np.zeros(len(a))
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    h = (a - ca).T @ (b - cb)
    u, _, vt = np.linalg.svd(h)
    r = vt.T @ u.T
    if np.linalg.det(r) < 0:  # a reflection is not a body motion
        vt[-1] *= -1
        r = vt.T @ u.T
    fit = (a - ca) @ r.T + cb
    return np.hypot(*(fit - b).T)


def kinematic_slip_mm(robot, feet_mm, stance, assembly_error_rad) -> dict:
    """Slip forced on the stance feet by servo assembly errors, along a planned gait.

    ``feet_mm`` (N, 4, 3): planned foot targets, thesis body frame; ``stance`` (N, 4) bool: the
    planned stance feet; ``assembly_error_rad`` (4, 3): joint = commanded + error, servo angles.
    Returns ``increments_mm`` (N, 4): slip credited at each tick (0 off stance), ``per_phase_mm``:
    a list of (leg, start tick, end tick, slip mm) per stance phase, and ``max_per_phase_mm``.
    """
    feet = np.asarray(feet_mm, dtype=float)
    st = np.asarray(stance, dtype=bool)
    err = np.asarray(assembly_error_rad, dtype=float).reshape(4, 3)
    q = kinematics.servos_from_feet(robot, feet)
    actual = kinematics.feet_from_servos(robot, q + err)[..., [0, 2]]  # ground plane (X, Z)
    inc = np.zeros(st.shape)
    for k in range(1, len(feet)):
        both = np.flatnonzero(st[k] & st[k - 1])
        if len(both):
            inc[k, both] = rigid_residuals_mm(actual[k - 1, both], actual[k, both])
    phases = [(leg, s, e, float(inc[s + 1:e + 1, leg].sum())) for leg in range(4) for s, e in runs(st[:, leg])]
    return {"increments_mm": inc, "per_phase_mm": phases,
            "max_per_phase_mm": max((p[3] for p in phases), default=0.0)}
