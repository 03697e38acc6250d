"""Seeded random draws of the real robot's imperfections (the default draw: 20 of them, seed 0).

A scenario is a plain JSON-serialisable dict that the episode runner applies:

    index               int, 0 is always the nominal robot
    friction            floor friction coefficient (0.2 .. 0.8)
    mass_scale          total mass factor (0.8 .. 1.2), every link scaled alike
    com_offset_mm       [X, Y, Z] base CoM offset, thesis frame (right, up, forward), mm (+-10 on X, Z)
    assembly_error_rad  (4, 3) per-servo assembly error, joint = commanded + error (+-3 deg)
    torque_scale        servo torque factor (0.7 .. 1.0: up to 30% weaker)
    floor_bump_height_mm  heightfield bump height (0 = flat plane; up to 3 mm)
    floor_seed          seed of the heightfield

Nominal values leave the robot exactly as in ``urdf/robot.yaml`` (friction ``None`` means the
robot file's / command line's friction).

The ranges default to the project's own (:data:`RANGES`). A scenario ranges file (YAML, ``key: [low, high]``,
any subset of :data:`RANGES`' keys) narrows or widens them, e.g. servos calibrated to +-0.5 deg. The
same seed gives the same uniform draws, so scenario i under other ranges is the same robot with its
imperfections rescaled.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from quadsim.common.errors import InputError
from quadsim.common.yamlio import shown

RANGES = {
    "friction": (0.2, 0.8),
    "mass_scale": (0.8, 1.2),
    "com_offset_mm": (-10.0, 10.0),
    "assembly_error_deg": (-3.0, 3.0),
    "torque_scale": (0.7, 1.0),
    "floor_bump_height_mm": (0.0, 3.0),
}


# What a ranges file may ask for: (lowest low, highest high), the physically meaningful span.
RANGE_LIMITS = {
    "friction": (0.05, 2.0),
    "mass_scale": (0.3, 3.0),
    "com_offset_mm": (-40.0, 40.0),
    "assembly_error_deg": (-15.0, 15.0),
    "torque_scale": (0.2, 1.5),
    "floor_bump_height_mm": (0.0, 10.0),
}


def load_ranges(path: str | Path | None) -> dict:
    """Scenario ranges: :data:`RANGES` with a ranges file's entries on top (None: the defaults).

    Each entry is ``key: [low, high]`` with low <= high inside :data:`RANGE_LIMITS`; anything else is an
    InputError naming the file and the key."""
    ranges = dict(RANGES)
    if path is None:
        return ranges
    from quadsim.common.fileio import read_yaml

    src = str(path)
    data = read_yaml(path)
    if data is None:
        return ranges
    if not isinstance(data, Mapping):
        raise InputError(src, "(top level)", "must be a mapping of scenario factor to [low, high]")
    for key, value in data.items():
        ranges[key] = check_range(src, key, value)
    return ranges


def check_range(src: str, key, value) -> tuple[float, float]:
    """One factor's ``[low, high]`` as floats, low <= high inside :data:`RANGE_LIMITS`; else an InputError
    naming ``src`` and the factor."""
    if key not in RANGES:
        raise InputError(src, str(key), f"unknown scenario factor; known: {', '.join(RANGES)}")
    ok = (isinstance(value, (list, tuple)) and len(value) == 2
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value))
    if not ok:
        raise InputError(src, key, f"must be [low, high], two numbers, got {shown(value)}")
    lo, hi = (float(v) for v in value)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise InputError(src, key, "must be finite")
    if lo > hi:
        raise InputError(src, key, f"low {lo:g} is above high {hi:g}")
    a, b = RANGE_LIMITS[key]
    if lo < a or hi > b:
        raise InputError(src, key, f"[{lo:g}, {hi:g}] is outside its bounds [{a:g}, {b:g}]")
    return lo, hi


def describe_ranges(ranges: dict) -> str:
    """One line: the span of every factor."""
    units = {"com_offset_mm": " mm", "assembly_error_deg": " deg", "floor_bump_height_mm": " mm"}
    return ", ".join(f"{k} {lo:g} to {hi:g}{units.get(k, '')}" for k, (lo, hi) in ranges.items())


def nominal_scenario() -> dict:
    """Scenario 0: the robot of the robot file on a flat floor."""
    return {
        "index": 0,
        "friction": None,
        "mass_scale": 1.0,
        "com_offset_mm": [0.0, 0.0, 0.0],
        "assembly_error_rad": [[0.0] * 3 for _ in range(4)],
        "torque_scale": 1.0,
        "floor_bump_height_mm": 0.0,
        "floor_seed": 0,
    }


def draw_scenarios(count: int, seed: int = 0, ranges: dict | None = None) -> list[dict]:
    """``count`` scenarios; scenario 0 is nominal, the rest drawn from ``seed`` (same seed, same list)
    within ``ranges`` (default :data:`RANGES`; see :func:`load_ranges`).

    Scenario i > 0 is drawn from its own stream (seed, i), so the first K scenarios do not depend
    on how many are asked for.
    """
    if count < 1:
        raise ValueError("count must be >= 1")
    spans = {**RANGES, **(ranges or {})}
    out = [nominal_scenario()]
    for i in range(1, count):
        rng = np.random.default_rng([int(seed), i])
        u = lambda key, size=None: rng.uniform(*spans[key], size=size)  # noqa: E731
        err = np.radians(u("assembly_error_deg", (4, 3)))
        com = u("com_offset_mm", 2)
        out.append({
            "index": i,
            "friction": round(float(u("friction")), 4),
            "mass_scale": round(float(u("mass_scale")), 4),
            "com_offset_mm": [round(float(com[0]), 3), 0.0, round(float(com[1]), 3)],
            "assembly_error_rad": [[round(float(v), 6) for v in row] for row in err],
            "torque_scale": round(float(u("torque_scale")), 4),
            "floor_bump_height_mm": round(float(u("floor_bump_height_mm")), 3),
            "floor_seed": int(rng.integers(0, 2**31 - 1)),
        })
    return out


def scenario_at(index: int, seed: int = 0, ranges: dict | None = None) -> dict:
    """Scenario ``index`` of ``draw_scenarios(count, seed, ranges)`` for any count > index: the one a
    comparison with that seed and those ranges ran as ``VARIANT#index``."""
    if index < 0:
        raise ValueError("index must be >= 0")
    return draw_scenarios(index + 1, seed, ranges)[index]


def describe(s: dict) -> str:
    """One line for tables: what is off in this scenario (and, once leveled, what corrects it)."""
    leveled = ""
    if s.get("offset_correction_rad") is not None:
        fix = np.degrees(np.abs(np.asarray(s["offset_correction_rad"]))).max()
        leveled = f"; feet leveled, offsets corrected <= {fix:.1f} deg"
    if s["index"] == 0:
        return "nominal" + leveled
    err = np.degrees(np.abs(np.asarray(s["assembly_error_rad"]))).max()
    return (f"mu {s['friction']:.2f}, mass x{s['mass_scale']:.2f}, CoM ({s['com_offset_mm'][0]:+.1f}, "
            f"{s['com_offset_mm'][2]:+.1f}) mm, servo err <= {err:.1f} deg, torque x{s['torque_scale']:.2f}, "
            f"bumps {s['floor_bump_height_mm']:.1f} mm" + leveled)


