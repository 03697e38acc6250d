/* Firmware state and control tick (see fw_state.h). */
#include "fw_state.h"

#include <math.h>
#include <string.h>

#include "kinematics.h"
#include "robot.h"
#include "sag.h"
#include "servo.h"

void fw_init(fw_state_t *fw, const ws_params_t *params)
{
    memset(fw, 0, sizeof *fw);
    memcpy(fw->offset_rad, robot_assembly_offset_rad, sizeof fw->offset_rad);
    ws_init(&fw->ws, params);
}

fw_status_t fw_control_tick(fw_state_t *fw, float dt_s)
{
    /* The script drives the servos only while it has work, so a `set joints` holds when idle. */
    const int active = !ws_idle(&fw->ws);
    ws_update(&fw->ws, dt_s);
    if (!active) {
        if (fw->settle_pending) {
            /* The last action's stepping leg is down now: the same feet, their loads on all four. */
            fw->settle_pending = 0;
            fw_command(fw, (const float(*)[3])fw->q_plan_rad, (const float(*)[3])fw->ws.feet_mm);
        }
        return FW_OK;
    }
    fw_status_t st = FW_OK;
    if (!fw->coxa_tracking) {
        /* The first planned motion counts from where the feet were, as in the Python plan. */
        for (int leg = 0; leg < ROBOT_LEG_COUNT; leg++) {
            float theta[3], q[3];
            if (kin_solve(&robot_legs[leg], fw->ws.start_feet_mm[leg], KIN_KNEE_UP, theta) == KIN_OK &&
                kin_servo_from_joint(&robot_legs[leg], theta, q) == KIN_OK) {
                fw->coxa_prev_rad[leg] = q[0];
            }
        }
        fw->coxa_tracking = 1;
    }
    for (int leg = 0; leg < ROBOT_LEG_COUNT; leg++) {
        float theta[3];
        if (kin_solve(&robot_legs[leg], fw->ws.feet_mm[leg], KIN_KNEE_UP, theta) != KIN_OK) {
            st = FW_ERR_IK; /* this leg keeps its previous plan */
            continue;
        }
        (void)kin_servo_from_joint(&robot_legs[leg], theta, fw->q_plan_rad[leg]);
    }
    fw_command(fw, (const float(*)[3])fw->q_plan_rad, (const float(*)[3])fw->ws.feet_mm);
    fw->settle_pending = 1;
    return st;
}

void fw_planned_stance(const fw_state_t *fw, uint8_t stance[4])
{
    ws_planned_stance(&fw->ws, stance);
}

/* A planned coxa change below this (rad) per tick is holding still (sag.py COXA_MOTION_EPS_RAD). */
#define COXA_MOTION_EPS_RAD 1e-4f

void fw_command(fw_state_t *fw, const float q_plan[4][3], const float feet_mm[4][3])
{
    uint8_t stance[4];
    memmove(fw->q_plan_rad, q_plan, sizeof fw->q_plan_rad);
    fw_planned_stance(fw, stance);
    sag_compensate(robot_legs, (const float(*)[3])fw->q_plan_rad, feet_mm, stance, fw->ws.params.sag_compensation,
                   fw->q_rad);
    const float offset = fw->ws.params.deadband_compensation * 0.5f * ROBOT_SERVO_DEADBAND_RAD;
    for (int leg = 0; leg < ROBOT_LEG_COUNT; leg++) {
        const float coxa = fw->q_plan_rad[leg][0];
        if (fw->coxa_tracking) {
            const float d = coxa - fw->coxa_prev_rad[leg];
            if (fabsf(d) > COXA_MOTION_EPS_RAD) {
                fw->coxa_dir[leg] = d > 0.0f ? 1 : -1;
            }
        }
        fw->coxa_prev_rad[leg] = coxa;
        if (offset != 0.0f) {
            fw->q_rad[leg][0] += offset * (float)fw->coxa_dir[leg];
        }
    }
    fw->coxa_tracking = 1;
}

void fw_forget_plan_history(fw_state_t *fw)
{
    memset(fw->coxa_dir, 0, sizeof fw->coxa_dir);
    fw->coxa_tracking = 0;
    fw->settle_pending = 0;
}

void fw_servo_ticks(const fw_state_t *fw, uint32_t ticks[4][3])
{
    for (int leg = 0; leg < ROBOT_LEG_COUNT; leg++) {
        for (int j = 0; j < 3; j++) {
            float pulse_us = 0.5f * (ROBOT_PULSE_MIN_US + ROBOT_PULSE_MAX_US);
            /* An impossible error (state is always finite) falls back to the centre pulse. */
            (void)servo_pulse_from_angle(fw->q_rad[leg][j], fw->offset_rad[leg][j], robot_assembly_dir[leg][j], &pulse_us);
            ticks[leg][j] = servo_ticks_from_pulse(pulse_us);
        }
    }
}
