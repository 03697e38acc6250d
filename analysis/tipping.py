"""Tipping and falling: body contact, tilt, CoM outside the support polygon, falls.

Everything here works on the arrays of an episode log sampled at the control rate. An *interval* is
a contiguous run of ticks ``start..end`` (inclusive) where a condition holds; it lasts
``(end - start + 1) * dt_s`` seconds, each sample standing for the tick that ends at it.
Angles in the inputs are radians, the reported values degrees where the name says ``_deg``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.slip import runs


@dataclass(frozen=True)
class Interval:
    """A run of ticks where a condition held; ``worst`` is the extreme value of the quantity in it
    (the most negative margin, the largest tilt ...), in the unit its producer documents."""

    start: int
    end: int
    duration_s: float
    worst: float
    worst_tick: int


def intervals(mask, values=None, dt_s: float = 0.02, worst: str = "max") -> list[Interval]:
    """Intervals where ``mask`` holds; ``worst`` picks "max" or "min" of ``values`` in each one."""
    mask = np.asarray(mask, dtype=bool)
    vals = np.zeros(mask.shape) if values is None else np.asarray(values, dtype=float)
    out = []
    for s, e in runs(mask):
        seg = vals[s:e + 1]
        k = int(np.nanargmax(seg) if worst == "max" else np.nanargmin(seg)) if np.any(np.isfinite(seg)) else 0
        out.append(Interval(s, e, (e - s + 1) * dt_s, float(seg[k]), s + k))
    return out


def tilt_deg(base_rpy_rad) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch of the body (deg), each (N,)."""
    rpy = np.asarray(base_rpy_rad, dtype=float)
    return np.degrees(rpy[:, 0]), np.degrees(rpy[:, 1])


def max_abs_tilt_deg(base_rpy_rad) -> np.ndarray:
    """max(|roll|, |pitch|) of the body (deg), (N,)."""
    roll, pitch = tilt_deg(base_rpy_rad)
    return np.maximum(np.abs(roll), np.abs(pitch))


def tilt_intervals(base_rpy_rad, max_tilt_deg: float, dt_s: float) -> list[Interval]:
    """Intervals with |roll| or |pitch| above ``max_tilt_deg``; worst = largest tilt (deg)."""
    tilt = max_abs_tilt_deg(base_rpy_rad)
    return intervals(tilt > max_tilt_deg, tilt, dt_s, "max")


def body_contact_intervals(body_contact, dt_s: float) -> list[Interval]:
    """Intervals with any non-foot link on the floor."""
    return intervals(body_contact, None, dt_s)


def outside_support_intervals(margin_mm, dt_s: float) -> list[Interval]:
    """Intervals with the CoM outside its support polygon (static margin < 0, or no foot down);
    worst = most negative margin (mm), NaN-free where any foot is down."""
    m = np.asarray(margin_mm, dtype=float)
    return intervals(~(m >= 0), m, dt_s, "min")


def fall_tick(base_pos_m, base_rpy_rad, fall_height_mm: float, fall_tilt_deg: float) -> int | None:
    """First tick at which the robot has fallen: body origin below ``fall_height_mm`` above the floor
    or |roll| / |pitch| beyond ``fall_tilt_deg``; None if it never does."""
    z_mm = 1000.0 * np.asarray(base_pos_m, dtype=float)[:, 2]
    fallen = (z_mm < fall_height_mm) | (max_abs_tilt_deg(base_rpy_rad) > fall_tilt_deg)
    idx = np.flatnonzero(fallen)
    return int(idx[0]) if len(idx) else None


def links_in_contact(body_contact_links, link_names, start: int, end: int) -> list[str]:
    """Names of the non-foot links that touched the floor in ticks ``start..end``, in link order."""
    bcl = np.asarray(body_contact_links, dtype=bool)
    if bcl.ndim != 2 or bcl.shape[1] == 0:
        return []
    hit = bcl[start:end + 1].any(axis=0)
    return [str(n) for n, h in zip(link_names, hit) if h]
