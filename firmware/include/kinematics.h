/* Leg kinematics (docs/spec.md, Forward and Inverse kinematics): the C port of quadsim/model/kinematics.py, float32, no NaN ever returned.
 * Frame: thesis frame (X right, Y up, Z forward), millimetres, origin at the body centre. theta are the
 * thesis joint angles of the transform chain (rad); q are servo angles, q = wrap(theta - alpha) (rad). */
#ifndef QUADSIM_KINEMATICS_H
#define QUADSIM_KINEMATICS_H

#include <stdint.h>

#define KIN_PI_F 3.14159265358979f
#define KIN_SOLUTIONS 4
/* A servo angle this far (rad) past a limit still counts as inside: float32 pi/2 is above pi/2. */
#define KIN_LIMIT_TOL_RAD 1e-6f
/* r^2 of A sin + B cos = D may come out slightly negative at the edge of reach (relative, float32). */
#define KIN_REACH_RTOL 1e-6f
/* Targets are good to float32 resolution, relative to the largest coordinate (as quadsim/model/kinematics.py). */
#define KIN_TARGET_ROUNDING_REL 1.1920929e-7f

typedef enum {
    KIN_OK = 0,
    KIN_ERR_NONFINITE = 1,   /* an input was NaN or infinite */
    KIN_ERR_UNREACHABLE = 2, /* no real solution, or every solution needs a servo outside its limits */
    KIN_ERR_RANGE = 3        /* a servo angle outside its limits */
} kin_status_t;

typedef enum { KIN_KNEE_UP = 0, KIN_KNEE_DOWN = 1 } kin_knee_t;

/* One leg's geometry, read-only (docs/spec.md, Forward kinematics table). */
typedef struct {
    float alpha_rad[3];
    float mount_mm[3]; /* (dx, dy, dz) */
    float d1_mm;
    float d2_mm;
    float d3_mm;
    float d3x_mm;
    float lower_rad[3]; /* servo angle limits */
    float upper_rad[3];
} kin_leg_t;

/* Wrap an angle (rad) into [-pi, pi). */
float kin_wrap_angle(float x_rad);

/* Foot tip p_mm from thesis joint angles theta_rad. */
kin_status_t kin_forward(const kin_leg_t *leg, const float theta_rad[3], float p_mm[3]);

/* Every IK solution for target p_mm. Solution 0/1: knee up/down of the theta1 root that points the leg
 * towards the target; 2/3: the same for the other root. An invalid solution holds zeros.
 * Returns KIN_OK if at least one is valid, KIN_ERR_UNREACHABLE if none, KIN_ERR_NONFINITE (all invalid). */
kin_status_t kin_inverse(const kin_leg_t *leg, const float p_mm[3], float theta_rad[KIN_SOLUTIONS][3],
                         uint8_t valid[KIN_SOLUTIONS]);

/* The natural valid solution: towards the target first, the knee asked for first. theta_rad is left
 * untouched unless KIN_OK. */
kin_status_t kin_solve(const kin_leg_t *leg, const float p_mm[3], kin_knee_t knee, float theta_rad[3]);

/* q = wrap(theta - alpha) and theta = q + alpha; KIN_ERR_NONFINITE leaves the output untouched. */
kin_status_t kin_servo_from_joint(const kin_leg_t *leg, const float theta_rad[3], float q_rad[3]);
kin_status_t kin_joint_from_servo(const kin_leg_t *leg, const float q_rad[3], float theta_rad[3]);

/* KIN_OK when every servo angle is finite and inside its limits. */
kin_status_t kin_check_servo_range(const kin_leg_t *leg, const float q_rad[3]);

/* Four legs at once, all or nothing: on any error the output is untouched. Leg order RF RB LF LB. */
kin_status_t kin_feet_from_servos(const kin_leg_t legs[4], const float q_rad[4][3], float p_mm[4][3]);
kin_status_t kin_servos_from_feet(const kin_leg_t legs[4], const float p_mm[4][3], kin_knee_t knee,
                                  float q_rad[4][3]);

#endif /* QUADSIM_KINEMATICS_H */
