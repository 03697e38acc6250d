/* servo.c against the Python reference mapping (quadsim.firmware.codegen.servo_pulse_us) and its clamps. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "kinematics_vectors.h"
#include "robot_params.h"
#include "servo.h"

static void test_servo_vectors(void **state)
{
    (void)state;
    assert_true(SERVO_VECTOR_COUNT >= 20);
    for (size_t i = 0; i < SERVO_VECTOR_COUNT; i++) {
        const servo_vector_t *v = &SERVO_VECTORS[i];
        float pulse = -1.0f;
        assert_int_equal(servo_pulse_from_angle(v->q_rad, v->offset_rad, v->dir, &pulse), SERVO_OK);
        if (!(fabsf(pulse - v->pulse_us) <= 1e-2f)) {
            print_error("case %zu: pulse %.4f want %.4f\n", i, (double)pulse, (double)v->pulse_us);
            fail();
        }
        assert_int_equal(servo_ticks_from_pulse(pulse), v->ticks);
    }
}

static void test_servo_endpoints(void **state)
{
    (void)state;
    float pulse;
    assert_int_equal(servo_pulse_from_angle(0.0f, 0.0f, 1, &pulse), SERVO_OK);
    assert_true(fabsf(pulse - 1500.0f) < 1e-3f);
    assert_int_equal(servo_pulse_from_angle(10.0f, 0.0f, 1, &pulse), SERVO_OK);
    assert_true(pulse == ROBOT_PULSE_MAX_US);
    assert_int_equal(servo_pulse_from_angle(10.0f, 0.0f, -1, &pulse), SERVO_OK);
    assert_true(pulse == ROBOT_PULSE_MIN_US);
    assert_int_equal(servo_ticks_from_pulse(1500.0f), 1500u);
}

static void test_servo_errors(void **state)
{
    (void)state;
    float pulse = 1234.0f;
    assert_int_equal(servo_pulse_from_angle(NAN, 0.0f, 1, &pulse), SERVO_ERR_NONFINITE);
    assert_int_equal(servo_pulse_from_angle(0.0f, INFINITY, 1, &pulse), SERVO_ERR_NONFINITE);
    assert_int_equal(servo_pulse_from_angle(0.0f, 0.0f, 0, &pulse), SERVO_ERR_DIR);
    assert_true(pulse == 1234.0f);
    assert_int_equal(servo_ticks_from_pulse(NAN), 0u);
    assert_int_equal(servo_ticks_from_pulse(-5.0f), 0u);
    assert_int_equal(servo_ticks_from_pulse(1e9f), ROBOT_PWM_PERIOD_TICKS);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_servo_vectors),
        cmocka_unit_test(test_servo_endpoints),
        cmocka_unit_test(test_servo_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
