/* walkscript.c: pending commands expanded a cycle at a time in fixed memory, error codes that change
 * nothing, and gait invariants. The tick by
 * tick agreement with quadsim/gait/walk.py is tested from Python (tests/test_firmware_loop.py). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "walkscript.h"

static walkscript_t ws, before;
enum { RB_LEG = 1 };

static void init(void)
{
    ws_params_t p;
    ws_params_default(&p);
    ws_init(&ws, &p);
}

static void run_until_idle(int max_ticks, int *ticks)
{
    int n = 0;
    while (!ws_idle(&ws) && n < max_ticks) {
        ws_update(&ws, 0.02f);
        n++;
    }
    *ticks = n;
}

static void assert_feet_near(const float a[4][3], const float b[4][3], float tol_mm)
{
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 3; j++) {
            if (!(fabsf(a[i][j] - b[i][j]) <= tol_mm)) {
                print_error("foot %d axis %d: %.5f vs %.5f\n", i, j, (double)a[i][j], (double)b[i][j]);
                fail();
            }
        }
    }
}

static void test_initial_home_idle(void **state)
{
    (void)state;
    init();
    assert_true(ws_idle(&ws));
    assert_int_equal(ws_moving(&ws), WS_IDLE);
    assert_int_equal(ws.step_index, -1);
    assert_true(ws.feet_mm[0][0] > 0.0f && ws.feet_mm[0][2] > 0.0f); /* RF: right, front */
    assert_true(ws.feet_mm[3][0] < 0.0f && ws.feet_mm[3][2] < 0.0f); /* LB: left, back */
    ws_update(&ws, 0.02f); /* nothing queued: nothing moves */
    assert_int_equal(ws.step_index, -1);
}

static void test_walk_action_count_and_duration(void **state)
{
    (void)state;
    init();
    assert_int_equal(ws_add_walk_straight(&ws, 1.0f), WS_OK);
    /* Pending until the next update plans it. */
    assert_int_equal(ws_pending(&ws), 1);
    assert_int_equal(ws_queued(&ws), 0);
    assert_false(ws_idle(&ws));
    ws_update(&ws, 0.02f);
    /* 100 mm at 2 x 25 mm per cycle: 2 cycles x 6 actions, plus 2 feet set back to start the creep;
     * both cycles fit, so all 14 are planned and the first has started. */
    assert_int_equal(ws_pending(&ws), 0);
    assert_int_equal(ws_queued(&ws), 13);
    int ticks;
    run_until_idle(10000, &ticks);
    ticks += 1;
    /* Each action is 0.5 s = 25 ticks. */
    assert_int_equal(ticks, 14 * 25);
    assert_int_equal(ws.step_index, 13);
}

static void test_turn_returns_to_square(void **state)
{
    (void)state;
    init();
    assert_int_equal(ws_add_turn(&ws, 2.0f * 3.14159265f), WS_OK);
    assert_int_equal(ws_pending(&ws), 1);
    int ticks;
    run_until_idle(10000, &ticks);
    assert_int_equal(ticks, 40 * 25);
    /* A whole number of 45 deg cycles ends on the home square. */
    assert_feet_near((const float(*)[3])ws.feet_mm, (const float(*)[3])ws.home_mm, 1e-2f);
}

static void test_feet_stay_finite_and_three_down(void **state)
{
    (void)state;
    init();
    assert_int_equal(ws_add_walk_straight(&ws, 0.7f), WS_OK);
    assert_int_equal(ws_add_turn(&ws, -1.0f), WS_OK);
    for (int t = 0; t < 3000 && !ws_idle(&ws); t++) {
        ws_update(&ws, 0.02f);
        int lifted = 0;
        for (int i = 0; i < 4; i++) {
            for (int j = 0; j < 3; j++) {
                assert_true(isfinite(ws.feet_mm[i][j]));
            }
            lifted += ws.feet_mm[i][1] > -ws.params.belly_y_mm + 1e-3f;
        }
        assert_true(lifted <= 1); /* creep and turn: at most one foot in the air */
    }
    assert_true(ws_idle(&ws));
}

static void test_refused_add_changes_nothing(void **state)
{
    (void)state;
    init();
    for (int i = 0; i < WS_PENDING_CAPACITY; i++) {
        assert_int_equal(ws_add_walk_straight(&ws, 2.0f), WS_OK);
    }
    memcpy(&before, &ws, sizeof ws);
    assert_int_equal(ws_add_walk_straight(&ws, 1.0f), WS_ERR_FULL);
    assert_memory_equal(&ws, &before, sizeof ws);
    assert_int_equal(ws_add_turn(&ws, 1.0f), WS_ERR_FULL);
    assert_memory_equal(&ws, &before, sizeof ws);
    assert_int_equal(ws_add_walk_straight(&ws, NAN), WS_ERR_NONFINITE);
    assert_int_equal(ws_add_turn(&ws, -INFINITY), WS_ERR_NONFINITE);
    assert_memory_equal(&ws, &before, sizeof ws);
    /* Once the first walk has been planned, its slot takes a new command. */
    ws_update(&ws, 0.02f);
    assert_int_equal(ws_pending(&ws), WS_PENDING_CAPACITY - 1);
    assert_int_equal(ws_add_turn(&ws, 1.0f), WS_OK);
    /* More cycles than one command can count: refused, whatever is pending. */
    init();
    memcpy(&before, &ws, sizeof ws);
    assert_int_equal(ws_add_walk_straight(&ws, 1e30f), WS_ERR_FULL);
    assert_int_equal(ws_add_turn(&ws, 1e30f), WS_ERR_FULL);
    assert_memory_equal(&ws, &before, sizeof ws);
}

/* A walk of 100 cycles (600 actions) and a 720 deg turn with body shifts run through the 40-slot FIFO. */
static void test_long_commands_run_in_fixed_memory(void **state)
{
    (void)state;
    init();
    assert_int_equal(ws_add_walk_straight(&ws, 50.0f), WS_OK);
    int ticks = 0, most = 0;
    while (!ws_idle(&ws) && ticks < 100000) {
        ws_update(&ws, 0.02f);
        most = ws_queued(&ws) > most ? ws_queued(&ws) : most;
        ticks++;
    }
    assert_true(ws_idle(&ws));
    assert_int_equal(ws.step_index + 1, 2 + 100 * 6);
    assert_int_equal(ticks, (2 + 100 * 6) * 25);
    assert_true(most <= WS_FIFO_CAPACITY);

    ws_params_t p;
    ws_params_default(&p);
    p.body_shift_mm = 20.0f;
    p.max_turn_at_once_rad = 0.3f;
    ws_init(&ws, &p);
    assert_int_equal(ws_add_turn(&ws, 4.0f * 3.14159265f), WS_OK);
    run_until_idle(200000, &ticks);
    assert_true(ws_idle(&ws));
    /* 42 cycles of 4 shifts, 4 steps and a body move. */
    assert_int_equal(ws.step_index + 1, 42 * 9);
    assert_feet_near((const float(*)[3])ws.feet_mm, (const float(*)[3])ws.home_mm, 2e-2f);
}

static void test_clear_lets_current_action_finish(void **state)
{
    (void)state;
    init();
    assert_int_equal(ws_add_walk_straight(&ws, 1.0f), WS_OK);
    for (int t = 0; t < 10; t++) {
        ws_update(&ws, 0.02f);
    }
    const int leg = ws_moving(&ws);
    assert_true(leg >= 0 && leg < 4);
    ws_clear(&ws);
    assert_int_equal(ws_queued(&ws), 0);
    assert_int_equal(ws_pending(&ws), 0);
    int ticks;
    run_until_idle(1000, &ticks);
    assert_int_equal(ticks, 25 - 10);
    /* The foot came down where that action was taking it. */
    assert_true(fabsf(ws.feet_mm[leg][1] + ws.params.belly_y_mm) < 1e-3f);
    /* Planning restarts from there: a new walk is accepted and runs to the end. */
    assert_int_equal(ws_add_walk_straight(&ws, 0.5f), WS_OK);
    run_until_idle(10000, &ticks);
    assert_true(ws_idle(&ws));
}

static void test_body_shift_adds_shift_moves(void **state)
{
    (void)state;
    ws_params_t p;
    ws_params_default(&p);
    p.body_shift_mm = 15.0f;
    ws_init(&ws, &p);
    assert_int_equal(ws_add_walk_straight(&ws, 0.5f), WS_OK);
    ws_update(&ws, 0.02f);
    int shifts = ws.action.kind == WS_KIND_SHIFT;
    for (int i = 0; i < ws_queued(&ws); i++) {
        shifts += ws.fifo[(ws.head + i) % WS_FIFO_CAPACITY].kind == WS_KIND_SHIFT;
    }
    assert_true(shifts >= 4);
    int ticks;
    run_until_idle(10000, &ticks);
    assert_true(ws_idle(&ws));
}

/* Run the script until idle; returns how many of its actions were body shifts. */
static int run_counting_shifts(void)
{
    int shifts = 0, ticks = 0, last = -1;
    while (!ws_idle(&ws) && ticks < 100000) {
        ws_update(&ws, 0.02f);
        if (ws.step_index != last) {
            shifts += ws.action.kind == WS_KIND_SHIFT;
            last = ws.step_index;
        }
        ticks++;
    }
    return shifts;
}

/* The rotation-wave turn: 8 cycles of 4 steps and 4 body turns, plus the 2 shifts of its first and last
 * lift, and back on the home square; the same in the other sense. */
static void test_wave_turn_cycles_and_square(void **state)
{
    (void)state;
    ws_params_t p;
    ws_params_default(&p);
    p.turn_wave = 1;
    p.body_shift_mm = 20.0f; /* the stagger of 45 deg cycles holds the centre 24.8 mm inside */
    p.leg_x_pos_mm = 90.0f;
    p.leg_z_retracted_mm = 65.0f;
    const float angles[] = {2.0f * 3.14159265f, -2.0f * 3.14159265f};
    for (int a = 0; a < 2; a++) {
        ws_init(&ws, &p);
        assert_int_equal(ws_add_turn(&ws, angles[a]), WS_OK);
        assert_int_equal(run_counting_shifts(), 2);
        assert_int_equal(ws.step_index + 1, 8 * 8 + 2);
        assert_feet_near((const float(*)[3])ws.feet_mm, (const float(*)[3])ws.home_mm, 1e-3f);
    }
}

/* A wave turn of 5 deg staggers the feet by a fraction of a mm: its two middle lifts shift the body
 * too, each just far enough, and every action is a step, a turn or one of the 4 shifts. */
static void test_small_wave_turn_shifts_every_lift(void **state)
{
    (void)state;
    ws_params_t p;
    ws_params_default(&p);
    p.turn_wave = 1;
    p.body_shift_mm = 20.0f;
    ws_init(&ws, &p);
    assert_int_equal(ws_add_turn(&ws, 0.0872665f), WS_OK);
    assert_int_equal(run_counting_shifts(), 4);
    assert_int_equal(ws.step_index + 1, 8 + 4);
    assert_feet_near((const float(*)[3])ws.feet_mm, (const float(*)[3])ws.home_mm, 1e-3f);
}

/* Distance (mm) of the body centre from the line through two feet, in X-Z. */
static float centre_to_line_mm(const float a[3], const float b[3])
{
    const float dx = b[0] - a[0], dz = b[2] - a[2];
    return fabsf(dx * a[2] - dz * a[0]) / sqrtf(dx * dx + dz * dz);
}

/* The sweep turn: 20 mm margin, 20 deg a cycle, shifts of up to 15 mm allowed (none needed). */
static void sweep_params(ws_params_t *p)
{
    ws_params_default(p);
    p->turn_sweep_margin_mm = 20.0f;
    p->body_shift_mm = 15.0f;
    p->max_turn_at_once_rad = 20.0f * 3.14159265f / 180.0f;
}

static void test_sweep_turn_rests_in_its_stagger_and_never_shifts(void **state)
{
    (void)state;
    ws_params_t p;
    sweep_params(&p);
    ws_init(&ws, &p);
    /* It boots off both diagonals of the four feet (RF LB and RB LF), 20 mm from each. */
    assert_float_equal(centre_to_line_mm(ws.feet_mm[0], ws.feet_mm[3]), 20.0f, 1e-3f);
    assert_float_equal(centre_to_line_mm(ws.feet_mm[1], ws.feet_mm[2]), 20.0f, 1e-3f);
    /* 90 deg left then right: 5 cycles each, a half cycle is 4 steps and a body turn, no shift. */
    assert_int_equal(ws_add_turn(&ws, 3.14159265f / 2.0f), WS_OK);
    assert_int_equal(ws_add_turn(&ws, -3.14159265f / 2.0f), WS_OK);
    assert_int_equal(run_counting_shifts(), 0);
    assert_int_equal(ws.step_index + 1, 2 * 10 * 5);
}

/* turn_rest_hover_mm: a turn ends with its last foot (o0, RB) held up and out of the planned stance;
 * the next turn steps it first, and a walk repositions it before any other leg lifts. */
static void test_rest_on_the_last_tripod(void **state)
{
    (void)state;
    ws_params_t p;
    sweep_params(&p);
    p.turn_sweep_merge_ends = 1;
    p.turn_rest_hover_mm = 8.0f;
    ws_init(&ws, &p);
    const float ground = -p.belly_y_mm;
    uint8_t stance[4];
    int ticks;
    for (int c = 0; c < 3; c++) {
        if (c < 2) {
            assert_int_equal(ws_add_turn(&ws, c == 0 ? 0.5f : -0.3f), WS_OK);
        } else {
            assert_int_equal(ws_add_walk_straight(&ws, 0.3f), WS_OK);
        }
        int first_leg = WS_IDLE;
        while (!ws_idle(&ws)) {
            ws_update(&ws, 0.02f);
            const int m = ws_moving(&ws);
            if (first_leg == WS_IDLE && m >= 0 && m < 4) {
                first_leg = m;
            }
            ws_planned_stance(&ws, stance);
            for (int leg = 0; leg < 4; leg++) {
                const int up = ws.feet_mm[leg][1] > ground + 1e-3f;
                assert_int_equal(stance[leg], leg != m && !up);
                if (up && leg != m) {
                    assert_true(m == WS_BODY || m == WS_IDLE); /* no other leg lifts while it is held */
                }
            }
        }
        if (c > 0) {
            assert_int_equal(first_leg, RB_LEG); /* the held foot stepped first */
        }
        run_until_idle(5, &ticks);
        ws_update(&ws, 0.02f);
        ws_planned_stance(&ws, stance);
        for (int leg = 0; leg < 4; leg++) {
            const int held = c < 2 && leg == RB_LEG;
            assert_float_equal(ws.feet_mm[leg][1], ground + (held ? 8.0f : 0.0f), 1e-4f);
            assert_int_equal(stance[leg], !held);
        }
    }
}

/* One tick of ``ws`` and of ``plain``, the same plan without one parameter: the same action at every
 * tick, and the same feet wherever an action ends. Returns the leg ``ws`` moves. */
static int update_beside(walkscript_t *plain)
{
    ws_update(plain, 0.02f);
    ws_update(&ws, 0.02f);
    assert_int_equal(ws.step_index, plain->step_index);
    const int m = ws_moving(&ws);
    if (ws.action_done || m == WS_IDLE) {
        assert_feet_near((const float(*)[3])ws.feet_mm, (const float(*)[3])plain->feet_mm, 1e-4f);
    }
    return m;
}

/* turn_body_while_clear: a turning step's stance feet stand still while its foot rises and lowers
 * (the first and last swing_vertical_fraction of the step), and every action ends where it did. */
static void test_turn_the_body_while_clear(void **state)
{
    (void)state;
    static walkscript_t plain;
    ws_params_t p;
    sweep_params(&p);
    p.turn_sweep_merge_ends = 1;
    p.swing_vertical_fraction = 0.15f;
    ws_init(&plain, &p);
    p.turn_body_while_clear = 1;
    ws_init(&ws, &p);
    assert_int_equal(ws_add_turn(&plain, 1.0f), WS_OK);
    assert_int_equal(ws_add_turn(&ws, 1.0f), WS_OK);
    int still = 0, moved = 0, turning_steps = 0, last = -1;
    while (!ws_idle(&ws)) {
        const int m = update_beside(&plain);
        if (m < 0 || m > 3 || ws.action.kind != WS_KIND_TURNING_STEP) {
            continue;
        }
        turning_steps += ws.step_index != last;
        last = ws.step_index;
        const float s = ws.time_s * p.speed_steps_per_s;
        for (int leg = 0; leg < 4; leg++) {
            if (leg == m) {
                continue;
            }
            const float d = fabsf(ws.feet_mm[leg][0] - ws.start_feet_mm[leg][0]) +
                            fabsf(ws.feet_mm[leg][2] - ws.start_feet_mm[leg][2]);
            if (s <= 0.15f) {
                assert_true(d < 1e-5f);
                still++;
            } else if (s < 0.85f) {
                moved += d > 1e-3f;
            }
        }
    }
    assert_true(turning_steps >= 6 && still > 0 && moved > 0);
}

/* swing_hold_fraction: every leg step is done that fraction early; the feet then stand where the step
 * ends, and the plan, action for action and at each action's end, is the one without the hold. */
static void test_swing_hold_sets_the_foot_down_early(void **state)
{
    (void)state;
    static walkscript_t plain;
    ws_params_t p;
    sweep_params(&p);
    p.turn_sweep_merge_ends = 1;
    ws_init(&plain, &p);
    p.swing_hold_fraction = 0.1f;
    ws_init(&ws, &p);
    assert_int_equal(ws_add_turn(&plain, 1.0f), WS_OK);
    assert_int_equal(ws_add_turn(&ws, 1.0f), WS_OK);
    assert_int_equal(ws_add_walk_straight(&plain, 0.3f), WS_OK);
    assert_int_equal(ws_add_walk_straight(&ws, 0.3f), WS_OK);
    float held[4][3];
    int holding = 0, moving = 0, last = -1;
    while (!ws_idle(&ws)) {
        const int m = update_beside(&plain);
        if (m < 0 || m > 3 || ws.action_done) {
            continue;
        }
        const float s = ws.time_s * p.speed_steps_per_s;
        if (s >= 0.91f) {
            if (last == ws.step_index) {
                assert_feet_near((const float(*)[3])ws.feet_mm, (const float(*)[3])held, 1e-5f);
                holding++;
            }
            memcpy(held, ws.feet_mm, sizeof held);
            last = ws.step_index;
        } else if (s > 0.1f && s < 0.85f) {
            moving += fabsf(ws.feet_mm[m][1] - plain.feet_mm[m][1]) > 1e-3f;
        }
    }
    assert_true(holding > 10 && moving > 10);
}

/* Found by the fuzzer: a distance far below a step rounded down to zero cycles and divided by zero. */
static void test_tiny_amounts_stay_finite(void **state)
{
    (void)state;
    const float tiny[] = {9.3e-9f, -1e-8f, 1e-6f};
    for (size_t i = 0; i < sizeof tiny / sizeof tiny[0]; i++) {
        init();
        assert_int_equal(ws_add_walk_straight(&ws, tiny[i]), WS_OK);
        assert_int_equal(ws_add_turn(&ws, tiny[i] * 1e-3f), WS_OK);
        int ticks;
        run_until_idle(10000, &ticks);
        for (int l = 0; l < 4; l++) {
            for (int j = 0; j < 3; j++) {
                assert_true(isfinite(ws.feet_mm[l][j]));
            }
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_initial_home_idle),
        cmocka_unit_test(test_walk_action_count_and_duration),
        cmocka_unit_test(test_turn_returns_to_square),
        cmocka_unit_test(test_feet_stay_finite_and_three_down),
        cmocka_unit_test(test_refused_add_changes_nothing),
        cmocka_unit_test(test_long_commands_run_in_fixed_memory),
        cmocka_unit_test(test_clear_lets_current_action_finish),
        cmocka_unit_test(test_body_shift_adds_shift_moves),
        cmocka_unit_test(test_wave_turn_cycles_and_square),
        cmocka_unit_test(test_small_wave_turn_shifts_every_lift),
        cmocka_unit_test(test_sweep_turn_rests_in_its_stagger_and_never_shifts),
        cmocka_unit_test(test_rest_on_the_last_tripod),
        cmocka_unit_test(test_turn_the_body_while_clear),
        cmocka_unit_test(test_swing_hold_sets_the_foot_down_early),
        cmocka_unit_test(test_tiny_amounts_stay_finite),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
