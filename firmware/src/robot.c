/* The robot's tables, filled from the generated robot_params.h so no number is typed twice. */
#include "robot.h"

#define ROBOT_LEG(N)                                                                                     \
    {                                                                                                    \
        ROBOT_##N##_ALPHA_RAD, ROBOT_##N##_MOUNT_MM, ROBOT_##N##_D1_MM, ROBOT_##N##_D2_MM,               \
            ROBOT_##N##_D3_MM, ROBOT_##N##_D3X_MM, ROBOT_SERVO_LOWER_RAD, ROBOT_SERVO_UPPER_RAD          \
    }

const kin_leg_t robot_legs[ROBOT_LEG_COUNT] = {ROBOT_LEG(RF), ROBOT_LEG(RB), ROBOT_LEG(LF), ROBOT_LEG(LB)};
const float robot_assembly_offset_rad[ROBOT_LEG_COUNT][3] = ROBOT_ASSEMBLY_OFFSET_RAD;
const int8_t robot_assembly_dir[ROBOT_LEG_COUNT][3] = ROBOT_ASSEMBLY_DIR;
