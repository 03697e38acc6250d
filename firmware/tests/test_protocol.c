/* protocol.c against the committed frame vectors (quadsim/firmware/vectors.py) and its own rules. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "protocol.h"

#define MAX_BYTES 512

static int hex_decode(const char *hex, uint8_t *out, size_t cap)
{
    if (strcmp(hex, "-") == 0) {
        return 0;
    }
    const size_t n = strlen(hex);
    if (n % 2 != 0 || n / 2 > cap) {
        return -1;
    }
    for (size_t i = 0; i < n / 2; i++) {
        unsigned v;
        if (sscanf(hex + 2 * i, "%2x", &v) != 1) {
            return -1;
        }
        out[i] = (uint8_t)v;
    }
    return (int)(n / 2);
}

static float le_f32(const uint8_t *b)
{
    const uint32_t u = (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* Replies compare frame by frame: float payloads of gets within tolerance, every other byte exactly. */
static void compare_replies(const char *where, const uint8_t *got, int n_got, const uint8_t *want, int n_want)
{
    if (n_got != n_want) {
        print_error("%s: reply has %d bytes, want %d\n", where, n_got, n_want);
        fail();
    }
    int i = 0;
    while (i < n_want) {
        const uint8_t b = want[i];
        const int is_get = (b == PROTO_GET_JOINTS || b == PROTO_GET_OFFSETS || b == PROTO_GET_POSITIONS);
        if (got[i] != b) {
            print_error("%s: reply byte %d is %02x, want %02x\n", where, i, got[i], b);
            fail();
        }
        if (is_get && i + (int)PROTO_MAX_REPLY <= n_want) {
            const float tol = b == PROTO_GET_POSITIONS ? 1e-3f : 1e-4f;
            for (int k = 0; k < 12; k++) {
                const float g = le_f32(got + i + 1 + 4 * k), w = le_f32(want + i + 1 + 4 * k);
                if (!(fabsf(g - w) <= tol)) {
                    print_error("%s: value %d is %.7g, want %.7g\n", where, k, (double)g, (double)w);
                    fail();
                }
            }
            i += (int)PROTO_MAX_REPLY;
        } else {
            i += 1;
        }
    }
}

static void test_protocol_vectors(void **state)
{
    (void)state;
    FILE *f = fopen(PROTOCOL_VECTORS_FILE, "r");
    assert_non_null(f);
    static char line[4096];
    static fw_state_t fw;
    proto_parser_t parser;
    ws_params_t params;
    ws_params_default(&params);
    char name[128] = "";
    int cases = 0, steps = 0, naks = 0;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || line[0] == '\n') {
            continue;
        }
        if (sscanf(line, "case %127s", name) == 1) {
            fw_init(&fw, &params);
            proto_init(&parser);
            cases++;
            continue;
        }
        unsigned long t_ms;
        static char req_hex[2 * MAX_BYTES + 2], rep_hex[2 * MAX_BYTES + 2];
        assert_int_equal(sscanf(line, "step %lu %1025s %1025s", &t_ms, req_hex, rep_hex), 3);
        uint8_t req[MAX_BYTES], want[MAX_BYTES], got[MAX_BYTES];
        const int n_req = hex_decode(req_hex, req, sizeof req);
        const int n_want = hex_decode(rep_hex, want, sizeof want);
        assert_true(n_req >= 0 && n_want >= 0);
        int n_got = 0;
        for (int i = 0; i < n_req; i++) {
            uint8_t reply[PROTO_MAX_REPLY];
            const size_t n = proto_feed(&parser, &fw, req[i], (uint32_t)t_ms, reply);
            assert_true(n_got + (int)n <= MAX_BYTES);
            memcpy(got + n_got, reply, n);
            n_got += (int)n;
        }
        char where[160];
        snprintf(where, sizeof where, "case %s step %d", name, steps);
        compare_replies(where, got, n_got, want, n_want);
        naks += (n_want == 1 && want[0] == PROTO_NAK);
        steps++;
    }
    fclose(f);
    assert_true(cases >= 15);
    assert_true(naks >= 10);
}

/* A NAK leaves every byte of the firmware state as it was. */
static void test_nak_changes_nothing(void **state)
{
    (void)state;
    static fw_state_t fw, before;
    ws_params_t params;
    ws_params_default(&params);
    fw_init(&fw, &params);
    uint8_t frame[PROTO_MAX_FRAME], reply[PROTO_MAX_REPLY];
    const float q[12] = {0.1f, 0.2f, 0.3f, 0.1f, 0.2f, 0.3f, 0.1f, 0.2f, 0.3f, 0.1f, 0.2f, 0.3f};
    frame[0] = PROTO_SET_JOINTS;
    memcpy(frame + 1, q, sizeof q); /* host is little-endian, like the wire */
    assert_int_equal(proto_handle_frame(&fw, frame, PROTO_MAX_FRAME, reply), 1);
    assert_int_equal(reply[0], PROTO_SET_JOINTS);
    assert_int_equal(ws_add_walk_straight(&fw.ws, 0.5f), WS_OK);
    memcpy(&before, &fw, sizeof fw);

    const float bad_values[] = {NAN, INFINITY, -INFINITY, 2.0f, -1.6f, 1e30f};
    const uint8_t cmds[] = {PROTO_SET_JOINTS, PROTO_SET_OFFSETS, PROTO_SET_POSITIONS};
    for (size_t c = 0; c < sizeof cmds; c++) {
        for (size_t b = 0; b < sizeof bad_values / sizeof bad_values[0]; b++) {
            float v[12];
            memcpy(v, q, sizeof v);
            if (cmds[c] == PROTO_SET_POSITIONS) {
                for (int i = 0; i < 12; i++) {
                    v[i] = 50.0f;
                }
            }
            v[7] = bad_values[b] * (cmds[c] == PROTO_SET_POSITIONS ? 1000.0f : 1.0f);
            frame[0] = cmds[c];
            memcpy(frame + 1, v, sizeof v);
            assert_int_equal(proto_handle_frame(&fw, frame, PROTO_MAX_FRAME, reply), 1);
            assert_int_equal(reply[0], PROTO_NAK);
            assert_memory_equal(&fw, &before, sizeof fw);
        }
    }
    const float bad_walk[] = {NAN, INFINITY, 101.0f, -1000.0f};
    for (size_t b = 0; b < sizeof bad_walk / sizeof bad_walk[0]; b++) {
        frame[0] = PROTO_WALK_STRAIGHT;
        memcpy(frame + 1, &bad_walk[b], 4);
        assert_int_equal(proto_handle_frame(&fw, frame, 5, reply), 1);
        assert_int_equal(reply[0], PROTO_NAK);
        assert_memory_equal(&fw, &before, sizeof fw);
        frame[0] = PROTO_TURN;
        const float angle = bad_walk[b] * 1000.0f;
        memcpy(frame + 1, &angle, 4);
        assert_int_equal(proto_handle_frame(&fw, frame, 5, reply), 1);
        assert_int_equal(reply[0], PROTO_NAK);
        assert_memory_equal(&fw, &before, sizeof fw);
    }
    /* A walk or turn beyond the pending commands the firmware holds: NAK, nothing changes. */
    for (int i = 1; i < WS_PENDING_CAPACITY; i++) {
        frame[0] = PROTO_WALK_STRAIGHT;
        const float dm = 99.0f; /* within the protocol's range: planned a cycle at a time, it fits */
        memcpy(frame + 1, &dm, 4);
        assert_int_equal(proto_handle_frame(&fw, frame, 5, reply), 1);
        assert_int_equal(reply[0], PROTO_WALK_STRAIGHT);
    }
    memcpy(&before, &fw, sizeof fw);
    for (int k = 0; k < 2; k++) {
        frame[0] = k ? PROTO_TURN : PROTO_WALK_STRAIGHT;
        const float x = 1.0f;
        memcpy(frame + 1, &x, 4);
        assert_int_equal(proto_handle_frame(&fw, frame, 5, reply), 1);
        assert_int_equal(reply[0], PROTO_NAK);
        assert_memory_equal(&fw, &before, sizeof fw);
    }
    ws_clear(&fw.ws);
    memcpy(&before, &fw, sizeof fw);
    /* Every unknown command byte: NAK at once, nothing changes. */
    proto_parser_t parser;
    proto_init(&parser);
    for (unsigned cmd = 0; cmd < 256; cmd++) {
        const int known = cmd <= 0x02u || (cmd >= 0x80u && cmd <= 0x82u) || (cmd >= 0x10u && cmd <= 0x12u);
        if (known) {
            continue;
        }
        assert_int_equal(proto_feed(&parser, &fw, (uint8_t)cmd, 0u, reply), 1);
        assert_int_equal(reply[0], PROTO_NAK);
    }
    assert_memory_equal(&fw, &before, sizeof fw);
}

static void test_timeout_boundary(void **state)
{
    (void)state;
    static fw_state_t fw;
    ws_params_t params;
    ws_params_default(&params);
    fw_init(&fw, &params);
    proto_parser_t parser;
    proto_init(&parser);
    uint8_t reply[PROTO_MAX_REPLY];
    const uint8_t walk[5] = {PROTO_WALK_STRAIGHT, 0x00, 0x00, 0x80, 0x3f}; /* 1.0f dm */
    for (int i = 0; i < 4; i++) {
        assert_int_equal(proto_feed(&parser, &fw, walk[i], 1000u, reply), 0);
    }
    /* Completed exactly 100 ms after the first byte: still in time. */
    assert_int_equal(proto_feed(&parser, &fw, walk[4], 1100u, reply), 1);
    assert_int_equal(reply[0], PROTO_WALK_STRAIGHT);
    for (int i = 0; i < 4; i++) {
        assert_int_equal(proto_feed(&parser, &fw, walk[i], 2000u, reply), 0);
    }
    /* 101 ms: the partial frame is dropped and 0x3f starts a new (unknown) frame. */
    assert_int_equal(proto_feed(&parser, &fw, walk[4], 2101u, reply), 1);
    assert_int_equal(reply[0], PROTO_NAK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_protocol_vectors),
        cmocka_unit_test(test_nak_changes_nothing),
        cmocka_unit_test(test_timeout_boundary),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
