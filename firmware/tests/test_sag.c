/* sag.c against quadsim/model/sag.py (tests/vectors/sag_vectors.h), and sag compensation in the control tick. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "fw_state.h"
#include "protocol.h"
#include "robot.h"
#include "sag.h"
#include "sag_vectors.h"

#define Q_TOL_RAD 1e-4f
#define LOAD_TOL_N 1e-4f

static void test_sag_vectors(void **state)
{
    (void)state;
    assert_true(SAG_VECTOR_COUNT >= 100);
    int counts[5] = {0, 0, 0, 0, 0};
    for (size_t i = 0; i < SAG_VECTOR_COUNT; i++) {
        const sag_vector_t *v = &SAG_VECTORS[i];
        uint8_t stance[4];
        int n = 0;
        for (int leg = 0; leg < 4; leg++) {
            stance[leg] = v->stance[leg];
            n += stance[leg] != 0;
        }
        counts[n]++;
        float loads[4], out[4][3];
        sag_stance_loads(v->feet_mm, stance, sag_weight_n(), loads);
        sag_compensate(robot_legs, v->q_rad, v->feet_mm, stance, v->gain, out);
        for (int leg = 0; leg < 4; leg++) {
            if (!(fabsf(loads[leg] - v->loads_n[leg]) <= LOAD_TOL_N)) {
                print_error("%s: leg %d load %.6f N want %.6f\n", v->label, leg, (double)loads[leg], (double)v->loads_n[leg]);
                fail();
            }
            for (int j = 0; j < 3; j++) {
                if (!(fabsf(out[leg][j] - v->out_rad[leg][j]) <= Q_TOL_RAD)) {
                    print_error("%s: leg %d joint %d q %.7f want %.7f\n", v->label, leg, j, (double)out[leg][j],
                                (double)v->out_rad[leg][j]);
                    fail();
                }
            }
        }
    }
    /* The WalkScript's stances (3 and 4 feet) and the degenerate ones. */
    assert_true(counts[4] >= 10 && counts[3] >= 40 && counts[2] > 0 && counts[1] > 0 && counts[0] > 0);
}

static void test_sag_in_place_and_gain_zero(void **state)
{
    (void)state;
    const sag_vector_t *v = &SAG_VECTORS[0];
    const uint8_t stance[4] = {1, 1, 1, 1};
    float q[4][3], out[4][3];
    memcpy(q, v->q_rad, sizeof q);
    sag_compensate(robot_legs, v->q_rad, v->feet_mm, stance, 0.0f, out);
    assert_memory_equal(out, v->q_rad, sizeof out);
    sag_compensate(robot_legs, v->q_rad, v->feet_mm, stance, 1.0f, out);
    sag_compensate(robot_legs, (const float(*)[3])q, v->feet_mm, stance, 1.0f, q); /* out aliases q */
    assert_memory_equal(out, q, sizeof out);
}

static void test_sag_loads_balance_the_weight(void **state)
{
    (void)state;
    /* A centred square stance: each foot carries a quarter of the weight. */
    const float feet[4][3] = {{80, -50, 70}, {80, -50, -70}, {-80, -50, 70}, {-80, -50, -70}};
    const uint8_t all[4] = {1, 1, 1, 1};
    float loads[4];
    sag_stance_loads(feet, all, 4.0f, loads);
    for (int leg = 0; leg < 4; leg++) {
        assert_true(fabsf(loads[leg] - 1.0f) < 1e-5f);
    }
    /* Collinear three feet fall back to an equal split; no stance, no load. */
    const float line[4][3] = {{0, -50, 70}, {0, -50, -70}, {0, -50, 10}, {-80, -50, -70}};
    const uint8_t three[4] = {1, 1, 1, 0}, none[4] = {0, 0, 0, 0};
    sag_stance_loads(line, three, 3.0f, loads);
    assert_true(fabsf(loads[0] - 1.0f) < 1e-5f && fabsf(loads[2] - 1.0f) < 1e-5f && loads[3] == 0.0f);
    sag_stance_loads(feet, none, 3.0f, loads);
    assert_true(loads[0] == 0.0f && loads[1] == 0.0f && loads[2] == 0.0f && loads[3] == 0.0f);
}

/* Three feet of a square, at any rotation, with the centre on the diagonal of two of them: the third
 * carries nothing and is not commanded past its target, whatever float32 rounding leaves of its load
 * (quadsim/model/sag.py gives the same, so the C and Python commands agree; tests/test_sag.py). */
static void test_sag_centre_on_a_diagonal_loads_nothing(void **state)
{
    (void)state;
    const uint8_t no_rb[4] = {1, 0, 1, 1}; /* RB lifted: RF and LB on the diagonal, LF off it */
    for (int k = 0; k < 64; k++) {
        const float a = 0.0491f * (float)k, c = cosf(a), s = sinf(a);
        const float sq[4][2] = {{80, 70}, {80, -70}, {-80, 70}, {-80, -70}};
        float feet[4][3], loads[4], q[4][3], out[4][3];
        for (int leg = 0; leg < 4; leg++) {
            feet[leg][0] = c * sq[leg][0] + s * sq[leg][1];
            feet[leg][1] = -50.0f;
            feet[leg][2] = -s * sq[leg][0] + c * sq[leg][1];
            for (int j = 0; j < 3; j++) {
                q[leg][j] = 0.1f * (float)(j + 1);
            }
        }
        sag_stance_loads(feet, no_rb, sag_weight_n(), loads);
        assert_true(loads[2] == 0.0f && loads[1] == 0.0f);
        assert_true(fabsf(loads[0] + loads[3] - sag_weight_n()) < 1e-4f);
        sag_compensate(robot_legs, (const float(*)[3])q, feet, no_rb, 1.0f, out);
        assert_memory_equal(out[2], q[2], sizeof out[2]);
    }
}

/* The control tick commands the compensated IK: a stepping leg none, the stance legs their sag. */
static void test_control_tick_compensates(void **state)
{
    (void)state;
    ws_params_t p;
    ws_params_default(&p);
    p.body_shift_mm = 20.0f;
    static fw_state_t plain, comp;
    fw_init(&plain, &p);
    p.sag_compensation = 1.0f;
    fw_init(&comp, &p);
    assert_int_equal(ws_add_turn(&plain.ws, 0.5f), WS_OK);
    assert_int_equal(ws_add_turn(&comp.ws, 0.5f), WS_OK);
    int stepping_ticks = 0;
    for (int tick = 0; tick < 2000 && !ws_idle(&comp.ws); tick++) {
        assert_int_equal(fw_control_tick(&plain, 0.02f), FW_OK);
        assert_int_equal(fw_control_tick(&comp, 0.02f), FW_OK);
        assert_memory_equal(plain.q_rad, comp.q_plan_rad, sizeof plain.q_rad);
        uint8_t stance[4];
        fw_planned_stance(&comp, stance);
        float want[4][3];
        sag_compensate(robot_legs, (const float(*)[3])comp.q_plan_rad, (const float(*)[3])comp.ws.feet_mm, stance, 1.0f,
                       want);
        assert_memory_equal(want, comp.q_rad, sizeof want);
        const int moving = ws_moving(&comp.ws);
        for (int leg = 0; leg < 4; leg++) {
            const float d = comp.q_rad[leg][1] - comp.q_plan_rad[leg][1];
            if (leg == moving) {
                assert_true(d == 0.0f);
                stepping_ticks++;
            } else {
                assert_true(d > 0.005f); /* a stance femur is pushed down past its target */
            }
        }
    }
    assert_true(ws_idle(&comp.ws) && stepping_ticks > 0);
}

/* set positions compensates (all four feet down when idle), set joints commands the angles as given. */
static void test_protocol_set_positions_and_joints(void **state)
{
    (void)state;
    ws_params_t p;
    ws_params_default(&p);
    p.sag_compensation = 1.0f;
    static fw_state_t fw;
    fw_init(&fw, &p);
    const float *feet = &fw.ws.feet_mm[0][0];
    uint8_t frame[1 + PROTO_ARRAY_BYTES], reply[PROTO_MAX_REPLY];
    frame[0] = PROTO_SET_POSITIONS;
    memcpy(frame + 1, feet, PROTO_ARRAY_BYTES); /* the host is little-endian */
    assert_int_equal(proto_handle_frame(&fw, frame, sizeof frame, reply), 1u);
    assert_int_equal(reply[0], PROTO_SET_POSITIONS);
    float plan[4][3], want[4][3];
    assert_int_equal(kin_servos_from_feet(robot_legs, (const float(*)[3])fw.ws.feet_mm, KIN_KNEE_UP, plan), KIN_OK);
    const uint8_t all[4] = {1, 1, 1, 1};
    sag_compensate(robot_legs, (const float(*)[3])plan, (const float(*)[3])fw.ws.feet_mm, all, 1.0f, want);
    assert_memory_equal(fw.q_plan_rad, plan, sizeof plan);
    assert_memory_equal(fw.q_rad, want, sizeof want);
    /* get joints returns the command the servos get, compensated. */
    frame[0] = PROTO_GET_JOINTS;
    assert_int_equal(proto_handle_frame(&fw, frame, 1u, reply), PROTO_MAX_REPLY);
    assert_memory_equal(reply + 1, want, PROTO_ARRAY_BYTES);
    frame[0] = PROTO_SET_JOINTS;
    memcpy(frame + 1, plan, PROTO_ARRAY_BYTES);
    assert_int_equal(proto_handle_frame(&fw, frame, sizeof frame, reply), 1u);
    assert_memory_equal(fw.q_rad, plan, sizeof plan);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sag_vectors),
        cmocka_unit_test(test_sag_in_place_and_gain_zero),
        cmocka_unit_test(test_sag_loads_balance_the_weight),
        cmocka_unit_test(test_sag_centre_on_a_diagonal_loads_nothing),
        cmocka_unit_test(test_control_tick_compensates),
        cmocka_unit_test(test_protocol_set_positions_and_joints),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
