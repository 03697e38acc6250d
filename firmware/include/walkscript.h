/* The thesis' WalkScript (docs/spec.md, Gaits): the C port of quadsim/gait/walk.py, float32, fixed capacity.
 * Frame: thesis body frame (X right, Y up, Z forward), mm; a positive turn is a left turn.
 * Legs RF=0, RB=1, LF=2, LB=3; WS_BODY marks an action of the whole body. */
#ifndef QUADSIM_WALKSCRIPT_H
#define QUADSIM_WALKSCRIPT_H

#include <stdint.h>

/* A walk or turn is queued whole as a pending command and expanded into actions one gait cycle at a
 * time as the action FIFO drains, so a command of any length the protocol accepts fits in fixed RAM.
 * The FIFO holds two expansions of the largest kind (28 bytes per action, 2 KiB static RAM budget). */
#define WS_FIFO_CAPACITY 40
/* Most actions one expansion adds: repositioning (4 steps, each after a body shift when body_shift_mm > 0)
 * and a creep cycle (4 steps after shifts, 2 body moves) or a wave turn cycle (4 steps, 4 body moves,
 * up to 4 shifts when its stagger is small) or half a sweep turn cycle (a body move undoing the
 * repositioning's shifts, 4 steps after shifts, 1 body move). */
#define WS_CYCLE_MAX_ACTIONS 20
/* Walks and turns waiting for expansion; a fifth add is refused until the first has been expanded. */
#define WS_PENDING_CAPACITY 4
/* Most gait cycles in one command (its count is stored in 16 bits); the protocol's limits need 5000. */
#define WS_MAX_CYCLES 65535

#define WS_BODY 4
#define WS_IDLE (-1)

typedef enum {
    WS_OK = 0,
    WS_ERR_NONFINITE = 1, /* a distance or angle was NaN or infinite; nothing queued */
    WS_ERR_FULL = 2       /* WS_PENDING_CAPACITY commands wait already, or more than WS_MAX_CYCLES cycles */
} ws_status_t;

/* WS_KIND_TURNING_STEP: a leg step while the body turns on the other three feet (merged sweep ends). */
typedef enum {
    WS_KIND_STEP = 0, WS_KIND_REPOSITION = 1, WS_KIND_SHIFT = 2, WS_KIND_BODY = 3, WS_KIND_TURNING_STEP = 4
} ws_kind_t;

/* The turn planners, chosen once from the params (ws_turn_planner): the thesis' turn, the rotation-wave
 * turn (turn_wave) and the sweep turn (turn_sweep_margin_mm > 0, whichever turn_wave says). */
typedef enum { WS_TURN_THESIS = 0, WS_TURN_WAVE = 1, WS_TURN_SWEEP = 2, WS_TURN_COUNT = 3 } ws_turn_t;

/* Gait parameters: the fields of gait.py GaitParams, the schema, with their names and in their order
 * (float, bool as uint8_t, leg order as uint8_t[4]; a test checks it). ws_params_default fills them from
 * walk_params.h (ws_params_init.h's WS_PARAMS_INIT); the Python binding fills them by name. */
typedef struct {
    float speed_steps_per_s;
    float max_turn_at_once_rad;
    float belly_y_mm;
    float leg_lift_mm;
    float leg_x_pos_mm;
    float leg_z_retracted_mm;
    float leg_stretch_half_mm;
    uint8_t right_balanced;
    float body_shift_mm;
    uint8_t turn_leg_order[4];
    float sag_compensation; /* not used by the WalkScript: fw_command's gain on the planned sag (sag.h) */
    uint8_t turn_wave;      /* 1: rotation-wave turn (gait.py WaveTurn) */
    float deadband_compensation; /* not used by the WalkScript: fw_command's coxa deadband gain */
    uint8_t body_shift_to_margin; /* 1: a shift stops once the centre is body_shift_mm inside */
    float swing_vertical_fraction; /* fraction of a step at each end in which the foot only rises or lowers */
    float turn_sweep_margin_mm; /* > 0: the sweep turn (gait.py SweepTurn) and its rest stance */
    float swing_lift_exponent; /* a step lifts its foot (1 - |2s - 1|^n) x leg_lift_mm; 2: the parabola */
    float turn_scale; /* a turn plans turn_scale x the commanded angle; 1: as commanded */
    uint8_t turn_sweep_merge_ends; /* 1: the sweep's body turns happen while its end leg is in the air */
    float turn_rest_hover_mm; /* > 0: a merged sweep's last step holds its foot this far up (mm) at the rest */
    uint8_t turn_body_while_clear; /* 1: a turning step turns the body only while its foot is clear of the floor */
    float swing_hold_fraction; /* the last fraction of a leg step in which its foot stands at its target */
} ws_params_t;

/* One action. A leg step keeps its foot target and its arc centre; a body move keeps only the mean
 * of its feet targets, which is all the body translation depends on (gait.py _body_translation). */
typedef struct {
    int8_t who;   /* leg 0..3 or WS_BODY */
    uint8_t kind; /* ws_kind_t */
    float turn_rad;
    float target_mm[3];   /* leg: foot target; body: mean of the feet targets (x, unused, z) */
    /* leg: centre of the arc. A turning step's arc is about the body centre, so its [0] holds the body's
     * turn instead (ws_action_t stays 28 B: the 40-action FIFO keeps static RAM under 2 KiB). */
    float centre_xz_mm[2];
} ws_action_t;

/* A walk or turn not yet fully expanded into actions. */
typedef struct {
    uint8_t turn;        /* 1: turn in place, 0: creep walk */
    uint8_t started;     /* its repositioning has been expanded */
    uint16_t cycles_left; /* a sweep turn counts half cycles */
    float per_cycle;     /* turn: angle per cycle (rad); walk: signed unit (mm), a foot steps 2 units */
} ws_command_t;

typedef struct {
    ws_params_t params;
    float home_mm[4][3];
    float feet_mm[4][3]; /* current foot targets, body frame */
    ws_action_t fifo[WS_FIFO_CAPACITY];
    uint16_t head;
    uint16_t count;
    ws_command_t pending[WS_PENDING_CAPACITY];
    uint8_t pending_head;
    uint8_t pending_count;
    ws_action_t action; /* the current action (valid while running) */
    uint8_t running;
    uint8_t action_done; /* the current action reached its end on the last update */
    int32_t step_index; /* actions started, -1 before the first */
    float time_s;
    float start_feet_mm[4][3];
    float body_t_mm[2];
    float plan_feet_mm[4][3];
    float plan_nominal_mm[4][3];
    float plan_shift_xz_mm[2];
    float sweep_q_rad;      /* the sweep's stagger angle (gait.py sweep_stagger_rad) */
    uint8_t sweep_known;    /* the planned feet stand in a sweep stagger (gait.py SweepTurn.stagger) */
    uint8_t sweep_a_left;   /* ... in A of a left turn (else B) */
    uint8_t turn_planner;   /* ws_turn_t, chosen by ws_init from the params */
    float sweep_c_left_rad; /* ... turned by this from it (rad, left positive) */
} walkscript_t;

void ws_params_default(ws_params_t *params);
/* The turn planner params pick: the sweep turn when turn_sweep_margin_mm > 0, else the wave turn when
 * turn_wave, else the thesis' (gait.py turn_planner_name). */
ws_turn_t ws_turn_planner(const ws_params_t *params);
void ws_init(walkscript_t *ws, const ws_params_t *params);
/* Drop every queued action; the current one finishes and planning restarts from its end. */
void ws_clear(walkscript_t *ws);
/* Queue a creep walk of distance_dm decimetres (negative: backward); on an error nothing changes. */
ws_status_t ws_add_walk_straight(walkscript_t *ws, float distance_dm);
/* Queue a turn in place by angle_rad (positive: left), at most max_turn_at_once per cycle; on an error
 * nothing changes. */
ws_status_t ws_add_turn(walkscript_t *ws, float angle_rad);
/* Advance by dt_s seconds (50 Hz: 0.02 s); feet_mm then holds the new foot targets. */
void ws_update(walkscript_t *ws, float dt_s);
/* The stepping leg (0..3), WS_BODY, or WS_IDLE. */
int ws_moving(const walkscript_t *ws);
/* 1 for each foot planned on the ground: not the stepping leg, nor a foot held above its stance height
 * (y = -belly_y_mm) after a turn (turn_rest_hover_mm); gait.py WalkScript.planned_stance. */
void ws_planned_stance(const walkscript_t *ws, uint8_t stance[4]);
/* 1 when nothing is queued or pending and the current action (if any) has finished. */
int ws_idle(const walkscript_t *ws);
/* Actions expanded and not yet started (pending commands not counted). */
int ws_queued(const walkscript_t *ws);
/* Commands (walks, turns) not yet fully expanded into actions. */
int ws_pending(const walkscript_t *ws);

#endif /* QUADSIM_WALKSCRIPT_H */
