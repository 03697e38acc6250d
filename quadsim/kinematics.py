"""Forward and inverse kinematics of one leg (SPEC sections 3-4, thesis errata applied).

Pure numpy, vectorised over leading dimensions. Frame: thesis frame (X right, Y up, Z forward),
millimetres, origin at the body centre. ``theta`` are the thesis joint angles of the transform chain
(rad); ``q`` are servo angles, ``q = wrap(theta - alpha)`` (rad, 0 = servo centred).
"""
from __future__ import annotations

from typing import Union

import numpy as np

from .robot import LEG_NAMES, LegGeometry, Robot, default_robot

LegLike = Union[LegGeometry, str]

# r^2 of the A sin + B cos = D solution may come out a few ulps negative at the edge of reach.
_REACH_RTOL = 1e-12
# Servo limit check tolerance (rad): a theta exactly on a limit stays valid after rounding.
_LIMIT_TOL = 1e-9


class UnreachableError(ValueError):
    """No valid IK solution: the target is out of reach or needs a servo outside its limits."""


def _leg(leg: LegLike) -> LegGeometry:
    if isinstance(leg, LegGeometry):
        return leg
    if isinstance(leg, str) and leg.lower() in LEG_NAMES:
        return default_robot().leg(leg)
    raise ValueError(f"unknown leg {leg!r}; expected a LegGeometry or one of {LEG_NAMES}")


def _finite(x, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape[-1:] != (3,):
        raise ValueError(f"{what} must have a last dimension of 3, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} contains non-finite values")
    return a


def wrap_angle(x):
    """Wrap angles (rad) into [-pi, pi)."""
    return (np.asarray(x, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def servo_from_joint(leg: LegLike, theta) -> np.ndarray:
    """Servo angles q (rad) from thesis joint angles theta (rad), shape (..., 3)."""
    g = _leg(leg)
    return wrap_angle(_finite(theta, "theta") - g.alpha_arr)


def joint_from_servo(leg: LegLike, q) -> np.ndarray:
    """Thesis joint angles theta (rad) from servo angles q (rad), shape (..., 3)."""
    g = _leg(leg)
    return _finite(q, "q") + g.alpha_arr


def forward(leg: LegLike, theta) -> np.ndarray:
    """Foot tip position (..., 3), mm, thesis frame, from thesis joint angles theta (..., 3) rad."""
    g = _leg(leg)
    th = _finite(theta, "theta")
    t1, t2, t3 = th[..., 0], th[..., 1], th[..., 2]
    s1, c1 = np.sin(t1), np.cos(t1)
    reach = np.cos(t2 + t3) * g.d3_mm + np.cos(t2) * g.d2_mm + g.d1_mm
    dx, dy, dz = g.mount_mm
    px = c1 * g.d3x_mm + s1 * reach + dx
    py = -np.sin(t2 + t3) * g.d3_mm - np.sin(t2) * g.d2_mm + dy
    pz = -s1 * g.d3x_mm + c1 * reach + dz
    return np.stack([px, py, pz], axis=-1)


def _sincos_roots(A, B, D):
    """Both roots of A sin t + B cos t = D, and whether they are real.

    Returns (t_plus, t_minus, real); t_plus = atan2(AD + Br, BD - Ar).
    """
    rho2 = A * A + B * B
    r2 = rho2 - D * D
    real = r2 >= -_REACH_RTOL * np.maximum(rho2, 1.0)
    r = np.sqrt(np.where(real, np.maximum(r2, 0.0), 0.0))
    t_plus = np.arctan2(A * D + B * r, B * D - A * r)
    t_minus = np.arctan2(A * D - B * r, B * D + A * r)
    return t_plus, t_minus, real


def inverse(leg: LegLike, p):
    """Every IK solution for foot targets p (..., 3), mm, thesis frame.

    Returns ``(theta, valid)``: theta (..., 4, 3) thesis joint angles (rad), valid (..., 4) bool.
    Index 0/1: knee up/down for the theta1 root that points the leg towards the target; 2/3: the
    same for the other theta1 root. An invalid solution (not real, or a servo out of its limits)
    holds zeros, never NaN.
    """
    g = _leg(leg)
    p = _finite(p, "target")
    dx, dy, dz = g.mount_mm
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    # theta1: A = dz - pz, B = px - dx, D = d3x (SPEC errata of thesis eq. 2).
    t1_towards, t1_away, real1 = _sincos_roots(dz - pz, px - dx, np.full_like(px, g.d3x_mm))
    h = dy - py
    thetas, valids = [], []
    for t1 in (t1_towards, t1_away):
        # l without the thesis' division by S1, which is singular at theta1 = 0 or pi.
        l = np.sin(t1) * (px - dx) + np.cos(t1) * (pz - dz) - g.d1_mm
        e = (l * l + g.d2_mm**2 + h * h - g.d3_mm**2) / (2.0 * g.d2_mm)
        t2_down, t2_up, real2 = _sincos_roots(h, l, e)
        for t2 in (t2_up, t2_down):
            t23 = np.arctan2(h - np.sin(t2) * g.d2_mm, l - np.cos(t2) * g.d2_mm)
            th = np.stack([t1, t2, t23 - t2], axis=-1)
            q = wrap_angle(th - g.alpha_arr)
            inside = np.all(
                (q >= g.lower_arr - _LIMIT_TOL) & (q <= g.upper_arr + _LIMIT_TOL), axis=-1
            )
            ok = real1 & real2 & inside
            thetas.append(np.where(ok[..., None], q + g.alpha_arr, 0.0))
            valids.append(ok)
    return np.stack(thetas, axis=-2), np.stack(valids, axis=-1)


def solve(leg: LegLike, p, knee: str = "up") -> np.ndarray:
    """The natural valid IK solution (..., 3) rad for targets p (..., 3) mm.

    Prefers the theta1 root pointing towards the target and, within it, the knee asked for
    ("up" or "down"). Raises :class:`UnreachableError` naming the leg and the first target
    without any valid solution.
    """
    if knee not in ("up", "down"):
        raise ValueError(f"knee must be 'up' or 'down', got {knee!r}")
    g = _leg(leg)
    theta, valid = inverse(g, p)
    order = [0, 1, 2, 3] if knee == "up" else [1, 0, 3, 2]
    v = valid[..., order]
    if not np.all(np.any(v, axis=-1)):
        bad = np.argwhere(~np.any(v, axis=-1).reshape(-1))[0, 0]
        target = np.asarray(p, dtype=float).reshape(-1, 3)[bad]
        raise UnreachableError(
            f"leg {g.name.upper()}: target ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f}) mm "
            "is out of reach or needs a servo outside its limits"
        )
    pick = np.asarray(order)[np.argmax(v, axis=-1)]
    return np.take_along_axis(theta, pick[..., None, None], axis=-2)[..., 0, :]


def feet_from_servos(robot: Robot, q) -> np.ndarray:
    """Foot positions (..., 4, 3) mm, thesis frame, from servo angles q (..., 4, 3) rad, leg order RF RB LF LB."""
    q = np.asarray(q, dtype=float)
    return np.stack(
        [forward(robot.leg(n), joint_from_servo(robot.leg(n), q[..., i, :])) for i, n in enumerate(LEG_NAMES)],
        axis=-2,
    )


def servos_from_feet(robot: Robot, p, knee: str = "up") -> np.ndarray:
    """Servo angles q (..., 4, 3) rad from foot targets p (..., 4, 3) mm; raises UnreachableError."""
    p = np.asarray(p, dtype=float)
    return np.stack(
        [servo_from_joint(robot.leg(n), solve(robot.leg(n), p[..., i, :], knee)) for i, n in enumerate(LEG_NAMES)],
        axis=-2,
    )


def reach_annulus_mm(leg: LegLike, height_mm: float, n: int = 4001) -> tuple[float, float]:
    """Min and max horizontal distance (mm) from the first servo axis at which the foot can stand.

    Scanned along the leg's neutral direction (servo 1 centred) at foot height ``height_mm``
    (thesis Y). Returns (nan, nan) if no distance is reachable.
    """
    g = _leg(leg)
    dx, _, dz = g.mount_mm
    a1 = g.alpha[0]
    dist = np.linspace(0.0, g.d1_mm + g.d2_mm + g.d3_mm + 5.0, n)
    p = np.stack([dx + np.sin(a1) * dist, np.full_like(dist, height_mm), dz + np.cos(a1) * dist], axis=-1)
    _, valid = inverse(g, p)
    ok = np.any(valid, axis=-1)
    if not ok.any():
        return float("nan"), float("nan")
    return float(dist[ok].min()), float(dist[ok].max())
