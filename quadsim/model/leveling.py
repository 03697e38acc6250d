"""Foot leveling: four foot heights a builder measures, turned into servo offset corrections.

Why: with +-3 deg servo assembly errors the four feet stand a few mm off one plane, so on four feet the
robot's weight goes wherever the errors put it, not where the gait planned it, and a foot whose load
moves slides. Only the feet's heights decide that, and a builder can measure them to a tenth of a mm:

- put the body on a block ``belly_y_mm`` tall (the stance height) on a flat table, legs hanging free,
  in the rest stance the robot powers up in (:func:`quadsim.gait.walk.rest_stance`);
- each foot that is perfectly assembled just touches the table; measure each foot's height above it
  (feeler gauges, or a block a few mm taller and a depth gauge), mm, +up (thesis Y).

:func:`level_offsets_rad` turns those heights into a correction of the firmware's per-servo assembly
offsets (docs/spec.md, Servo calibration) that lowers each foot by its height in that pose and leaves it where it was
across the floor. Only the servo angles change, so the correction is an ordinary calibration: it goes
into ``assembly.<leg>.offset_deg`` of the robot file (``quadsim level``) and from there into the
firmware's ``robot_params.h``.

Frames and units: feet in the body frame of docs/spec.md, Frames and units (X right, Y up, Z forward), mm; angles in
servo radians, (4, 3) in leg order RF RB LF LB and joint order coxa, femur, tibia. No pybullet here.
"""
from __future__ import annotations

import math
import re

import numpy as np

from quadsim.model import kinematics
from quadsim.common.errors import InputError
from quadsim.model.robot import LEG_NAMES, Robot

# Newton on each leg's three joints: the correction is a few degrees, so 4 steps reach 1e-9 mm; 2 spare.
NEWTON_STEPS = 6
# A measured height this large is no assembly error a correction should chase: the robot is broken.
MAX_HEIGHT_MM = 15.0
# The coarsest measurement a leveling takes (`--level-feet`): beyond it the reading says nothing.
MAX_RESOLUTION_MM = 5.0


def check_level_resolution(value, source: str = "--level-feet") -> float:
    """A leveling's measurement resolution, mm, in [0, MAX_RESOLUTION_MM]; else an InputError naming ``source``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(source, "level_feet", f"must be a number of mm, got {value!r}") from None
    if not (math.isfinite(v) and 0.0 <= v <= MAX_RESOLUTION_MM):
        raise InputError(source, "level_feet", f"must be in [0, {MAX_RESOLUTION_MM:g}] mm, got {value!r}")
    return v


def check_heights(values, source: str) -> np.ndarray:
    """(4,) measured foot heights, mm, each finite and within +-MAX_HEIGHT_MM; else an InputError."""
    try:
        h = np.asarray(values, dtype=float).reshape(4)
    except (TypeError, ValueError):
        raise InputError(source, "heights", f"must be four numbers (mm, RF RB LF LB), got {values!r}") from None
    for name, v in zip(LEG_NAMES, h):
        if not (math.isfinite(v) and abs(v) <= MAX_HEIGHT_MM):
            raise InputError(source, f"heights.{name}",
                             f"must be a finite height within +-{MAX_HEIGHT_MM:g} mm, got {float(v)!r}")
    return h


def foot_heights_mm(robot: Robot, stance_mm, true_error_rad) -> np.ndarray:
    """(4,) what the measurement reads: each foot's height (mm, +up) above its commanded position
    ``stance_mm`` (4, 3), body frame, on a robot whose joints sit ``true_error_rad`` (4, 3) off the
    commanded servo angles, with no load on the legs."""
    stance = np.asarray(stance_mm, dtype=float).reshape(4, 3)
    q = kinematics.servos_from_feet(robot, stance)
    true = kinematics.feet_from_servos(robot, q + np.asarray(true_error_rad, dtype=float).reshape(4, 3))
    return true[:, 1] - stance[:, 1]


def level_offsets_rad(robot: Robot, stance_mm, heights_mm) -> np.ndarray:
    """(4, 3) servo offset corrections, rad, that move each foot of ``stance_mm`` (4, 3) mm, body frame,
    straight down by its measured height ``heights_mm`` (4,) mm (+up), on the robot's own geometry.

    Add them to the firmware's assembly offsets: the servo then turns q + correction for a command q.
    Solved per leg by Newton's method on the forward kinematics, so the foot moves by exactly
    (0, -height, 0) in the pose measured; elsewhere the correction moves it by about as much.
    """
    stance = np.asarray(stance_mm, dtype=float).reshape(4, 3)
    h = np.asarray(heights_mm, dtype=float).reshape(4)
    q = kinematics.servos_from_feet(robot, stance)
    out = np.zeros((4, 3))
    for i, name in enumerate(LEG_NAMES):
        leg = robot.leg(name)
        # From where IK puts the foot (not the stance itself, 1e-14 mm away): no height, no correction.
        want = kinematics.forward(leg, kinematics.joint_from_servo(leg, q[i])) - np.array([0.0, h[i], 0.0])
        c = np.zeros(3)
        for _ in range(NEWTON_STEPS):
            theta = kinematics.joint_from_servo(leg, q[i] + c)
            miss = want - kinematics.forward(leg, theta)
            c = c + np.linalg.solve(kinematics.jacobian_mm_per_rad(leg, theta), miss)
        out[i] = c
    return out


def measurement_noise_mm(resolution_mm: float, seed: int, index: int) -> np.ndarray:
    """(4,) a measurement's reading errors, uniform in [-resolution_mm, +resolution_mm], drawn from
    (seed, index) alone, so the same scenario is always measured the same."""
    rng = np.random.default_rng([int(seed), int(index), 0x1E7E1])
    return rng.uniform(-resolution_mm, resolution_mm, 4)


def level_scenario(robot: Robot, stance_mm, scenario: dict, seed: int, resolution_mm: float) -> tuple[dict, dict]:
    """A drawn robot leveled as its builder would level it: ``scenario`` (the keys of
    :func:`quadsim.sim.episode.run_episode`) with ``offset_correction_rad`` set from its feet's heights in
    ``stance_mm`` (the gait's rest stance), each read to +-``resolution_mm`` (seeded by ``seed`` and
    the scenario's ``index``) and written down to 0.01 mm, and what was measured: ``heights_mm``, the
    ``offset_correction_deg`` and the ``resolution_mm``. ``quadsim level --heights`` with those heights
    gives the same correction."""
    err = scenario.get("assembly_error_rad")
    err = np.zeros((4, 3)) if err is None else np.asarray(err, dtype=float).reshape(4, 3)
    noise = measurement_noise_mm(resolution_mm, seed, int(scenario.get("index", 0)))
    heights = np.round(foot_heights_mm(robot, stance_mm, err) + noise, 2)
    correction = level_offsets_rad(robot, stance_mm, heights)
    out = {**scenario, "offset_correction_rad": [[round(float(v), 9) for v in row] for row in correction]}
    info = {"resolution_mm": float(resolution_mm), "heights_mm": [float(h) for h in heights],
            "offset_correction_deg": [[round(float(v), 4) for v in row] for row in np.degrees(correction)]}
    return out, info


def format_deg(values, sign: str = "") -> str:
    """Angles (deg) as the robot file and ``quadsim level`` write them: "a, b, c" to 0.001 deg, never "-0.000"."""
    return ", ".join(f"{round(float(v), 3) + 0.0:{sign}.3f}" for v in values)  # + 0.0 turns -0.0 into 0.0


_OFFSET_LINE = re.compile(r"^(\s+)(rf|rb|lf|lb)(\s*:\s*\{.*?offset_deg\s*:\s*)\[[^\]]*\](.*)$")


def robot_text_with_offsets(text: str, source: str, offsets_deg) -> str:
    """``text`` of a robot file with each leg's ``assembly.<leg>.offset_deg`` replaced by ``offsets_deg``
    (4, 3) deg, every other line (comments too) as it was. The assembly block must keep the one-line
    form of urdf/robot.yaml (``rf: {offset_deg: [..], dir: [..]}``); else an InputError naming ``source``."""
    offsets = np.asarray(offsets_deg, dtype=float).reshape(4, 3)
    lines = text.splitlines(keepends=True)
    try:
        start = next(i for i, line in enumerate(lines) if re.match(r"^assembly\s*:", line))
    except StopIteration:
        raise InputError(source, "assembly", "no top-level assembly block") from None
    done = set()
    for i in range(start + 1, len(lines)):
        if re.match(r"^\S", lines[i]):
            break  # the next top-level key
        m = _OFFSET_LINE.match(lines[i].rstrip("\n"))
        if m and m.group(2) not in done:
            values = format_deg(offsets[LEG_NAMES.index(m.group(2))])
            end = "\n" if lines[i].endswith("\n") else ""
            lines[i] = f"{m.group(1)}{m.group(2)}{m.group(3)}[{values}]{m.group(4)}{end}"
            done.add(m.group(2))
    missing = [n for n in LEG_NAMES if n not in done]
    if missing:
        raise InputError(source, f"assembly.{missing[0]}.offset_deg",
                         "not found as a one-line list (rf: {offset_deg: [..], dir: [..]})")
    return "".join(lines)


def non_planarity_mm(feet_mm) -> np.ndarray:
    """(...,) how far four feet (..., 4, 3) mm, body frame, are off one plane: the largest vertical
    distance of a foot from the least-squares plane y = a + b x + c z through all four, mm. What decides
    how a four-foot stance shares the weight: any three feet lie on a plane, the fourth's miss does not."""
    f = np.asarray(feet_mm, dtype=float)
    a = np.stack([np.ones(f.shape[:-1]), f[..., 0], f[..., 2]], axis=-1)  # (..., 4, 3)
    coef = np.linalg.solve(np.swapaxes(a, -1, -2) @ a, np.swapaxes(a, -1, -2) @ f[..., 1:2])
    return np.max(np.abs(f[..., 1] - (a @ coef)[..., 0]), axis=-1)
