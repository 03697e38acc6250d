"""Every registered variant, C WalkScript and control tick against the Python reference, tick by tick:
the same turn planner, feet and joints, for a straight walk and a turn each way."""
from __future__ import annotations

import math

import numpy as np
import pytest

from quadsim.model import kinematics, sag
from quadsim.firmware.binding import TURN_PLANNER_NAMES, FirmwareWalkScript
from quadsim.gait.walk import TURN_PLANNERS, WalkScript, turn_planner_name
from quadsim.model.robot import default_robot
from quadsim.gait.variants import load_variants, resolve_params

pytestmark = pytest.mark.slow  # every variant through the C firmware's host build

DT_S = 0.02
# float32 (C) against float64 (Python): the feet and the joints commanded from them agree to rounding.
FEET_TOL_MM = 1e-2
JOINT_TOL_RAD = 1e-3
IDLE_TICKS_COMPARED = 3
# A creep cycle, and a turn each way: one cycle of the 45 deg variants, two of those that turn less per cycle.
COMMANDS = {"walk": ("add_walk_straight", 0.5), "left": ("add_turn", math.radians(25.0)),
            "right": ("add_turn", math.radians(-25.0))}
VARIANTS = sorted(load_variants())


def test_the_registries_name_the_same_planners():
    assert set(TURN_PLANNER_NAMES) == set(TURN_PLANNERS)
    assert {turn_planner_name(resolve_params(v)) for v in VARIANTS} == set(TURN_PLANNERS)


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("variant", VARIANTS)
def test_c_follows_python_tick_by_tick(variant, command):
    params = resolve_params(variant)
    robot = default_robot()
    py, c = WalkScript(params), FirmwareWalkScript(params)
    assert c.turn_planner_name == turn_planner_name(params)
    name, arg = COMMANDS[command]
    getattr(py, name)(arg)
    getattr(c, name)(arg)
    coxa = sag.CoxaDeadband(robot, params.deadband_compensation,
                            kinematics.servos_from_feet(robot, py.feet_mm, knee="up"))
    np.testing.assert_allclose(c.feet_mm, py.feet_mm, atol=FEET_TOL_MM)
    ticks, busy, steps = 0, None, set()
    while busy is None or ticks < busy + IDLE_TICKS_COMPARED:
        py.update(DT_S)
        c.update(DT_S)
        ticks += 1
        feet_err = float(np.max(np.abs(py.feet_mm - c.feet_mm)))
        assert feet_err < FEET_TOL_MM, f"tick {ticks}: feet differ by {feet_err:.2e} mm"
        # As run_episode commands the Python controller: its IK, compensated for the planned sag and deadband.
        q_py = kinematics.servos_from_feet(robot, py.feet_mm, knee="up")
        q_py = coxa(q_py, sag.compensate(robot, q_py, py.feet_mm, py.planned_stance, params.sag_compensation))
        joint_err = float(np.max(np.abs(q_py - c.joints_rad)))
        assert joint_err < JOINT_TOL_RAD, f"tick {ticks}: joints differ by {joint_err:.2e} rad"
        assert c.last_tick_status == 0, f"tick {ticks}: the firmware found no IK solution"
        assert (py.moving, py.step_index, py.idle) == (c.moving, c.step_index, c.idle), f"tick {ticks}"
        assert np.array_equal(py.planned_stance, c.planned_stance), f"tick {ticks}"
        steps.add(py.moving)
        assert ticks < 20000, "did not finish"
        if busy is None and py.idle and c.idle:
            busy = ticks
    assert steps >= {0, 1, 2, 3}, "every leg stepped"
