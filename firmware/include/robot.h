/* The robot's read-only data, built from the generated robot_params.h (one place, no retyping). */
#ifndef QUADSIM_ROBOT_H
#define QUADSIM_ROBOT_H

#include <stdint.h>

#include "kinematics.h"
#include "robot_params.h"

extern const kin_leg_t robot_legs[ROBOT_LEG_COUNT];
extern const float robot_assembly_offset_rad[ROBOT_LEG_COUNT][3];
extern const int8_t robot_assembly_dir[ROBOT_LEG_COUNT][3];

#endif /* QUADSIM_ROBOT_H */
