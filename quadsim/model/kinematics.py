"""Forward and inverse kinematics of one leg (docs/spec.md, Forward and Inverse kinematics; the thesis' errata applied).

Pure numpy, vectorised over leading dimensions. Frame: thesis frame (X right, Y up, Z forward),
millimetres, origin at the body centre. ``theta`` are the thesis joint angles of the transform chain
(rad); ``q`` are servo angles, ``q = wrap(theta - alpha)`` (rad, 0 = servo centred).
"""
from __future__ import annotations

from typing import Union

import numpy as np

from quadsim.model.robot import LEG_NAMES, LegGeometry, Robot, default_robot

LegLike = Union[LegGeometry, str]

# r^2 of the A sin + B cos = D solution may come out a few ulps negative at the edge of reach.
_REACH_RTOL = 1e-12
# Targets are good to float32 resolution (the wire and the firmware carry float32), relative to the largest coordinate.
TARGET_ROUNDING_REL = float(np.finfo(np.float32).eps)
# Servo limit check tolerance (rad): a theta exactly on a limit stays valid after rounding.
_LIMIT_TOL = 1e-9
_TWO_PI = 2.0 * np.pi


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
    return _wrap(np.asarray(x, dtype=float))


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


def jacobian_mm_per_rad(leg: LegLike, theta) -> np.ndarray:
    """d(foot tip)/d(theta) (..., 3, 3), mm/rad, thesis frame: row = X, Y, Z of the foot, column =
    joint 1..3, at thesis joint angles theta (..., 3) rad. The derivative of :func:`forward`."""
    g = _leg(leg)
    th = _finite(theta, "theta")
    t1, t2, t23 = th[..., 0], th[..., 1], th[..., 1] + th[..., 2]
    s1, c1 = np.sin(t1), np.cos(t1)
    reach = np.cos(t23) * g.d3_mm + np.cos(t2) * g.d2_mm + g.d1_mm
    dreach = np.stack([np.zeros_like(t1), -np.sin(t23) * g.d3_mm - np.sin(t2) * g.d2_mm,
                       -np.sin(t23) * g.d3_mm], axis=-1)
    j = np.empty(th.shape[:-1] + (3, 3))
    j[..., 0, :] = s1[..., None] * dreach
    j[..., 0, 0] = c1 * reach - s1 * g.d3x_mm
    j[..., 1, 0] = 0.0
    j[..., 1, 1] = -np.cos(t23) * g.d3_mm - np.cos(t2) * g.d2_mm
    j[..., 1, 2] = -np.cos(t23) * g.d3_mm
    j[..., 2, :] = c1[..., None] * dreach
    j[..., 2, 0] = -s1 * reach - c1 * g.d3x_mm
    return j


def inverse(leg: LegLike, p):
    """Every IK solution for foot targets p (..., 3), mm, thesis frame.

    Returns ``(theta, valid)``: theta (..., 4, 3) thesis joint angles (rad), valid (..., 4) bool.
    Index 0/1: knee up/down for the theta1 root that points the leg towards the target; 2/3: the
    same for the other theta1 root. An invalid solution (not real, or a servo out of its limits)
    holds zeros, never NaN.

    Each A sin t + B cos t = D is solved as t = atan2(AD +- Br, BD -+ Ar), r = sqrt(A^2 + B^2 - D^2);
    sines and cosines of the roots are taken from that algebraic form, so no trig is recomputed.
    """
    g = _leg(leg)
    p = _finite(p, "target")
    dx, dy, dz = g.mount_mm
    d1, d2, d3, d3x = g.d1_mm, g.d2_mm, g.d3_mm, g.d3x_mm
    # theta1: A = dz - pz, B = px - dx, D = d3x (the thesis' eq. 2 corrected; docs/spec.md, Inverse kinematics).
    A = dz - p[..., 2]
    B = p[..., 0] - dx
    tol1, tol2 = _rounding_slack_mm2(g, p)
    rho2 = A * A + B * B
    r2 = rho2 - d3x * d3x
    real1 = r2 >= -_REACH_RTOL * np.maximum(rho2, 1.0) - tol1
    r1 = np.sqrt(np.maximum(r2, 0.0))
    h = dy - p[..., 1]
    h2 = h * h
    alpha, lo, hi = g.alpha, g.lower, g.upper
    # Component-major buffers: every write below is contiguous; the result is returned as a view.
    theta = np.empty((4, 3) + p.shape[:-1])
    valid = np.empty((4,) + p.shape[:-1], dtype=bool)
    for k, sign1 in enumerate((1.0, -1.0)):
        # The + root points the leg towards the target: along the leg, the target lies at +r1.
        t1 = np.arctan2(A * d3x + sign1 * B * r1, B * d3x - sign1 * A * r1)
        q1 = _wrap(t1 - alpha[0])
        ok1 = real1 & (q1 >= lo[0] - _LIMIT_TOL) & (q1 <= hi[0] + _LIMIT_TOL)
        # l = S1 (px - dx) + C1 (pz - dz) - d1 = +-r1 - d1, without the thesis' division by S1.
        l = sign1 * r1 - d1
        e = (l * l + d2 * d2 + h2 - d3 * d3) / (2.0 * d2)
        rho2b = h2 + l * l
        r2b = rho2b - e * e
        ok1 &= r2b >= -_REACH_RTOL * np.maximum(rho2b, 1.0) - tol2
        rb = np.sqrt(np.maximum(r2b, 0.0))
        inv = 1.0 / np.where(rho2b > 0.0, rho2b, 1.0)
        for j, sign2 in enumerate((-1.0, 1.0)):  # the - root keeps the knee up
            i = 2 * k + j
            s2 = (h * e + sign2 * l * rb) * inv
            c2 = (l * e - sign2 * h * rb) * inv
            t2 = np.arctan2(s2, c2)
            q2 = _wrap(t2 - alpha[1])
            q3 = _wrap(np.arctan2(h - s2 * d2, l - c2 * d2) - t2 - alpha[2])
            ok = ok1 & (q2 >= lo[1] - _LIMIT_TOL) & (q2 <= hi[1] + _LIMIT_TOL)
            ok &= (q3 >= lo[2] - _LIMIT_TOL) & (q3 <= hi[2] + _LIMIT_TOL)
            valid[i] = ok
            for c, qc in enumerate((q1, q2, q3)):
                theta[i, c] = np.where(ok, qc + alpha[c], 0.0)
    return np.moveaxis(theta, (0, 1), (-2, -1)), np.moveaxis(valid, 0, -1)


def rounding_mm(p) -> np.ndarray:
    """How far (mm) a target p (..., 3), mm, may lie from the point FK gave once rounded to float32:
    TARGET_ROUNDING_REL of its largest coordinate (at least 1 mm's), per coordinate. Shape (...)."""
    p = np.asarray(p, dtype=float)
    return TARGET_ROUNDING_REL * np.maximum(np.max(np.abs(p), axis=-1), 1.0)


def _rounding_slack_mm2(g: LegGeometry, p) -> tuple[np.ndarray, np.ndarray]:
    """How far below 0 (mm^2) each r^2 of :func:`inverse` may come out for a target within its rounding
    of the reachable set. theta1 is real while the target's distance rho from the first axis is at least
    |d3x|: moving the target delta (horizontally) moves r^2 = rho^2 - d3x^2 by up to 2 |d3x| delta at
    the edge. The knee is real while the target's distance from the second axis lies within
    [|d2 - d3|, d2 + d3], where r^2 moves by up to 2 (d2 + d3) d3 / d2 per mm; the knee axis itself moves
    with theta1, so that distance is taken as twice the target's displacement."""
    u = rounding_mm(p)
    delta_h = np.sqrt(2.0) * u
    delta_k = 2.0 * np.sqrt(3.0) * u
    tol1 = 2.0 * abs(g.d3x_mm) * delta_h
    tol2 = 2.0 * (g.d2_mm + g.d3_mm) * g.d3_mm / g.d2_mm * delta_k
    return tol1, tol2


def _wrap(x):
    """Wrap into [-pi, pi) (floor is much faster than fmod on large arrays)."""
    return x - _TWO_PI * np.floor((x + np.pi) / _TWO_PI)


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


def max_reach_mm(leg: LegLike, height_mm) -> np.ndarray:
    """Largest horizontal distance (mm) from the leg's mount (its first servo axis) at which the foot
    can stand at height ``height_mm`` (thesis Y, any shape): the femur and tibia in one straight line.

    From the IK (docs/spec.md, Inverse kinematics): the leg plane holds the foot at r1 = sqrt(rho^2 - d3x^2) from the axis, and
    the knee reaches l = r1 - d1 out only while l^2 + h^2 <= (d2 + d3)^2, h the mount's height above
    the foot. So rho_max = sqrt(d3x^2 + (d1 + sqrt((d2 + d3)^2 - h^2))^2); 0 where the foot is out of
    reach at any distance. Servo limits do not bind at full stretch on this robot (tested).
    """
    g = _leg(leg)
    h = g.mount_mm[1] - np.asarray(height_mm, dtype=float)
    span2 = (g.d2_mm + g.d3_mm) ** 2 - h * h
    out = np.sqrt(g.d3x_mm ** 2 + (g.d1_mm + np.sqrt(np.maximum(span2, 0.0))) ** 2)
    return np.where(span2 >= 0.0, out, 0.0)


def reach_slack_mm(robot: Robot, feet_mm) -> np.ndarray:
    """How far (mm) inside full stretch (:func:`max_reach_mm`) each foot of ``feet_mm`` (..., 4, 3),
    thesis frame, stands, horizontally from its leg's mount; negative past it. Shape (..., 4)."""
    p = np.asarray(feet_mm, dtype=float)
    out = []
    for i, name in enumerate(LEG_NAMES):
        g = robot.leg(name)
        rho = np.hypot(p[..., i, 0] - g.mount_mm[0], p[..., i, 2] - g.mount_mm[2])
        out.append(max_reach_mm(g, p[..., i, 1]) - rho)
    return np.stack(out, axis=-1)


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
