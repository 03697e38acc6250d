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

from quadsim.model import kinematics

from analysis.slip import runs


def rigid_residuals_mm(prev_xz: np.ndarray, cur_xz: np.ndarray) -> np.ndarray:
    """Residuals (K,) mm of the best rigid 2-D motion taking ``cur_xz`` (K, 2) onto ``prev_xz``.

    The motion is the least-squares rotation and translation (Kabsch); with fewer than 2 points any
    motion fits and the residuals are 0."""
    return rigid_residuals_batch_mm(np.asarray(prev_xz, dtype=float)[None], np.asarray(cur_xz, dtype=float)[None])[0]


def rigid_residuals_batch_mm(prev_xz: np.ndarray, cur_xz: np.ndarray) -> np.ndarray:
    """:func:`rigid_residuals_mm` over a batch: (M, K, 2) point sets in, (M, K) residuals mm out."""
    a = np.asarray(cur_xz, dtype=float)
    b = np.asarray(prev_xz, dtype=float)
    if a.shape[1] < 2:
        return np.zeros(a.shape[:2])
    ca, cb = a.mean(axis=1, keepdims=True), b.mean(axis=1, keepdims=True)
    h = np.einsum("mki,mkj->mij", a - ca, b - cb)
    u, _, vt = np.linalg.svd(h)
    # A reflection is not a body motion: flip the last singular direction where det < 0.
    vt[:, -1] *= np.where(np.linalg.det(np.einsum("mji,mkj->mik", vt, u)) < 0, -1.0, 1.0)[:, None]
    r = np.einsum("mji,mkj->mik", vt, u)  # vt^T u^T
    fit = np.einsum("mki,mji->mkj", a - ca, r) + cb
    return np.hypot(*np.moveaxis(fit - b, -1, 0))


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
    both = st[1:] & st[:-1]
    # Ticks with the same stance feet are fitted together, one batched Kabsch per set of feet.
    for mask in np.unique(both, axis=0):
        legs = np.flatnonzero(mask)
        ticks = 1 + np.flatnonzero((both == mask).all(axis=1))
        inc[np.ix_(ticks, legs)] = rigid_residuals_batch_mm(actual[np.ix_(ticks - 1, legs)], actual[np.ix_(ticks, legs)])
    phases = [(leg, s, e, float(inc[s + 1:e + 1, leg].sum())) for leg in range(4) for s, e in runs(st[:, leg])]
    return {"increments_mm": inc, "per_phase_mm": phases,
            "max_per_phase_mm": max((p[3] for p in phases), default=0.0)}
