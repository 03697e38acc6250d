"""The robot description: frozen dataclasses loaded (and validated) from ``urdf/robot.yaml``.

Geometry is in the thesis frame (X right, Y up, Z forward) in millimetres; angles in radians unless a
name says ``_deg``; masses in kilograms unless a name says ``_g``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from quadsim.common.errors import InputError
from quadsim.common.resources import data_path
from quadsim.common.yamlio import number_problem, shown

LEG_NAMES = ("rf", "rb", "lf", "lb")
JOINT_NAMES = ("coxa", "femur", "tibia")
DEFAULT_ROBOT_FILE = data_path("urdf/robot.yaml")


@dataclass(frozen=True)
class LegGeometry:
    """One leg of the forward kinematics table (docs/spec.md). Lengths mm, angles rad, thesis frame."""

    name: str
    alpha: tuple[float, float, float]
    mount_mm: tuple[float, float, float]  # (dx, dy, dz)
    d1_mm: float
    d2_mm: float
    d3_mm: float
    d3x_mm: float
    lower: tuple[float, float, float]  # servo angle limits, rad
    upper: tuple[float, float, float]

    @property
    def alpha_arr(self) -> np.ndarray:
        return np.asarray(self.alpha, dtype=float)

    @property
    def lower_arr(self) -> np.ndarray:
        return np.asarray(self.lower, dtype=float)

    @property
    def upper_arr(self) -> np.ndarray:
        return np.asarray(self.upper, dtype=float)


@dataclass(frozen=True)
class ServoSpec:
    """SG-90 model data. Torque N m, speed rad/s, angles rad, pulses microseconds."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    pulse_min_us: float
    pulse_max_us: float
    update_hz: float
    stall_torque_nm: float
    no_load_speed_rad_s: float
    position_gain_per_s: float
    deadband_rad: float
    backlash_rad: float
    mass_g: float
    armature_kgm2: float
    derivative_time_s: float


@dataclass(frozen=True)
class Assembly:
    """Per-servo assembly offset (rad, added to the commanded servo angle) and direction (+1/-1)."""

    offset: tuple[float, float, float]
    direction: tuple[int, int, int]


@dataclass(frozen=True)
class Robot:
    """The whole robot file, validated. ``source`` is the file it came from."""

    source: str
    name: str
    legs: Mapping[str, LegGeometry]
    servo: ServoSpec
    assembly: Mapping[str, Assembly]
    pwm_timer_tick_hz: float
    pwm_period_ticks: int
    body_length_mm: float
    body_width_mm: float
    plate_thickness_mm: float
    plate_spacing_mm: float
    belly_below_origin_mm: float
    foot_radius_mm: float
    link_masses_g: Mapping[str, float]  # base_link, coxa, femur, tibia, foot (per leg link)
    floor_friction: float
    floor_spinning_friction: float
    floor_rolling_friction: float
    raw: Mapping[str, Any]

    def leg(self, name: str) -> LegGeometry:
        return self.legs[name.lower()]

    @property
    def total_mass_kg(self) -> float:
        m = self.link_masses_g
        per_leg = m["coxa"] + m["femur"] + m["tibia"] + m["foot"]
        return (m["base_link"] + 4.0 * per_leg) / 1000.0

    def mass_breakdown_g(self) -> dict[str, float]:
        """Mass per link kind, grams (leg links counted for all four legs)."""
        m = self.link_masses_g
        out = {"base_link": m["base_link"]}
        for k in ("coxa", "femur", "tibia", "foot"):
            out[f"{k} x4"] = 4.0 * m[k]
        return out


# Plausible range of every physical field, [low, high] in the unit its name gives: a value outside is a
# typo or a wrong unit, not a robot. "*" stands for any leg (legs, assembly) or leg link (masses).
BOUNDS: dict[str, tuple[float, float]] = {
    "legs.*.alpha_deg": (-180.0, 180.0),
    "legs.*.mount_mm": (-300.0, 300.0),
    "legs.*.d1_mm": (0.0, 200.0),
    "legs.*.d2_mm": (1.0, 300.0),
    "legs.*.d3_mm": (1.0, 300.0),
    "legs.*.d3x_mm": (-50.0, 50.0),
    "servo.joint_limits_deg.*": (-180.0, 180.0),
    "servo.pulse_min_us": (400.0, 3000.0),
    "servo.pulse_max_us": (400.0, 3000.0),
    "servo.update_hz": (10.0, 1000.0),
    "servo.stall_torque_nm": (0.01, 10.0),
    "servo.no_load_speed_rad_s": (0.1, 100.0),
    "servo.position_gain_per_s": (1.0, 10000.0),
    "servo.derivative_time_s": (0.0, 1.0),
    "servo.armature_kgm2": (0.0, 0.01),
    "servo.deadband_deg": (0.0, 10.0),
    "servo.backlash_deg": (0.0, 10.0),
    "servo.mass_g": (1.0, 200.0),
    "servo.body_size_mm": (1.0, 100.0),
    "pwm.timer_tick_hz": (1e3, 1e9),
    "pwm.period_ticks": (100.0, 1e6),
    "assembly.*.offset_deg": (-90.0, 90.0),
    "body.length_mm": (10.0, 500.0),
    "body.width_mm": (10.0, 500.0),
    "body.plate_thickness_mm": (0.1, 20.0),
    "body.plate_spacing_mm": (1.0, 200.0),
    "body.belly_below_origin_mm": (0.1, 200.0),
    "foot.radius_mm": (0.1, 20.0),
    "collision.femur.*": (0.1, 200.0),
    "collision.body.*": (0.1, 500.0),
    "masses.base_link.mass_g": (10.0, 5000.0),
    "masses.*.mass_g": (0.01, 1000.0),
    "masses.*.box_mm": (0.1, 500.0),
    "masses.*.com_mm": (-100.0, 100.0),
    "floor.friction": (0.01, 5.0),
    "floor.spinning_friction": (0.0, 1.0),
    "floor.rolling_friction": (0.0, 1.0),
}
# The keys of each section, so a misspelt key is refused rather than ignored.
LEG_KEYS = ("alpha_deg", "mount_mm", "d1_mm", "d2_mm", "d3_mm", "d3x_mm")
SERVO_KEYS = ("joint_limits_deg", "pulse_min_us", "pulse_max_us", "update_hz", "stall_torque_nm",
              "no_load_speed_rad_s", "position_gain_per_s", "derivative_time_s", "armature_kgm2",
              "deadband_deg", "backlash_deg", "mass_g", "body_size_mm")
COLLISION_KEYS = {"body": ("tab_radius_mm", "main_plate_mm"), "femur": ("tab_gap_mm", "plate_thickness_mm", "plate_width_mm", "crossbar_mm")}
MASS_KEYS = {"base_link": ("mass_g", "box_mm", "com_mm"), "coxa": ("mass_g", "box_mm"),
             "femur": ("mass_g", "box_mm"), "tibia": ("mass_g", "box_mm"), "foot": ("mass_g",)}
SECTIONS = {"name": None, "legs": LEG_NAMES, "servo": SERVO_KEYS, "pwm": ("timer_tick_hz", "period_ticks"),
            "assembly": LEG_NAMES, "body": ("length_mm", "width_mm", "plate_thickness_mm", "plate_spacing_mm",
                                            "belly_below_origin_mm"),
            "foot": ("radius_mm",), "masses": tuple(MASS_KEYS), "collision": tuple(COLLISION_KEYS), "floor": ("friction", "spinning_friction",
                                                                          "rolling_friction")}
# A name reaches XML comments, Markdown tables and file names: these characters only, and no "--".
NAME_RE = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")


def check_name(name: Any, source: str, field: str) -> str:
    """``name`` if it is 1 to 64 of ``A-Z a-z 0-9 _ . -`` without ``--``; else an InputError."""
    if not isinstance(name, str) or not NAME_RE.match(name) or "--" in name:
        raise InputError(source, field, f"must be 1 to 64 of the characters A-Z a-z 0-9 _ . - (no '--'), "
                                        f"got {shown(name)}")
    return name


def _bounds_of(field: str) -> tuple[float, float] | None:
    """BOUNDS' entry for a dotted field (an index [i] dropped), exact or with one part after the first as "*"."""
    field = re.sub(r"\[\d+\]$", "", field)
    if field in BOUNDS:
        return BOUNDS[field]
    parts = field.split(".")
    for i in range(1, len(parts)):
        wild = ".".join([*parts[:i], "*", *parts[i + 1:]])
        if wild in BOUNDS:
            return BOUNDS[wild]
    return None


class _Reader:
    """Walks the YAML tree and raises InputError naming the dotted field on any problem."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, problem: str):
        raise InputError(self.source, field, problem)

    def section(self, d: Any, path: str, keys) -> Mapping:
        """``d`` checked to be a mapping with no key outside ``keys`` (missing ones fail when read)."""
        if not isinstance(d, Mapping):
            self.fail(path or "(top level)", f"must be a mapping, got {shown(d)}")
        for k in d:
            if k not in keys:
                field = f"{path}.{k}" if path else str(k)
                self.fail(field, f"unknown key; expected one of {', '.join(keys)}")
        return d

    def get(self, d: Any, key: str, path: str) -> Any:
        if not isinstance(d, Mapping):
            self.fail(path, "must be a mapping")
        if key not in d:
            self.fail(f"{path}.{key}" if path else key, "missing")
        return d[key]

    def scalar(self, field: str, v: Any, positive=False, nonneg=False) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(field, number_problem(v))
        v = float(v)
        if not math.isfinite(v):
            self.fail(field, f"must be finite, got {v}")
        if positive and v <= 0:
            self.fail(field, f"must be > 0, got {v}")
        if nonneg and v < 0:
            self.fail(field, f"must be >= 0, got {v}")
        bounds = _bounds_of(field)
        if bounds is not None and not bounds[0] <= v <= bounds[1]:
            self.fail(field, f"{v:g} is outside its plausible range [{bounds[0]:g}, {bounds[1]:g}]")
        return v

    def number(self, d, key, path, *, positive=False, nonneg=False) -> float:
        field = f"{path}.{key}" if path else key
        return self.scalar(field, self.get(d, key, path), positive, nonneg)

    def vector(self, d, key, path, n, *, positive=False) -> tuple:
        field = f"{path}.{key}" if path else key
        v = self.get(d, key, path)
        if not isinstance(v, (list, tuple)) or len(v) != n:
            self.fail(field, f"must be a list of {n} numbers, got {shown(v)}")
        return tuple(self.scalar(f"{field}[{i}]", x, positive) for i, x in enumerate(v))

    def directions(self, d, key, path) -> tuple:
        field = f"{path}.{key}"
        v = self.get(d, key, path)
        if not isinstance(v, (list, tuple)) or len(v) != 3:
            self.fail(field, f"must be a list of 3 directions (+1 or -1), got {shown(v)}")
        for i, x in enumerate(v):
            # Exactly +1 or -1: 1.7 is a typo, not a direction to truncate.
            if isinstance(x, bool) or x not in (1, -1):
                self.fail(f"{field}[{i}]", f"must be +1 or -1, got {shown(x)}")
        return tuple(int(x) for x in v)


def parse_robot(data: Any, source: str = "<robot>") -> Robot:
    """Validate a parsed robot YAML tree and build a :class:`Robot`; raises InputError.

    Every key must be known (a misspelt one is refused, not ignored) and every physical value must lie in
    its plausible range (:data:`BOUNDS`)."""
    r = _Reader(source)
    r.section(data, "", tuple(SECTIONS))
    name = check_name(r.get(data, "name", ""), source, "name")
    sv = r.section(r.get(data, "servo", ""), "servo", SERVO_KEYS)
    lim = r.section(r.get(sv, "joint_limits_deg", "servo"), "servo.joint_limits_deg", JOINT_NAMES)
    lower, upper = [], []
    for j in JOINT_NAMES:
        lo, hi = r.vector(lim, j, "servo.joint_limits_deg", 2)
        if not lo < hi:
            r.fail(f"servo.joint_limits_deg.{j}", f"lower {lo} must be < upper {hi}")
        lower.append(math.radians(lo))
        upper.append(math.radians(hi))
    servo = ServoSpec(
        lower=tuple(lower),
        upper=tuple(upper),
        pulse_min_us=r.number(sv, "pulse_min_us", "servo", positive=True),
        pulse_max_us=r.number(sv, "pulse_max_us", "servo", positive=True),
        update_hz=r.number(sv, "update_hz", "servo", positive=True),
        stall_torque_nm=r.number(sv, "stall_torque_nm", "servo", positive=True),
        no_load_speed_rad_s=r.number(sv, "no_load_speed_rad_s", "servo", positive=True),
        position_gain_per_s=r.number(sv, "position_gain_per_s", "servo", positive=True),
        deadband_rad=math.radians(r.number(sv, "deadband_deg", "servo", nonneg=True)),
        backlash_rad=math.radians(r.number(sv, "backlash_deg", "servo", nonneg=True)),
        mass_g=r.number(sv, "mass_g", "servo", positive=True),
        armature_kgm2=r.number(sv, "armature_kgm2", "servo", nonneg=True),
        derivative_time_s=r.number(sv, "derivative_time_s", "servo", nonneg=True),
    )
    if "body_size_mm" in sv:
        r.vector(sv, "body_size_mm", "servo", 3, positive=True)
    if not servo.pulse_min_us < servo.pulse_max_us:
        r.fail("servo.pulse_max_us", "must be greater than servo.pulse_min_us")

    legs_d = r.get(data, "legs", "")
    if isinstance(legs_d, Mapping):
        extra = set(legs_d) - set(LEG_NAMES)
        if extra:
            r.fail("legs", f"unknown leg(s) {shown(sorted(map(str, extra)))}; expected {list(LEG_NAMES)}")
    legs = {}
    for name_ in LEG_NAMES:
        p = f"legs.{name_}"
        ld = r.section(r.get(legs_d, name_, "legs"), p, LEG_KEYS)
        alpha = tuple(math.radians(a) for a in r.vector(ld, "alpha_deg", p, 3))
        legs[name_] = LegGeometry(
            name=name_,
            alpha=alpha,
            mount_mm=r.vector(ld, "mount_mm", p, 3),
            d1_mm=r.number(ld, "d1_mm", p, nonneg=True),
            d2_mm=r.number(ld, "d2_mm", p, positive=True),
            d3_mm=r.number(ld, "d3_mm", p, positive=True),
            d3x_mm=r.number(ld, "d3x_mm", p),
            lower=servo.lower,
            upper=servo.upper,
        )

    asm_d = r.section(r.get(data, "assembly", ""), "assembly", LEG_NAMES)
    assembly = {}
    for name_ in LEG_NAMES:
        p = f"assembly.{name_}"
        ad = r.section(r.get(asm_d, name_, "assembly"), p, ("offset_deg", "dir"))
        off = tuple(math.radians(o) for o in r.vector(ad, "offset_deg", p, 3))
        assembly[name_] = Assembly(offset=off, direction=r.directions(ad, "dir", p))

    pwm = r.section(r.get(data, "pwm", ""), "pwm", SECTIONS["pwm"])
    body = r.section(r.get(data, "body", ""), "body", SECTIONS["body"])
    masses = r.section(r.get(data, "masses", ""), "masses", tuple(MASS_KEYS))
    link_masses = {}
    for k, keys in MASS_KEYS.items():
        md = r.section(r.get(masses, k, "masses"), f"masses.{k}", keys)
        link_masses[k] = r.number(md, "mass_g", f"masses.{k}", positive=True)
        if "box_mm" in keys:
            r.vector(md, "box_mm", f"masses.{k}", 3, positive=True)
        if "com_mm" in keys:
            r.vector(md, "com_mm", f"masses.{k}", 3)
    coll = r.section(r.get(data, "collision", ""), "collision", tuple(COLLISION_KEYS))
    for k, keys in COLLISION_KEYS.items():
        cd = r.section(r.get(coll, k, "collision"), f"collision.{k}", keys)
        for key in keys:
            if key == "main_plate_mm":
                r.vector(cd, key, f"collision.{k}", 2, positive=True)
            else:
                r.number(cd, key, f"collision.{k}", positive=True)
    floor = r.section(r.get(data, "floor", ""), "floor", SECTIONS["floor"])
    foot = r.section(r.get(data, "foot", ""), "foot", SECTIONS["foot"])
    period = r.number(pwm, "period_ticks", "pwm", positive=True)
    if period != int(period):
        r.fail("pwm.period_ticks", f"must be an integer, got {period}")
    return Robot(
        source=source,
        name=name,
        legs=legs,
        servo=servo,
        assembly=assembly,
        pwm_timer_tick_hz=r.number(pwm, "timer_tick_hz", "pwm", positive=True),
        pwm_period_ticks=int(period),
        body_length_mm=r.number(body, "length_mm", "body", positive=True),
        body_width_mm=r.number(body, "width_mm", "body", positive=True),
        plate_thickness_mm=r.number(body, "plate_thickness_mm", "body", positive=True),
        plate_spacing_mm=r.number(body, "plate_spacing_mm", "body", positive=True),
        belly_below_origin_mm=r.number(body, "belly_below_origin_mm", "body", positive=True),
        foot_radius_mm=r.number(foot, "radius_mm", "foot", positive=True),
        link_masses_g=link_masses,
        floor_friction=r.number(floor, "friction", "floor", positive=True),
        floor_spinning_friction=r.number(floor, "spinning_friction", "floor", nonneg=True),
        floor_rolling_friction=r.number(floor, "rolling_friction", "floor", nonneg=True),
        raw=data,
    )


def load_robot(path: str | Path = DEFAULT_ROBOT_FILE) -> Robot:
    """Load and validate a robot YAML file; raises :class:`InputError` naming file and field."""
    from quadsim.common.fileio import read_yaml

    return parse_robot(read_yaml(path), str(path))


@lru_cache(maxsize=None)
def default_robot() -> Robot:
    """The robot of ``urdf/robot.yaml`` (cached)."""
    return load_robot(DEFAULT_ROBOT_FILE)
