/* libFuzzer target: the protocol parser and dispatcher, with control ticks in between.
 * Input: byte 0 is the clock step per byte (ms, so timeouts get exercised), the rest is the serial
 * stream. Any crash, sanitizer report or broken invariant (abort) is a finding. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "kinematics.h"
#include "protocol.h"
#include "robot.h"

static void check_invariants(const fw_state_t *fw, size_t reply_len, const uint8_t *reply)
{
    if (reply_len != 0u && reply_len != 1u && reply_len != PROTO_MAX_REPLY) {
        abort();
    }
    if (reply_len == PROTO_MAX_REPLY && reply[0] > PROTO_GET_POSITIONS) {
        abort(); /* only gets carry a payload */
    }
    for (int leg = 0; leg < 4; leg++) {
        /* Whatever arrives, the commanded angles stay finite and inside the servo limits. */
        if (kin_check_servo_range(&robot_legs[leg], fw->q_rad[leg]) != KIN_OK) {
            abort();
        }
        for (int j = 0; j < 3; j++) {
            if (!isfinite(fw->offset_rad[leg][j]) || !isfinite(fw->ws.feet_mm[leg][j])) {
                abort();
            }
        }
    }
    if (fw->ws.count > WS_FIFO_CAPACITY || fw->ws.pending_count > WS_PENDING_CAPACITY) {
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fw_state_t fw;
    proto_parser_t parser;
    ws_params_t params;
    if (size == 0u) {
        return 0;
    }
    ws_params_default(&params);
    fw_init(&fw, &params);
    proto_init(&parser);
    const uint32_t step_ms = data[0];
    uint32_t now_ms = 0xFFFFFF00u; /* start near the wrap of the millisecond clock */
    for (size_t i = 1; i < size; i++) {
        uint8_t reply[PROTO_MAX_REPLY];
        const size_t n = proto_feed(&parser, &fw, data[i], now_ms, reply);
        check_invariants(&fw, n, reply);
        if (n > 0u) {
            /* A few control ticks after every reply, so queued walks actually run. */
            for (int t = 0; t < 5; t++) {
                (void)fw_control_tick(&fw, 0.02f);
            }
            check_invariants(&fw, 0u, reply);
        }
        now_ms += step_ms;
    }
    return 0;
}
