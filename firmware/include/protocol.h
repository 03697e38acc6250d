/* Serial protocol (docs/spec.md, Serial protocol): a byte-at-a-time parser and dispatcher over a fw_state_t.
 * Pure: the caller brings the bytes and the millisecond clock, and sends the reply bytes.
 * get joints returns the commanded servo angles (sag compensation included), get positions their FK;
 * set positions is sag-compensated for the planned stance (fw_command), set joints is commanded as given. */
#ifndef QUADSIM_PROTOCOL_H
#define QUADSIM_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

#include "fw_state.h"

#define PROTO_GET_JOINTS 0x00u
#define PROTO_GET_OFFSETS 0x01u
#define PROTO_GET_POSITIONS 0x02u
#define PROTO_SET_JOINTS 0x80u
#define PROTO_SET_OFFSETS 0x81u
#define PROTO_SET_POSITIONS 0x82u
#define PROTO_WALK_STRAIGHT 0x10u
#define PROTO_TURN 0x11u
#define PROTO_STOP 0x12u
#define PROTO_NAK 0x7Fu

#define PROTO_ARRAY_BYTES 48u
#define PROTO_MAX_FRAME (1u + PROTO_ARRAY_BYTES)
#define PROTO_MAX_REPLY (1u + PROTO_ARRAY_BYTES)
/* A frame not completed within this long after its first byte is dropped (ms). */
#define PROTO_FRAME_TIMEOUT_MS 100u
/* Accepted walk commands; quadsim/firmware/vectors.py holds the same numbers. */
#define PROTO_WALK_MAX_DM 100.0f
#define PROTO_TURN_MAX_RAD (4.0f * 3.14159265358979f)
/* An assembly offset beyond the servo's half range makes no sense. */
#define PROTO_OFFSET_MAX_RAD (0.5f * 3.14159265358979f)

typedef struct {
    uint8_t buf[PROTO_MAX_FRAME];
    uint8_t len;       /* bytes of the frame so far, 0 between frames */
    uint32_t first_ms; /* clock at the frame's first byte */
} proto_parser_t;

void proto_init(proto_parser_t *parser);

/* Feed one byte received at now_ms. When it completes a frame, the frame is applied to fw and the
 * reply is written to `reply` (room for PROTO_MAX_REPLY bytes); returns the reply length, else 0. */
size_t proto_feed(proto_parser_t *parser, fw_state_t *fw, uint8_t byte, uint32_t now_ms, uint8_t *reply);

/* Apply one complete frame (command byte and payload) and write its reply; returns the reply length.
 * A NAK changes nothing. */
size_t proto_handle_frame(fw_state_t *fw, const uint8_t *frame, size_t len, uint8_t *reply);

/* Payload bytes after the command byte (0 for an unknown command, which is answered at once). */
size_t proto_payload_bytes(uint8_t cmd);

#endif /* QUADSIM_PROTOCOL_H */
