/* Sag compensation: the C port of quadsim/model/sag.py, float32, no dynamic memory.
 *
 * An SG-90 holds its angle with a finite stiffness, so a stance leg carrying load ends short of its
 * command. Each stance leg is commanded past its target by the sag its planned load causes: the weight
 * W = m g split over the stance feet by the weighted least-norm solution that puts the centre of
 * pressure under the body centre, the femur and tibia holding torques of that load, and per joint
 * sag = tau / k + sign(tau) * deadband / 2. Mass, g, k and the deadband come from robot_params.h.
 * Frame: thesis body frame (X right, Y up, Z forward), mm, N, N m, rad; legs RF RB LF LB. */
#ifndef QUADSIM_SAG_H
#define QUADSIM_SAG_H

#include <stdint.h>

#include "kinematics.h"

/* The weight (N) the stance feet carry: total mass times g. */
float sag_weight_n(void);

/* Vertical load (N) on each foot: the least-norm split of weight_n over the feet with stance[i] != 0
 * (sum F = W, sum F x = 0, sum F z = 0), negatives and loads under 1e-4 of the total set to 0 and the
 * rest renormalised to W. Three or four non-collinear feet: exact (quadsim/model/sag.py). Two feet: the
 * least-squares split numpy's pinv gives; one foot carries everything; none, nothing. Collinear three
 * or four feet (never planned by the WalkScript) fall back to an equal split. */
void sag_stance_loads(const float feet_mm[4][3], const uint8_t stance[4], float weight_n, float loads_n[4]);

/* Servo torques (N m) that hold each leg against a vertical ground force loads_n: coxa 0,
 * femur F (C23 d3 + C2 d2) / 1000, tibia F C23 d3 / 1000. */
void sag_holding_torques(const kin_leg_t legs[4], const float q_rad[4][3], const float loads_n[4],
                         float tau_nm[4][3]);

/* How far (rad) each joint yields under its planned load: tau / k + sign(tau) * deadband / 2. */
void sag_expected(const kin_leg_t legs[4], const float q_rad[4][3], const float feet_mm[4][3],
                  const uint8_t stance[4], float sag_rad[4][3]);

/* Servo commands out_rad = q_rad + gain * sag (out_rad may be q_rad). feet_mm: the foot targets, body
 * frame; stance: the planned stance feet. gain 0 copies q_rad. */
void sag_compensate(const kin_leg_t legs[4], const float q_rad[4][3], const float feet_mm[4][3],
                    const uint8_t stance[4], float gain, float out_rad[4][3]);

#endif /* QUADSIM_SAG_H */
