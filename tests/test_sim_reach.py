"""The controller fed into the kinematics alone (no physics): every foot target is reachable."""
import math

import numpy as np
import pytest

from quadsim.model import kinematics
from quadsim.sim.episode import CONTROL_DT_S, make_controller
from quadsim.model.robot import default_robot
from quadsim.gait.variants import load_variants, resolve_params


@pytest.mark.parametrize("command", [("straight", 1.0), ("straight", -1.0), ("turn", 360.0), ("turn", -90.0)], ids=str)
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
    feet = []
    while not ctrl.idle:
        ctrl.update(CONTROL_DT_S)
        feet.append(ctrl.feet_mm.copy())
        assert len(feet) < 20000
    assert len(feet) > 10
    # Every tick in one vectorised call (the same IK per target as tick by tick).
    feet = np.array(feet)
    q = kinematics.servos_from_feet(robot, feet)  # raises UnreachableError
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
    # The IK solution lands where the controller asked.
    np.testing.assert_allclose(kinematics.feet_from_servos(robot, q), feet, atol=1e-6)
