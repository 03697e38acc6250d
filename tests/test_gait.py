"""The WalkScript port, without physics: step structure, step height, arcs, FIFO, parameter file."""
import dataclasses
import itertools
import math

import numpy as np
import pytest
import yaml
from hypothesis import example, given, settings, strategies as st

from quadsim.gait import walk as g

from quadsim.model import kinematics
from quadsim.common.errors import InputError
from quadsim.gait.walk import BODY, IDLE, GaitParams, WalkScript, home_stance, load_gait_params
from quadsim.model.robot import default_robot

DT = 0.02


def run(ws, max_ticks=100_000):
    """Step to idle; returns per-tick (moving, step_index, kind, feet)."""
    rows = []
    for _ in range(max_ticks):
        if ws.idle:
            break
        ws.update(DT)
        rows.append((ws.moving, ws.step_index, ws.action.kind, ws.feet_mm.copy()))
    assert ws.idle
    return rows


def actions(ws):
    return [(a.who, a.kind) for a in ws.script]


def test_default_file_is_the_dataclass_default():
    assert load_gait_params() == GaitParams()


def test_creep_is_six_steps_per_cycle_in_thesis_order():
    ws = WalkScript(GaitParams())
    ws.add_walk_straight(1.0)  # 100 mm = 2 cycles of 2 x 25 mm
    acts = actions(ws)
    reposition = [a for a in acts if a[1] == "reposition"]
    cycle = [a for a in acts if a[1] != "reposition"]
    assert [w for w, _ in reposition] == [g.RB, g.RF]
    assert [w for w, _ in cycle] == [g.RB, g.RF, BODY, g.LB, g.LF, BODY] * 2


def test_creep_body_displacement_exact():
    """Two body moves of one unit each per cycle: the body travels the distance asked."""
    p = GaitParams()
    ws = WalkScript(p)
    ws.add_walk_straight(0.5)  # one cycle, unit 25 mm
    total = 0.0
    last = ws.feet_mm.copy()
    for moving, idx, kind, feet in run(ws):
        if moving == BODY or (kind == "body"):
            total += float(np.mean(last[:, 2] - feet[:, 2]))
        last = feet
    assert total == pytest.approx(50.0, abs=1e-9)


def test_turn_is_five_steps_per_cycle_at_most_45_deg():
    ws = WalkScript(GaitParams())
    ws.add_turn(math.radians(100))  # 3 cycles of 33.3 deg
    acts = actions(ws)
    assert acts == [(g.RB, "step"), (g.RF, "step"), (g.LF, "step"), (g.LB, "step"), (BODY, "body")] * 3
    phis = [a.turn_rad for a in ws.script]
    assert all(v == pytest.approx(math.radians(100) / 3) for v in phis)


def test_turn_feet_move_on_circles_and_end_on_the_square():
    p = GaitParams()
    ws = WalkScript(p)
    ws.add_turn(math.radians(45))
    r0 = np.hypot(ws.feet_mm[:, 0], ws.feet_mm[:, 2])
    for moving, idx, kind, feet in run(ws):
        r = np.hypot(feet[:, 0], feet[:, 2])
        np.testing.assert_allclose(r, r0, atol=1e-9)
    np.testing.assert_allclose(ws.feet_mm, home_stance(p), atol=1e-9)


def test_left_turn_moves_front_feet_left():
    ws = WalkScript(GaitParams())
    ws.add_turn(math.radians(45))
    rf0 = ws.feet_mm[g.RF].copy()
    for moving, idx, kind, feet in run(ws):
        if moving == g.RF:
            last = feet[g.RF]
    # RF (front right) rotates counter-clockwise from above: towards the front centre line
    assert last[0] < rf0[0] and last[2] > rf0[2]
    assert last[0] == pytest.approx(0.0, abs=1e-9)


def test_step_height_is_the_thesis_parabola():
    p = GaitParams()
    ws = WalkScript(p)
    ws.add_turn(math.radians(45))
    heights = [feet[g.RB, 1] for moving, idx, kind, feet in run(ws) if moving == g.RB]
    n = round(p.step_time_s / DT)
    t = np.arange(1, n) / n
    expected = -p.belly_y_mm + (1 - (2 * t - 1) ** 2) * p.leg_lift_mm
    np.testing.assert_allclose(heights[: n - 1], expected, atol=1e-9)
    assert max(heights) == pytest.approx(expected.max(), abs=1e-9) and max(heights) <= -p.belly_y_mm + p.leg_lift_mm


def test_planned_stance_and_idle():
    ws = WalkScript(GaitParams())
    assert ws.moving == IDLE and ws.idle and ws.planned_stance.all()
    ws.add_turn(0.3)
    ws.update(DT)
    assert ws.moving == g.RB and list(ws.planned_stance) == [True, False, True, True]


def test_clear_drops_queue_but_finishes_current_action():
    ws = WalkScript(GaitParams())
    ws.add_turn(math.radians(90))
    for _ in range(5):
        ws.update(DT)
    ws.clear()
    assert not ws.script
    rows = run(ws)
    assert {r[0] for r in rows} == {g.RB}
    # and planning continues from where the feet are
    ws.add_turn(math.radians(10))
    assert ws.script[0].kind == "reposition" and ws.script[0].who == g.RB


def test_turn_then_walk_repositions():
    ws = WalkScript(GaitParams())
    ws.add_walk_straight(0.5)
    ws.add_turn(math.radians(30))
    kinds = [(a.who, a.kind) for a in ws.script]
    assert kinds.count((g.RB, "reposition")) == 2  # into the creep start, then back to the square
    run(ws)
    np.testing.assert_allclose(ws.feet_mm, home_stance(ws.params), atol=1e-9)


def test_body_shift_moves_com_into_the_next_triangle():
    p = GaitParams(body_shift_mm=20.0)
    ws = WalkScript(p)
    ws.add_turn(math.radians(20))
    first = ws.script[0]
    assert first.who == BODY and first.kind == "shift"
    feet = np.asarray(first.target)
    tri = np.delete(feet, g.RB, axis=0)[:, [0, 2]]
    # the body centre (origin) is now strictly inside the triangle of RF, LF, LB
    def side(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    o = np.zeros(2)
    s = [side(tri[i], tri[(i + 1) % 3], o) for i in range(3)]
    assert all(v > 0 for v in s) or all(v < 0 for v in s)
    run(ws)
    np.testing.assert_allclose(ws.feet_mm, home_stance(p), atol=1e-9)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_commands_rejected(bad):
    ws = WalkScript(GaitParams())
    with pytest.raises(ValueError):
        ws.add_turn(bad)
    with pytest.raises(ValueError):
        ws.add_walk_straight(bad)
    assert not ws.script


def _write(tmp_path, **changes):
    d = yaml.safe_load(g.DEFAULT_GAIT_FILE.read_text())
    for k, v in changes.items():
        if v is KeyError:
            del d[k]
        else:
            d[k] = v
    f = tmp_path / "gait.yaml"
    f.write_text(yaml.safe_dump(d))
    return f


@pytest.mark.parametrize("key,value,problem", [
    ("belly_y_mm", 500.0, "outside its bounds"),
    ("belly_y_mm", "high", "must be a number"),
    ("speed_steps_per_s", KeyError, "missing"),
    ("right_balanced", 1, "true or false"),
    ("turn_leg_order", ["rb", "rb", "lf", "lb"], "each of"),
    ("wobble", 3, "unknown parameter"),
])
def test_bad_gait_file(tmp_path, key, value, problem):
    f = _write(tmp_path, **{key: value})
    with pytest.raises(InputError) as exc:
        load_gait_params(f)
    assert str(exc.value).startswith(f"{f}: {key}: ") and problem in str(exc.value)


WAVE = GaitParams(turn_wave=True, body_shift_mm=20.0, leg_x_pos_mm=90.0, leg_z_retracted_mm=65.0)


def _lift_margins_mm(params, angle_deg, gait="turn"):
    """Planned margin of the body centre in the support triangle at every tick with a leg in the air."""
    from analysis.stability import margin_of_point_mm
    from analysis.support import support_polygon

    feet, stance = g.plan_command(params, gait, angle_deg)
    return [margin_of_point_mm(np.zeros(2), support_polygon(f[s][:, [0, 2]]))
            for f, s in zip(feet, stance) if s.sum() == 3]


@pytest.mark.parametrize("angle_deg", [360.0, -360.0, 90.0, 30.0])
def test_wave_turn_holds_its_margin_with_two_shifts(angle_deg):
    ws = g.command_script(WAVE, "turn", angle_deg)
    script = list(ws.script)
    # Only the first lift (out of the square) and the last (back into it) shift the body: the stagger
    # holds the centre 24.8 mm inside at the others.
    assert [a.kind for a in script].count("shift") == 2
    assert sum(a.turn_rad for a in script if a.who == BODY) == pytest.approx(math.radians(angle_deg))
    assert min(_lift_margins_mm(WAVE, angle_deg)) >= 20.0 - 0.05
    run(ws)
    np.testing.assert_allclose(ws.feet_mm, home_stance(WAVE), atol=1e-9)


def test_wave_turn_in_the_other_sense_has_to_shift_at_every_lift():
    # The stagger only leans the right way when the wave runs round the body in the sense of the turn:
    # the other way round, it holds no lift's centre inside and each of the 32 lifts shifts the body.
    backwards = GaitParams(**{**WAVE.__dict__, "turn_leg_order": (g.LB, g.LF, g.RF, g.RB)})
    no_shift = GaitParams(**{**backwards.__dict__, "body_shift_mm": 0.0})
    assert min(_lift_margins_mm(no_shift, 360.0)) < 0.0
    assert [a.kind for a in g.command_script(no_shift, "turn", 360.0).script].count("shift") == 0  # none asked
    assert [a.kind for a in g.command_script(backwards, "turn", 360.0).script].count("shift") == 32


def test_optional_parameters_default_and_stay_out_of_the_dict(tmp_path):
    p = load_gait_params()  # a gait file without the optional keys means the thesis
    assert p.turn_wave is False and p.deadband_compensation == 0.0
    d = yaml.safe_load(g.DEFAULT_GAIT_FILE.read_text())
    for k in g.OPTIONAL_PARAMS:
        d.pop(k, None)
    f = tmp_path / "old.yaml"
    f.write_text(yaml.safe_dump(d))
    assert load_gait_params(f) == p
    assert not set(g.OPTIONAL_PARAMS) & set(p.to_dict())
    assert WAVE.to_dict()["turn_wave"] is True


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(phi_deg=st.floats(8.0, 45.0), x_mm=st.floats(70.0, 100.0), shift_mm=st.floats(5.0, 30.0),
       cycles=st.floats(0.05, 3.0), left=st.booleans())
@example(phi_deg=8.0, x_mm=98.0, shift_mm=30.0, cycles=1.0, left=False)  # every shift stops at reach
def test_wave_margin_law(phi_deg, x_mm, shift_mm, cycles, left):
    """Over the whole space, a turn of any size down to a twentieth of a cycle: every lift of a wave turn
    keeps the centre body_shift_mm inside its support triangle, by the stagger where it is large enough
    and by a shift where it is not (these stances' triangles have room for 30 mm), but where that shift
    would take a foot nearer than REACH_MARGIN_MM to full stretch (feet 98 mm out: 29.8 mm)."""
    p = GaitParams(turn_wave=True, body_shift_mm=shift_mm, leg_x_pos_mm=x_mm, leg_z_retracted_mm=x_mm - 25.0,
                   max_turn_at_once_rad=math.radians(phi_deg))
    angle = cycles * phi_deg * (1 if left else -1)
    cut_by_reach = [after_mm <= g.REACH_MARGIN_MM + 1e-6 for _, after_mm in _shift_reach_slack_mm(p, "turn", angle)]
    for (_, margin_mm), cut in zip(_shifts(p, "turn", angle), cut_by_reach):
        assert margin_mm >= shift_mm - 0.05 or cut
    if not any(cut_by_reach):
        assert min(_lift_margins_mm(p, angle)) >= shift_mm - 0.05


@pytest.mark.parametrize("angle_deg", [5.0, -5.0, 15.0])
def test_small_wave_turn_shifts_where_its_stagger_is_short(angle_deg):
    # A 5 deg cycle staggers the feet by a fraction of a mm: every lift shifts, as the classic creep does.
    script = list(g.command_script(WAVE, "turn", angle_deg).script)
    assert [a.kind for a in script].count("shift") == 4
    # Just far enough: each lift's centre ends body_shift_mm inside, not deeper (more shift, more slip).
    np.testing.assert_allclose(_lift_margins_mm(WAVE, angle_deg), 20.0, atol=1e-6)


SWEEP = GaitParams(turn_sweep_margin_mm=20.0, body_shift_mm=15.0, max_turn_at_once_rad=math.radians(20.0),
                   leg_x_pos_mm=85.0, leg_z_retracted_mm=60.0)


def _queue(ws, commands):
    """Queue turns (deg, positive left) and walks ('w', dm) on ``ws``."""
    for c in commands:
        if isinstance(c, tuple):
            ws.add_walk_straight(c[1])
        else:
            ws.add_turn(math.radians(c))


# The leg orders a merged sweep accepts: round the body anticlockwise seen from above, from any leg.
ROUND_ORDERS = [o for o in itertools.permutations(range(4)) if g.runs_round_the_body(o)]


def _planned_lifts(ws, feet):
    """(kind, centre's planned margin mm in the other three feet) of every leg step queued on ``ws``,
    planning from ``feet``; and the feet after the last action."""
    out = []
    for a in list(ws.script):
        if a.who != BODY:
            out.append((a.kind, g._centre_margin_xz(np.delete(feet, a.who, axis=0))))
        feet = ws._end_feet(a, feet)
    return out, feet


def _diagonal_distances_mm(feet):
    """Distances (mm) of the body centre from the RF-LB and RB-LF diagonals of four feet (4, 3)."""
    out = []
    for a, b in ((g.RF, g.LB), (g.RB, g.LF)):
        pa, pb = feet[a][[0, 2]], feet[b][[0, 2]]
        d = pb - pa
        out.append(abs(d[0] * pa[1] - d[1] * pa[0]) / math.hypot(*d))
    return out


def test_sweep_gait_rests_in_its_stagger_off_both_diagonals():
    rest = g.rest_stance(SWEEP)
    np.testing.assert_allclose(_diagonal_distances_mm(rest), [20.0, 20.0], atol=1e-9)
    np.testing.assert_allclose(np.hypot(rest[:, 0], rest[:, 2]), np.hypot(85.0, 85.0), atol=1e-9)
    np.testing.assert_allclose(WalkScript(SWEEP).feet_mm, rest)
    np.testing.assert_allclose(_diagonal_distances_mm(home_stance(SWEEP)), [0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(g.rest_stance(WAVE), home_stance(WAVE))  # every other gait rests in the square


@pytest.mark.parametrize("angle_deg", [360.0, -360.0, 90.0, 30.0, -5.0])
def test_sweep_turn_holds_its_margin_with_no_shift(angle_deg):
    ws = g.command_script(SWEEP, "turn", angle_deg)
    script = list(ws.script)
    n = math.ceil(abs(angle_deg) / 20.0 - 1e-9)
    assert [a.kind for a in script] == (["step"] * 4 + ["body"]) * 2 * n
    assert sum(a.turn_rad for a in script if a.who == BODY) == pytest.approx(math.radians(angle_deg))
    lifts, _ = _planned_lifts(ws, g.rest_stance(SWEEP))
    assert min(m for _, m in lifts) == pytest.approx(20.0, abs=1e-6)
    # The stance feet move only while the body turns: a body move carries no translation.
    assert all(a.turn_rad != 0.0 for a in script if a.who == BODY)


@settings(max_examples=40, deadline=None)
@given(margin_mm=st.floats(10.0, 22.0), phi_deg=st.floats(5.0, 30.0), x_mm=st.floats(75.0, 95.0),
       turns=st.lists(st.floats(-120.0, 120.0).filter(lambda a: abs(a) > 0.5), min_size=1, max_size=4),
       walk_first=st.booleans())
@example(margin_mm=20.0, phi_deg=20.0, x_mm=85.0, turns=[90.0, -90.0, 45.0, -7.0], walk_first=True)
def test_sweep_margin_law(margin_mm, phi_deg, x_mm, turns, walk_first):
    """Whatever turns follow each other, left or right, of any size, after a walk or from rest: every
    lift of a sweep keeps the centre turn_sweep_margin_mm inside the other three feet, with no body
    shift, and each turn's body turns add up to its angle. Only a walk's square needs repositioning."""
    p = GaitParams(turn_sweep_margin_mm=margin_mm, body_shift_mm=margin_mm - 2.0, leg_x_pos_mm=x_mm,
                   leg_z_retracted_mm=x_mm - 25.0, max_turn_at_once_rad=math.radians(phi_deg))
    ws = WalkScript(p)
    _queue(ws, [("w", 0.5)] if walk_first else [])
    walk_steps = sum(a.who != BODY for a in ws.script)
    _queue(ws, turns)
    script = list(ws.script)
    lifts, _ = _planned_lifts(ws, g.rest_stance(p))
    assert min(m for kind, m in lifts[walk_steps:] if kind == "step") >= margin_mm - 1e-6
    turned = sum(a.turn_rad for a in script if a.who == BODY)
    assert turned == pytest.approx(math.radians(sum(turns)), abs=1e-9)
    assert [a.kind for a in script].count("reposition") == (8 if walk_first else 0)  # into the walk, out of it
    if not walk_first:
        assert [a.kind for a in script].count("shift") == 0


def _floor_feet_during(ws, feet, action, s_values):
    """Feet (len(s), 4, 3) over the floor (the body frame at the action's start) at progresses s of a
    turning step, by running the planner's own pose."""
    ws._start_feet = feet.copy()
    out = []
    for s in s_values:
        body = ws._pose(action, s)
        out.append(g.rotate_ground(body, action.body_turn_rad * s))
    return np.array(out)


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(margin_mm=st.floats(15.0, 25.0), phi_deg=st.floats(8.0, 25.0),
       turns=st.lists(st.floats(-200.0, 200.0).filter(lambda a: abs(a) > 0.5), min_size=1, max_size=3),
       walk_first=st.booleans())
@example(margin_mm=20.0, phi_deg=20.0, turns=[360.0, -45.0], walk_first=False)
def test_merged_sweep_ends_law(margin_mm, phi_deg, turns, walk_first):
    """turn_sweep_merge_ends: the same turns end in the same stagger as the plain sweep, two leg steps
    and both body turns fewer a cycle; every lift keeps the centre turn_sweep_margin_mm inside the
    other three feet; and while the end leg swings and the body turns, the other three feet stand
    still on the floor and the centre stays inside them."""
    base = dict(turn_sweep_margin_mm=margin_mm, body_shift_mm=margin_mm - 2.0, leg_x_pos_mm=85.0,
                leg_z_retracted_mm=60.0, max_turn_at_once_rad=math.radians(phi_deg))
    plain, merged = WalkScript(GaitParams(**base)), WalkScript(GaitParams(**base, turn_sweep_merge_ends=True))
    for ws in (plain, merged):
        _queue(ws, [("w", 0.5)] if walk_first else [])
    walk_actions = len(merged.script)
    for ws in (plain, merged):
        _queue(ws, turns)
    np.testing.assert_allclose(merged._plan_feet, plain._plan_feet, atol=1e-9)
    halves = sum(2 * math.ceil(abs(a) / phi_deg - 1e-9) for a in turns)
    # A body turn and a step fewer each half cycle, but for the first step of each turn.
    assert len(plain.script) - len(merged.script) == 2 * halves - len(turns)
    feet = g.rest_stance(merged.params)
    turned = 0.0
    for i, a in enumerate(list(merged.script)):
        if i >= walk_actions and a.who != BODY and a.kind == "step":
            assert g._centre_margin_xz(np.delete(feet, a.who, axis=0)) >= margin_mm - 1e-6
        if a.body_turn_rad:
            turned += a.body_turn_rad
            path = _floor_feet_during(merged, feet, a, np.linspace(0.0, 0.999, 9))
            stance = [i for i in range(4) if i != a.who]
            np.testing.assert_allclose(path[:, stance], np.broadcast_to(path[0, stance], path[:, stance].shape),
                                       atol=1e-9)
            assert g._centre_margin_xz(feet[stance]) >= margin_mm - 1e-6
        elif a.who == BODY:
            turned += a.turn_rad
        feet = merged._end_feet(a, feet)
    assert turned == pytest.approx(math.radians(sum(turns)), abs=1e-9)


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(hover_mm=st.floats(1.0, 20.0), phi_deg=st.floats(8.0, 25.0), order=st.sampled_from(ROUND_ORDERS),
       commands=st.lists(st.one_of(st.floats(-200.0, 200.0).filter(lambda a: abs(a) > 0.5),
                                   st.just(("w", 0.3))), min_size=1, max_size=4))
@example(hover_mm=8.0, phi_deg=20.0, order=(g.RB, g.RF, g.LF, g.LB), commands=[360.0, -45.0, ("w", 0.3), 30.0])
@example(hover_mm=1.0, phi_deg=22.0, order=(g.LB, g.RB, g.RF, g.LF), commands=[22.0, 1.0])
def test_rest_on_the_last_tripod_law(hover_mm, phi_deg, order, commands):
    """turn_rest_hover_mm: until a walk follows a turn, the plan is the merged sweep's action for
    action, but that each turn's last step stops hover_mm above its landing; that foot steps first in
    the next turn, or first in a walk's repositioning (the merged sweep's back legs first may differ),
    and no other foot is ever held up. Run, the held foot is out of the planned stance until it steps
    again, no other leg lifts meanwhile, and every other foot stands.

    This holds for the leg orders a merged sweep accepts (round the body anticlockwise), with which no
    lift of the sweep shifts the body: no shift is made while the foot is held (held up, it reaches
    further than landed, and the shift's reach limit would differ), and every turning step's way ends
    at its landing."""
    base = dict(turn_sweep_margin_mm=22.0, body_shift_mm=15.0, max_turn_at_once_rad=math.radians(phi_deg),
                turn_sweep_merge_ends=True, turn_leg_order=tuple(order))
    plain, held = WalkScript(GaitParams(**base)), WalkScript(GaitParams(**base, turn_rest_hover_mm=hover_mm))
    ends, cut = [], None  # index of each turn's last action; of the first action of a walk after a turn
    for c in commands:
        if isinstance(c, tuple) and ends and cut is None:
            cut = len(held.script)
        for ws in (plain, held):
            _queue(ws, [c])
        if not isinstance(c, tuple):
            ends.append(len(held.script) - 1)
    assert len(plain.script) == len(held.script)
    ground = -held.params.belly_y_mm
    feet = g.rest_stance(held.params)
    for i, (a, b) in enumerate(list(zip(plain.script, held.script))[:cut]):
        assert (a.who, a.kind, a.turn_rad, a.body_turn_rad) == (b.who, b.kind, b.turn_rad, b.body_turn_rad)
        assert b.kind != "shift" or not held._held_up(feet).any()  # nothing shifts the body over a held foot
        if b.who != BODY:
            lift = hover_mm if i in ends else 0.0
            np.testing.assert_allclose(np.subtract(b.target, a.target), [0.0, lift, 0.0], atol=1e-9)
        if b.body_turn_rad:  # the foot's way ends where the step puts it: no jump as the step ends
            end = held._end_feet(b, feet)
            np.testing.assert_allclose(_floor_feet_during(held, feet, b, [1.0 - 1e-9])[0],
                                       g.rotate_ground(end, b.body_turn_rad), atol=1e-5)
        feet = held._end_feet(b, feet)
    for i, b in enumerate(held.script):
        if i in ends:
            steps = [n for n in list(held.script)[i + 1:] if n.who != BODY]
            assert not steps or (steps[0].who == b.who and steps[0].target[1] == ground)  # it comes down first
    held_leg, ticks_idle = None, 0
    while ticks_idle < 2:  # on past the end, where the robot rests
        ticks_idle += held.idle
        held.update(0.02)
        up = held.feet_mm[:, 1] > ground + 1e-9
        assert np.array_equal(held.planned_stance, ~up & (np.arange(4) != held.moving))
        resting = up & (np.arange(4) != held.moving)
        assert resting.sum() <= 1
        assert not resting.any() or held.moving in (BODY, IDLE)  # no other leg lifts while one is held
        held_leg = int(np.flatnonzero(resting)[0]) if resting.any() else None
    assert (held_leg is not None) == (not isinstance(commands[-1], tuple))
    if held_leg is not None:
        assert held.feet_mm[held_leg, 1] == pytest.approx(ground + hover_mm)


@pytest.mark.parametrize("params,problem", [
    ({"turn_rest_hover_mm": 8.0}, "needs the sweep turn with merged ends"),
    ({"turn_rest_hover_mm": 8.0, "turn_sweep_margin_mm": 22.0}, "needs the sweep turn with merged ends"),
    ({"turn_rest_hover_mm": 25.0, "turn_sweep_margin_mm": 22.0, "turn_sweep_merge_ends": True}, "outside its bounds"),
])
def test_rest_hover_needs_the_merged_sweep(params, problem):
    with pytest.raises(InputError) as exc:
        g.params_from_mapping(params, "gaits/x.yaml", base=load_gait_params())
    assert str(exc.value).startswith("gaits/x.yaml: turn_rest_hover_mm: ") and problem in str(exc.value)
    assert "turn_rest_hover_mm" not in GaitParams().to_dict()


def test_merged_sweep_needs_the_legs_round_the_body():
    """A merged sweep takes only a leg order round the body anticlockwise (RB RF LF LB from any leg).
    With any other its stagger leaves lifts short of the margin, the sweep shifts the body, and a
    turning step, which takes no shift back, leaves its arc for its landing in its last tick: with
    LB RF RB LF (a random draw, 22 deg then 1) the foot jumps 7.8 mm there."""
    merged = {"turn_sweep_margin_mm": 22.0, "body_shift_mm": 15.0, "turn_sweep_merge_ends": True}
    for order in itertools.permutations(range(4)):
        names = [g.LEG_NAMES[i] for i in order]
        if order in ROUND_ORDERS:
            assert g.params_from_mapping({**merged, "turn_leg_order": names}, "gaits/x.yaml",
                                         base=load_gait_params()).turn_leg_order == order
            continue
        with pytest.raises(InputError) as exc:
            g.params_from_mapping({**merged, "turn_leg_order": names}, "gaits/x.yaml", base=load_gait_params())
        assert str(exc.value) == (f"gaits/x.yaml: turn_sweep_merge_ends: needs turn_leg_order round the body "
                                  f"anticlockwise seen from above (rb rf lf lb, from any leg), so that no lift of "
                                  f"the sweep shifts the body; got {' '.join(names)}")
    assert len(ROUND_ORDERS) == 4
    # Unmerged, the body's four-foot turns take the shifts back: any order is accepted.
    g.params_from_mapping({**merged, "turn_sweep_merge_ends": False, "turn_leg_order": ["lb", "rf", "rb", "lf"]},
                          "gaits/x.yaml", base=load_gait_params())
    ws = WalkScript(GaitParams(**merged, max_turn_at_once_rad=math.radians(22.0),
                               turn_leg_order=(g.LB, g.RF, g.RB, g.LF)))
    _queue(ws, [22.0, 1.0])
    assert "shift" in [a.kind for a in ws.script]
    feet, gaps = g.rest_stance(ws.params), []
    for a in list(ws.script):
        if a.body_turn_rad:  # how far from its landing the foot's way ends
            end = g.rotate_ground(ws._end_feet(a, feet), a.body_turn_rad)
            gaps.append(float(np.max(np.abs(_floor_feet_during(ws, feet, a, [1.0 - 1e-9])[0] - end))))
        feet = ws._end_feet(a, feet)
    assert max(gaps) > 5.0


@settings(max_examples=25, deadline=None)
@given(v=st.floats(0.05, 0.45), phi_deg=st.floats(8.0, 25.0), order=st.sampled_from(ROUND_ORDERS),
       turns=st.lists(st.floats(-200.0, 200.0).filter(lambda a: abs(a) > 0.5), min_size=1, max_size=3),
       s=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=8))
@example(v=0.15, phi_deg=20.0, order=(g.RB, g.RF, g.LF, g.LB), turns=[360.0, -45.0], s=[0.0, 0.1, 0.15, 0.5, 0.85, 0.9, 1.0])
def test_turning_the_body_while_clear_law(v, phi_deg, order, turns, s):
    """turn_body_while_clear: the same plan, action for action; a turning step's foot takes the same way
    over the floor, and the body makes the same turn, but only over the step's middle 1 - 2v: none while
    the foot rises, all of it by the time it lowers. Every other action moves exactly as before."""
    base = dict(turn_sweep_margin_mm=22.0, body_shift_mm=15.0, max_turn_at_once_rad=math.radians(phi_deg),
                turn_sweep_merge_ends=True, turn_leg_order=tuple(order), swing_vertical_fraction=v)
    plain, clear = WalkScript(GaitParams(**base)), WalkScript(GaitParams(**base, turn_body_while_clear=True))
    for ws in (plain, clear):
        _queue(ws, turns)
    assert list(plain.script) == list(clear.script)
    start, turning = g.rest_stance(plain.params), 0
    for a in plain.script:
        for ws in (plain, clear):
            ws._start_feet = start
            ws._body_T = g._body_translation(a, start) if a.who == BODY else None
        for si in s:
            p_feet, c_feet = plain._pose(a, si), clear._pose(a, si)
            if not a.body_turn_rad:
                np.testing.assert_array_equal(p_feet, c_feet)
                continue
            sc = min(max((si - v) / (1.0 - 2.0 * v), 0.0), 1.0)
            stand = np.arange(4) != a.who
            np.testing.assert_allclose(c_feet[stand], g.rotate_ground(start, -a.body_turn_rad * sc)[stand], atol=1e-9)
            np.testing.assert_allclose(g.rotate_ground(c_feet[a.who], a.body_turn_rad * sc),
                                       g.rotate_ground(p_feet[a.who], a.body_turn_rad * si), atol=1e-9)
        turning += bool(a.body_turn_rad)
        start = plain._end_feet(a, start)
    assert turning > 0


@pytest.mark.parametrize("params", [
    {"turn_body_while_clear": True, "swing_vertical_fraction": 0.15},
    {"turn_body_while_clear": True, "swing_vertical_fraction": 0.15, "turn_sweep_margin_mm": 22.0},
    {"turn_body_while_clear": True, "turn_sweep_margin_mm": 22.0, "turn_sweep_merge_ends": True},
])
def test_turning_while_clear_needs_the_merged_sweep_and_vertical_step_ends(params):
    with pytest.raises(InputError) as exc:
        g.params_from_mapping(params, "gaits/x.yaml", base=load_gait_params())
    assert str(exc.value).startswith("gaits/x.yaml: turn_body_while_clear: needs the sweep turn with merged ends")
    assert "turn_body_while_clear" not in GaitParams().to_dict()


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(h=st.floats(0.005, 0.25), v=st.sampled_from([0.0, 0.15]), sweep=st.booleans(), clear=st.booleans(),
       commands=st.lists(st.one_of(st.floats(-120.0, 120.0).filter(lambda a: abs(a) > 0.5),
                                   st.tuples(st.just("w"), st.floats(-1.0, 1.0).filter(lambda d: abs(d) > 0.05))),
                         min_size=1, max_size=3),
       s=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=8))
@example(h=0.014, v=0.15, sweep=True, clear=False, commands=[360.0, ("w", 0.5)], s=[0.0, 0.5, 0.985, 0.986, 0.99, 1.0])
def test_swing_hold_law(h, v, sweep, clear, commands, s):
    """swing_hold_fraction h: the same plan, action for action; a leg step at progress s stands where the
    step without the hold stands at min(s / (1 - h), 1), so over its last h the foot stands at its
    target and every foot where the action ends; a body move is unchanged. The same feet are planned
    down at every tick."""
    base = dict(body_shift_mm=15.0, swing_vertical_fraction=v, speed_steps_per_s=5.0)
    if sweep:
        base.update(turn_sweep_margin_mm=22.0, max_turn_at_once_rad=math.radians(20.0), turn_sweep_merge_ends=True,
                    turn_rest_hover_mm=8.0, turn_body_while_clear=clear and v > 0.0)
    plain, held = WalkScript(GaitParams(**base)), WalkScript(GaitParams(**base, swing_hold_fraction=h))
    for ws in (plain, held):
        _queue(ws, commands)
    assert list(plain.script) == list(held.script)
    start, legs = plain.feet_mm.copy(), 0
    for a in plain.script:
        for ws in (plain, held):
            ws._start_feet = start
            ws._body_T = g._body_translation(a, start) if a.who == BODY else None
        end = plain._end_feet(a, start)
        for si in s:
            if a.who == BODY:
                np.testing.assert_array_equal(held._pose(a, si), plain._pose(a, si))
                continue
            np.testing.assert_array_equal(held._pose(a, si), plain._pose(a, min(si / (1.0 - h), 1.0)))
            if si >= 1.0 - h:
                np.testing.assert_allclose(held._pose(a, si), end, atol=1e-9)
        legs += a.who != BODY
        start = end
    assert legs > 0
    plain, held = WalkScript(GaitParams(**base)), WalkScript(GaitParams(**base, swing_hold_fraction=h))
    for ws in (plain, held):
        _queue(ws, commands)
    while not plain.idle:
        plain.update(0.02)
        held.update(0.02)
        assert plain.step_index == held.step_index and plain.moving == held.moving
        np.testing.assert_array_equal(plain.planned_stance, held.planned_stance)
    assert held.idle
    np.testing.assert_allclose(held.feet_mm, plain.feet_mm, atol=1e-9)
    assert "swing_hold_fraction" not in GaitParams().to_dict()


@pytest.mark.parametrize("value, problem", [(0.3, "outside"), (-0.01, "outside"), ("a tick", "number")])
def test_swing_hold_is_refused_out_of_bounds(value, problem):
    with pytest.raises(InputError) as exc:
        g.params_from_mapping({"swing_hold_fraction": value}, "gaits/x.yaml", base=load_gait_params())
    assert str(exc.value).startswith("gaits/x.yaml: swing_hold_fraction: ") and problem in str(exc.value)


def _shifts(params, gait, amount):
    """(length mm, centre's margin mm in the next lift's triangle after it) of every shift of a plan."""
    ws = g.command_script(params, gait, amount)
    actions = list(ws.script)
    feet, out = g.rest_stance(params), []
    for k, a in enumerate(actions):
        after = ws._end_feet(a, feet)
        if a.kind == "shift":
            lifted = actions[k + 1].who
            out.append((float(np.hypot(*(feet - after).mean(axis=0)[[0, 2]])),
                        g._centre_margin_xz(np.delete(after, lifted, axis=0))))
        feet = after
    return out


def _shift_reach_slack_mm(params, gait, amount):
    """(before, after) of each shift of a plan: how far (mm) inside full stretch the nearest foot stands,
    counting the landing of the step that follows it (before: where it would land with no such shift)."""
    ws = g.command_script(params, gait, amount)
    actions, robot = list(ws.script), default_robot()
    feet, out = g.rest_stance(params), []

    def nearest(stance, step):
        landed = ws._end_feet(step, stance)
        return min(float(kinematics.reach_slack_mm(robot, stance).min()),
                   float(kinematics.reach_slack_mm(robot, landed)[step.who]))

    for k, a in enumerate(actions):
        after = ws._end_feet(a, feet)
        if a.kind == "shift":
            nxt = actions[k + 1]
            delta = (feet - after)[0]  # the shift: every foot moves by its opposite
            unshifted = dataclasses.replace(nxt, target=tuple(np.asarray(nxt.target) + delta * [1.0, 0.0, 1.0]))
            out.append((nearest(feet, unshifted), nearest(after, nxt)))
        feet = after
    return out


@settings(max_examples=40, deadline=None)
@given(shift_mm=st.floats(5.0, 25.0), x_mm=st.floats(75.0, 95.0), turn=st.booleans(),
       amount=st.floats(0.05, 1.0), left=st.booleans())
def test_shift_to_margin_law(shift_mm, x_mm, turn, amount, left):
    """body_shift_to_margin, over turns and straight walks of any size: a shift is never longer than
    body_shift_mm (the incentre rule's) and stops once the centre is body_shift_mm inside (going deeper
    only costs slip); short of that only where it is that long, or where a foot reached the limit."""
    p = GaitParams(body_shift_mm=shift_mm, body_shift_to_margin=True, leg_x_pos_mm=x_mm,
                   leg_z_retracted_mm=x_mm - 25.0)
    gait, cmd = ("turn", 360.0 * amount) if turn else ("straight", 2.0 * amount)
    shifts = _shifts(p, gait, cmd if left else -cmd)
    slack = _shift_reach_slack_mm(p, gait, cmd if left else -cmd)
    assert shifts
    for (length_mm, margin_mm), (_, slack_mm) in zip(shifts, slack):
        assert length_mm <= shift_mm + 1e-9 and margin_mm <= shift_mm + 1e-6
        assert (margin_mm >= shift_mm - 1e-6 or length_mm >= shift_mm - 1e-9
                or slack_mm <= g.REACH_MARGIN_MM + 1e-6)


@settings(max_examples=40, deadline=None)
@given(shift_mm=st.floats(5.0, 40.0), x_mm=st.floats(75.0, 100.0), stretch_mm=st.floats(15.0, 35.0),
       turn=st.booleans(), to_margin=st.booleans(), amount=st.floats(-1.0, 1.0).filter(lambda a: abs(a) > 0.05))
def test_a_shift_never_takes_a_foot_past_the_reach_margin(shift_mm, x_mm, stretch_mm, turn, to_margin, amount):
    """Whatever the shift asks, the feet it moves and the step after it stay REACH_MARGIN_MM inside full
    stretch, walking either way or turning; where the gait itself puts one nearer (a wide stance's turn
    lands its feet within 2 mm of full stretch), the shift brings none nearer still."""
    p = GaitParams(body_shift_mm=shift_mm, body_shift_to_margin=to_margin, leg_x_pos_mm=x_mm,
                   leg_z_retracted_mm=x_mm - 25.0, leg_stretch_half_mm=stretch_mm)
    gait, cmd = ("turn", 360.0 * amount) if turn else ("straight", 2.0 * amount)
    for before_mm, after_mm in _shift_reach_slack_mm(p, gait, cmd):
        assert after_mm >= min(g.REACH_MARGIN_MM - 1e-6, before_mm - 1e-9)


def test_shift_to_margin_shifts_less_than_the_incentre_rule():
    # The registered body_shift and margin_shift: the same margin with half the shifts on a 360 deg turn,
    # and with shorter ones on a walk.
    old, new = GaitParams(body_shift_mm=15.0), GaitParams(body_shift_mm=15.0, body_shift_to_margin=True)
    for gait, amount, counts in (("turn", 360.0, (32, 16)), ("straight", 1.0, (10, 8))):
        assert tuple(len(_shifts(q, gait, amount)) for q in (old, new)) == counts
        assert min(_lift_margins_mm(new, amount, gait)) == pytest.approx(min(_lift_margins_mm(old, amount, gait)),
                                                                         abs=1e-6)
    assert sum(n for n, _ in _shifts(new, "straight", 1.0)) < 0.8 * sum(n for n, _ in _shifts(old, "straight", 1.0))


@settings(max_examples=25, deadline=None)
@given(fraction=st.floats(0.0, 0.45), angle_deg=st.floats(-90.0, 90.0).filter(lambda a: abs(a) > 1.0),
       straight=st.booleans())
def test_vertical_step_ends(fraction, angle_deg, straight):
    """swing_vertical_fraction a: over the first and last a of every leg step the foot only rises or
    lowers (its X and Z stay at the start or the target), its height is the thesis' parabola all the
    way, and in between it moves along as the thesis' step does, compressed into [a, 1 - a]."""
    p = GaitParams(swing_vertical_fraction=fraction, speed_steps_per_s=5.0)
    ws = WalkScript(p)
    ws.add_walk_straight(angle_deg / 100.0) if straight else ws.add_turn(math.radians(angle_deg))
    legs = 0
    while not ws.idle:
        ws.update(0.02)
        a = ws.action
        if a.who == BODY or ws._action_done:
            continue
        s = ws.time_s * p.speed_steps_per_s
        foot, p0, p1 = ws.feet_mm[a.who], ws._start_feet[a.who], np.asarray(a.target)
        assert foot[1] == pytest.approx(p0[1] + (1.0 - (2.0 * s - 1.0) ** 2) * p.leg_lift_mm, abs=1e-9)
        if s <= fraction:
            np.testing.assert_allclose(foot[[0, 2]], p0[[0, 2]], atol=1e-9)
        elif s >= 1.0 - fraction:
            np.testing.assert_allclose(foot[[0, 2]], p1[[0, 2]], atol=1e-9)
        else:
            legs += 1
            thesis = WalkScript(GaitParams(speed_steps_per_s=5.0))
            thesis.action, thesis._start_feet = a, ws._start_feet
            ref = thesis._pose(a, (s - fraction) / (1.0 - 2.0 * fraction))
            np.testing.assert_allclose(foot[[0, 2]], ref[a.who][[0, 2]], atol=1e-9)
    assert legs > 0


@settings(max_examples=25, deadline=None)
@given(exponent=st.floats(1.0, 8.0), fraction=st.sampled_from([0.0, 0.15]),
       angle_deg=st.floats(-60.0, 60.0).filter(lambda a: abs(a) > 1.0))
def test_lift_exponent(exponent, fraction, angle_deg):
    """swing_lift_exponent n: a stepping foot stands (1 - |2s - 1|^n) x leg_lift_mm above its straight
    path at progress s, and its way along the floor is the one the thesis' parabola would take. So a
    larger n only lifts it off and sets it down more steeply."""
    p = GaitParams(swing_lift_exponent=exponent, swing_vertical_fraction=fraction, speed_steps_per_s=5.0)
    ref = WalkScript(GaitParams(swing_vertical_fraction=fraction, speed_steps_per_s=5.0))
    ws = WalkScript(p)
    ws.add_turn(math.radians(angle_deg))
    ref.add_turn(math.radians(angle_deg))
    steps = 0
    while not ws.idle:
        ws.update(0.02)
        ref.update(0.02)
        a = ws.action
        if a.who == BODY or ws._action_done:
            np.testing.assert_allclose(ws.feet_mm, ref.feet_mm, atol=1e-9)
            continue
        s = ws.time_s * p.speed_steps_per_s
        p0, p1 = ws._start_feet[a.who], np.asarray(a.target)
        lift = (1.0 - abs(2.0 * s - 1.0) ** exponent) * p.leg_lift_mm
        along = min(max((s - fraction) / (1.0 - 2.0 * fraction), 0.0), 1.0)
        assert ws.feet_mm[a.who][1] == pytest.approx(p0[1] + (p1[1] - p0[1]) * along + lift, abs=1e-9)
        np.testing.assert_allclose(ws.feet_mm[a.who][[0, 2]], ref.feet_mm[a.who][[0, 2]], atol=1e-9)
        steps += 1
    assert steps > 0


def test_lift_exponent_is_steeper_off_the_floor():
    """n = 4 has the foot twice as high as the parabola one tick into a step (8s against 4s, to first
    order), and 2 is the parabola bit for bit, so every gait file without the key plans as before."""
    def first_lift_mm(n):
        ws = WalkScript(GaitParams(swing_lift_exponent=n, speed_steps_per_s=0.5))
        ws.add_turn(math.radians(30.0))
        ws.update(0.02)
        while ws.action.who == BODY:
            ws.update(0.02)
        return ws.feet_mm[ws.action.who][1] + GaitParams().belly_y_mm
    assert first_lift_mm(4.0) == pytest.approx(2.0 * first_lift_mm(2.0), rel=0.02)
    ws = WalkScript(GaitParams(speed_steps_per_s=5.0))
    ws.add_turn(math.radians(45.0))
    while not ws.idle:
        ws.update(0.02)
        if ws.action.who != BODY and not ws._action_done:
            s = ws.time_s * ws.params.speed_steps_per_s
            parabola = ws._start_feet[ws.action.who][1] + (1.0 - (2.0 * s - 1.0) ** 2) * ws.params.leg_lift_mm
            assert ws.feet_mm[ws.action.who][1] == parabola  # exactly, not approximately
    assert "swing_lift_exponent" not in GaitParams().to_dict()
    with pytest.raises(InputError, match="swing_lift_exponent"):
        g.params_from_mapping({"swing_lift_exponent": 0.5}, "gaits/x.yaml", base=load_gait_params())


@pytest.mark.parametrize("sweep", [False, True])
@pytest.mark.parametrize("scale", [0.93, 1.07])
def test_turn_scale_plans_the_scaled_turn(scale, sweep):
    """turn_scale s: a turn by a plans exactly what a turn by s a plans without it (cycle count
    included), for the thesis' turn and the sweep; 1 is absent from to_dict and out of bounds is refused."""
    base = dict(turn_sweep_margin_mm=20.0, max_turn_at_once_rad=math.radians(20.0), belly_y_mm=48.0) if sweep else {}
    for angle_deg in (90.0, -37.0):
        scaled = g.plan_command(GaitParams(turn_scale=scale, **base), "turn", angle_deg)
        plain = g.plan_command(GaitParams(**base), "turn", math.degrees(math.radians(angle_deg) * scale))
        assert all(np.array_equal(a, b) for a, b in zip(scaled, plain))
        assert not np.array_equal(scaled[0], g.plan_command(GaitParams(**base), "turn", angle_deg)[0])
    assert "turn_scale" not in GaitParams().to_dict()
    with pytest.raises(InputError, match="turn_scale"):
        g.params_from_mapping({"turn_scale": 1.5}, "gaits/x.yaml", base=load_gait_params())


def test_vertical_step_ends_bounds():
    """A fraction of 0.5 or more would leave no time to move along: refused, naming the key."""
    with pytest.raises(InputError, match="swing_vertical_fraction"):
        g.params_from_mapping({"swing_vertical_fraction": 0.5}, "gaits/x.yaml", base=load_gait_params())


@settings(max_examples=200, deadline=None)
@given(k=st.floats(0.9, 1.1), gain=st.floats(0.7, 1.4), c=st.floats(5.0, 720.0), left=st.booleans())
def test_a_trimmed_turn_is_the_commanded_one_for_a_robot_that_turns_in_proportion(k, gain, c, left):
    """A robot turning ``gain`` x its plan (turn_scale x command) turns as commanded once trimmed from
    one measured turn, to the 6 decimals the gait file keeps; or the trim is refused, never clipped."""
    c = c if left else -c
    measured = gain * k * c
    try:
        t = g.trimmed_turn_scale(k, c, measured)
    except InputError as exc:
        assert "turn_scale: trimmed to" in str(exc) and not 0.8 <= 1.0 / gain <= 1.2
        return
    lo, hi = g.PARAM_BOUNDS["turn_scale"]
    assert lo <= t <= hi and t == round(t, 6)
    assert abs(gain * t * c - c) <= gain * 5e-7 * abs(c) + 1e-12


@pytest.mark.parametrize("commanded,measured,field", [
    (360.0, -350.0, "measured_deg"), (360.0, 0.0, "measured_deg"), (360.0, float("nan"), "measured_deg"),
    (360.0, float("inf"), "measured_deg"), (0.0, 10.0, "commanded_deg"), (float("nan"), 10.0, "commanded_deg"),
    (360.0, 200.0, "turn_scale"), (360.0, 500.0, "turn_scale")])
def test_a_trim_that_is_no_trim_is_refused(commanded, measured, field):
    with pytest.raises(InputError) as exc:
        g.trimmed_turn_scale(0.982, commanded, measured, "--measured-deg")
    assert str(exc.value).startswith(f"--measured-deg: {field}: ")
