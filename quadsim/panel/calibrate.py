"""Calibration at the bench, as ``quadsim level`` and ``quadsim trim-turn`` do it, through the same functions.

:func:`leveling` turns four measured foot heights (mm, +up, RF RB LF LB) into the corrected assembly
offsets and the robot file text ``quadsim level --heights ... --out FILE`` writes; :func:`turn_trim` gives
the gait file text and ``turn_scale`` of ``quadsim trim-turn``. Angles in degrees where the names say so.
Bad input is an :class:`quadsim.common.errors.InputError`, as on the command line; nothing here writes a file.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadsim.gait.walk import rest_stance
from quadsim.model.leveling import check_heights, format_deg, level_offsets_rad, robot_text_with_offsets
from quadsim.model.robot import DEFAULT_ROBOT_FILE, LEG_NAMES, load_robot
from quadsim.gait.variants import resolve_params, variant_label


@dataclass(frozen=True)
class Leveling:
    """One leveling: ``correction_deg`` and ``offsets_deg`` (the old offsets plus it), (4, 3) deg, and
    ``robot_text``, the robot file with those offsets, as ``quadsim level`` writes it."""

    heights_mm: np.ndarray
    correction_deg: np.ndarray
    offsets_deg: np.ndarray
    robot_text: str

    def lines(self) -> list[str]:
        """What ``quadsim level`` prints for it, one line a leg."""
        return [f"{n.upper()}: foot {h:+.2f} mm -> offsets {format_deg(c, '+')} deg (now {format_deg(new)})"
                for n, h, c, new in zip(LEG_NAMES, self.heights_mm, self.correction_deg, self.offsets_deg)]

    @property
    def offsets_rad(self) -> np.ndarray:
        """The new offsets as the robot file holds them (0.001 deg), in rad, for ``set offsets``."""
        return np.radians(np.round(self.offsets_deg, 3))


def leveling(heights_mm, robot_file=None, variant: str = "thesis", params_file=None,
             source: str = "heights") -> Leveling:
    """``quadsim level --heights H --robot ROBOT --variant V --params P`` without the write."""
    heights = check_heights(heights_mm, source)
    robot_file = Path(robot_file or DEFAULT_ROBOT_FILE)
    robot = load_robot(robot_file)
    correction_deg = np.degrees(level_offsets_rad(robot, rest_stance(resolve_params(variant, params_file)), heights))
    old_deg = np.degrees([robot.assembly[n].offset for n in LEG_NAMES])
    text = robot_text_with_offsets(robot_file.read_text(encoding="utf-8"), str(robot_file), old_deg + correction_deg)
    return Leveling(heights, correction_deg, old_deg + correction_deg, text)


def turn_trim(commanded_deg: float, measured_deg: float, variant: str = "thesis", params_file=None) -> tuple[str, float]:
    """``quadsim trim-turn --variant V --params P --commanded-deg C --measured-deg M`` without the write:
    (the gait file text, its new turn_scale)."""
    from quadsim.gait.trim import trimmed_gait_file

    return trimmed_gait_file(resolve_params(variant, params_file), variant_label(variant, params_file), commanded_deg,
                  measured_deg)
