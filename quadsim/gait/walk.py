"""The thesis' WalkScript (docs/spec.md, Gaits), ported to Python: a FIFO of actions stepped at 50 Hz.

Pure Python/numpy, no pybullet. Frame: thesis body frame (X right, Y up, Z forward), millimetres,
origin at the body centre; a positive turn angle is a left turn (counter-clockwise seen from above,
positive URDF yaw). Legs are indexed RF=0, RB=1, LF=2, LB=3. This module is the reference that the C
port (firmware/src/walkscript.c) follows operation by operation; it is complete.

Actions:
- a leg step: one foot moves to a target, along a line (straight walk) or along an arc about the body
  centre (turn), lifted by y = -belly + (1 - |2t - 1|^n) * lift, n = swing_lift_exponent (2: the
  thesis' parabola);
- a body move: all four feet move by the opposite of the body's motion (a translation in the body's
  ground plane and a rotation about the body centre), feet stay down.
Each action lasts 1 / speed seconds.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from quadsim.common.errors import InputError
from quadsim.common.fileio import read_yaml
from quadsim.model.kinematics import max_reach_mm
from quadsim.common.resources import data_path
from quadsim.model.robot import LEG_NAMES, Robot, default_robot
from quadsim.common.yamlio import number_problem, shown

DEFAULT_GAIT_FILE = data_path("gaits/default.yaml")
BODY = 4  # action target meaning "the whole body"
IDLE = -1
RF, RB, LF, LB = 0, 1, 2, 3
# A walk shorter than this (mm) or a turn smaller than this (rad) queues nothing (walkscript.c alike).
NOOP_WALK_MM = 1e-9
NOOP_TURN_RAD = 1e-12
# An action ends when its progress is within this of 1, so float32 (C) and float64 agree on the tick.
_PROGRESS_EPS = 1e-4
# A body shift stops short of taking a planned foot nearer than this (mm) to full stretch (a straight
# knee: out of reach a hair further, and no give left for the servo). walkscript.c alike.
REACH_MARGIN_MM = 2.0
# A foot target this far (mm) above its stance height is held up (turn_rest_hover_mm), not standing.
HELD_UP_TOL_MM = 1e-3


def _param(default, c_doc: str, bounds: tuple[float, float] | None = None, optional: bool = False,
           yaml_key: str | None = None):
    """A GaitParams field with its schema entry (see :class:`GaitParams`)."""
    return field(default=default, metadata={"c_doc": c_doc, "bounds": bounds, "optional": optional,
                                            "yaml_key": yaml_key})


@dataclass(frozen=True)
class GaitParams:
    """WalkScript parameters (docs/spec.md, Gaits). Lengths mm (thesis frame), angles rad.

    This class is the one schema of the gait parameters, in Python and in C. Each field is declared
    with :func:`_param`, whose metadata give:

    - ``c_doc``: the one-line comment of its macro in ``firmware/include/walk_params.h``;
    - ``bounds``: (lower, upper) of a numeric field in its gait-file units (PARAM_BOUNDS), None otherwise;
    - ``optional``: a gait file may leave it out, and it then takes its default (OPTIONAL_PARAMS);
    - ``yaml_key``: its gait-file key when that differs from the name (degrees for an angle).

    The field's type gives its C type in ``ws_params_t`` (firmware/include/walkscript.h): float ->
    ``float``, bool -> ``uint8_t``, a tuple of leg indices -> ``uint8_t[4]``. From the fields, in this
    order, ``quadsim firmware regen`` writes walk_params.h (one ``WALK_<NAME>`` macro each) and
    ws_params_init.h (``WS_PARAMS_INIT``, the struct filled from those macros), and the Python binding
    fills ``ws_params_t`` by field name (quadsim/firmware/binding.py). A test checks that ``ws_params_t``
    declares these fields with these C types in this order.
    """

    speed_steps_per_s: float = _param(2.0, "leg steps or body moves per second; each action lasts 1 / speed",
                                      bounds=(0.1, 10.0))
    max_turn_at_once_rad: float = _param(math.pi / 4, "largest turn of one five-step turn cycle (rad)",
                                         bounds=(1.0, 45.0), yaml_key="max_turn_at_once_deg")
    belly_y_mm: float = _param(45.0, "body origin above the feet (mm); a standing foot is at y = -belly",
                               bounds=(25.0, 90.0))
    leg_lift_mm: float = _param(20.0, "height of a stepping foot's parabola (mm)", bounds=(0.0, 50.0))
    leg_x_pos_mm: float = _param(85.0, "feet's sideways distance from the body centre (mm)", bounds=(40.0, 140.0))
    leg_z_retracted_mm: float = _param(60.0, "front feet's forward distance when retracted (mm); back feet mirrored",
                                       bounds=(0.0, 120.0))
    leg_stretch_half_mm: float = _param(25.0, "half of the longest step (mm)", bounds=(1.0, 50.0))
    right_balanced: bool = _param(True, "1: the right side steps first; 0: the mirror image")
    body_shift_mm: float = _param(0.0, "body shift towards the next support triangle before a lift (mm); "
                                       "0 in the thesis", bounds=(0.0, 60.0))
    turn_leg_order: tuple = _param((RB, RF, LF, LB), "order of the legs in a turn cycle (RF=0, RB=1, LF=2, LB=3)")
    # 0: the thesis; 1: command each stance leg past its target by its planned sag
    sag_compensation: float = _param(0.0, "gain on each stance joint's planned sag added to its command "
                                          "(quadsim/model/sag.py); 0 in the thesis", bounds=(0.0, 1.5))
    # Optional (OPTIONAL_PARAMS): the rotation-wave turn, the coxa deadband compensation, and shifts
    # that stop at the margin.
    turn_wave: bool = _param(False, "1: rotation-wave turn (the body turns a quarter cycle after each leg step); "
                                    "0: the thesis' turn", optional=True)
    deadband_compensation: float = _param(0.0, "gain on half the deadband added to each coxa command in its "
                                               "direction of motion (quadsim/model/sag.py)", bounds=(0.0, 1.5), optional=True)
    # False: a shift moves the body up to body_shift_mm towards the next support triangle's incentre;
    # True: the same way, but only as far as it takes to put the centre body_shift_mm inside (none when
    # it already is).
    body_shift_to_margin: bool = _param(False, "1: a shift towards the incentre stops once the centre is body_shift_mm "
                                               "inside the next support triangle; 0: it moves body_shift_mm (or to the "
                                               "incentre)", optional=True)
    # Fraction of a step at each end in which the foot only rises (lowers) and does not move along: a
    # foot that meets the floor early (a servo error puts it lower than planned) is not dragged. 0: the
    # thesis' step, which moves along all the way.
    swing_vertical_fraction: float = _param(0.0, "fraction of a step at each end in which the foot only rises or "
                                                 "lowers, so an early touchdown is not dragged; 0 in the thesis",
                                            bounds=(0.0, 0.45), optional=True)
    # > 0: the sweep turn (:class:`SweepTurn`), whose stagger alone holds the centre this far inside
    # every support triangle (mm), and the robot rests in that stagger (:func:`rest_stance`) instead of
    # the square. 0: off.
    turn_sweep_margin_mm: float = _param(0.0, "> 0: the sweep turn (the wave round the body and back), its stagger "
                                              "holding the centre this far inside every support triangle (mm), and the "
                                              "robot rests in that stagger; 0: off", bounds=(0.0, 40.0), optional=True)
    # Shape of a step's rise: the foot is lifted (1 - |2s - 1|^n) x leg_lift_mm at progress s. 2: the
    # thesis' parabola; larger n leaves and meets the floor more steeply, so a loaded foot spends fewer
    # ticks grazing it while its load moves onto the other legs.
    swing_lift_exponent: float = _param(2.0, "a step lifts its foot (1 - |2s - 1|^n) x leg_lift_mm at progress s; 2: "
                                             "the thesis' parabola, larger: steeper off and onto the floor",
                                        bounds=(1.0, 8.0), optional=True)
    # A turn plans turn_scale x the commanded angle: a gait whose steps' slip turns the body further than
    # planned (the sweep turns over-turn on the nominal robot) is calibrated with it. 1: as commanded.
    turn_scale: float = _param(1.0, "a turn plans this times the commanded angle, for a gait whose steps' slip turns "
                                    "the body further than planned; 1: as commanded", bounds=(0.8, 1.2), optional=True)
    # The sweep turn's body turns happen while the leg that ends one sweep and starts the next is in the
    # air, in one step from its landing before the turn to its landing after (no four-foot turn, and
    # two steps fewer a cycle). False: the body turns on four feet between the sweeps.
    turn_sweep_merge_ends: bool = _param(False, "1: the sweep turn's body turns happen while the leg that ends one "
                                                "sweep and starts the next is in the air, in one step; 0: on four feet "
                                                "between the sweeps", optional=True)
    # > 0 (merged sweep ends only): a turn's last step ends with its foot held this far (mm) above the
    # floor, so the robot rests on the last tripod, whose loads it planned, instead of on four feet of
    # unequal length; the next command sets the foot down first. 0: the robot rests on all four.
    turn_rest_hover_mm: float = _param(0.0, "> 0: a merged sweep turn's last step holds its foot this far up (mm), so "
                                            "the robot rests on the last tripod; the next command sets it down first; "
                                            "0: rests on four feet", bounds=(0.0, 20.0), optional=True)
    # True (merged sweep ends, swing_vertical_fraction > 0): a turning step turns the body only while its
    # foot is clear of the floor, over the middle 1 - 2 swing_vertical_fraction of the step, so the body
    # never turns while the foot may still touch where a servo error puts it low. False: over the whole step.
    turn_body_while_clear: bool = _param(False, "1: a merged sweep's turning step turns the body only while its foot "
                                                "is clear of the floor (the middle 1 - 2 x swing_vertical_fraction of "
                                                "the step); 0: over the whole step", optional=True)
    # Fraction of every leg step, at its end, in which the foot stands at its landing target: the step's
    # way, lift and body turn are done by 1 - h. A lagging servo has then set the foot down before the
    # next foot lifts, so the robot does not rock onto a diagonal in between. 0: the foot reaches its
    # target as the step ends.
    swing_hold_fraction: float = _param(0.0, "the last fraction of every leg step, in which the foot stands at its "
                                             "landing target (the way, lift and body turn done by 1 - h), so a lagging "
                                             "servo has set it down before the next foot lifts; 0: the target is "
                                             "reached as the step ends", bounds=(0.0, 0.25), optional=True)

    def to_dict(self, complete: bool = False) -> dict:
        """YAML-style dict (degrees for the turn, leg names for the order). An optional parameter at its
        default is left out, so gait files and task hashes from before it existed stay as they were;
        ``complete`` keeps every parameter."""
        d = asdict(self)
        d["max_turn_at_once_deg"] = math.degrees(d.pop("max_turn_at_once_rad"))
        d["turn_leg_order"] = [LEG_NAMES[i] for i in self.turn_leg_order]
        for k, default in OPTIONAL_PARAMS.items():
            if not complete and d[k] == default:
                del d[k]
        return d

    @property
    def step_time_s(self) -> float:
        return 1.0 / self.speed_steps_per_s

    @property
    def leg_z_nominal_mm(self) -> float:
        """Front feet's forward distance in the home stance (back feet mirrored)."""
        return self.leg_z_retracted_mm + self.leg_stretch_half_mm


# The schema's tables, read off GaitParams' fields (in field order).
_FIELDS = fields(GaitParams)
# YAML key -> (lower bound, upper bound); bounds keep the parameters physically meaningful.
PARAM_BOUNDS: dict[str, tuple[float, float]] = {f.metadata["yaml_key"] or f.name: f.metadata["bounds"]
                                                for f in _FIELDS if f.metadata["bounds"] is not None}
BOOL_KEYS = tuple(f.name for f in _FIELDS if f.type == "bool")
PARAM_KEYS = tuple(PARAM_BOUNDS) + BOOL_KEYS + ("turn_leg_order",)
# Parameters a complete gait file may leave out, with the value that then applies (the thesis').
OPTIONAL_PARAMS = {f.name: f.default for f in _FIELDS if f.metadata["optional"]}
# The sweep's two stagger patterns, in units of its stagger angle, for legs o0..o3 of the wave order:
# a sweep up steps the feet from A to B (o0 first), a sweep down from B back to A (o3 first).
SWEEP_A = (-3.0, -3.0, -1.0, -1.0)
SWEEP_B = tuple(a + 4.0 for a in SWEEP_A)  # (1, 1, 3, 3)


def _check_value(source: str, field: str, key: str, value: Any):
    """Validate one YAML value; returns it converted (float, bool or tuple of leg indices)."""
    if key in PARAM_BOUNDS:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(source, field, number_problem(value))
        v = float(value)
        lo, hi = PARAM_BOUNDS[key]
        if not math.isfinite(v) or not lo <= v <= hi:
            raise InputError(source, field, f"{v} is outside its bounds [{lo}, {hi}]")
        return v
    if key in BOOL_KEYS:
        if not isinstance(value, bool):
            raise InputError(source, field, f"must be true or false, got {shown(value)}")
        return value
    if key == "turn_leg_order":
        names = [str(x).lower() for x in value] if isinstance(value, (list, tuple)) else None
        if names is None or sorted(names) != sorted(LEG_NAMES):
            raise InputError(source, field, f"must list each of {list(LEG_NAMES)} once, got {shown(value)}")
        return tuple(LEG_NAMES.index(n) for n in names)
    raise InputError(source, field, f"unknown parameter; expected one of {sorted(PARAM_KEYS)}")


def params_from_mapping(data: Mapping, source: str, base: GaitParams | None = None,
                        require_all: bool = False, prefix: str = "") -> GaitParams:
    """GaitParams from a YAML mapping of parameter overrides over ``base`` (defaults if None)."""
    if not isinstance(data, Mapping):
        raise InputError(source, prefix or "(top level)", "must be a mapping of gait parameters")
    values = {}
    for key, value in data.items():
        field = f"{prefix}{key}"
        values[str(key)] = _check_value(source, field, str(key), value)
    if require_all:
        missing = [k for k in PARAM_KEYS if k not in values and k not in OPTIONAL_PARAMS]
        if missing:
            raise InputError(source, f"{prefix}{missing[0]}", "missing")
    kw = {}
    for k, v in values.items():
        if k == "max_turn_at_once_deg":
            kw["max_turn_at_once_rad"] = math.radians(v)
        else:
            kw[k] = v
    base = base or GaitParams()
    p = GaitParams(**{**asdict(base), **kw, "turn_leg_order": kw.get("turn_leg_order", base.turn_leg_order)})
    if p.turn_sweep_merge_ends and 0.0 < p.turn_sweep_margin_mm <= p.body_shift_mm:
        # A turning step makes and undoes no body shift, so the stagger alone must hold every lift.
        raise InputError(source, f"{prefix}turn_sweep_merge_ends",
                         f"needs body_shift_mm ({p.body_shift_mm:g}) below turn_sweep_margin_mm "
                         f"({p.turn_sweep_margin_mm:g}), so that no lift of the sweep shifts the body")
    merged_sweep = p.turn_sweep_margin_mm > 0.0 and p.turn_sweep_merge_ends
    if merged_sweep and not runs_round_the_body(p.turn_leg_order):
        # Any other order leaves a lift short of the margin, and a turning step cannot take a shift back.
        raise InputError(source, f"{prefix}turn_sweep_merge_ends",
                         f"needs turn_leg_order round the body anticlockwise seen from above ({' '.join(_ROUND)}, "
                         f"from any leg), so that no lift of the sweep shifts the body; got "
                         f"{' '.join(LEG_NAMES[i] for i in p.turn_leg_order)}")
    needs_merged = "needs the sweep turn with merged ends (turn_sweep_margin_mm > 0 and turn_sweep_merge_ends true)"
    if p.turn_rest_hover_mm > 0.0 and not merged_sweep:
        # Only a merged sweep ends on a leg step, and only the sweep's stagger holds the last tripod.
        raise InputError(source, f"{prefix}turn_rest_hover_mm", needs_merged)
    if p.turn_body_while_clear and not (merged_sweep and p.swing_vertical_fraction > 0.0):
        # Only a merged sweep's steps turn the body, and only vertical step ends leave a part to skip.
        raise InputError(source, f"{prefix}turn_body_while_clear", f"{needs_merged} and swing_vertical_fraction > 0")
    return p


# The thesis' turn order, which runs round the body anticlockwise seen from above.
_ROUND = ("rb", "rf", "lf", "lb")


def runs_round_the_body(order) -> bool:
    """Whether ``order`` (leg indices) runs round the body anticlockwise seen from above, as the
    thesis' RB RF LF LB does, starting at any leg: only then does the sweep's stagger alone hold the
    centre turn_sweep_margin_mm inside every lift's support triangle (its wave runs in the turn's sense)."""
    names = tuple(LEG_NAMES[i] for i in order)
    return any(names == _ROUND[k:] + _ROUND[:k] for k in range(4))


def load_gait_params(path: str | Path = DEFAULT_GAIT_FILE) -> GaitParams:
    """Load a complete gait parameter file (or a tuned.yaml); raises InputError naming file and key."""
    path = Path(path)
    data = read_yaml(path)
    if isinstance(data, Mapping) and isinstance(data.get("params"), Mapping):
        # A tuned.yaml of `quadsim tune`: the parameters sit under `params`, next to the search record.
        return params_from_mapping(data["params"], str(path), require_all=True, prefix="params.")
    return params_from_mapping(data, str(path), require_all=True)


def home_stance(p: GaitParams) -> np.ndarray:
    """Feet (4, 3) mm of the square home stance, body frame, order RF RB LF LB."""
    x, z, y = p.leg_x_pos_mm, p.leg_z_nominal_mm, -p.belly_y_mm
    return np.array([[x, y, z], [x, y, -z], [-x, y, z], [-x, y, -z]], dtype=float)


def sweep_stagger_rad(p: GaitParams) -> float:
    """The sweep turn's stagger angle q (rad): R sin(q) = turn_sweep_margin_mm, R the home feet's least
    distance from the body centre (ground plane)."""
    home = home_stance(p)
    r_mm = float(np.min(np.hypot(home[:, 0], home[:, 2])))
    return math.asin(min(1.0, p.turn_sweep_margin_mm / r_mm))


def rest_stance(p: GaitParams) -> np.ndarray:
    """Feet (4, 3) mm the controller stands in before its first command (the robot powers up in it),
    body frame: the square home stance, or for a sweep turn its stagger A for a left turn (which is
    stagger B of a right one), each foot turned about the centre from its square position by
    SWEEP_A x the stagger angle, so the centre is off both diagonals of the four feet (the turn
    planner's :meth:`TurnPlanner.rest_stance`)."""
    return turn_planner(p).rest_stance(p)


def rotate_ground(p: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rotate points (..., 3) about the body's vertical axis by a left-turn angle (thesis frame).

    A left turn (counter-clockwise from above) takes the front (+Z) towards the left (-X).
    """
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    out = np.array(p, dtype=float, copy=True)
    out[..., 0] = p[..., 0] * c - p[..., 2] * s
    out[..., 2] = p[..., 0] * s + p[..., 2] * c
    return out


@dataclass(frozen=True)
class QuadAction:
    """One gait step. ``who``: leg index 0..3 or BODY.

    Leg step: ``target`` (3,) foot target; ``turn_rad`` != 0 moves it on an arc about ``centre_xz``
    by that angle (the target is then the arc's end), else on a line.
    Body move: ``target`` (4, 3) feet after the move, ``turn_rad`` the body's rotation.
    ``kind`` is a label for reports: "step", "reposition", "shift", "body".
    """

    who: int
    target: tuple
    turn_rad: float = 0.0
    kind: str = "step"
    centre_xz: tuple = (0.0, 0.0)  # centre of a leg's arc, body frame (moves with a body shift)
    body_turn_rad: float = 0.0  # leg step: the body turns this much meanwhile, on the other three feet


def _incentre_xz(tri: np.ndarray) -> np.ndarray:
    """Incentre (X, Z) of a triangle of points (3, 3); the point of largest stability margin."""
    a = np.hypot(*(tri[1, [0, 2]] - tri[2, [0, 2]]))
    b = np.hypot(*(tri[0, [0, 2]] - tri[2, [0, 2]]))
    c = np.hypot(*(tri[0, [0, 2]] - tri[1, [0, 2]]))
    w = a + b + c
    if w <= 0.0:
        return tri[0, [0, 2]].copy()
    return (a * tri[0, [0, 2]] + b * tri[1, [0, 2]] + c * tri[2, [0, 2]]) / w


def _edges_xz(tri: np.ndarray):
    """(distance of the body centre inside the edge's line mm, inward unit normal (2,)) of each edge of a
    triangle of feet (3, 3) in X-Z; [] for a degenerate triangle."""
    pts = tri[:, [0, 2]]
    area2 = (pts[1, 0] - pts[0, 0]) * (pts[2, 1] - pts[0, 1]) - (pts[1, 1] - pts[0, 1]) * (pts[2, 0] - pts[0, 0])
    if area2 == 0.0:
        return []
    out = []
    for i in range(3):
        p, q = pts[i], pts[(i + 1) % 3]
        ex, ez = q - p
        n = math.copysign(1.0, area2) * np.array([-ez, ex]) / math.hypot(ex, ez)
        out.append((float(-(n @ p)), n))  # n . (centre - p), the centre at the origin
    return out


def _centre_margin_xz(tri: np.ndarray) -> float:
    """Signed distance (mm) of the body centre inside a triangle of feet (3, 3), in X-Z; < 0 outside."""
    return min((d for d, _ in _edges_xz(tri)), default=0.0)


def _shift_to_margin_xz(tri: np.ndarray, margin_mm: float) -> np.ndarray:
    """Shortest body move (X, Z) mm towards the incentre of a triangle of feet (3, 3) that puts the
    centre ``margin_mm`` inside it; never longer than ``margin_mm`` (the incentre rule's longest move,
    so the feet stay in reach) nor past the incentre."""
    c = _incentre_xz(tri)
    dist = math.hypot(c[0], c[1])
    if dist <= 1e-9:
        return np.zeros(2)
    u = c / dist
    t = 0.0
    for d, n in _edges_xz(tri):
        rate = float(n @ u)  # the margin to this edge gained per mm moved
        if d < margin_mm:
            t = max(t, (margin_mm - d) / rate if rate > 0.0 else dist)
    return u * min(t, dist, margin_mm)


class WalkScript:
    """The gait controller. Call :meth:`update` at the control rate (dt = 0.02 s).

    ``feet_mm`` (4, 3) holds the current foot targets in the body frame; ``moving`` is the stepping
    leg (0..3), BODY or IDLE; ``step_index`` counts the actions started (-1 before the first);
    ``action.kind`` says what the current action is for; ``turn_planner`` is the :class:`TurnPlanner`
    the params pick (:func:`turn_planner_name`), which plans every turn.
    """

    def __init__(self, params: GaitParams, robot: Robot | None = None):
        self.params = params
        # The legs' geometry bounds body shifts by reach (default: the robot file's).
        self._legs = [(robot or default_robot()).leg(n) for n in LEG_NAMES]
        self.home_mm = home_stance(params)
        self.feet_mm = rest_stance(params)
        self.script: deque[QuadAction] = deque()
        self.action: QuadAction | None = None
        self.prev_action: QuadAction | None = None
        self.time_s = 0.0
        self.running = False
        self._action_done = False
        self.step_index = -1
        self._start_feet = self.feet_mm.copy()
        self._body_T = np.zeros(2)
        # The planner works on where the feet will be once every queued action is done: the actual
        # feet (body frame), the nominal feet (as if the body had not been shifted) and that shift.
        self._plan_feet = self.feet_mm.copy()
        self._plan_nominal = self.feet_mm.copy()
        self._plan_shift_xz = np.zeros(2)
        # The turn planner the params pick, chosen once (it may keep state of its own).
        self.turn_planner = turn_planner(params)(self)

    # ---- public interface of the thesis' WalkScript ---------------------------------------------
    @property
    def moving(self) -> int:
        return self.action.who if (self.running and self.action is not None) else IDLE

    @property
    def planned_stance(self) -> np.ndarray:
        """(4,) bool: the feet the controller keeps on the ground now: not the stepping leg, nor a foot
        held above the stance height (y = -belly_y_mm) after a turn (``turn_rest_hover_mm``)."""
        m = self.moving
        s = ~self._held_up(self.feet_mm)
        if 0 <= m < 4:
            s[m] = False
        return s

    @property
    def idle(self) -> bool:
        """Nothing queued and the current action (if any) has finished."""
        return not self.script and (not self.running or self._action_done)

    def clear(self) -> None:
        """Drop every queued action; the current one finishes, and planning restarts from its end."""
        self.script.clear()
        end = self._end_feet(self.action, self._start_feet) if self.running and not self._action_done else self.feet_mm.copy()
        self._plan_feet = end.copy()
        self._plan_nominal = end.copy()
        self._plan_shift_xz = np.zeros(2)
        self.turn_planner.forget_stance()

    def add_walk_straight(self, distance_dm: float) -> None:
        """Queue a creep walk of ``distance_dm`` decimetres forward (negative: backward)."""
        d_mm = float(distance_dm) * 100.0
        if not math.isfinite(d_mm):
            raise ValueError("distance must be finite")
        if abs(d_mm) < NOOP_WALK_MM:
            return
        p = self.params
        n = math.ceil(abs(d_mm) / (2.0 * p.leg_stretch_half_mm) - 1e-9)
        unit = abs(d_mm) / (2.0 * n)
        sign = 1.0 if d_mm > 0 else -1.0
        # The trailing leg of a side steps first: back legs walking forward, front legs walking back.
        order = (RB, RF, LB, LF) if sign > 0 else (RF, RB, LF, LB)
        if not self.params.right_balanced:
            order = order[2:] + order[:2]
        self.turn_planner.forget_stance()  # the walk's square is no stance a turn planner keeps
        # Creep start (thesis fig. 15): the first side's feet one unit behind, the others at home.
        start = self.home_mm.copy()
        for leg in order[:2]:
            start[leg, 2] -= sign * unit
        self._reposition(start)
        for _ in range(n):
            for side in (order[:2], order[2:]):
                for leg in side:
                    tgt = self._plan_nominal[leg].copy()
                    tgt[2] += 2.0 * sign * unit
                    self._add_leg_step(leg, tgt, 0.0)
                after = self._plan_nominal.copy()
                after[:, 2] -= sign * unit
                self._add_body(after, 0.0)

    def add_turn(self, angle_rad: float) -> None:
        """Queue a turn in place by ``angle_rad`` (positive = left), at most max_turn_at_once per cycle."""
        angle = float(angle_rad)
        if not math.isfinite(angle):
            raise ValueError("angle must be finite")
        if abs(angle) < NOOP_TURN_RAD:
            return
        p = self.params
        angle *= p.turn_scale
        n = math.ceil(abs(angle) / p.max_turn_at_once_rad - 1e-9)
        phi = angle / n
        self.turn_planner.plan(n, phi)

    def _add_turning_step(self, leg: int, target: np.ndarray, arc_rad: float, body_turn_rad: float,
                          hover_mm: float = 0.0) -> None:
        """A step of ``leg`` to ``target`` (mm, body frame after the turn) on an arc of ``arc_rad`` over
        the floor, while the body turns by ``body_turn_rad`` on the other three feet (no body shift);
        with ``hover_mm`` > 0 the foot stops that far above ``target`` and stays up."""
        nominal = rotate_ground(self._plan_nominal, -body_turn_rad)
        nominal[leg] = target
        self._plan_shift_xz = np.zeros(2)
        self._plan_nominal = nominal
        end = np.array(target, dtype=float)
        end[1] += hover_mm
        self._append(QuadAction(who=leg, target=tuple(float(v) for v in end), turn_rad=arc_rad, kind="step",
                                body_turn_rad=body_turn_rad))

    def update(self, dt: float) -> None:
        """Advance by ``dt`` seconds (50 Hz in the firmware: dt = 0.02).

        An action that completes stays current for that tick (so ``moving`` names it); the next
        one starts on the following update.
        """
        if not self.running or self._action_done:
            if not self.script:
                self.running = False
                return
            self._start(self.script.popleft())
        self.time_s += dt
        s = min(self.time_s * self.params.speed_steps_per_s, 1.0)
        if s >= 1.0 - _PROGRESS_EPS:
            self.feet_mm = self._end_feet(self.action, self._start_feet)
            self.prev_action = self.action
            self._action_done = True
        else:
            self.feet_mm = self._pose(self.action, s)

    # ---- planning ------------------------------------------------------------------------------
    def _append(self, action: QuadAction) -> None:
        self.script.append(action)
        self._plan_feet = self._end_feet(action, self._plan_feet)

    def _add_leg_step(self, leg: int, nominal_target: np.ndarray, turn_rad: float, kind: str = "step",
                      to_margin: bool = False) -> None:
        """Queue a step of ``leg`` to ``nominal_target`` (mm, before any shift), after a body shift when
        body_shift_mm > 0; ``to_margin`` asks for the margin rule whatever body_shift_to_margin says."""
        p = self.params
        if p.body_shift_mm > 0.0:
            # Classic creep fix: move the CoM towards the incentre of the next support triangle first.
            others = np.delete(self._plan_feet, leg, axis=0)
            if to_margin or p.body_shift_to_margin:
                if _centre_margin_xz(others) < p.body_shift_mm:
                    self._add_shift(_shift_to_margin_xz(others, p.body_shift_mm), leg, nominal_target)
            else:
                c = _incentre_xz(others)
                dist = math.hypot(c[0], c[1])
                if dist > 1e-9:
                    self._add_shift(c * min(1.0, p.body_shift_mm / dist), leg, nominal_target)
        sx, sz = self._plan_shift_xz
        t = np.array(nominal_target, dtype=float)
        t[0] -= sx
        t[2] -= sz
        self._append(QuadAction(who=leg, target=tuple(t), turn_rad=turn_rad, kind=kind,
                                centre_xz=(-sx, -sz)))
        self._plan_nominal[leg] = nominal_target

    def _reach_limited(self, delta_xz, leg: int, nominal_target) -> np.ndarray:
        """``delta_xz`` (X, Z) mm, cut to the fraction t in [0, 1] of it that keeps every foot and the
        landing of ``leg``'s step at ``nominal_target`` (mm, before any shift) REACH_MARGIN_MM inside
        full stretch (:func:`quadsim.model.kinematics.max_reach_mm`); the whole of it when that holds.

        A point at a (X, Z) from its mount moves to a - t d; the largest t with |a - t d| <= R is the
        larger root of |d|^2 t^2 - 2 (a.d) t + |a|^2 - R^2 (the closest approach when there is none),
        continuous in a, so float32 (C) and float64 agree even for a foot that sits on the limit.
        """
        d = np.asarray(delta_xz, dtype=float)
        dd = float(d @ d)
        if dd < 1e-12:
            return d
        land = np.array(nominal_target, dtype=float)
        land[0] -= self._plan_shift_xz[0]
        land[2] -= self._plan_shift_xz[1]
        t = 1.0
        for i, pt in zip([0, 1, 2, 3, leg], np.vstack([self._plan_feet, land])):
            g = self._legs[i]
            r = float(max_reach_mm(g, pt[1])) - REACH_MARGIN_MM
            a = np.array([pt[0] - g.mount_mm[0], pt[2] - g.mount_mm[2]])
            ad = float(a @ d)
            disc = ad * ad - dd * (float(a @ a) - r * r)
            t = min(t, max(0.0, (ad + math.sqrt(max(disc, 0.0))) / dd))
        return d * t if t < 1.0 else d

    def _add_shift(self, delta_xz, leg: int, nominal_target) -> None:
        """A body shift by ``delta_xz`` (X, Z) mm in the body frame, cut short where it would take a foot
        out of reach (:meth:`_reach_limited`), before ``leg`` steps to ``nominal_target``: the feet move
        by its opposite."""
        delta_xz = self._reach_limited(delta_xz, leg, nominal_target)
        after = self._plan_feet.copy()
        after[:, 0] -= delta_xz[0]
        after[:, 2] -= delta_xz[1]
        self._plan_shift_xz = self._plan_shift_xz + delta_xz
        self._append(QuadAction(who=BODY, target=_tup(after), kind="shift"))

    def _add_body(self, nominal_after: np.ndarray, turn_rad: float) -> None:
        """A body move that ends with the feet at ``nominal_after`` and any body shift undone."""
        self._plan_shift_xz = np.zeros(2)
        self._plan_nominal = np.array(nominal_after, dtype=float)
        self._append(QuadAction(who=BODY, target=_tup(nominal_after), turn_rad=turn_rad, kind="body"))

    def _reposition(self, stance: np.ndarray) -> None:
        """Step every foot that is not at ``stance`` there, one at a time, back legs first, but a foot
        held up after a turn (``turn_rest_hover_mm``) first, so that no other leg lifts while it is up.
        A held foot is never at ``stance``: it stands turned in the sweep's stagger, off every stance
        repositioned to, and after a clear the plan's nominal foot is the held one."""
        up = self._held_up(self._plan_feet)
        for leg in sorted((RB, LB, RF, LF), key=lambda leg: not up[leg]):
            if np.max(np.abs(self._plan_nominal[leg] - stance[leg])) > 1e-6:
                self._add_leg_step(leg, stance[leg].copy(), 0.0, "reposition")

    def _held_up(self, feet: np.ndarray) -> np.ndarray:
        """(4,) bool: which of ``feet`` (4, 3) mm, body frame, are held above the stance height
        (y = -belly_y_mm; ``turn_rest_hover_mm``)."""
        return np.asarray(feet)[:, 1] > -self.params.belly_y_mm + HELD_UP_TOL_MM

    # ---- execution -----------------------------------------------------------------------------
    def _start(self, action: QuadAction) -> None:
        self.action = action
        self._start_feet = self.feet_mm.copy()
        if action.who == BODY:
            self._body_T = _body_translation(action, self._start_feet)
        self.time_s = 0.0
        self.running = True
        self._action_done = False
        self.step_index += 1

    def _end_feet(self, action: QuadAction, start: np.ndarray) -> np.ndarray:
        if action.who == BODY:
            return _body_pose(action, start, _body_translation(action, start), 1.0)
        out = rotate_ground(start, -action.body_turn_rad) if action.body_turn_rad else start.copy()
        out[action.who] = np.asarray(action.target, dtype=float)
        return out

    def _pose(self, action: QuadAction, s: float) -> np.ndarray:
        """Feet (4, 3) at progress s in [0, 1) of ``action``."""
        start = self._start_feet
        if action.who == BODY:
            return _body_pose(action, start, self._body_T, s)
        s, s_turn, lift = swing_profile(self.params, s)
        feet = start.copy()
        p0 = start[action.who]
        p1 = np.asarray(action.target, dtype=float)
        bt = action.body_turn_rad
        if bt:
            # The way is planned over the floor (the starting body frame); the body turns meanwhile.
            p1 = rotate_ground(p1, bt)
        if action.turn_rad != 0.0:
            # On the circle about the turn centre (a straight line would pass close to the leg's root).
            cx, cz = action.centre_xz
            rel0 = np.array([p0[0] - cx, p0[1], p0[2] - cz])
            foot = rotate_ground(rel0, action.turn_rad * s)
            r0 = math.hypot(rel0[0], rel0[2])
            r1 = math.hypot(p1[0] - cx, p1[2] - cz)
            k = (r0 + (r1 - r0) * s) / r0 if r0 > 1e-9 else 1.0
            foot[0] = foot[0] * k + cx
            foot[2] = foot[2] * k + cz
        else:
            foot = p0 + (p1 - p0) * s
        foot[1] = p0[1] + (p1[1] - p0[1]) * s + lift
        if bt:
            feet = rotate_ground(start, -bt * s_turn)
            foot = rotate_ground(foot, -bt * s_turn)
        feet[action.who] = foot
        return feet


def swing_profile(p: GaitParams, s: float) -> tuple[float, float, float]:
    """The foot's path within a leg step at progress ``s`` in [0, 1): (way, turn, lift_mm).

    ``way`` is the fraction of its way (line or arc, start to target) the foot has made, ``turn`` the
    fraction of the step's body turn done (a turning step's), ``lift_mm`` its height (mm) above the
    straight rise from start to target height. The swing parameters shape it: the step is done by
    1 - swing_hold_fraction, the foot then stands at its target; it rises
    (1 - |2s - 1|^swing_lift_exponent) x leg_lift_mm; for the first and last swing_vertical_fraction
    it only rises or lowers; and with turn_body_while_clear the body turns with the way."""
    h = p.swing_hold_fraction
    if h > 0.0:
        s = min(s / (1.0 - h), 1.0)  # the step is done by 1 - h; the foot then stands at its target
    s_turn = s
    lift = (1.0 - abs(2.0 * s - 1.0) ** p.swing_lift_exponent) * p.leg_lift_mm
    a = p.swing_vertical_fraction
    s = min(max((s - a) / (1.0 - 2.0 * a), 0.0), 1.0)  # progress along the way, once clear of the floor
    if p.turn_body_while_clear:
        s_turn = s  # the body turns with the foot's way, not while it rises or lowers
    return s, s_turn, lift


# ---- turn planners ---------------------------------------------------------------------------------
def wave_order(p: GaitParams, phi: float) -> tuple:
    """turn_leg_order for a left turn, reversed for a right one: the wave runs round the body in the
    sense of the turn (with the thesis' RB RF LF LB, anticlockwise seen from above)."""
    order = tuple(p.turn_leg_order)
    return order if phi > 0 else order[::-1]


class TurnPlanner:
    """A turn in place, planned into a :class:`WalkScript`'s queue with its planning primitives
    (``_reposition``, ``_add_leg_step``, ``_add_body``, ``_add_turning_step``). Every planner has the
    same interface; :func:`turn_planner` picks one from the gait parameters, once per WalkScript."""

    def __init__(self, ws: "WalkScript"):
        self.ws = ws

    @staticmethod
    def rest_stance(p: GaitParams) -> np.ndarray:
        """Feet (4, 3) mm, body frame, the robot stands in before its first command: the square."""
        return home_stance(p)

    def forget_stance(self) -> None:
        """The planned feet left any stance the planner keeps track of (a walk, or a clear)."""

    def plan(self, n: int, phi: float) -> None:
        """Queue ``n`` turn cycles of ``phi`` rad each (positive = left)."""
        raise NotImplementedError


class ThesisTurn(TurnPlanner):
    """The thesis' turn: from the home square, each leg of turn_leg_order steps phi on its arc about
    the body centre, then the body turns phi on four feet back into the square, once per cycle."""

    def plan(self, n: int, phi: float) -> None:
        ws = self.ws
        ws._reposition(ws.home_mm)
        for _ in range(n):
            for leg in ws.params.turn_leg_order:
                ws._add_leg_step(leg, rotate_ground(ws._plan_nominal[leg], phi), phi)
            ws._add_body(ws.home_mm.copy(), phi)


class WaveTurn(TurnPlanner):
    """The rotation-wave turn (``turn_wave``): ``n`` cycles of ``phi`` rad, from the home square back to it.

    After each leg step the body turns by phi / 4, so the feet keep a staggered pattern: when the
    k-th leg of the wave order lifts, leg k - 1 (just landed) is 3 phi / 8 ahead of its square
    position and leg k + 1 phi / 8 behind, so the two legs beside the lifted one lean towards it and
    the centre lies R sin(phi / 4) inside their diagonal, with no body shift. The first cycle steps
    from the square into that stagger and the last one back out. Their first and last lift (from a
    square) shift the body first (up to body_shift_mm towards the incentre), and a lift whose stagger
    leaves the centre less than body_shift_mm inside (a small phi) shifts just far enough to put it
    there; the body turn after each takes the shift back."""

    def plan(self, n: int, phi: float) -> None:
        ws = self.ws
        ws._reposition(ws.home_mm)
        order = wave_order(ws.params, phi)
        stagger = [(2 * k - 3) * phi / 8.0 for k in range(4)]
        for c in range(n):
            start = stagger if c > 0 else [0.0] * 4
            end = stagger if c < n - 1 else [0.0] * 4
            for k, leg in enumerate(order):
                step = end[k] - start[k] + phi  # lands where 4 - k more body turns take it to `end`
                # A lift from a square shifts by the gait's rule; the stagger's lifts only as far as it
                # falls short (a small phi staggers the feet too little).
                edge = (c == 0 and k == 0) or (c == n - 1 and k == 3)
                ws._add_leg_step(leg, rotate_ground(ws._plan_nominal[leg], step), step, to_margin=not edge)
                last = c == n - 1 and k == 3
                ws._add_body(ws.home_mm.copy() if last else rotate_ground(ws._plan_nominal, -phi / 4.0),
                             phi / 4.0)


class SweepTurn(TurnPlanner):
    """The sweep turn (``turn_sweep_margin_mm`` > 0): ``n`` sweep cycles of ``phi`` rad, the rotation
    wave run round the body and back.

    Legs o0..o3 of the wave order (:func:`wave_order`) stand in stagger A (SWEEP_A x q from their
    square positions, in the turn's sense, q = :func:`sweep_stagger_rad`) or B = A + 4 q. A sweep up
    steps o0, o1, o2, o3 from A to B, a sweep down o3, o2, o1, o0 from B to A; each step carries its
    foot across the diagonal through the centre and the opposite foot, so when any leg lifts the
    two beside it lean towards it and the centre is ``turn_sweep_margin_mm`` inside their diagonal,
    with the body standing still. After each sweep the body turns phi / 2, the only time the
    stance feet move: R phi / 2 per stance phase, however large the margin.

    All four feet of a stagger may sit turned by a common angle c (the body turn after the last
    sweep). A lift's margin depends only on the feet's offsets from each other, so a sweep up lands
    at B + max(c, 0) and a sweep down at A + min(c, 0): the stepped feet never lean less than the
    pattern asks. The planner remembers the stagger it leaves the feet in, as A or B of a left turn
    (A of a left turn is B of a right one, turned the other way). After a walk (or a clear) there
    is none, and the feet first step into :func:`rest_stance`."""

    def __init__(self, ws: "WalkScript"):
        super().__init__(ws)
        # The sweep stagger the planned feet stand in: (in A of a left turn, their common turn c, rad,
        # left positive), or None (the feet left it).
        self.stagger: tuple[bool, float] | None = (True, 0.0)

    @staticmethod
    def rest_stance(p: GaitParams) -> np.ndarray:
        """Stagger A of a left turn: each foot turned about the centre from its square position by
        SWEEP_A x the stagger angle (:func:`sweep_stagger_rad`)."""
        home = home_stance(p)
        q = sweep_stagger_rad(p)
        out = home.copy()
        for k, leg in enumerate(p.turn_leg_order):
            out[leg] = rotate_ground(home[leg], SWEEP_A[k] * q)
        return out

    def forget_stance(self) -> None:
        self.stagger = None

    def plan(self, n: int, phi: float) -> None:
        ws = self.ws
        order = wave_order(ws.params, phi)
        sense = 1.0 if phi > 0 else -1.0
        q = sweep_stagger_rad(ws.params)
        if self.stagger is None:
            ws._reposition(rest_stance(ws.params))
            if np.any(ws._plan_shift_xz != 0.0):
                ws._add_body(ws._plan_nominal.copy(), 0.0)  # take the repositioning's shifts back
            self.stagger = (True, 0.0)
        # A whole turn ends in A of a left turn with o0 stepped last, and every turn from there steps o0
        # first, so a foot held up (turn_rest_hover_mm) comes down in the next turn's first step.
        halves = []
        for _ in range(2 * n):
            in_a_left, c_left = self.stagger
            up = in_a_left == (sense > 0)  # in A, in the turn's sense
            c0 = sense * c_left
            c = max(c0, 0.0) if up else min(c0, 0.0)
            units = SWEEP_B if up else SWEEP_A
            arc = sense * ((4.0 if up else -4.0) * q + c - c0)  # from one pattern turned by c0 to the other by c
            halves.append(((0, 1, 2, 3) if up else (3, 2, 1, 0), units, c, arc))
            self.stagger = ((not up) == (sense > 0), sense * (c - abs(phi) / 2.0))
        self._add_sweeps(order, sense, q, phi, halves)

    def _add_sweeps(self, order, sense: float, q: float, phi: float, halves) -> None:
        """The sweeps of :meth:`plan` (``halves``: legs, pattern, turn c and arc of each),
        each followed by a body turn of phi / 2 on four feet; or, with ``turn_sweep_merge_ends``, each
        body turn made while the leg that ends one sweep, and starts the next, is in the air: it steps
        once, from its place before the turn to its landing in the next sweep (after the last sweep, to
        its place in the final stagger), on the arc of both steps."""
        ws = self.ws
        merged = ws.params.turn_sweep_merge_ends
        for i, (ks, units, c, arc) in enumerate(halves):
            # Merged, a sweep's first leg stepped in the turn before it, and its last steps in the next one.
            for k in (ks[(1 if i > 0 else 0):-1] if merged else ks):
                leg = order[k]
                ws._add_leg_step(leg, rotate_ground(ws.home_mm[leg], sense * (units[k] * q + c)), arc,
                                 to_margin=True)
            if not merged:
                ws._add_body(rotate_ground(ws._plan_nominal, -phi / 2.0), phi / 2.0)
                continue
            leg = order[ks[-1]]
            hover = 0.0
            if i + 1 < len(halves):
                ks2, units2, c2, arc2 = halves[i + 1]
                target, way = rotate_ground(ws.home_mm[leg], sense * (units2[ks2[0]] * q + c2)), arc + arc2
            else:
                target, way = rotate_ground(ws.home_mm[leg], sense * (units[ks[-1]] * q + c) - phi / 2.0), arc
                hover = ws.params.turn_rest_hover_mm  # the turn's last step: the robot rests on the others
            ws._add_turning_step(leg, target, way, phi / 2.0, hover)


# The registry of turn planners, by the name reports use.
TURN_PLANNERS: dict[str, type[TurnPlanner]] = {"thesis": ThesisTurn, "wave": WaveTurn, "sweep": SweepTurn}


def turn_planner_name(p: GaitParams) -> str:
    """The turn planner the gait parameters pick (the one place their turn flags are read): the
    sweep turn when turn_sweep_margin_mm > 0, else the wave turn when turn_wave, else the thesis'."""
    if p.turn_sweep_margin_mm > 0.0:
        return "sweep"
    return "wave" if p.turn_wave else "thesis"


def turn_planner(p: GaitParams) -> type[TurnPlanner]:
    """The :class:`TurnPlanner` class the gait parameters pick (:func:`turn_planner_name`)."""
    return TURN_PLANNERS[turn_planner_name(p)]


def _tup(a: np.ndarray) -> tuple:
    return tuple(tuple(float(v) for v in row) for row in np.asarray(a, dtype=float))


def _body_translation(action: QuadAction, start: np.ndarray) -> np.ndarray:
    """Body translation (X, Z) mm, in the starting body frame, that takes the feet to the target."""
    target = rotate_ground(np.asarray(action.target, dtype=float), action.turn_rad)
    d = start - target
    return np.array([d[:, 0].mean(), d[:, 2].mean()])


def _body_pose(action: QuadAction, start: np.ndarray, T: np.ndarray, s: float) -> np.ndarray:
    """Feet after the body has moved by s*T and turned by s*turn: p = R(-s turn)(p0 - s T)."""
    moved = start.copy()
    moved[:, 0] -= s * T[0]
    moved[:, 2] -= s * T[1]
    return rotate_ground(moved, -action.turn_rad * s)


# The largest command the firmware's protocol accepts (firmware/include/protocol.h): 4 pi rad, 100 dm.
MAX_AMOUNT = {"turn": 720.0, "straight": 100.0}  # degrees, decimetres


def check_amount(gait: str, amount: float, source: str = "--amount") -> float:
    """``amount`` (deg for a turn, dm for a straight walk) as a float; InputError unless it is finite
    and within what the firmware accepts, so a huge command is refused before anything is planned."""
    a = float(amount)
    limit = MAX_AMOUNT[gait]
    if not (math.isfinite(a) and abs(a) <= limit):
        unit = "deg" if gait == "turn" else "dm"
        raise InputError(source, "amount", f"must be finite and within +-{limit:g} {unit} (the firmware's range), got {a:g}")
    return a


def command_script(params: GaitParams, gait: str, amount: float) -> WalkScript:
    """A WalkScript with one command queued (``gait`` "turn": ``amount`` deg; else straight: dm), not run."""
    ws = WalkScript(params)
    if gait == "turn":
        ws.add_turn(math.radians(float(amount)))
    else:
        ws.add_walk_straight(float(amount))
    return ws


def plan_command(params: GaitParams, gait: str, amount: float) -> tuple[np.ndarray, np.ndarray]:
    """(feet_mm (N, 4, 3), planned stance (N, 4)) of one command at 50 Hz, thesis body frame: the
    home stance first, then the state after every update until the script is idle."""
    ws = command_script(params, gait, amount)
    feet, stance = [ws.feet_mm.copy()], [ws.planned_stance.copy()]
    while not ws.idle:
        ws.update(0.02)
        feet.append(ws.feet_mm.copy())
        stance.append(ws.planned_stance.copy())
    return np.asarray(feet), np.asarray(stance)


def trimmed_turn_scale(turn_scale: float, commanded_deg: float, achieved_deg: float,
                       source: str = "--measured-deg") -> float:
    """The ``turn_scale`` that makes a robot which turned ``achieved_deg`` (deg, body yaw over the floor,
    positive = left) when commanded ``commanded_deg`` under ``turn_scale`` turn as commanded: the turn
    it makes is proportional to the one it plans (measured under the servo errors: corr 0.998 between
    its 120 and 360 deg errors), so the trim is turn_scale x commanded / achieved, rounded to 6 decimals
    (what a gait file holds, so a study's trim and the file written from it run alike). InputError, naming
    ``source``, unless both turns are finite, non-zero, of one sense and the result within bounds."""
    c, a, k = float(commanded_deg), float(achieved_deg), float(turn_scale)
    if not (math.isfinite(c) and c != 0.0):
        raise InputError(source, "commanded_deg", f"must be a finite, non-zero turn, got {c:g}")
    if not (math.isfinite(a) and a * c > 0.0):
        raise InputError(source, "measured_deg", f"must be finite and turn the same way as the command "
                                                 f"({c:g} deg), got {a:g}")
    trimmed = round(k * c / a, 6)
    lo, hi = PARAM_BOUNDS["turn_scale"]
    if not lo <= trimmed <= hi:
        raise InputError(source, "turn_scale", f"trimmed to {trimmed:.4f}, outside its bounds [{lo}, {hi}]: "
                                               f"a robot that turns {a:g} deg for {c:g} is not a trim away")
    return trimmed
