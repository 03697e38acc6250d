/* WalkScript: the C port of quadsim/gait/walk.py (complete there), operation by operation, in float32.
 * Deviations, each for float32 or fixed memory: a body move stores the mean of its feet targets (all
 * its translation uses); step counts use a 1e-5 rather than 1e-9 slack below an integer; a reposition
 * is skipped when the foot is within 1e-3 mm (not 1e-6) of its stance; a walk or turn waits as a
 * pending command and is planned one gait cycle at a time as the FIFO drains (gait.py plans it whole;
 * the actions are the same, planned from the same state in the same order; a sweep turn half a cycle at
 * a time). */
#include "walkscript.h"

#include <math.h>

#include "fmath.h"
#include <string.h>

#include "robot.h"
#include "ws_params_init.h"

enum { RF = 0, RB = 1, LF = 2, LB = 3 };

/* An action ends when its progress is within this of 1, so float32 and float64 agree on the tick. */
#define PROGRESS_EPS 1e-4f
/* Slack below an integer step count: float32 rounding of d / (2 h) must not add a whole cycle. */
#define COUNT_EPS 1e-5f
/* A foot this close (mm) to its stance needs no reposition step; float32 noise is ~1e-5 mm. */
#define REPOSITION_TOL_MM 1e-3f
/* A body shift stops short of taking a planned foot nearer than this (mm) to full stretch (gait.py's
 * REACH_MARGIN_MM). */
#define REACH_MARGIN_MM 2.0f
/* A foot target this far (mm) above its stance height is held up (turn_rest_hover_mm), not standing. */
#define HELD_UP_TOL_MM 1e-3f

void ws_params_default(ws_params_t *params)
{
    static const ws_params_t defaults = WS_PARAMS_INIT;
    *params = defaults;
}

/* A foot (mm, body frame) held above the stance height, y = -belly_y_mm (turn_rest_hover_mm). */
static int held_up(const walkscript_t *ws, const float foot[3])
{
    return foot[1] > -ws->params.belly_y_mm + HELD_UP_TOL_MM;
}

static void copy_feet(float dst[4][3], const float src[4][3])
{
    memcpy(dst, src, sizeof(float[4][3]));
}

/* Rotate a point about the vertical axis by a left-turn angle: front (+Z) goes towards the left (-X). */
static void rotate_ground(const float p[3], float angle_rad, float out[3])
{
    const float c = fm_cosf(angle_rad), s = fm_sinf(angle_rad);
    const float x = p[0] * c - p[2] * s;
    const float z = p[0] * s + p[2] * c;
    out[0] = x;
    out[1] = p[1];
    out[2] = z;
}

static void home_stance(const ws_params_t *p, float home[4][3])
{
    const float x = p->leg_x_pos_mm, z = p->leg_z_retracted_mm + p->leg_stretch_half_mm, y = -p->belly_y_mm;
    const float h[4][3] = {{x, y, z}, {x, y, -z}, {-x, y, z}, {-x, y, -z}};
    copy_feet(home, h);
}

static float len_xz(float x, float z);

/* The sweep's stagger A (gait.py SWEEP_A) in units of its stagger angle, legs o0..o3; B is A + 4. */
static const float SWEEP_A[4] = {-3.0f, -3.0f, -1.0f, -1.0f};

/* The sweep's stagger angle q: R sin(q) = turn_sweep_margin_mm (gait.py sweep_stagger_rad); atan2,
 * which the kinematics use anyway, rather than an asin. */
static float sweep_stagger_rad(const ws_params_t *p, const float home[4][3])
{
    float r_mm = INFINITY;
    for (int i = 0; i < 4; i++) {
        r_mm = fminf(r_mm, len_xz(home[i][0], home[i][2]));
    }
    const float m = fminf(p->turn_sweep_margin_mm, r_mm);
    return fm_atan2f(m, sqrtf(r_mm * r_mm - m * m));
}

/* Turn planners (gait.py ThesisTurn, WaveTurn, SweepTurn), one function each: one expansion of a turn of
 * phi rad per cycle (a cycle; the sweep's, half a cycle), `first` and `last` of the turn or not. */
typedef ws_status_t (*turn_expand_fn)(walkscript_t *ws, float phi, int first, int last);
static ws_status_t thesis_turn_cycle(walkscript_t *ws, float phi, int first, int last);
static ws_status_t wave_turn_cycle(walkscript_t *ws, float phi, int first, int last);
static ws_status_t sweep_turn_half(walkscript_t *ws, float phi, int first, int last);

typedef struct {
    turn_expand_fn expand;
    uint8_t expansions_per_cycle; /* the sweep plans half a cycle at a time */
    uint8_t rests_staggered;      /* the robot rests in the planner's stagger (rest_stance), not the square */
} turn_planner_t;

/* The registry, by ws_turn_t (gait.py TURN_PLANNERS). */
static const turn_planner_t TURN_PLANNERS[WS_TURN_COUNT] = {
    [WS_TURN_THESIS] = {thesis_turn_cycle, 1u, 0u},
    [WS_TURN_WAVE] = {wave_turn_cycle, 1u, 0u},
    [WS_TURN_SWEEP] = {sweep_turn_half, 2u, 1u},
};

ws_turn_t ws_turn_planner(const ws_params_t *params)
{
    if (params->turn_sweep_margin_mm > 0.0f) {
        return WS_TURN_SWEEP;
    }
    return params->turn_wave ? WS_TURN_WAVE : WS_TURN_THESIS;
}

/* The planner ws_init chose from the params. */
static const turn_planner_t *planner(const walkscript_t *ws)
{
    return &TURN_PLANNERS[ws->turn_planner];
}

/* Where the robot stands before its first command (gait.py rest_stance): the square, or the sweep's
 * stagger A of a left turn. */
static void rest_stance(const walkscript_t *ws, float out[4][3])
{
    copy_feet(out, ws->home_mm);
    if (!planner(ws)->rests_staggered) {
        return;
    }
    for (int k = 0; k < 4; k++) {
        const int leg = ws->params.turn_leg_order[k];
        rotate_ground(ws->home_mm[leg], SWEEP_A[k] * ws->sweep_q_rad, out[leg]);
    }
}

void ws_init(walkscript_t *ws, const ws_params_t *params)
{
    memset(ws, 0, sizeof *ws);
    ws->params = *params;
    ws->turn_planner = (uint8_t)ws_turn_planner(params);
    home_stance(params, ws->home_mm);
    ws->sweep_q_rad = sweep_stagger_rad(params, ws->home_mm);
    rest_stance(ws, ws->feet_mm);
    ws->sweep_known = planner(ws)->rests_staggered;
    ws->sweep_a_left = 1;
    copy_feet(ws->start_feet_mm, ws->feet_mm);
    copy_feet(ws->plan_feet_mm, ws->feet_mm);
    copy_feet(ws->plan_nominal_mm, ws->feet_mm);
    ws->step_index = -1;
}

/* Body translation (X, Z) mm in the starting body frame that takes the feet to the action's target. */
static void body_translation(const ws_action_t *a, const float start[4][3], float t_xz[2])
{
    float mean_target[3];
    rotate_ground(a->target_mm, a->turn_rad, mean_target);
    float sx = 0.0f, sz = 0.0f;
    for (int i = 0; i < 4; i++) {
        sx += start[i][0];
        sz += start[i][2];
    }
    t_xz[0] = sx / 4.0f - mean_target[0];
    t_xz[1] = sz / 4.0f - mean_target[2];
}

/* Feet after the body has moved by s*T and turned by s*turn: p = R(-s turn)(p0 - s T). */
static void body_pose(const ws_action_t *a, const float start[4][3], const float t_xz[2], float s, float out[4][3])
{
    for (int i = 0; i < 4; i++) {
        const float moved[3] = {start[i][0] - s * t_xz[0], start[i][1], start[i][2] - s * t_xz[1]};
        rotate_ground(moved, -a->turn_rad * s, out[i]);
    }
}

/* The body's turn during a leg action (rad): only a turning step has one. */
static float body_turn_of(const ws_action_t *a)
{
    return a->kind == WS_KIND_TURNING_STEP ? a->centre_xz_mm[0] : 0.0f;
}

static void end_feet(const ws_action_t *a, const float start[4][3], float out[4][3])
{
    if (a->who == WS_BODY) {
        float t[2];
        body_translation(a, start, t);
        body_pose(a, start, t, 1.0f, out);
        return;
    }
    const float bt = body_turn_of(a);
    if (bt != 0.0f) {
        for (int i = 0; i < 4; i++) {
            rotate_ground(start[i], -bt, out[i]);
        }
    } else {
        copy_feet(out, start);
    }
    for (int j = 0; j < 3; j++) {
        out[a->who][j] = a->target_mm[j];
    }
}

void ws_clear(walkscript_t *ws)
{
    ws->head = 0;
    ws->count = 0;
    ws->pending_head = 0;
    ws->pending_count = 0;
    float end[4][3];
    if (ws->running && !ws->action_done) {
        end_feet(&ws->action, ws->start_feet_mm, end);
    } else {
        copy_feet(end, ws->feet_mm);
    }
    copy_feet(ws->plan_feet_mm, end);
    copy_feet(ws->plan_nominal_mm, end);
    ws->plan_shift_xz_mm[0] = ws->plan_shift_xz_mm[1] = 0.0f;
    ws->sweep_known = 0;
}

/* Expansion only runs with WS_CYCLE_MAX_ACTIONS free (refill), so the FULL branch is a guard. */
static ws_status_t append(walkscript_t *ws, const ws_action_t *a)
{
    if (ws->count >= WS_FIFO_CAPACITY) {
        return WS_ERR_FULL;
    }
    ws->fifo[(ws->head + ws->count) % WS_FIFO_CAPACITY] = *a;
    ws->count++;
    float after[4][3];
    end_feet(a, ws->plan_feet_mm, after);
    copy_feet(ws->plan_feet_mm, after);
    return WS_OK;
}

static void body_action(ws_action_t *a, const float target[4][3], float turn_rad, ws_kind_t kind)
{
    a->who = WS_BODY;
    a->kind = (uint8_t)kind;
    a->turn_rad = turn_rad;
    a->target_mm[0] = (target[0][0] + target[1][0] + target[2][0] + target[3][0]) / 4.0f;
    a->target_mm[1] = (target[0][1] + target[1][1] + target[2][1] + target[3][1]) / 4.0f;
    a->target_mm[2] = (target[0][2] + target[1][2] + target[2][2] + target[3][2]) / 4.0f;
    a->centre_xz_mm[0] = a->centre_xz_mm[1] = 0.0f;
}

/* Length of (x, z): sqrtf (one FPU instruction) rather than libm's hypotf (about 400 B of flash); the
 * values are millimetres, far from hypotf's overflow range. */
static float len_xz(float x, float z)
{
    return sqrtf(x * x + z * z);
}

/* The three feet other than `skip`, in leg order. */
static void other_feet(const float feet[4][3], int skip, const float *t[3])
{
    int n = 0;
    for (int i = 0; i < 4; i++) {
        if (i != skip) {
            t[n++] = feet[i];
        }
    }
}

/* Incentre (X, Z) of the three feet other than `skip`: the point of largest stability margin. */
static void incentre_xz(const float feet[4][3], int skip, float c[2])
{
    const float *t[3];
    other_feet(feet, skip, t);
    const float a = len_xz(t[1][0] - t[2][0], t[1][2] - t[2][2]);
    const float b = len_xz(t[0][0] - t[2][0], t[0][2] - t[2][2]);
    const float cc = len_xz(t[0][0] - t[1][0], t[0][2] - t[1][2]);
    const float w = a + b + cc;
    if (w <= 0.0f) {
        c[0] = t[0][0];
        c[1] = t[0][2];
        return;
    }
    c[0] = (a * t[0][0] + b * t[1][0] + cc * t[2][0]) / w;
    c[1] = (a * t[0][2] + b * t[1][2] + cc * t[2][2]) / w;
}

/* For the three feet other than `skip`: each edge's distance (mm) of the body centre inside its line
 * and inward unit normal (X, Z) (gait.py _edges_xz); 0 for a degenerate triangle. */
static int edges_xz(const float feet[4][3], int skip, float dist_mm[3], float normal[3][2])
{
    const float *t[3];
    other_feet(feet, skip, t);
    const float area2 = (t[1][0] - t[0][0]) * (t[2][2] - t[0][2]) - (t[1][2] - t[0][2]) * (t[2][0] - t[0][0]);
    if (area2 == 0.0f) {
        return 0;
    }
    for (int i = 0; i < 3; i++) {
        const float *a = t[i], *b = t[(i + 1) % 3];
        const float ex = b[0] - a[0], ez = b[2] - a[2];
        const float s = copysignf(1.0f, area2) / len_xz(ex, ez);
        normal[i][0] = -ez * s;
        normal[i][1] = ex * s;
        dist_mm[i] = -(normal[i][0] * a[0] + normal[i][1] * a[2]); /* n . (centre - a), centre at 0 */
    }
    return 1;
}

/* Signed distance (mm) of the body centre inside the triangle of the feet other than `skip`, in X-Z. */
static float centre_margin_xz(const float feet[4][3], int skip)
{
    float d[3], n[3][2];
    if (!edges_xz(feet, skip, d, n)) {
        return 0.0f;
    }
    return fminf(d[0], fminf(d[1], d[2]));
}

/* Shortest body move (X, Z) mm towards the incentre of the feet other than `skip` that puts the centre
 * margin_mm inside their triangle; never longer than margin_mm (the incentre rule's longest move, so
 * the feet stay in reach) nor past the incentre. */
static void shift_to_margin_xz(const float feet[4][3], int skip, float margin_mm, float delta[2])
{
    float c[2], d[3], n[3][2];
    incentre_xz(feet, skip, c);
    const float dist = len_xz(c[0], c[1]);
    delta[0] = delta[1] = 0.0f;
    if (dist <= 1e-9f || !edges_xz(feet, skip, d, n)) {
        return;
    }
    const float u[2] = {c[0] / dist, c[1] / dist};
    float t = 0.0f;
    for (int i = 0; i < 3; i++) {
        const float rate = n[i][0] * u[0] + n[i][1] * u[1]; /* the margin to this edge gained per mm */
        if (d[i] < margin_mm) {
            t = fmaxf(t, rate > 0.0f ? (margin_mm - d[i]) / rate : dist);
        }
    }
    t = fminf(t, fminf(dist, margin_mm));
    delta[0] = u[0] * t;
    delta[1] = u[1] * t;
}

/* Horizontal distance (mm) from a leg's mount at which its foot, at height y_mm, is at full stretch
 * (kinematics.py max_reach_mm). */
static float max_reach_mm(const kin_leg_t *g, float y_mm)
{
    const float h = g->mount_mm[1] - y_mm;
    const float span = g->d2_mm + g->d3_mm;
    const float span2 = span * span - h * h;
    if (span2 < 0.0f) {
        return 0.0f;
    }
    const float r1 = g->d1_mm + sqrtf(span2);
    return sqrtf(g->d3x_mm * g->d3x_mm + r1 * r1);
}

/* delta cut to the fraction t in [0, 1] that keeps every foot and the landing of `leg` at
 * nominal_target REACH_MARGIN_MM inside full stretch (gait.py _reach_limited: the larger root of
 * |d|^2 t^2 - 2 (a.d) t + |a|^2 - R^2, or the closest approach). */
static void reach_limited(const walkscript_t *ws, int leg, const float nominal_target[3], float delta[2])
{
    const float dd = delta[0] * delta[0] + delta[1] * delta[1];
    if (dd < 1e-12f) {
        return;
    }
    const float land[3] = {nominal_target[0] - ws->plan_shift_xz_mm[0], nominal_target[1],
                           nominal_target[2] - ws->plan_shift_xz_mm[1]};
    float t = 1.0f;
    for (int k = 0; k < 5; k++) {
        const int i = k < 4 ? k : leg;
        const kin_leg_t *g = &robot_legs[i];
        const float *pt = k < 4 ? ws->plan_feet_mm[i] : land;
        const float r = max_reach_mm(g, pt[1]) - REACH_MARGIN_MM;
        const float ax = pt[0] - g->mount_mm[0], az = pt[2] - g->mount_mm[2];
        const float ad = ax * delta[0] + az * delta[1];
        const float disc = ad * ad - dd * (ax * ax + az * az - r * r);
        t = fminf(t, fmaxf(0.0f, (ad + sqrtf(fmaxf(disc, 0.0f))) / dd));
    }
    if (t < 1.0f) {
        delta[0] *= t;
        delta[1] *= t;
    }
}

/* A body shift by delta (X, Z) mm in the body frame, cut short where it would take a foot out of reach
 * (reach_limited), before `leg` steps to nominal_target: the feet move by its opposite. */
static ws_status_t add_shift(walkscript_t *ws, const float delta_in[2], int leg, const float nominal_target[3])
{
    float delta[2] = {delta_in[0], delta_in[1]};
    reach_limited(ws, leg, nominal_target, delta);
    float after[4][3];
    copy_feet(after, ws->plan_feet_mm);
    for (int i = 0; i < 4; i++) {
        after[i][0] -= delta[0];
        after[i][2] -= delta[1];
    }
    ws->plan_shift_xz_mm[0] += delta[0];
    ws->plan_shift_xz_mm[1] += delta[1];
    ws_action_t move;
    body_action(&move, after, 0.0f, WS_KIND_SHIFT);
    return append(ws, &move);
}

/* Queue a step of `leg` to nominal_target (mm, before any shift), after a body shift when
 * body_shift_mm > 0; to_margin asks for the margin rule whatever body_shift_to_margin says. */
static ws_status_t add_leg_step(walkscript_t *ws, int leg, const float nominal_target[3], float turn_rad, ws_kind_t kind,
                                int to_margin)
{
    const ws_params_t *p = &ws->params;
    if (p->body_shift_mm > 0.0f) {
        /* Classic creep fix: move the CoM towards the incentre of the next support triangle first. */
        if (to_margin || p->body_shift_to_margin) {
            if (centre_margin_xz(ws->plan_feet_mm, leg) < p->body_shift_mm) {
                float delta[2];
                shift_to_margin_xz(ws->plan_feet_mm, leg, p->body_shift_mm, delta);
                if (add_shift(ws, delta, leg, nominal_target) != WS_OK) {
                    return WS_ERR_FULL;
                }
            }
        } else {
            float c[2];
            incentre_xz(ws->plan_feet_mm, leg, c);
            const float dist = len_xz(c[0], c[1]);
            if (dist > 1e-9f) {
                const float k = fminf(1.0f, p->body_shift_mm / dist);
                const float delta[2] = {c[0] * k, c[1] * k};
                if (add_shift(ws, delta, leg, nominal_target) != WS_OK) {
                    return WS_ERR_FULL;
                }
            }
        }
    }
    const float sx = ws->plan_shift_xz_mm[0], sz = ws->plan_shift_xz_mm[1];
    ws_action_t a;
    a.who = (int8_t)leg;
    a.kind = (uint8_t)kind;
    a.turn_rad = turn_rad;
    a.target_mm[0] = nominal_target[0] - sx;
    a.target_mm[1] = nominal_target[1];
    a.target_mm[2] = nominal_target[2] - sz;
    a.centre_xz_mm[0] = -sx;
    a.centre_xz_mm[1] = -sz;
    if (append(ws, &a) != WS_OK) {
        return WS_ERR_FULL;
    }
    for (int j = 0; j < 3; j++) {
        ws->plan_nominal_mm[leg][j] = nominal_target[j];
    }
    return WS_OK;
}

/* A body move that ends with the feet at nominal_after and any body shift undone. */
static ws_status_t add_body(walkscript_t *ws, const float nominal_after[4][3], float turn_rad)
{
    ws->plan_shift_xz_mm[0] = ws->plan_shift_xz_mm[1] = 0.0f;
    copy_feet(ws->plan_nominal_mm, nominal_after);
    ws_action_t a;
    body_action(&a, nominal_after, turn_rad, WS_KIND_BODY);
    return append(ws, &a);
}

/* Step every foot that is not at `stance` there, one at a time, back legs first, but a foot held up
 * after a turn (turn_rest_hover_mm) first, so that no other leg lifts while it is up (gait.py
 * WalkScript._reposition). */
static ws_status_t reposition(walkscript_t *ws, const float stance[4][3])
{
    static const int back_first[4] = {RB, LB, RF, LF};
    int order[4], n = 0;
    for (int pass = 0; pass < 2; pass++) {
        for (int k = 0; k < 4; k++) {
            const int leg = back_first[k];
            if (held_up(ws, ws->plan_feet_mm[leg]) == (pass == 0)) {
                order[n++] = leg;
            }
        }
    }
    for (int k = 0; k < 4; k++) {
        const int leg = order[k];
        float dmax = 0.0f;
        for (int j = 0; j < 3; j++) {
            dmax = fmaxf(dmax, fabsf(ws->plan_nominal_mm[leg][j] - stance[leg][j]));
        }
        if (dmax > REPOSITION_TOL_MM && add_leg_step(ws, leg, stance[leg], 0.0f, WS_KIND_REPOSITION, 0) != WS_OK) {
            return WS_ERR_FULL;
        }
    }
    return WS_OK;
}

/* Number of gait cycles for |amount| / per_cycle_max, or 0 for more than WS_MAX_CYCLES. */
static int cycle_count(float ratio)
{
    const float cycles = ceilf(ratio - COUNT_EPS);
    if (!(cycles <= (float)WS_MAX_CYCLES)) {
        return 0;
    }
    /* At least one cycle: the slack must not round a tiny amount down to none (a division by 0). */
    return cycles < 1.0f ? 1 : (int)cycles;
}

static ws_status_t push_command(walkscript_t *ws, uint8_t turn, int cycles, float per_cycle)
{
    if (cycles == 0 || ws->pending_count >= WS_PENDING_CAPACITY) {
        return WS_ERR_FULL;
    }
    ws_command_t *c = &ws->pending[(ws->pending_head + ws->pending_count) % WS_PENDING_CAPACITY];
    c->turn = turn;
    c->started = 0;
    c->cycles_left = (uint16_t)cycles;
    c->per_cycle = per_cycle;
    ws->pending_count++;
    return WS_OK;
}

ws_status_t ws_add_walk_straight(walkscript_t *ws, float distance_dm)
{
    const float d_mm = distance_dm * 100.0f;
    if (!isfinite(d_mm)) {
        return WS_ERR_NONFINITE;
    }
    const float dist_mm = fabsf(d_mm);
    if (dist_mm < 1e-9f) {
        return WS_OK;
    }
    const int n = cycle_count(dist_mm / (2.0f * ws->params.leg_stretch_half_mm));
    const float unit = n > 0 ? dist_mm / (2.0f * (float)n) : 0.0f;
    return push_command(ws, 0, n, d_mm > 0.0f ? unit : -unit);
}

ws_status_t ws_add_turn(walkscript_t *ws, float angle_rad)
{
    if (!isfinite(angle_rad)) {
        return WS_ERR_NONFINITE;
    }
    if (fabsf(angle_rad) < 1e-12f) {
        return WS_OK;
    }
    angle_rad *= ws->params.turn_scale; /* gait.py WalkScript.add_turn */
    const int n = cycle_count(fabsf(angle_rad) / ws->params.max_turn_at_once_rad);
    const int expansions = (int)planner(ws)->expansions_per_cycle * n;
    return push_command(ws, 1, expansions <= WS_MAX_CYCLES ? expansions : 0, n > 0 ? angle_rad / (float)n : 0.0f);
}

/* One creep cycle of a walk (signed unit mm), after the creep start when it is the walk's first. */
static ws_status_t expand_walk(walkscript_t *ws, float signed_unit, int first)
{
    const ws_params_t *p = &ws->params;
    const float sign = signed_unit > 0.0f ? 1.0f : -1.0f;
    const float unit = fabsf(signed_unit);
    /* The trailing leg of a side steps first: back legs walking forward, front legs walking back. */
    int order[4] = {RB, RF, LB, LF};
    if (sign < 0.0f) {
        order[0] = RF, order[1] = RB, order[2] = LF, order[3] = LB;
    }
    if (!p->right_balanced) {
        const int a = order[0], b = order[1];
        order[0] = order[2], order[1] = order[3], order[2] = a, order[3] = b;
    }
    if (first) {
        ws->sweep_known = 0; /* the walk's square is no sweep stagger */
        /* Creep start (thesis fig. 15): the first side's feet one unit behind, the others at home. */
        float start[4][3];
        copy_feet(start, ws->home_mm);
        start[order[0]][2] -= sign * unit;
        start[order[1]][2] -= sign * unit;
        if (reposition(ws, start) != WS_OK) {
            return WS_ERR_FULL;
        }
    }
    for (int side = 0; side < 2; side++) {
        for (int k = 0; k < 2; k++) {
            const int leg = order[2 * side + k];
            float tgt[3] = {ws->plan_nominal_mm[leg][0], ws->plan_nominal_mm[leg][1], ws->plan_nominal_mm[leg][2]};
            tgt[2] += 2.0f * sign * unit;
            if (add_leg_step(ws, leg, tgt, 0.0f, WS_KIND_STEP, 0) != WS_OK) {
                return WS_ERR_FULL;
            }
        }
        float after[4][3];
        copy_feet(after, ws->plan_nominal_mm);
        for (int i = 0; i < 4; i++) {
            after[i][2] -= sign * unit;
        }
        if (add_body(ws, after, 0.0f) != WS_OK) {
            return WS_ERR_FULL;
        }
    }
    return WS_OK;
}

/* Round the body in the sense of the turn: the order for a left turn, reversed for a right one. */
static void wave_order(const ws_params_t *p, float phi, int order[4])
{
    for (int k = 0; k < 4; k++) {
        order[k] = phi > 0.0f ? p->turn_leg_order[k] : p->turn_leg_order[3 - k];
    }
}

/* A body move that turns the body by turn_rad, the planned feet turning by its opposite. */
static ws_status_t add_body_turn(walkscript_t *ws, float turn_rad)
{
    float after[4][3];
    for (int i = 0; i < 4; i++) {
        rotate_ground(ws->plan_nominal_mm[i], -turn_rad, after[i]);
    }
    return add_body(ws, after, turn_rad);
}

/* One rotation-wave cycle (gait.py WaveTurn), from the home square when it is the turn's first: each leg
 * steps, then the body turns by phi / 4; the first cycle steps out of the square into the stagger and
 * the last back. Their first and last lift shift the body, and a lift whose stagger leaves the centre
 * less than body_shift_mm inside shifts just far enough to put it there. */
static ws_status_t wave_turn_cycle(walkscript_t *ws, float phi, int first, int last)
{
    if (first && reposition(ws, ws->home_mm) != WS_OK) {
        return WS_ERR_FULL;
    }
    int order[4];
    wave_order(&ws->params, phi, order);
    for (int k = 0; k < 4; k++) {
        const int leg = order[k];
        const float stagger = (float)(2 * k - 3) * phi / 8.0f;
        const float start = first ? 0.0f : stagger;
        const float end = last ? 0.0f : stagger;
        const float step = end - start + phi;
        float tgt[3];
        rotate_ground(ws->plan_nominal_mm[leg], step, tgt);
        /* A lift from a square shifts by the gait's rule; the stagger's lifts only as far as it falls
         * short (a small phi staggers the feet too little). */
        const int edge = (first && k == 0) || (last && k == 3);
        if (add_leg_step(ws, leg, tgt, step, WS_KIND_STEP, !edge) != WS_OK) {
            return WS_ERR_FULL;
        }
        const ws_status_t st = last && k == 3 ? add_body(ws, ws->home_mm, phi / 4.0f) : add_body_turn(ws, phi / 4.0f);
        if (st != WS_OK) {
            return WS_ERR_FULL;
        }
    }
    return WS_OK;
}

/* A step of `leg` to `target` (body frame after the turn) on an arc of arc_rad over the floor while the
 * body turns by body_turn_rad on the other three feet (gait.py WalkScript._add_turning_step); with
 * hover_mm > 0 the foot stops that far above `target` and stays up. */
static ws_status_t add_turning_step(walkscript_t *ws, int leg, const float target[3], float arc_rad,
                                    float body_turn_rad, float hover_mm)
{
    ws_action_t a;
    a.who = (int8_t)leg;
    a.kind = (uint8_t)WS_KIND_TURNING_STEP;
    a.turn_rad = arc_rad;
    for (int j = 0; j < 3; j++) {
        a.target_mm[j] = target[j];
    }
    a.target_mm[1] += hover_mm;
    a.centre_xz_mm[0] = body_turn_rad; /* the arc is about the body centre (body_turn_of) */
    a.centre_xz_mm[1] = 0.0f;
    if (append(ws, &a) != WS_OK) {
        return WS_ERR_FULL;
    }
    float nominal[4][3];
    for (int i = 0; i < 4; i++) {
        rotate_ground(ws->plan_nominal_mm[i], -body_turn_rad, nominal[i]);
    }
    for (int j = 0; j < 3; j++) {
        nominal[leg][j] = target[j];
    }
    copy_feet(ws->plan_nominal_mm, nominal);
    ws->plan_shift_xz_mm[0] = ws->plan_shift_xz_mm[1] = 0.0f;
    return WS_OK;
}

/* Half a sweep cycle of a phi rad cycle (gait.py SweepTurn): a sweep up (A to B, o0
 * first) or down (B to A, o3 first), landing at B + max(c, 0) or A + min(c, 0), then the body turns
 * phi / 2. With no stagger known (after a walk) the feet first step into the rest stance. */
static ws_status_t sweep_turn_half(walkscript_t *ws, float phi, int first, int last)
{
    const ws_params_t *p = &ws->params;
    int order[4];
    wave_order(p, phi, order);
    const float sense = phi > 0.0f ? 1.0f : -1.0f;
    const float q = ws->sweep_q_rad;
    if (!ws->sweep_known) {
        float rest[4][3];
        rest_stance(ws, rest);
        if (reposition(ws, rest) != WS_OK) {
            return WS_ERR_FULL;
        }
        if (ws->plan_shift_xz_mm[0] != 0.0f || ws->plan_shift_xz_mm[1] != 0.0f) {
            float nominal[4][3];
            copy_feet(nominal, ws->plan_nominal_mm);
            if (add_body(ws, nominal, 0.0f) != WS_OK) { /* take the repositioning's shifts back */
                return WS_ERR_FULL;
            }
        }
        ws->sweep_known = 1, ws->sweep_a_left = 1, ws->sweep_c_left_rad = 0.0f;
    }
    const int up = ws->sweep_a_left == (phi > 0.0f); /* in A, in the turn's sense */
    const float c0 = sense * ws->sweep_c_left_rad;
    const float c = up ? fmaxf(c0, 0.0f) : fminf(c0, 0.0f);
    /* Each foot steps from its pattern turned by c0 to the other pattern turned by c: 4 q + c - c0 on. */
    const float arc = sense * ((up ? 4.0f : -4.0f) * q + c - c0);
    const int merge = p->turn_sweep_merge_ends;
    /* Merged ends (gait.py SweepTurn._add_sweeps): the first leg of a sweep after the first
     * stepped with the body turn before it, and the last steps with the body turn after it. */
    for (int i = merge && !first ? 1 : 0; i < (merge ? 3 : 4); i++) {
        const int k = up ? i : 3 - i;
        const int leg = order[k];
        float tgt[3];
        rotate_ground(ws->home_mm[leg], sense * ((SWEEP_A[k] + (up ? 4.0f : 0.0f)) * q + c), tgt);
        if (add_leg_step(ws, leg, tgt, arc, WS_KIND_STEP, 1) != WS_OK) {
            return WS_ERR_FULL;
        }
    }
    ws->sweep_a_left = (uint8_t)(!up == (phi > 0.0f));
    ws->sweep_c_left_rad = sense * (c - fabsf(phi) / 2.0f);
    if (!merge) {
        return add_body_turn(ws, phi / 2.0f);
    }
    const int k = up ? 3 : 0;
    const int leg = order[k];
    float tgt[3];
    float way = arc;
    float hover = 0.0f;
    if (last) {
        rotate_ground(ws->home_mm[leg], sense * ((SWEEP_A[k] + (up ? 4.0f : 0.0f)) * q + c) - phi / 2.0f, tgt);
        hover = p->turn_rest_hover_mm; /* the turn's last step: the robot rests on the other three */
    } else {
        /* The next sweep's first step of this leg, from the stagger the turn leaves. */
        const float c0n = sense * ws->sweep_c_left_rad;
        const float cn = up ? fminf(c0n, 0.0f) : fmaxf(c0n, 0.0f); /* the next sweep goes the other way */
        rotate_ground(ws->home_mm[leg], sense * ((SWEEP_A[k] + (up ? 0.0f : 4.0f)) * q + cn), tgt);
        way += sense * ((up ? -4.0f : 4.0f) * q + cn - c0n);
    }
    /* A whole turn ends in A of a left turn with o0 stepped last, and every turn from there steps o0
     * first, so a held-up foot comes down in the next turn's first step. */
    return add_turning_step(ws, leg, tgt, way, phi / 2.0f, hover);
}

/* One cycle of the thesis' turn (gait.py ThesisTurn), from the home square when it is the turn's first:
 * each leg of turn_leg_order steps phi on its arc, then the body turns phi back into the square. */
static ws_status_t thesis_turn_cycle(walkscript_t *ws, float phi, int first, int last)
{
    (void)last;
    const ws_params_t *p = &ws->params;
    if (first && reposition(ws, ws->home_mm) != WS_OK) {
        return WS_ERR_FULL;
    }
    for (int k = 0; k < 4; k++) {
        const int leg = p->turn_leg_order[k];
        float tgt[3];
        rotate_ground(ws->plan_nominal_mm[leg], phi, tgt);
        if (add_leg_step(ws, leg, tgt, phi, WS_KIND_STEP, 0) != WS_OK) {
            return WS_ERR_FULL;
        }
    }
    return add_body(ws, ws->home_mm, phi);
}

/* Expand pending commands, a cycle at a time, while the FIFO has room for the largest cycle. */
static void refill(walkscript_t *ws)
{
    while (ws->pending_count > 0 && ws->count + WS_CYCLE_MAX_ACTIONS <= WS_FIFO_CAPACITY) {
        ws_command_t *c = &ws->pending[ws->pending_head];
        const int first = !c->started;
        c->started = 1;
        if (c->turn) {
            (void)planner(ws)->expand(ws, c->per_cycle, first, c->cycles_left == 1);
        } else {
            (void)expand_walk(ws, c->per_cycle, first);
        }
        if (--c->cycles_left == 0) {
            ws->pending_head = (uint8_t)((ws->pending_head + 1u) % WS_PENDING_CAPACITY);
            ws->pending_count--;
        }
    }
}

static void start_next(walkscript_t *ws)
{
    ws->action = ws->fifo[ws->head];
    ws->head = (uint16_t)((ws->head + 1u) % WS_FIFO_CAPACITY);
    ws->count--;
    copy_feet(ws->start_feet_mm, ws->feet_mm);
    if (ws->action.who == WS_BODY) {
        body_translation(&ws->action, ws->start_feet_mm, ws->body_t_mm);
    }
    ws->time_s = 0.0f;
    ws->running = 1;
    ws->action_done = 0;
    ws->step_index++;
}

/* The foot's path within a leg step at progress s in [0, 1) (gait.py swing_profile): the fraction of its
 * way made, the fraction of the step's body turn done, and its height (mm) above the straight rise. */
typedef struct {
    float way;
    float turn;
    float lift_mm;
} swing_t;

static swing_t swing_profile(const ws_params_t *p, float s)
{
    const float h = p->swing_hold_fraction;
    if (h > 0.0f) {
        s = fminf(s / (1.0f - h), 1.0f); /* the step is done by 1 - h; the foot then stands at its target */
    }
    const float u = 2.0f * s - 1.0f;
    /* u * u for the thesis' parabola keeps its plans bit for bit; |u|^n = exp(n log |u|) otherwise
     * (the core's own exp and log, the same bits on host and board; a powf would add 2 KB of flash). */
    const float n = p->swing_lift_exponent;
    const float au = fabsf(u);
    const float rise = n == 2.0f ? u * u : (au > 0.0f ? fm_expf(n * fm_logf(au)) : 0.0f);
    swing_t out;
    out.lift_mm = (1.0f - rise) * p->leg_lift_mm;
    /* Progress along the way only once clear of the floor. */
    const float v = p->swing_vertical_fraction;
    out.way = fminf(fmaxf((s - v) / (1.0f - 2.0f * v), 0.0f), 1.0f);
    /* turn_body_while_clear: the body turns with the foot's way, not while it rises or lowers. */
    out.turn = p->turn_body_while_clear ? out.way : s;
    return out;
}

/* Feet at progress s in [0, 1) of the current action. */
static void pose(const walkscript_t *ws, float s, float feet[4][3])
{
    const ws_action_t *a = &ws->action;
    if (a->who == WS_BODY) {
        body_pose(a, ws->start_feet_mm, ws->body_t_mm, s, feet);
        return;
    }
    const swing_t sw = swing_profile(&ws->params, s);
    s = sw.way;
    copy_feet(feet, ws->start_feet_mm);
    const float *p0 = ws->start_feet_mm[a->who];
    const float bt = body_turn_of(a);
    float p1_floor[3];
    const float *p1 = a->target_mm;
    if (bt != 0.0f) {
        /* A turning step's way is planned over the floor (the starting body frame); the body turns meanwhile. */
        rotate_ground(a->target_mm, bt, p1_floor);
        p1 = p1_floor;
    }
    float foot[3];
    if (a->turn_rad != 0.0f) {
        /* On the circle about the turn centre (a straight line would pass close to the leg's root). */
        const float cx = bt != 0.0f ? 0.0f : a->centre_xz_mm[0], cz = a->centre_xz_mm[1];
        const float rel0[3] = {p0[0] - cx, p0[1], p0[2] - cz};
        rotate_ground(rel0, a->turn_rad * s, foot);
        const float r0 = len_xz(rel0[0], rel0[2]);
        const float r1 = len_xz(p1[0] - cx, p1[2] - cz);
        const float k = r0 > 1e-9f ? (r0 + (r1 - r0) * s) / r0 : 1.0f;
        foot[0] = foot[0] * k + cx;
        foot[2] = foot[2] * k + cz;
    } else {
        for (int j = 0; j < 3; j++) {
            foot[j] = p0[j] + (p1[j] - p0[j]) * s;
        }
    }
    foot[1] = p0[1] + (p1[1] - p0[1]) * s + sw.lift_mm;
    if (bt != 0.0f) {
        for (int i = 0; i < 4; i++) {
            rotate_ground(ws->start_feet_mm[i], -bt * sw.turn, feet[i]);
        }
        const float f0[3] = {foot[0], foot[1], foot[2]};
        rotate_ground(f0, -bt * sw.turn, foot);
    }
    for (int j = 0; j < 3; j++) {
        feet[a->who][j] = foot[j];
    }
}

/* An action that completes stays current for that tick (so ws_moving names it); the next one starts
 * on the following update. */
void ws_update(walkscript_t *ws, float dt_s)
{
    refill(ws);
    if (!ws->running || ws->action_done) {
        if (ws->count == 0) {
            ws->running = 0;
            return;
        }
        start_next(ws);
    }
    ws->time_s += dt_s;
    const float s = fminf(ws->time_s * ws->params.speed_steps_per_s, 1.0f);
    if (s >= 1.0f - PROGRESS_EPS) {
        float end[4][3];
        end_feet(&ws->action, ws->start_feet_mm, end);
        copy_feet(ws->feet_mm, end);
        ws->action_done = 1;
    } else {
        float feet[4][3];
        pose(ws, s, feet);
        copy_feet(ws->feet_mm, feet);
    }
}

int ws_moving(const walkscript_t *ws)
{
    return ws->running ? ws->action.who : WS_IDLE;
}

void ws_planned_stance(const walkscript_t *ws, uint8_t stance[4])
{
    const int moving = ws_moving(ws);
    for (int leg = 0; leg < 4; leg++) {
        stance[leg] = leg != moving && !held_up(ws, ws->feet_mm[leg]);
    }
}

int ws_idle(const walkscript_t *ws)
{
    return ws->count == 0 && ws->pending_count == 0 && (!ws->running || ws->action_done);
}

int ws_queued(const walkscript_t *ws)
{
    return ws->count;
}

int ws_pending(const walkscript_t *ws)
{
    return ws->pending_count;
}
