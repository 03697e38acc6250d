"""Stability margins of a walking robot on flat ground, vectorised over time.

Ground-plane coordinates in mm (see :mod:`analysis.support`), heights in mm above the floor (z = 0).

Static stability margin (McGhee & Frank, 1968), ``static_margin_mm``:
    the signed distance from the ground projection of the centre of mass (CoM) to the boundary of
    the support polygon, positive inside. For a convex polygon and a point inside it this is the
    smallest distance to an edge. Outside, it is minus the distance to the polygon. With fewer than
    three feet down (or collinear feet) the support is a segment or a point that has no inside: the
    margin is minus the distance to it (zero when the CoM is exactly over it). No foot down: NaN.

Normalised energy stability margin (Hirose et al. 1998, after Messuri & Klein 1985), ``nesm_mm``:
    the height the CoM must rise to tip the robot over the weakest edge of the support polygon,
    i.e. the energy stability margin divided by m g. On flat ground every edge is a horizontal tipping
    axis; a CoM at horizontal distance d from edge i and height z above it is sqrt(d^2 + z^2) from
    the axis, so tipping about edge i lifts it by sqrt(d_i^2 + z^2) - z. We use

        NESM = sign(S) * (sqrt(S^2 + z^2) - z),   S = static margin (mm), z = CoM height (mm),

    which for a CoM inside the polygon equals min_i (sqrt(d_i^2 + z^2) - z) exactly, because that
    expression grows with d_i and the smallest d_i is S. Outside (or with a segment/point support)
    it is negative: the CoM is already past the axis, and the value is the drop it will take.
"""
from __future__ import annotations

import numpy as np

from analysis.support import pad_polygons


def _as_series(com_xy_mm, verts, counts):
    p = np.asarray(com_xy_mm, dtype=float)
    v = np.asarray(verts, dtype=float)
    c = np.asarray(counts, dtype=int)
    if v.ndim == 2:  # one polygon
        v, c = v[None], np.atleast_1d(c)
    if p.ndim == 1:
        p = np.broadcast_to(p, (len(v), 2))
    if len(p) != len(v) or len(c) != len(v):
        raise ValueError(f"com_xy_mm {p.shape}, verts {v.shape} and counts {c.shape} disagree in length")
    return p, v, c


def boundary_distance_mm(com_xy_mm, verts, counts) -> tuple[np.ndarray, np.ndarray]:
    """Distance (mm) from each point to its polygon's boundary, and whether it is strictly inside.

    com_xy_mm: (N, 2) or (2,); verts: padded (N, V, 2) counter-clockwise; counts: (N,).
    Returns (distance (N,), inside (N,) bool). Inside is False for counts < 3; NaN distance for 0.
    """
    p, v, c = _as_series(com_xy_mm, verts, counts)
    a = v
    b = np.roll(v, -1, axis=1)  # edge k runs from vertex k to k+1; the padding closes the polygon
    ab = b - a
    ap = p[:, None, :] - a
    len2 = np.einsum("nvi,nvi->nv", ab, ab)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(len2 > 0, np.einsum("nvi,nvi->nv", ap, ab) / np.where(len2 > 0, len2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    closest = a + t[..., None] * ab
    d = np.hypot(*(p[:, None, :] - closest).transpose(2, 0, 1))
    dist = np.min(np.where(np.isnan(d), np.inf, d), axis=1)
    cross = ab[..., 0] * ap[..., 1] - ab[..., 1] * ap[..., 0]
    # Zero-length padding edges have cross == 0 and must not veto the inside test.
    inside = (c >= 3) & np.all((cross > 0) | (len2 == 0), axis=1)
    dist = np.where(c == 0, np.nan, dist)
    return dist, inside


def static_margin_mm(com_xy_mm, verts, counts) -> np.ndarray:
    """Static stability margin (mm), positive inside; see the module docstring. Shape (N,)."""
    dist, inside = boundary_distance_mm(com_xy_mm, verts, counts)
    return np.where(inside, dist, -dist)


def margin_of_point_mm(point_xy_mm, polygon_mm) -> float:
    """Static margin (mm) of one ground point w.r.t. one support polygon of (M, 2) vertices (any order
    that :func:`analysis.support.support_polygon` returns, i.e. counter-clockwise)."""
    verts, counts = pad_polygons([np.asarray(polygon_mm, dtype=float).reshape(-1, 2)])
    return float(static_margin_mm(np.asarray(point_xy_mm, dtype=float)[None], verts, counts)[0])


def nesm_mm(static_margin, com_height_mm) -> np.ndarray:
    """Normalised energy stability margin (mm) from the static margin (mm) and the CoM height (mm).

    See the module docstring for the definition; NaN where the static margin is NaN.
    """
    s = np.asarray(static_margin, dtype=float)
    z = np.asarray(com_height_mm, dtype=float)
    return np.sign(s) * (np.hypot(s, z) - z)
