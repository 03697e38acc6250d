"""Pass thresholds of a report, and the analysis settings they depend on, in one place.

Defaults are below; a user overrides them with a YAML file (a mapping of field name to value) and/or
``name=value`` pairs on the command line. Unknown names and wrong types are an InputError naming the
file (or ``--threshold``) and the field.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping

from quadsim.common.errors import InputError
from quadsim.common.fileio import read_yaml
from quadsim.common.yamlio import number_problem, shown


@dataclass(frozen=True)
class Thresholds:
    """What a gait must achieve to pass. Units are in the names."""

    # Balance: the CoM's ground projection must stay this far inside the support polygon at all times.
    min_stability_margin_mm: float = 5.0
    # Slip: no stance foot may slide more than this during one gait step.
    max_slip_mm_per_step: float = 2.0
    # Slip: no foot may slide more than this between touchdown and lift-off (one stance phase).
    max_slip_mm_per_stance_phase: float = 5.0
    # Slip: all feet together over the whole episode.
    max_total_slip_mm: float = 10.0
    # Friction: |F_t| / (mu F_n) of any stance foot; 1 is sliding, keep a reserve.
    max_friction_use: float = 0.8
    # Attitude: |roll| and |pitch| of the body.
    max_tilt_deg: float = 10.0
    # Goal: turn: |achieved - commanded yaw|; straight: |final - initial yaw|.
    max_yaw_error_deg: float = 5.0
    # Goal: straight: |achieved - commanded| displacement (along and across); turn: drift of the body.
    max_position_error_mm: float = 15.0
    # Any non-foot link on the floor fails unless this is true.
    allow_body_contact: bool = False
    # Any link-link contact (a leg against the body or another leg) fails unless this is true.
    allow_self_collision: bool = False
    # A fall: body origin below this height above the floor ...
    fall_height_mm: float = 15.0
    # ... or |roll| / |pitch| beyond this.
    fall_tilt_deg: float = 45.0
    # Analysis setting: dead band of the slip odometer (see analysis.slip), not a pass limit.
    slip_noise_floor_mm: float = 0.05
    # Analysis setting: contacts lighter than this carry no meaningful friction ratio.
    min_normal_force_n: float = 0.02
    # Analysis setting: a foot hovering this little above the floor still supports (analysis.support).
    contact_gap_mm: float = 0.2

    def as_dict(self) -> dict:
        """The fields by name; ``allow_self_collision`` only when true, so the thresholds of every file
        made before it existed (reports, task hashes, tuned records) read as they did."""
        d = dataclasses.asdict(self)
        if not d["allow_self_collision"]:
            del d["allow_self_collision"]
        return d


# Plausible range of every numeric threshold, [low, high] in the unit its name gives: beyond it a value
# means nothing (a tilt past 180 deg) or is a typo. 1e6 mm is the way to switch a distance limit off.
BOUNDS: dict[str, tuple[float, float]] = {
    "min_stability_margin_mm": (-200.0, 200.0),
    "max_slip_mm_per_step": (0.0, 1e6),
    "max_slip_mm_per_stance_phase": (0.0, 1e6),
    "max_total_slip_mm": (0.0, 1e6),
    "max_friction_use": (0.0, 100.0),
    "max_tilt_deg": (0.0, 180.0),
    "max_yaw_error_deg": (0.0, 3600.0),
    "max_position_error_mm": (0.0, 1e6),
    "fall_height_mm": (0.0, 1000.0),
    "fall_tilt_deg": (0.0, 180.0),
    "slip_noise_floor_mm": (0.0, 100.0),
    "min_normal_force_n": (0.0, 1000.0),
    "contact_gap_mm": (0.0, 100.0),
}


def _coerce(source: str, name: str, value: Any, from_text: bool):
    known = {f.name: f for f in fields(Thresholds)}
    if name not in known:
        raise InputError(source, name, f"unknown threshold; known: {', '.join(sorted(known))}")
    kind = known[name].type
    if kind in (bool, "bool"):
        if from_text and isinstance(value, str):
            low = value.strip().lower()
            if low in ("true", "yes", "1"):
                return True
            if low in ("false", "no", "0"):
                return False
        if isinstance(value, bool):
            return value
        raise InputError(source, name, f"must be true or false, got {shown(value)}")
    if from_text and isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise InputError(source, name, f"must be a number, got {shown(value)}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(source, name, number_problem(value))
    value = float(value)
    if not math.isfinite(value):
        raise InputError(source, name, f"must be finite, got {value}")
    lo, hi = BOUNDS[name]
    if lo == 0.0 and value < 0:
        raise InputError(source, name, f"must be >= 0, got {value}")
    if not lo <= value <= hi:
        raise InputError(source, name, f"{value:g} is outside its plausible range [{lo:g}, {hi:g}]")
    return value


def with_overrides(base: Thresholds, overrides: Mapping[str, Any], source: str = "--threshold",
                   from_text: bool = False) -> Thresholds:
    """A copy of ``base`` with ``overrides`` applied and validated; ``from_text`` parses strings."""
    vals = {k: _coerce(source, str(k), v, from_text) for k, v in overrides.items()}
    return dataclasses.replace(base, **vals)


def load_thresholds(path: str | Path, base: Thresholds | None = None) -> Thresholds:
    """Thresholds from a YAML file of ``name: value`` on top of ``base`` (default: the defaults)."""
    path = Path(path)
    data = read_yaml(path)
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise InputError(str(path), "(top level)", "must be a mapping of threshold name to value")
    return with_overrides(base or Thresholds(), data, str(path))


def parse_assignments(pairs, source: str = "--threshold") -> dict:
    """``["name=value", ...]`` -> {name: "value"}; a pair without '=' is an InputError."""
    out = {}
    for pair in pairs or ():
        name, sep, value = str(pair).partition("=")
        if not sep or not name.strip():
            raise InputError(source, str(pair), "expected NAME=VALUE")
        out[name.strip()] = value.strip()
    return out
