/* Serial protocol parser and dispatcher (see protocol.h). Little-endian float32 on the wire. */
#include "protocol.h"

#include <math.h>
#include <string.h>

#include "kinematics.h"
#include "robot.h"

void proto_init(proto_parser_t *parser)
{
    memset(parser, 0, sizeof *parser);
}

size_t proto_payload_bytes(uint8_t cmd)
{
    switch (cmd) {
    case PROTO_SET_JOINTS:
    case PROTO_SET_OFFSETS:
    case PROTO_SET_POSITIONS:
        return PROTO_ARRAY_BYTES;
    case PROTO_WALK_STRAIGHT:
    case PROTO_TURN:
        return 4u;
    default:
        return 0u;
    }
}

/* Byte order spelled out so the host and the target decode alike whatever their endianness. */
static float get_f32(const uint8_t *b)
{
    const uint32_t u = (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static void put_f32(uint8_t *b, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    b[0] = (uint8_t)u;
    b[1] = (uint8_t)(u >> 8);
    b[2] = (uint8_t)(u >> 16);
    b[3] = (uint8_t)(u >> 24);
}

static void get_array(const uint8_t *b, float out[4][3])
{
    for (int i = 0; i < 12; i++) {
        out[i / 3][i % 3] = get_f32(b + 4 * i);
    }
}

static size_t reply_array(uint8_t cmd, const float v[4][3], uint8_t *reply)
{
    reply[0] = cmd;
    for (int i = 0; i < 12; i++) {
        put_f32(reply + 1 + 4 * i, v[i / 3][i % 3]);
    }
    return PROTO_MAX_REPLY;
}

static int all_finite(const float v[4][3])
{
    for (int i = 0; i < 12; i++) {
        if (!isfinite(v[i / 3][i % 3])) {
            return 0;
        }
    }
    return 1;
}

static size_t nak(uint8_t *reply)
{
    reply[0] = PROTO_NAK;
    return 1u;
}

static size_t ack(uint8_t cmd, uint8_t *reply)
{
    reply[0] = cmd;
    return 1u;
}

size_t proto_handle_frame(fw_state_t *fw, const uint8_t *frame, size_t len, uint8_t *reply)
{
    if (len == 0u || len != 1u + proto_payload_bytes(frame[0])) {
        return nak(reply);
    }
    const uint8_t cmd = frame[0];
    float v[4][3];
    switch (cmd) {
    case PROTO_GET_JOINTS:
        return reply_array(cmd, (const float(*)[3])fw->q_rad, reply);
    case PROTO_GET_OFFSETS:
        return reply_array(cmd, (const float(*)[3])fw->offset_rad, reply);
    case PROTO_GET_POSITIONS:
        if (kin_feet_from_servos(robot_legs, (const float(*)[3])fw->q_rad, v) != KIN_OK) {
            return nak(reply); /* unreachable: the state is always finite */
        }
        return reply_array(cmd, (const float(*)[3])v, reply);
    case PROTO_SET_JOINTS:
        get_array(frame + 1, v);
        for (int leg = 0; leg < ROBOT_LEG_COUNT; leg++) {
            if (kin_check_servo_range(&robot_legs[leg], v[leg]) != KIN_OK) {
                return nak(reply);
            }
        }
        /* Servo angles as given: the host commands the servos directly, no sag compensation. */
        memcpy(fw->q_rad, v, sizeof v);
        memcpy(fw->q_plan_rad, v, sizeof v);
        fw_forget_plan_history(fw);
        return ack(cmd, reply);
    case PROTO_SET_OFFSETS:
        get_array(frame + 1, v);
        if (!all_finite((const float(*)[3])v)) {
            return nak(reply);
        }
        for (int i = 0; i < 12; i++) {
            if (fabsf(v[i / 3][i % 3]) > PROTO_OFFSET_MAX_RAD) {
                return nak(reply);
            }
        }
        memcpy(fw->offset_rad, v, sizeof v);
        return ack(cmd, reply);
    case PROTO_SET_POSITIONS: {
        get_array(frame + 1, v);
        float q[4][3];
        /* All four legs or none: kin_servos_from_feet leaves q untouched on any failure. */
        if (kin_servos_from_feet(robot_legs, (const float(*)[3])v, KIN_KNEE_UP, q) != KIN_OK) {
            return nak(reply);
        }
        /* Foot targets, like the WalkScript's: sag-compensated for the planned stance (fw_command). */
        fw_command(fw, (const float(*)[3])q, (const float(*)[3])v);
        return ack(cmd, reply);
    }
    case PROTO_WALK_STRAIGHT:
    case PROTO_TURN: {
        const float x = get_f32(frame + 1);
        const float limit = cmd == PROTO_WALK_STRAIGHT ? PROTO_WALK_MAX_DM : PROTO_TURN_MAX_RAD;
        if (!isfinite(x) || fabsf(x) > limit) {
            return nak(reply);
        }
        const ws_status_t st = cmd == PROTO_WALK_STRAIGHT ? ws_add_walk_straight(&fw->ws, x) : ws_add_turn(&fw->ws, x);
        return st == WS_OK ? ack(cmd, reply) : nak(reply);
    }
    case PROTO_STOP:
        ws_clear(&fw->ws);
        return ack(cmd, reply);
    default:
        return nak(reply);
    }
}

size_t proto_feed(proto_parser_t *parser, fw_state_t *fw, uint8_t byte, uint32_t now_ms, uint8_t *reply)
{
    /* Unsigned difference: correct across the wrap of the 32-bit millisecond clock. */
    if (parser->len > 0u && (uint32_t)(now_ms - parser->first_ms) > PROTO_FRAME_TIMEOUT_MS) {
        parser->len = 0u; /* stale partial frame: resynchronise on this byte */
    }
    if (parser->len == 0u) {
        parser->first_ms = now_ms;
    }
    parser->buf[parser->len++] = byte;
    const size_t need = 1u + proto_payload_bytes(parser->buf[0]);
    if (parser->len < need) {
        return 0u;
    }
    const size_t len = parser->len;
    parser->len = 0u;
    return proto_handle_frame(fw, parser->buf, len, reply);
}
