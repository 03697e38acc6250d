"""IK against FK over the whole workspace, the thesis' singular points, symmetry."""
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from quadsim.model import kinematics as k
from quadsim.model.robot import LEG_NAMES, default_robot

ROBOT = default_robot()
LEGS = [ROBOT.leg(n) for n in LEG_NAMES]


def _holds(theta_all, valid, theta, tol=1e-7):
    err = np.abs(k.wrap_angle(theta_all - theta[..., None, :])).max(axis=-1)
    return np.any((err < tol) & valid, axis=-1)


@pytest.mark.parametrize("leg", LEGS, ids=LEG_NAMES)
def test_ik_recovers_10000_random_servo_triples(leg):
    rng = np.random.default_rng(20181)
    q = rng.uniform(leg.lower_arr, leg.upper_arr, size=(10_000, 3))
    theta = k.joint_from_servo(leg, q)
    p = k.forward(leg, theta)
    theta_all, valid = k.inverse(leg, p)
    assert theta_all.shape == (10_000, 4, 3) and valid.shape == (10_000, 4)
    assert np.all(_holds(theta_all, valid, theta))
    back = k.forward(leg, theta_all)
    err_mm = np.linalg.norm(back - p[:, None, :], axis=-1)
    assert np.max(err_mm[valid]) < 1e-6
    assert np.all(np.isfinite(theta_all))


servo_angle = st.floats(-math.pi / 2, math.pi / 2, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(leg_i=st.integers(0, 3), q1=servo_angle, q2=servo_angle, q3=servo_angle)
def test_ik_fk_property(leg_i, q1, q2, q3):
    leg = LEGS[leg_i]
    theta = k.joint_from_servo(leg, np.array([q1, q2, q3]))
    p = k.forward(leg, theta)
    theta_all, valid = k.inverse(leg, p)
    assert _holds(theta_all, valid, theta)
    for i in np.flatnonzero(valid):
        assert np.linalg.norm(k.forward(leg, theta_all[i]) - p) < 1e-6
        q = k.servo_from_joint(leg, theta_all[i])
        assert np.all(q >= leg.lower_arr - 1e-9) and np.all(q <= leg.upper_arr + 1e-9)


@settings(max_examples=300, deadline=None)
@given(leg_i=st.integers(0, 3), x=st.floats(-250, 250), y=st.floats(-200, 150), z=st.floats(-250, 250))
def test_ik_over_cartesian_workspace_never_nan(leg_i, x, y, z):
    """Any target: every valid solution lands on it, invalid ones hold zeros, never NaN."""
    leg = LEGS[leg_i]
    p = np.array([x, y, z])
    theta_all, valid = k.inverse(leg, p)
    assert np.all(np.isfinite(theta_all))
    for i in np.flatnonzero(valid):
        assert np.linalg.norm(k.forward(leg, theta_all[i]) - p) < 1e-6
    if valid.any():
        th = k.solve(leg, p)
        assert np.linalg.norm(k.forward(leg, th) - p) < 1e-6
    else:
        with pytest.raises(k.UnreachableError):
            k.solve(leg, p)


def _singular_cases():
    """(leg, theta1) pairs of the thesis' singular points that lie inside that leg's servo range."""
    cases = []
    for leg in LEGS:
        for t in (0.0, math.pi / 2, math.pi):
            q1 = float(k.wrap_angle(t - leg.alpha[0]))
            if leg.lower[0] <= q1 <= leg.upper[0]:
                cases.append(pytest.param(leg, t, id=f"{leg.name}-theta1={t:.3f}"))
    return cases


@pytest.mark.parametrize("leg,theta1", _singular_cases())
def test_thesis_singular_theta1(leg, theta1):
    """theta1 = 0 or pi divides by S1 = 0 in the thesis; theta1 = pi/2 is the back legs' root choice."""
    theta = np.array([theta1, 0.3, 0.9])
    p = k.forward(leg, theta)
    theta_all, valid = k.inverse(leg, p)
    assert _holds(theta_all, valid, theta, tol=1e-9)
    assert np.linalg.norm(k.forward(leg, k.solve(leg, p)) - p) < 1e-9


def test_every_singular_theta1_is_covered_by_some_leg():
    covered = set()
    for leg in LEGS:
        for t in (0.0, math.pi / 2, math.pi):
            q1 = float(k.wrap_angle(t - leg.alpha[0]))
            if leg.lower[0] <= q1 <= leg.upper[0]:
                covered.add(t)
    assert covered == {0.0, math.pi / 2, math.pi}


@pytest.mark.parametrize("leg", LEGS, ids=LEG_NAMES)
@pytest.mark.parametrize("theta2", [-0.5, 0.0, 0.4])
def test_fully_stretched_leg(leg, theta2):
    """theta3 = 0: femur and tibia in line, the edge of reach (r = 0 in the theta2 equation)."""
    theta = np.array([leg.alpha[0], theta2, 0.0])
    q = k.servo_from_joint(leg, theta)
    assert np.all(q >= leg.lower_arr) and np.all(q <= leg.upper_arr)
    p = k.forward(leg, theta)
    theta_all, valid = k.inverse(leg, p)
    assert _holds(theta_all, valid, theta, tol=1e-6)
    # 10 um further out along the stretched leg, away from the femur axis, is out of reach
    dx, dy, dz = leg.mount_mm
    femur_axis = np.array([dx + math.sin(leg.alpha[0]) * leg.d1_mm, dy, dz + math.cos(leg.alpha[0]) * leg.d1_mm])
    u = (p - femur_axis) / np.linalg.norm(p - femur_axis)
    with pytest.raises(k.UnreachableError, match=leg.name.upper()):
        k.solve(leg, p + 0.01 * u)


@pytest.mark.parametrize("leg", LEGS, ids=LEG_NAMES)
def test_target_on_first_servo_axis_is_unreachable(leg):
    dx, dy, dz = leg.mount_mm
    for y in (-80.0, -40.0, 0.0, 21.0, 60.0):
        with pytest.raises(k.UnreachableError) as exc:
            k.solve(leg, [dx, y, dz])
        assert leg.name.upper() in str(exc.value) and f"{y:.3f}" in str(exc.value)
        theta_all, valid = k.inverse(leg, [dx, y, dz])
        assert not valid.any() and np.all(np.isfinite(theta_all))


@pytest.mark.parametrize("leg", LEGS, ids=LEG_NAMES)
def test_just_outside_reach(leg):
    dx, dy, dz = leg.mount_mm
    a = leg.alpha[0]
    far = leg.d1_mm + leg.d2_mm + leg.d3_mm
    for extra in (0.001, 0.5, 20.0):
        r = math.hypot(far, leg.d3x_mm) + extra
        with pytest.raises(k.UnreachableError):
            k.solve(leg, [dx + math.sin(a) * r, dy, dz + math.cos(a) * r])


def test_unreachable_error_is_value_error_and_names_target():
    with pytest.raises(ValueError, match=r"leg RF: target \(500.000, 0.000, 0.000\)"):
        k.solve("rf", [500.0, 0.0, 0.0])


def test_solution_order_towards_then_away_knee_up_then_down():
    leg = ROBOT.leg("rf")
    p = k.forward(leg, k.joint_from_servo(leg, np.zeros(3)))
    theta_all, valid = k.inverse(leg, p)
    assert valid[0]
    # index 0 is the servos-centred pose itself: knee up, pointing towards the target
    np.testing.assert_allclose(k.servo_from_joint(leg, theta_all[0]), 0.0, atol=1e-12)
    # knee down has the knee below the hip-foot line: larger theta2
    if valid[1]:
        assert theta_all[1, 1] > theta_all[0, 1]
    np.testing.assert_allclose(k.solve(leg, p), theta_all[0], atol=1e-12)
    if valid[1]:
        np.testing.assert_allclose(k.solve(leg, p, knee="down"), theta_all[1], atol=1e-12)


def test_vectorised_leading_dimensions():
    leg = ROBOT.leg("lb")
    rng = np.random.default_rng(3)
    q = rng.uniform(-1.2, 1.2, size=(5, 7, 3))
    th = k.joint_from_servo(leg, q)
    p = k.forward(leg, th)
    assert p.shape == (5, 7, 3)
    theta_all, valid = k.inverse(leg, p)
    assert theta_all.shape == (5, 7, 4, 3) and valid.shape == (5, 7, 4)
    np.testing.assert_allclose(k.forward(leg, k.solve(leg, p)), p, atol=1e-9)
    # the same values one by one
    np.testing.assert_allclose(k.forward(leg, th[2, 3]), p[2, 3], atol=0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_raise_value_error(bad):
    with pytest.raises(ValueError):
        k.forward("rf", [0.0, bad, 0.0])
    with pytest.raises(ValueError):
        k.inverse("rf", [100.0, -40.0, bad])
    with pytest.raises(ValueError):
        k.solve("rf", [bad, -40.0, 100.0])
    with pytest.raises(ValueError):
        k.servo_from_joint("rf", [bad, 0, 0])


def test_servo_joint_round_trip_and_wrap():
    for leg in LEGS:
        q = np.array([-1.5, 0.2, 1.5])
        np.testing.assert_allclose(k.servo_from_joint(leg, k.joint_from_servo(leg, q)), q, atol=1e-12)
        np.testing.assert_allclose(k.servo_from_joint(leg, k.joint_from_servo(leg, q) + 2 * np.pi), q, atol=1e-12)


def _mirror_x(p):
    return p * np.array([-1.0, 1.0, 1.0])


def _mirror_z(p):
    return p * np.array([1.0, 1.0, -1.0])


@pytest.mark.parametrize("a,b,mirror", [("rf", "lf", _mirror_x), ("rb", "lb", _mirror_x),
                                        ("rf", "rb", _mirror_z), ("lf", "lb", _mirror_z)])
def test_left_right_front_back_symmetry(a, b, mirror):
    """Mirroring a leg's servo angles (coxa negated) mirrors its foot across the body's plane."""
    la, lb_ = ROBOT.leg(a), ROBOT.leg(b)
    rng = np.random.default_rng(7)
    q = rng.uniform(-1.5, 1.5, size=(2000, 3))
    qm = q * np.array([-1.0, 1.0, 1.0])
    pa = k.forward(la, k.joint_from_servo(la, q))
    pb = k.forward(lb_, k.joint_from_servo(lb_, qm))
    np.testing.assert_allclose(mirror(pa), pb, atol=1e-9)
    # and IK agrees: the mirrored target solves to the mirrored servo angles
    qa = k.servo_from_joint(la, k.solve(la, pa[:50]))
    qb = k.servo_from_joint(lb_, k.solve(lb_, mirror(pa[:50])))
    np.testing.assert_allclose(qa * np.array([-1, 1, 1]), qb, atol=1e-9)


def test_thesis_table_values():
    """The robot file holds the forward kinematics table of docs/spec.md exactly."""
    table = {
        "rf": (45, 35, 40, 4), "rb": (135, 35, -40, -4), "lf": (-45, -35, 40, -4), "lb": (-135, -35, -40, 4),
    }
    for n, (a1, dx, dz, d3x) in table.items():
        g = ROBOT.leg(n)
        assert g.alpha == (math.radians(a1), 0.0, math.radians(45))
        assert g.mount_mm == (dx, 21.0, dz)
        assert (g.d1_mm, g.d2_mm, g.d3_mm, g.d3x_mm) == (18.0, 40.0, 80.0, d3x)


def test_forward_matches_the_thesis_formula_at_centred_servos():
    leg = ROBOT.leg("rf")
    p = k.forward(leg, k.joint_from_servo(leg, np.zeros(3)))
    c = math.cos(math.pi / 4)
    reach = c * 80 + 40 + 18
    np.testing.assert_allclose(p, [c * 4 + c * reach + 35, -c * 80 + 21, -c * 4 + c * reach + 40], atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(leg_i=st.integers(0, 3), height=st.floats(-95.0, -5.0), turn=st.floats(-1.2, 1.2))
def test_max_reach_is_the_edge_of_the_ik(leg_i, height, turn):
    """A foot max_reach_mm from its mount (in any direction the coxa can point) is reachable a hair
    inside that distance and out of reach a hair beyond it: the planner's shift limit is the IK's."""
    g = ROBOT.leg(LEG_NAMES[leg_i])
    rho = float(k.max_reach_mm(g, height))
    assert rho > 0.0
    a = g.alpha[0] + turn  # direction from the mount, measured from +Z towards +X like alpha_1
    for dist, reachable in ((rho - 1e-3, True), (rho + 1e-3, False)):
        p = np.array([g.mount_mm[0] + math.sin(a) * dist, height, g.mount_mm[2] + math.cos(a) * dist])
        assert bool(np.any(k.inverse(g, p)[1])) == reachable, (dist, rho)


def test_max_reach_is_zero_where_no_distance_reaches():
    g = ROBOT.leg("rf")
    assert float(k.max_reach_mm(g, g.mount_mm[1] - (g.d2_mm + g.d3_mm) - 1.0)) == 0.0
    lo, hi = k.reach_annulus_mm(g, -48.0)
    assert hi <= float(k.max_reach_mm(g, -48.0)) < hi + 0.1  # the scan along the neutral direction agrees


@settings(max_examples=300, deadline=None)
@given(leg_i=st.integers(0, 3), q1=servo_angle, q2=servo_angle, q3=servo_angle)
def test_jacobian_is_the_derivative_of_forward(leg_i, q1, q2, q3):
    """Central differences of FK (step 1e-6 rad) agree with the analytic Jacobian to 1e-5 mm/rad."""
    leg = LEGS[leg_i]
    theta = k.joint_from_servo(leg, np.array([q1, q2, q3]))
    h = 1e-6
    numeric = np.stack([(k.forward(leg, theta + h * e) - k.forward(leg, theta - h * e)) / (2 * h)
                        for e in np.eye(3)], axis=-1)
    np.testing.assert_allclose(k.jacobian_mm_per_rad(leg, theta), numeric, rtol=0, atol=1e-5)


def test_jacobian_vectorises_over_leading_dimensions():
    rng = np.random.default_rng(3)
    theta = k.joint_from_servo(LEGS[2], rng.uniform(-1.0, 1.0, size=(5, 7, 3)))
    j = k.jacobian_mm_per_rad(LEGS[2], theta)
    assert j.shape == (5, 7, 3, 3)
    np.testing.assert_array_equal(j[3, 4], k.jacobian_mm_per_rad(LEGS[2], theta[3, 4]))


def _f32(x):
    return np.asarray(x, dtype=np.float32).astype(float)


def test_target_within_rounding_of_the_coxa_axis_offset_is_reachable():
    """RF with these servos puts the foot right at the first axis' sideways offset (rho = |d3x|): once
    rounded to float32 the target lies 4e-6 mm^2 inside it in r^2, and is still reached."""
    leg = ROBOT.leg("rf")
    q = np.array([0.0, 0.95, 0.3774190938148885])
    p = _f32(k.forward(leg, k.joint_from_servo(leg, q)))
    dx, _, dz = leg.mount_mm
    assert (p[0] - dx) ** 2 + (dz - p[2]) ** 2 - leg.d3x_mm ** 2 < 0.0  # the rounded target is off the edge
    theta_all, valid = k.inverse(leg, p)
    assert valid[0] and valid[2]
    assert np.linalg.norm(k.forward(leg, theta_all[0]) - p) < 1e-3
    np.testing.assert_allclose(k.servo_from_joint(leg, k.solve(leg, p))[1:], q[1:], atol=1e-3)


def test_rounding_slack_is_tiny_beside_the_reach():
    """The slack only covers float32 rounding: a target 1e-3 mm inside the axis offset stays unreachable."""
    leg = ROBOT.leg("rf")
    dx, dy, dz = leg.mount_mm
    rho = abs(leg.d3x_mm) - 1e-3
    with pytest.raises(k.UnreachableError):
        k.solve(leg, [dx + rho, dy - 80.0, dz])


@settings(max_examples=300, deadline=None)
@given(leg_i=st.integers(0, 3), q=st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3))
@example(leg_i=0, q=[0.0, 0.95, 0.3774190938148885])
def test_fk_of_in_range_servos_rounded_to_float32_is_reachable(leg_i, q):
    """Whatever FK reaches from servos inside their limits stays reachable once rounded to float32 (as
    the wire and the firmware carry it), and the solution lands on it."""
    leg = LEGS[leg_i]
    p = _f32(k.forward(leg, k.joint_from_servo(leg, np.asarray(q))))
    theta = k.solve(leg, p)
    assert np.linalg.norm(k.forward(leg, theta) - p) < 1e-2
