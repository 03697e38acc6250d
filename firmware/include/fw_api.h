/* A flat C API over the core for the Python binding (quadsim/firmware/binding.py): opaque state blocks
 * that the caller allocates (fw_api_*_size bytes, 8-byte aligned), plain arrays, int status codes. */
#ifndef QUADSIM_FW_API_H
#define QUADSIM_FW_API_H

#include <stddef.h>
#include <stdint.h>

#include "walkscript.h"

size_t fw_api_state_size(void);
/* sizeof(ws_params_t), so the binding can check its copy of the struct's layout. */
size_t fw_api_params_size(void);
/* Boot the firmware state with the gait parameters params (copied). */
void fw_api_init(void *state, const ws_params_t *params);
/* Same, with the compiled-in walk_params.h. */
void fw_api_init_default(void *state);
int fw_api_add_walk_straight(void *state, float distance_dm);
int fw_api_add_turn(void *state, float angle_rad);
void fw_api_clear(void *state);
int fw_api_tick(void *state, float dt_s);
void fw_api_feet_mm(const void *state, float out[12]);
void fw_api_joints_rad(const void *state, float out[12]);
void fw_api_servo_ticks(const void *state, uint32_t out[12]);
int fw_api_moving(const void *state);
/* 1 for each foot planned on the ground (ws_planned_stance). */
void fw_api_planned_stance(const void *state, uint8_t out[4]);
int fw_api_step_index(const void *state);
int fw_api_idle(const void *state);
int fw_api_running(const void *state);
int fw_api_queued(const void *state);
int fw_api_pending(const void *state);
int fw_api_action_kind(const void *state);
/* The turn planner the state's params picked (ws_turn_t). */
int fw_api_turn_planner(const void *state);
int fw_api_fifo_capacity(void);
int fw_api_pending_capacity(void);
int fw_api_max_cycles(void);

size_t fw_api_parser_size(void);
void fw_api_parser_init(void *parser);
size_t fw_api_proto_feed(void *parser, void *state, uint8_t byte, uint32_t now_ms, uint8_t reply[49]);

int fw_api_kin_forward(int leg, const float theta_rad[3], float p_mm[3]);
int fw_api_kin_inverse(int leg, const float p_mm[3], float theta_rad[12], uint8_t valid[4]);

#endif /* QUADSIM_FW_API_H */
