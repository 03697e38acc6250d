/* kinematics.c against the Python reference (vectors from `quadsim firmware vectors`) and its own
 * properties: FK/IK inverse pairs, error codes instead of NaN, non-finite input rejected. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>

#include "kinematics.h"
#include "kinematics_vectors.h"
#include "robot.h"

/* Float32 tolerances of the shared vectors. */
#define TOL_MM 1e-3f
#define TOL_RAD 1e-4f

static void assert_close(float got, float want, float tol, const char *what, const char *label)
{
    if (!(fabsf(got - want) <= tol)) {
        print_error("%s: %s got %.7g want %.7g (tol %.1g)\n", label, what, (double)got, (double)want, (double)tol);
        fail();
    }
}

static void test_fk_vectors(void **state)
{
    (void)state;
    assert_true(FK_VECTOR_COUNT >= 40);
    for (size_t i = 0; i < FK_VECTOR_COUNT; i++) {
        const fk_vector_t *v = &FK_VECTORS[i];
        float p[3];
        assert_int_equal(kin_forward(&robot_legs[v->leg], v->theta_rad, p), KIN_OK);
        for (int j = 0; j < 3; j++) {
            assert_close(p[j], v->p_mm[j], TOL_MM, "p_mm", v->label);
        }
    }
}

static void test_ik_vectors(void **state)
{
    (void)state;
    assert_true(IK_VECTOR_COUNT >= 60);
    int unreachable = 0, folded = 0;
    for (size_t i = 0; i < IK_VECTOR_COUNT; i++) {
        const ik_vector_t *v = &IK_VECTORS[i];
        float th[KIN_SOLUTIONS][3];
        uint8_t valid[KIN_SOLUTIONS];
        const kin_status_t st = kin_inverse(&robot_legs[v->leg], v->p_mm, th, valid);
        int any = 0;
        for (int k = 0; k < KIN_SOLUTIONS; k++) {
            if (valid[k] != v->valid[k]) {
                print_error("%s: solution %d valid %d want %d\n", v->label, k, valid[k], v->valid[k]);
                fail();
            }
            any |= v->valid[k];
            folded += (k >= 2 && v->valid[k]);
            for (int j = 0; j < 3; j++) {
                assert_close(th[k][j], v->theta_rad[k][j], TOL_RAD, "theta_rad", v->label);
                assert_true(isfinite(th[k][j]));
            }
        }
        assert_int_equal(st, any ? KIN_OK : KIN_ERR_UNREACHABLE);
        unreachable += !any;
    }
    /* The vectors must cover both the unreachable targets and the folded-back second root. */
    assert_true(unreachable >= 8);
    assert_true(folded >= 1);
}

static void test_ik_round_trip(void **state)
{
    (void)state;
    /* Every valid solution of every vector target lands on the target. */
    for (size_t i = 0; i < IK_VECTOR_COUNT; i++) {
        const ik_vector_t *v = &IK_VECTORS[i];
        float th[KIN_SOLUTIONS][3];
        uint8_t valid[KIN_SOLUTIONS];
        (void)kin_inverse(&robot_legs[v->leg], v->p_mm, th, valid);
        for (int k = 0; k < KIN_SOLUTIONS; k++) {
            if (!valid[k]) {
                continue;
            }
            float p[3];
            assert_int_equal(kin_forward(&robot_legs[v->leg], th[k], p), KIN_OK);
            for (int j = 0; j < 3; j++) {
                assert_close(p[j], v->p_mm[j], TOL_MM, "round trip p_mm", v->label);
            }
        }
    }
}

static void test_solve_prefers_towards_knee_up(void **state)
{
    (void)state;
    for (size_t i = 0; i < IK_VECTOR_COUNT; i++) {
        const ik_vector_t *v = &IK_VECTORS[i];
        float th[3] = {7.0f, 7.0f, 7.0f};
        const kin_status_t st = kin_solve(&robot_legs[v->leg], v->p_mm, KIN_KNEE_UP, th);
        int want = -1;
        for (int k = 0; k < KIN_SOLUTIONS && want < 0; k++) {
            if (v->valid[k]) {
                want = k;
            }
        }
        if (want < 0) {
            assert_int_equal(st, KIN_ERR_UNREACHABLE);
            assert_true(th[0] == 7.0f && th[1] == 7.0f && th[2] == 7.0f); /* untouched */
            continue;
        }
        assert_int_equal(st, KIN_OK);
        for (int j = 0; j < 3; j++) {
            assert_close(th[j], v->theta_rad[want][j], TOL_RAD, "solve", v->label);
        }
    }
}

static void test_nonfinite_rejected(void **state)
{
    (void)state;
    const float nan_p[3] = {NAN, 0.0f, 100.0f};
    const float inf_p[3] = {50.0f, -INFINITY, 100.0f};
    float th[KIN_SOLUTIONS][3];
    uint8_t valid[KIN_SOLUTIONS];
    assert_int_equal(kin_inverse(&robot_legs[0], nan_p, th, valid), KIN_ERR_NONFINITE);
    for (int k = 0; k < KIN_SOLUTIONS; k++) {
        assert_int_equal(valid[k], 0);
        assert_true(th[k][0] == 0.0f && th[k][1] == 0.0f && th[k][2] == 0.0f);
    }
    assert_int_equal(kin_inverse(&robot_legs[1], inf_p, th, valid), KIN_ERR_NONFINITE);
    float p[3];
    const float nan_th[3] = {0.0f, NAN, 0.0f};
    assert_int_equal(kin_forward(&robot_legs[0], nan_th, p), KIN_ERR_NONFINITE);
    float q[3];
    assert_int_equal(kin_servo_from_joint(&robot_legs[0], nan_th, q), KIN_ERR_NONFINITE);
    assert_int_equal(kin_check_servo_range(&robot_legs[0], nan_th), KIN_ERR_NONFINITE);
}

static void test_servo_range(void **state)
{
    (void)state;
    const float centred[3] = {0.0f, 0.0f, 0.0f};
    const float edge[3] = {1.5707964f, -1.5707964f, 0.0f}; /* float32 pi/2 is a hair above pi/2 */
    const float beyond[3] = {0.0f, 1.58f, 0.0f};
    assert_int_equal(kin_check_servo_range(&robot_legs[2], centred), KIN_OK);
    assert_int_equal(kin_check_servo_range(&robot_legs[2], edge), KIN_OK);
    assert_int_equal(kin_check_servo_range(&robot_legs[2], beyond), KIN_ERR_RANGE);
}

static void test_wrap(void **state)
{
    (void)state;
    const float xs[] = {0.0f, 3.0f, -3.0f, 3.2f, -3.2f, 7.0f, -7.0f, 100.0f, KIN_PI_F, -KIN_PI_F};
    for (size_t i = 0; i < sizeof xs / sizeof xs[0]; i++) {
        const float w = kin_wrap_angle(xs[i]);
        assert_true(w >= -KIN_PI_F && w < KIN_PI_F);
        /* Same angle: the difference is a whole number of turns. */
        const float turns = (xs[i] - w) / (2.0f * KIN_PI_F);
        assert_true(fabsf(turns - roundf(turns)) < 1e-4f);
    }
}

static void test_feet_servos_all_or_nothing(void **state)
{
    (void)state;
    float q[4][3] = {{0.1f, 0.2f, 0.3f}, {-0.1f, 0.4f, 0.2f}, {0.2f, 0.1f, 0.5f}, {0.0f, 0.3f, 0.3f}};
    float p[4][3];
    assert_int_equal(kin_feet_from_servos(robot_legs, (const float(*)[3])q, p), KIN_OK);
    float back[4][3];
    assert_int_equal(kin_servos_from_feet(robot_legs, (const float(*)[3])p, KIN_KNEE_UP, back), KIN_OK);
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 3; j++) {
            assert_close(back[i][j], q[i][j], TOL_RAD, "q round trip", "feet/servos");
        }
    }
    p[3][0] = 1000.0f; /* one leg out of reach: nothing written */
    float out[4][3] = {{9.0f}};
    assert_int_equal(kin_servos_from_feet(robot_legs, (const float(*)[3])p, KIN_KNEE_UP, out), KIN_ERR_UNREACHABLE);
    assert_true(out[0][0] == 9.0f && out[0][1] == 0.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fk_vectors),
        cmocka_unit_test(test_ik_vectors),
        cmocka_unit_test(test_ik_round_trip),
        cmocka_unit_test(test_solve_prefers_towards_knee_up),
        cmocka_unit_test(test_nonfinite_rejected),
        cmocka_unit_test(test_servo_range),
        cmocka_unit_test(test_wrap),
        cmocka_unit_test(test_feet_servos_all_or_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
