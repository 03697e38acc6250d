"""Support polygons on the ground plane.

Ground-plane coordinates are millimetres in the world frame of the episode log: x forward at the
start, y left, ``xy_mm = 1000 * world_m[..., :2]``. A support polygon is the convex hull of one point
per supporting foot, returned as its vertices, counter-clockwise, shape (M, 2):

- M >= 3: a proper convex polygon (triangle, quadrilateral);
- M == 2: a segment (two feet down, or three or more collinear feet: the two extreme points);
- M == 1: a point (one foot down, or all feet at the same point);
- M == 0: no foot down.

For time series the polygons are padded into a fixed-size array (see :func:`pad_polygons`) so the
margins in :mod:`analysis.stability` can be computed for all ticks at once.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

# Feet closer than this (mm) count as one point; hulls thinner than this count as a segment.
# 1 micrometre is far below the contact-point noise of the simulation and far above float round-off.
DEGENERATE_TOL_MM = 1e-3

LEG_LABELS = ("RF", "RB", "LF", "LB")
MAX_FEET = 4


def ground_xy_mm(points_m) -> np.ndarray:
    """World points (m, (..., 3) or (..., 2)) -> ground-plane coordinates (mm, (..., 2))."""
    return 1000.0 * np.asarray(points_m, dtype=float)[..., :2]


def support_polygon(points_xy_mm) -> np.ndarray:
    """Convex hull of ground-plane points (mm, (K, 2)), vertices counter-clockwise, shape (M, 2).

    Handles the degenerate cases: 0 points -> (0, 2); coincident points -> one point; collinear
    points -> the segment between the two extreme points (ordered by their position along the line).
    """
    p = np.asarray(points_xy_mm, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        return np.zeros((0, 2))
    centre = p.mean(axis=0)
    d = p - centre
    if len(p) == 1 or np.max(np.hypot(d[:, 0], d[:, 1])) <= DEGENERATE_TOL_MM:
        return centre.reshape(1, 2) if len(p) > 1 else p.copy()
    # Principal axis of the points: the direction of a segment, the long axis of a thin hull.
    _, s, vt = np.linalg.svd(d, full_matrices=False)
    axis = vt[0]
    along = d @ axis
    across = d @ np.array([-axis[1], axis[0]])
    if len(p) == 2 or np.ptp(across) <= DEGENERATE_TOL_MM:
        return np.stack([p[np.argmin(along)], p[np.argmax(along)]])
    try:
        hull = ConvexHull(p)
    except QhullError:  # pragma: no cover - the thinness test above catches what Qhull rejects
        return np.stack([p[np.argmin(along)], p[np.argmax(along)]])
    # For 2-D input scipy lists hull.vertices counter-clockwise.
    return p[hull.vertices].copy()


def polygon_kind(n_vertices: int) -> str:
    """A word for a support polygon with ``n_vertices`` vertices (for reports)."""
    return {0: "nothing", 1: "point", 2: "segment", 3: "triangle", 4: "quadrilateral"}.get(
        int(n_vertices), "polygon")


def pad_polygons(polygons, max_vertices: int = MAX_FEET) -> tuple[np.ndarray, np.ndarray]:
    """Stack polygons of (M_k, 2) into (N, V, 2) and counts (N,).

    Padding repeats the first vertex: a zero-length closing edge changes neither the distance to the
    boundary nor the inside test, so :func:`analysis.stability.static_margin_mm` needs no masks.
    Empty polygons are padded with NaN.
    """
    n = len(polygons)
    verts = np.full((n, max_vertices, 2), np.nan)
    counts = np.zeros(n, dtype=int)
    for k, poly in enumerate(polygons):
        m = len(poly)
        if m > max_vertices:
            raise ValueError(f"polygon {k} has {m} vertices, more than max_vertices={max_vertices}")
        counts[k] = m
        if m:
            verts[k, :m] = poly
            verts[k, m:] = poly[0]
    return verts, counts


def support_series(points_xy_mm, mask) -> tuple[np.ndarray, np.ndarray]:
    """Support polygons over time.

    points_xy_mm: (N, 4, 2) ground-plane points of the four feet (mm); mask: (N, 4) bool, which feet
    support. Returns padded vertices (N, 4, 2) and vertex counts (N,) as :func:`pad_polygons`.
    """
    pts = np.asarray(points_xy_mm, dtype=float)
    m = np.asarray(mask, dtype=bool)
    return pad_polygons([support_polygon(pts[k][m[k]]) for k in range(len(pts))])


def support_feet(log, contact_gap_mm: float = 0.0) -> np.ndarray:
    """Which feet support the body, (N, 4) bool: those the physics says touch the floor, and, when
    ``contact_gap_mm`` > 0, those the physics reports that close above the floor (``foot_floor_gap_m``,
    when the log has it: right on a bumpy floor) or whose centre is within that height of where the
    same foot's centre sits when it does touch (its median contact height over the episode, so no foot
    radius is needed; this part assumes a flat floor).

    Why: a statically indeterminate four-foot stance rocks onto one diagonal and the other two feet
    hover micrometres above the floor; they carry the body as soon as it rotates by a fraction of a
    degree, so for balance they count as support.
    """
    contact = np.asarray(log.foot_contact, dtype=bool)
    if contact_gap_mm <= 0:
        return contact.copy()
    z_mm = 1000.0 * np.asarray(log.foot_pos_m, dtype=float)[..., 2]
    near = np.zeros_like(contact)
    if "foot_floor_gap_m" in log.arrays:
        # The physics' own gap to the floor under the foot: right on bumpy floors too.
        near |= 1000.0 * np.asarray(log.foot_floor_gap_m, dtype=float) <= contact_gap_mm
    for f in range(contact.shape[1]):
        if contact[:, f].any():
            touch_z = float(np.median(z_mm[contact[:, f], f]))
            near[:, f] |= z_mm[:, f] - touch_z <= contact_gap_mm
    return contact | near


def measured_support(log, contact_gap_mm: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Support polygons of the feet on the floor (see :func:`support_feet`), at their contact points.

    Each foot's point is ``foot_contact_point_m`` (the normal-force weighted mean of its contact
    points; the foot's projection on the floor when it is not in contact). Returns padded vertices
    (N, 4, 2) mm and counts (N,).
    """
    return support_series(ground_xy_mm(log.foot_contact_point_m), support_feet(log, contact_gap_mm))


def planned_support(log) -> tuple[np.ndarray, np.ndarray]:
    """Support polygons of the controller's planned stance feet, at their measured positions.

    Uses ``foot_contact_point_m``, which is the contact point when the foot touches and the foot's
    projection on the floor when it does not, so a planned stance foot that lifted still counts.
    Returns padded vertices (N, 4, 2) mm and counts (N,).
    """
    return support_series(ground_xy_mm(log.foot_contact_point_m), log.planned_stance)


def unpad(verts, count) -> np.ndarray:
    """The (M, 2) vertices of one padded polygon."""
    return np.asarray(verts)[: int(count)]
