"""What both engine adapters share, engine-free: the contact rules, the floor (:class:`FloorSpec`), the
per-foot contact record (:class:`FootContacts`), the heightfield's heights and the base CoM shift.

World frame: URDF/REP-103 (x forward at the start, y left, z up), metres, kilograms, seconds, newtons.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

# What slip and belly contact see of a control tick: its last physics step ("instant"), or every
# physics step of its interval (what touched at any of them); support always sees the last.
CONTACT_SAMPLING = ("instant", "interval")
DEFAULT_CONTACT_SAMPLING = "interval"
# Heightfield floor: grid cell size and extent (m); the bumps are smooth random hills.
HEIGHTFIELD_CELL_M = 0.01
HEIGHTFIELD_SIZE_M = 2.0
# A foot's floor gap (m) when the engine reports no point for it (pybullet: none beyond ~0.1 mm).
NO_FLOOR_GAP_M = 1e-3


@dataclass(frozen=True)
class FloorSpec:
    """The floor: Coulomb friction (lateral, spinning, rolling) and optional bumps (heightfield)."""

    friction: float
    spinning_friction: float
    rolling_friction: float
    bump_height_mm: float = 0.0
    bump_seed: int = 0


@dataclass(frozen=True)
class FootContacts:
    """Per-foot contact state at one instant, leg order RF RB LF LB."""

    contact: np.ndarray        # (4,) bool
    point_m: np.ndarray        # (4, 3) normal-force weighted mean contact point on the floor; foot xy, z=0 if none
    normal_force_n: np.ndarray  # (4,) sum of normal forces
    friction_n: np.ndarray     # (4, 3) sum of both lateral friction force vectors (force on the foot)
    floor_gap_m: np.ndarray    # (4,) least contact distance of its reported points (< 0: in it); NO_FLOOR_GAP_M: none
    touched: np.ndarray        # (4,) bool: ``contact``, or ("interval" sampling) touched at any physics step of the tick
    touch_point_m: np.ndarray  # (4, 3) ``point_m``, or the point of its last touching step if only ``touched``


def heightfield_heights(bump_height_mm: float, seed: int, n: int) -> np.ndarray:
    """(n, n) floor heights (m) in [0, bump_height]: smoothed uniform noise from a seeded Generator.
    Row i is y = -1 m + i * cell, column j is x = -1 m + j * cell (both engines lay it so)."""
    rng = np.random.default_rng(int(seed))
    raw = rng.random((n, n))
    # Smooth with a separable box filter (about 5 cm hills), then rescale to [0, h].
    k = 5
    ker = np.ones(k) / k
    for axis in (0, 1):
        raw = np.apply_along_axis(lambda v: np.convolve(np.pad(v, k, mode="wrap"), ker, mode="same")[k:-k], axis, raw)
        raw = np.apply_along_axis(lambda v: np.convolve(np.pad(v, k, mode="wrap"), ker, mode="same")[k:-k], axis, raw)
    lo, hi = raw.min(), raw.max()
    h = (raw - lo) / (hi - lo if hi > lo else 1.0) * bump_height_mm / 1000.0
    return h


def shift_base_com(urdf_text: str, offset_mm) -> str:
    """URDF text with base_link's inertial origin moved by ``offset_mm`` (thesis frame X, Y, Z mm)."""
    X, Y, Z = (float(v) for v in offset_mm)
    d = np.array([Z, -X, Y]) / 1000.0  # thesis frame to URDF: x = Z, y = -X, z = Y
    pat = re.compile(r'(<link name="base_link">\s*<inertial>\s*<origin[^>]*xyz=")([^"]*)(")', re.S)
    m = pat.search(urdf_text)
    if m is None:
        raise ValueError("base_link inertial origin not found in the URDF")
    xyz = np.array([float(v) for v in m.group(2).split()]) + d
    return urdf_text[:m.start(2)] + " ".join(repr(float(v)) for v in xyz) + urdf_text[m.end(2):]
