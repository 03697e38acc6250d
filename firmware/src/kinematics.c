/* Leg FK/IK, float32: mirrors quadsim/model/kinematics.py operation by operation (see kinematics.h). */
#include "kinematics.h"

#include <math.h>

#include "fmath.h"

#define TWO_PI_F (2.0f * KIN_PI_F)

static int all_finite(const float *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

float kin_wrap_angle(float x_rad)
{
    float y = x_rad + KIN_PI_F;
    y -= TWO_PI_F * floorf(y / TWO_PI_F);
    /* floorf of a quotient just below an integer can leave y == 2 pi; keep the interval half-open. */
    if (y >= TWO_PI_F) {
        y -= TWO_PI_F;
    }
    return y - KIN_PI_F;
}

kin_status_t kin_forward(const kin_leg_t *leg, const float theta_rad[3], float p_mm[3])
{
    if (!all_finite(theta_rad, 3)) {
        return KIN_ERR_NONFINITE;
    }
    const float s1 = fm_sinf(theta_rad[0]), c1 = fm_cosf(theta_rad[0]);
    const float t23 = theta_rad[1] + theta_rad[2];
    const float reach = fm_cosf(t23) * leg->d3_mm + fm_cosf(theta_rad[1]) * leg->d2_mm + leg->d1_mm;
    p_mm[0] = c1 * leg->d3x_mm + s1 * reach + leg->mount_mm[0];
    p_mm[1] = -fm_sinf(t23) * leg->d3_mm - fm_sinf(theta_rad[1]) * leg->d2_mm + leg->mount_mm[1];
    p_mm[2] = -s1 * leg->d3x_mm + c1 * reach + leg->mount_mm[2];
    return KIN_OK;
}

/* Real-root test of A sin t + B cos t = D with r^2 = rho^2 - D^2 (slightly negative at the edge of reach);
 * slack_mm2: how far below 0 a target within its rounding of the reachable set may put r^2. */
static int real_root(float rho2, float r2, float slack_mm2)
{
    return r2 >= -KIN_REACH_RTOL * fmaxf(rho2, 1.0f) - slack_mm2;
}

/* How far (mm) a target may lie from the point FK gave, once rounded to float32. */
static float rounding_mm(const float p_mm[3])
{
    const float m = fmaxf(fmaxf(fabsf(p_mm[0]), fabsf(p_mm[1])), fmaxf(fabsf(p_mm[2]), 1.0f));
    return KIN_TARGET_ROUNDING_REL * m;
}

static int in_range(const kin_leg_t *leg, int joint, float q_rad)
{
    return q_rad >= leg->lower_rad[joint] - KIN_LIMIT_TOL_RAD && q_rad <= leg->upper_rad[joint] + KIN_LIMIT_TOL_RAD;
}

static int in_limits(const kin_leg_t *leg, const float q_rad[3])
{
    return in_range(leg, 0, q_rad[0]) && in_range(leg, 1, q_rad[1]) && in_range(leg, 2, q_rad[2]);
}

kin_status_t kin_inverse(const kin_leg_t *leg, const float p_mm[3], float theta_rad[KIN_SOLUTIONS][3],
                         uint8_t valid[KIN_SOLUTIONS])
{
    for (int k = 0; k < KIN_SOLUTIONS; k++) {
        valid[k] = 0;
        theta_rad[k][0] = theta_rad[k][1] = theta_rad[k][2] = 0.0f;
    }
    if (!all_finite(p_mm, 3)) {
        return KIN_ERR_NONFINITE;
    }
    const float d1 = leg->d1_mm, d2 = leg->d2_mm, d3 = leg->d3_mm, d3x = leg->d3x_mm;
    /* theta1: A = dz - pz, B = px - dx, D = d3x (the thesis' eq. 2 corrected; docs/spec.md, Inverse kinematics). */
    const float a = leg->mount_mm[2] - p_mm[2];
    const float b = p_mm[0] - leg->mount_mm[0];
    /* The r^2 slack of a target within its rounding of reach: at the edge, theta1's r^2 moves 2 |d3x| per
     * mm of horizontal displacement, the knee's 2 (d2 + d3) d3 / d2 per mm (twice the target's: the knee
     * axis moves with theta1). */
    const float u = rounding_mm(p_mm);
    const float slack1 = 2.0f * fabsf(d3x) * 1.41421356f * u;
    const float slack2 = 2.0f * (d2 + d3) * d3 / d2 * 2.0f * 1.73205081f * u;
    const float rho2 = a * a + b * b;
    const float r2 = rho2 - d3x * d3x;
    const int real1 = real_root(rho2, r2, slack1);
    const float r1 = sqrtf(fmaxf(r2, 0.0f));
    const float h = leg->mount_mm[1] - p_mm[1];
    const float h2 = h * h;
    int any = 0;
    for (int k = 0; k < 2; k++) {
        const float sign1 = k == 0 ? 1.0f : -1.0f;
        /* The + root points the leg towards the target: along the leg, the target lies at +r1. */
        const float t1 = fm_atan2f(a * d3x + sign1 * b * r1, b * d3x - sign1 * a * r1);
        const float q1 = kin_wrap_angle(t1 - leg->alpha_rad[0]);
        int ok1 = real1 && in_range(leg, 0, q1);
        /* l = S1 (px - dx) + C1 (pz - dz) - d1 = +-r1 - d1, without the thesis' division by S1. */
        const float l = sign1 * r1 - d1;
        const float e = (l * l + d2 * d2 + h2 - d3 * d3) / (2.0f * d2);
        const float rho2b = h2 + l * l;
        const float r2b = rho2b - e * e;
        ok1 = ok1 && real_root(rho2b, r2b, slack2);
        const float rb = sqrtf(fmaxf(r2b, 0.0f));
        const float inv = 1.0f / (rho2b > 0.0f ? rho2b : 1.0f);
        for (int j = 0; j < 2; j++) {
            const float sign2 = j == 0 ? -1.0f : 1.0f; /* the - root keeps the knee up */
            /* Sine and cosine of theta2 from the algebraic root: no trig recomputed. */
            const float s2 = (h * e + sign2 * l * rb) * inv;
            const float c2 = (l * e - sign2 * h * rb) * inv;
            const float t2 = fm_atan2f(s2, c2);
            const float q2 = kin_wrap_angle(t2 - leg->alpha_rad[1]);
            const float q3 = kin_wrap_angle(fm_atan2f(h - s2 * d2, l - c2 * d2) - t2 - leg->alpha_rad[2]);
            const int slot = 2 * k + j;
            if (ok1 && in_range(leg, 1, q2) && in_range(leg, 2, q3)) {
                valid[slot] = 1;
                any = 1;
                theta_rad[slot][0] = q1 + leg->alpha_rad[0];
                theta_rad[slot][1] = q2 + leg->alpha_rad[1];
                theta_rad[slot][2] = q3 + leg->alpha_rad[2];
            }
        }
    }
    return any ? KIN_OK : KIN_ERR_UNREACHABLE;
}

kin_status_t kin_solve(const kin_leg_t *leg, const float p_mm[3], kin_knee_t knee, float theta_rad[3])
{
    float all[KIN_SOLUTIONS][3];
    uint8_t valid[KIN_SOLUTIONS];
    const kin_status_t st = kin_inverse(leg, p_mm, all, valid);
    if (st != KIN_OK) {
        return st;
    }
    static const uint8_t order_up[KIN_SOLUTIONS] = {0, 1, 2, 3};
    static const uint8_t order_down[KIN_SOLUTIONS] = {1, 0, 3, 2};
    const uint8_t *order = (knee == KIN_KNEE_DOWN) ? order_down : order_up;
    for (int k = 0; k < KIN_SOLUTIONS; k++) {
        if (valid[order[k]]) {
            for (int j = 0; j < 3; j++) {
                theta_rad[j] = all[order[k]][j];
            }
            return KIN_OK;
        }
    }
    return KIN_ERR_UNREACHABLE; /* not reached: kin_inverse said one is valid */
}

kin_status_t kin_servo_from_joint(const kin_leg_t *leg, const float theta_rad[3], float q_rad[3])
{
    if (!all_finite(theta_rad, 3)) {
        return KIN_ERR_NONFINITE;
    }
    for (int j = 0; j < 3; j++) {
        q_rad[j] = kin_wrap_angle(theta_rad[j] - leg->alpha_rad[j]);
    }
    return KIN_OK;
}

kin_status_t kin_joint_from_servo(const kin_leg_t *leg, const float q_rad[3], float theta_rad[3])
{
    if (!all_finite(q_rad, 3)) {
        return KIN_ERR_NONFINITE;
    }
    for (int j = 0; j < 3; j++) {
        theta_rad[j] = q_rad[j] + leg->alpha_rad[j];
    }
    return KIN_OK;
}

kin_status_t kin_check_servo_range(const kin_leg_t *leg, const float q_rad[3])
{
    if (!all_finite(q_rad, 3)) {
        return KIN_ERR_NONFINITE;
    }
    return in_limits(leg, q_rad) ? KIN_OK : KIN_ERR_RANGE;
}

kin_status_t kin_feet_from_servos(const kin_leg_t legs[4], const float q_rad[4][3], float p_mm[4][3])
{
    float out[4][3];
    for (int i = 0; i < 4; i++) {
        float th[3];
        const kin_status_t st = kin_joint_from_servo(&legs[i], q_rad[i], th);
        if (st != KIN_OK) {
            return st;
        }
        (void)kin_forward(&legs[i], th, out[i]);
    }
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 3; j++) {
            p_mm[i][j] = out[i][j];
        }
    }
    return KIN_OK;
}

kin_status_t kin_servos_from_feet(const kin_leg_t legs[4], const float p_mm[4][3], kin_knee_t knee,
                                  float q_rad[4][3])
{
    float out[4][3];
    for (int i = 0; i < 4; i++) {
        float th[3];
        const kin_status_t st = kin_solve(&legs[i], p_mm[i], knee, th);
        if (st != KIN_OK) {
            return st;
        }
        (void)kin_servo_from_joint(&legs[i], th, out[i]);
    }
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 3; j++) {
            q_rad[i][j] = out[i][j];
        }
    }
    return KIN_OK;
}
