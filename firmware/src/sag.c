/* Sag compensation (see sag.h), mirroring quadsim/model/sag.py. */
#include "sag.h"

#include <math.h>
#include <string.h>

#include "fmath.h"
#include "robot_params.h"

/* The normal equations of three or more feet are solved with X and Z in decimetres: scaling the moment
 * rows leaves the (exact) solution unchanged and makes the 3x3 system well conditioned in float32. */
#define SAG_MOMENT_SCALE 0.01f
/* Relative determinant below which three or more feet count as collinear. */
#define SAG_COLLINEAR_RTOL 1e-5f
/* A load below this fraction of the total is none (sag.py LOAD_FLOOR_FRACTION): float noise on a diagonal. */
#define SAG_LOAD_FLOOR_FRACTION 1e-4f

float sag_weight_n(void)
{
    return ROBOT_TOTAL_MASS_KG * ROBOT_GRAVITY_M_S2;
}

/* Three or more feet: f_i = c_i . y with G y = (W, 0, 0), G = sum c_i c_i^T, c_i = (1, x_i, z_i).
 * Only the first column of G^-1 is needed: its cofactors over det G. Returns 0 if G is singular. */
static int split_normal_equations(const float feet_mm[4][3], const uint8_t stance[4], float weight_n, float f[4])
{
    float g00 = 0.0f, g01 = 0.0f, g02 = 0.0f, g11 = 0.0f, g12 = 0.0f, g22 = 0.0f;
    for (int i = 0; i < 4; i++) {
        if (stance[i]) {
            const float x = feet_mm[i][0] * SAG_MOMENT_SCALE, z = feet_mm[i][2] * SAG_MOMENT_SCALE;
            g00 += 1.0f;
            g01 += x;
            g02 += z;
            g11 += x * x;
            g12 += x * z;
            g22 += z * z;
        }
    }
    const float c0 = g11 * g22 - g12 * g12;
    const float c1 = g02 * g12 - g01 * g22;
    const float c2 = g01 * g12 - g02 * g11;
    const float det = g00 * c0 + g01 * c1 + g02 * c2;
    const float spread = g11 + g22;
    if (!(det > SAG_COLLINEAR_RTOL * g00 * spread * spread)) {
        return 0;
    }
    const float y0 = weight_n * c0 / det, y1 = weight_n * c1 / det, y2 = weight_n * c2 / det;
    for (int i = 0; i < 4; i++) {
        f[i] = stance[i] ? y0 + y1 * feet_mm[i][0] * SAG_MOMENT_SCALE + y2 * feet_mm[i][2] * SAG_MOMENT_SCALE : 0.0f;
    }
    return 1;
}

void sag_stance_loads(const float feet_mm[4][3], const uint8_t stance[4], float weight_n, float loads_n[4])
{
    int idx[4];
    int n = 0;
    float f[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    for (int i = 0; i < 4; i++) {
        if (stance[i]) {
            idx[n++] = i;
        }
    }
    if (n == 1) {
        f[idx[0]] = weight_n; /* pinv: W / (1 + x^2 + z^2), renormalised to W below */
    } else if (n == 2) {
        /* Least squares of two columns (1, p_a), (1, p_b): the 2x2 normal equations, whose determinant
         * is |p_a - p_b|^2 + (p_a x p_b)^2 (Lagrange's identity, no cancellation). */
        const float *pa = feet_mm[idx[0]], *pb = feet_mm[idx[1]];
        const float dx = pa[0] - pb[0], dz = pa[2] - pb[2];
        const float cross = pa[0] * pb[2] - pa[2] * pb[0];
        const float det = dx * dx + dz * dz + cross * cross;
        if (det > 0.0f) {
            f[idx[0]] = weight_n * -(pb[0] * dx + pb[2] * dz) / det;
            f[idx[1]] = weight_n * (pa[0] * dx + pa[2] * dz) / det;
        } else {
            f[idx[0]] = f[idx[1]] = 0.5f * weight_n; /* one point twice: pinv splits it evenly */
        }
    } else if (n >= 3 && !split_normal_equations(feet_mm, stance, weight_n, f)) {
        for (int k = 0; k < n; k++) {
            f[idx[k]] = weight_n / (float)n;
        }
    }
    float total = 0.0f;
    for (int i = 0; i < 4; i++) {
        f[i] = (stance[i] && f[i] > 0.0f) ? f[i] : 0.0f;
        total += f[i];
    }
    const float floor_n = SAG_LOAD_FLOOR_FRACTION * total;
    total = 0.0f;
    for (int i = 0; i < 4; i++) {
        f[i] = f[i] > floor_n ? f[i] : 0.0f;
        total += f[i];
    }
    for (int i = 0; i < 4; i++) {
        loads_n[i] = total > 0.0f ? f[i] * weight_n / total : 0.0f;
    }
}

void sag_holding_torques(const kin_leg_t legs[4], const float q_rad[4][3], const float loads_n[4],
                         float tau_nm[4][3])
{
    for (int leg = 0; leg < 4; leg++) {
        const float t2 = q_rad[leg][1] + legs[leg].alpha_rad[1];
        const float t23 = t2 + q_rad[leg][2] + legs[leg].alpha_rad[2];
        const float c23d3 = fm_cosf(t23) * legs[leg].d3_mm;
        const float f = loads_n[leg];
        tau_nm[leg][0] = 0.0f;
        tau_nm[leg][1] = f * (c23d3 + fm_cosf(t2) * legs[leg].d2_mm) / 1000.0f;
        tau_nm[leg][2] = f * c23d3 / 1000.0f;
    }
}

void sag_expected(const kin_leg_t legs[4], const float q_rad[4][3], const float feet_mm[4][3],
                  const uint8_t stance[4], float sag_rad[4][3])
{
    float loads[4];
    sag_stance_loads(feet_mm, stance, sag_weight_n(), loads);
    sag_holding_torques(legs, q_rad, loads, sag_rad);
    for (int leg = 0; leg < 4; leg++) {
        for (int j = 0; j < 3; j++) {
            const float tau = sag_rad[leg][j];
            const float half_band = tau > 0.0f ? 0.5f * ROBOT_SERVO_DEADBAND_RAD
                                    : tau < 0.0f ? -0.5f * ROBOT_SERVO_DEADBAND_RAD : 0.0f;
            sag_rad[leg][j] = tau / ROBOT_SERVO_STIFFNESS_NM_PER_RAD + half_band;
        }
    }
}

void sag_compensate(const kin_leg_t legs[4], const float q_rad[4][3], const float feet_mm[4][3],
                    const uint8_t stance[4], float gain, float out_rad[4][3])
{
    if (gain == 0.0f) {
        memmove(out_rad, q_rad, 12 * sizeof(float));
        return;
    }
    float s[4][3];
    sag_expected(legs, q_rad, feet_mm, stance, s);
    for (int leg = 0; leg < 4; leg++) {
        for (int j = 0; j < 3; j++) {
            out_rad[leg][j] = q_rad[leg][j] + gain * s[leg][j];
        }
    }
}
