"""The controller fed into the kinematics alone (no physics): every foot target is reachable."""
import math

import numpy as np
import pytest

from quadsim import kinematics
from quadsim.episode import CONTROL_DT_S, make_controller
from quadsim.robot import default_robot
from quadsim.variants import load_variants, resolve_params


@pytest.mark.parametrize("command", [("straight", 1.0), ("turn", 360.0), ("turn", -90.0)], ids=str)
@pytest.mark.parametrize("variant", sorted(load_variants()))
def test_every_commanded_foot_target_is_reachable(variant, command):
    robot = default_robot()
    ctrl = make_controller("python", resolve_params(variant), robot)
    gait, amount = command
    if gait == "turn":
        ctrl.add_turn(math.radians(amount))
    else:
        ctrl.add_walk_straight(amount)
    lo = np.array(robot.servo.lower)
    hi = np.array(robot.servo.upper)
    ticks = 0
    while not ctrl.idle:
        ctrl.update(CONTROL_DT_S)
        q = kinematics.servos_from_feet(robot, ctrl.feet_mm)  # raises UnreachableError
        assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
        # The IK solution lands where the controller asked.
        np.testing.assert_allclose(kinematics.feet_from_servos(robot, q), ctrl.feet_mm, atol=1e-6)
        ticks += 1
        assert ticks < 20000
    assert ticks > 10
