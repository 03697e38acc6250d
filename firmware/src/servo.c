/* Servo angle -> pulse -> timer ticks, float32; the Python reference is quadsim.firmware.codegen.servo_pulse_us. */
#include "servo.h"

#include <math.h>

#include "robot_params.h"

servo_status_t servo_pulse_from_angle(float q_rad, float offset_rad, int dir, float *pulse_us)
{
    if (dir != 1 && dir != -1) {
        return SERVO_ERR_DIR;
    }
    if (!isfinite(q_rad) || !isfinite(offset_rad)) {
        return SERVO_ERR_NONFINITE;
    }
    const float u_rad = (q_rad + offset_rad) * (float)dir;
    const float lo = ROBOT_PULSE_MIN_US, hi = ROBOT_PULSE_MAX_US;
    const float pulse = 0.5f * (lo + hi) + u_rad * (hi - lo) / 3.14159265358979f;
    *pulse_us = fminf(fmaxf(pulse, lo), hi);
    return SERVO_OK;
}

uint32_t servo_ticks_from_pulse(float pulse_us)
{
    const float ticks = pulse_us * (ROBOT_PWM_TIMER_TICK_HZ / 1e6f) + 0.5f;
    /* !(ticks > 0) also catches NaN, which must never reach a timer register. */
    if (!(ticks > 0.0f)) {
        return 0u;
    }
    if (ticks >= (float)ROBOT_PWM_PERIOD_TICKS) {
        return ROBOT_PWM_PERIOD_TICKS;
    }
    return (uint32_t)floorf(ticks);
}
