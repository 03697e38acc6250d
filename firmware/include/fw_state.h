/* The firmware's state: commanded servo angles, assembly offsets and the WalkScript, plus the 50 Hz
 * control tick that turns the WalkScript's foot targets into servo angles. Pure: no hardware calls. */
#ifndef QUADSIM_FW_STATE_H
#define QUADSIM_FW_STATE_H

#include <stdint.h>

#include "walkscript.h"

typedef enum {
    FW_OK = 0,
    FW_ERR_IK = 1 /* a foot target had no valid IK solution; that leg kept its previous angles */
} fw_status_t;

typedef struct {
    float q_rad[4][3];      /* commanded servo angles, leg order RF RB LF LB (sag compensation included) */
    float q_plan_rad[4][3]; /* the IK of the foot targets before sag compensation (= q_rad when it is off) */
    float offset_rad[4][3]; /* assembly offsets added to the commanded angles */
    walkscript_t ws;
    /* Coxa deadband compensation (fw_command): last planned coxa angles, and the sign of each coxa's
     * last planned motion (0 before it first moves); tracking is 0 until a plan has been commanded. */
    float coxa_prev_rad[4];
    int8_t coxa_dir[4];
    uint8_t coxa_tracking;
    /* 1 after a tick the script drove the servos: the next idle tick commands its feet once more, on
     * all four (the last action's stepping leg has landed), then the command holds. */
    uint8_t settle_pending;
} fw_state_t;

/* Servos centred, offsets from robot_params.h, an empty WalkScript with `params`. */
void fw_init(fw_state_t *fw, const ws_params_t *params);
/* Advance the WalkScript by dt_s; while it runs, q_plan_rad follows the IK (knee up) of its feet and
 * q_rad the sag-compensated command of them (fw_command); on the first idle tick after it ran, once
 * more with every foot in stance (as the Python plan's idle ticks); then the command holds. */
fw_status_t fw_control_tick(fw_state_t *fw, float dt_s);
/* The planned stance: every foot down except the WalkScript's stepping leg. */
void fw_planned_stance(const fw_state_t *fw, uint8_t stance[4]);
/* Command planned servo angles q_plan (the IK of foot targets feet_mm): q_plan_rad = q_plan and
 * q_rad = q_plan plus sag_compensation times the sag of the planned stance's loads (sag.h), plus on
 * each coxa deadband_compensation x half the deadband in its direction of motion (quadsim/model/sag.py
 * CoxaDeadband). */
void fw_command(fw_state_t *fw, const float q_plan[4][3], const float feet_mm[4][3]);
/* Forget the plan's history (after `set joints`, which bypasses the plan): the coxa motion
 * directions, and a settling command still to come (fw_control_tick). */
void fw_forget_plan_history(fw_state_t *fw);
/* Timer compare values for all twelve servos: angle + offset, direction, pulse, ticks. */
void fw_servo_ticks(const fw_state_t *fw, uint32_t ticks[4][3]);

#endif /* QUADSIM_FW_STATE_H */
