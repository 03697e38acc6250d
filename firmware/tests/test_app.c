/* app.c through the host HAL: UART bytes in, replies out, the 50 Hz tick drives the servo pulses. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <string.h>

#include "app.h"
#include "hal_host.h"

static app_t app;

static void setup_app(void)
{
    hal_host_reset();
    ws_params_t p;
    ws_params_default(&p);
    app_init(&app, &p);
}

static void test_uart_round_trip(void **state)
{
    (void)state;
    setup_app();
    const uint8_t req[] = {PROTO_GET_OFFSETS, 0x55 /* unknown */, PROTO_STOP};
    hal_host_uart_push_rx(req, sizeof req);
    app_poll(&app);
    uint8_t out[128];
    const size_t n = hal_host_uart_take_tx(out, sizeof out);
    assert_int_equal(n, 49 + 1 + 1);
    assert_int_equal(out[0], PROTO_GET_OFFSETS);
    assert_int_equal(out[49], PROTO_NAK);
    assert_int_equal(out[50], PROTO_STOP);
}

static void test_control_tick_writes_centred_pulses(void **state)
{
    (void)state;
    setup_app();
    app_poll(&app); /* no time has passed: no tick */
    assert_int_equal(hal_host_servo_writes(0), 0);
    hal_host_set_millis(20);
    hal_host_set_battery_adc(3000);
    app_poll(&app);
    for (uint8_t ch = 0; ch < HAL_SERVO_CHANNELS; ch++) {
        assert_int_equal(hal_host_servo_writes(ch), 1);
        assert_int_equal(hal_host_servo_ticks(ch), 1500u); /* servos centred: 1.5 ms */
    }
    assert_int_equal(app.battery_adc_raw, 3000);
}

static void test_walk_moves_servos(void **state)
{
    (void)state;
    setup_app();
    const uint8_t walk[5] = {PROTO_WALK_STRAIGHT, 0x00, 0x00, 0x80, 0x3f}; /* 1.0f dm */
    hal_host_uart_push_rx(walk, sizeof walk);
    app_poll(&app);
    uint8_t out[8];
    assert_int_equal(hal_host_uart_take_tx(out, sizeof out), 1);
    assert_int_equal(out[0], PROTO_WALK_STRAIGHT);
    uint32_t t = 0;
    int changed = 0;
    for (int k = 0; k < 200; k++) {
        t += 20;
        hal_host_set_millis(t);
        app_poll(&app);
        changed |= hal_host_servo_ticks(1) != 1500u;
    }
    assert_true(changed);
    assert_int_equal(app.ik_errors, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_uart_round_trip),
        cmocka_unit_test(test_control_tick_writes_centred_pulses),
        cmocka_unit_test(test_walk_moves_servos),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
