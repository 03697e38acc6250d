/* The MuJoCo adapter's inner loop (quadsim.sim.mujoco_engine): the SG-90 law at every physics step, the
 * step itself, the per-step contact probe and the tick-end named quantities, in C because Python per
 * physics step costs more than the physics. Built by quadsim.sim.mujoco_engine with the system C compiler
 * against the mujoco wheel's headers; the struct below is also declared there for cffi (keep in step).
 *
 * The law is quadsim.model.servo.servo_torque_nm (and its inline form in quadsim.sim.pybullet_engine.Sim.step):
 *   e = target - q - td * w;  d = clip((|e| - db/2) / band, 0, 1);  tau = tau_max * (sign(e) d - w / w0)
 * applied as qfrc_applied on the twelve joint dofs. Units: rad, rad/s, N m, m, N.
 */
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

#define QS_NJ 12
#define QS_NFOOT 4
#define QS_MAXOTHER 64
#define QS_MAXPAIR 256

typedef struct {
    /* set once by Python */
    int qadr[QS_NJ], dadr[QS_NJ];
    int foot_body[QS_NFOOT];
    int base_body;
    int ngeom;
    const int *geom_foot;   /* (ngeom,) foot slot of a geom, -1 none */
    const int *geom_other;  /* (ngeom,) other-link slot of a geom, -1 none (floor, feet) */
    const int *geom_floor;  /* (ngeom,) 1 for the floor's geoms */
    int nbody, npair;
    const int *pair_slot;   /* (nbody * nbody,) slot of a body pair that may touch, -1 none (parent and child) */
    double td, hdb, ib, iw;
    int probe;              /* 1: note the touches of every physics step ("interval" sampling) */
    /* set per tick */
    int law_on;
    double target[QS_NJ], tau_max[QS_NJ];
    /* outputs: the interval probe */
    int seen_foot[QS_NFOOT];
    double seen_point[QS_NFOOT * 3];
    int seen_other[QS_MAXOTHER];
    double seen_self[QS_MAXPAIR];  /* deepest link-link penetration (m) of each pair over the steps, -1 none */
    double last_tau[QS_NJ];
    /* outputs: the tick-end quantities (qs_read) */
    double q[QS_NJ], qd[QS_NJ];
    double base_pos[3], base_quat[4], base_lin[3], base_ang[3];
    double com[3], foot_pos[QS_NFOOT * 3], foot_vel[QS_NFOOT * 3], foot_quat[QS_NFOOT * 4];
    int contact[QS_NFOOT];
    double point[QS_NFOOT * 3], first[QS_NFOOT * 3], normal_force[QS_NFOOT], friction[QS_NFOOT * 3];
    double gap[QS_NFOOT];
    int other[QS_MAXOTHER];
    double self_now[QS_MAXPAIR];   /* the same at the last step */
} qs_tick_t;

/* The law for one joint; exported for the test against quadsim.model.servo.servo_torque_nm. */
double qs_servo_torque(const qs_tick_t *s, double target, double q, double w, double tau_max) {
    double e = target - q - s->td * w;
    double d = (fabs(e) - s->hdb) * s->ib;
    d = d <= 0.0 ? 0.0 : (d >= 1.0 ? 1.0 : d);
    return tau_max * ((e >= 0.0 ? d : -d) - w * s->iw);
}

/* A contact touches when it penetrates or carries force (the rule of quadsim.sim.pybullet_engine._touches). */
static int touches(const mjModel *m, const mjData *d, const mjContact *c, double *fn) {
    double f[6] = {0};
    if (c->efc_address >= 0)
        mj_contactForce(m, d, (int)(c - d->contact), f);
    *fn = f[0];
    return c->dist <= 0.0 || f[0] > 0.0;
}

/* Note a link-link contact in ``depth`` (by pair slot): its penetration (m), the deepest of a pair's points. */
static void note_self(const mjModel *m, const qs_tick_t *s, const mjContact *c, double *depth) {
    int b1 = m->geom_bodyid[c->geom[0]], b2 = m->geom_bodyid[c->geom[1]];
    int k = s->pair_slot[b1 * s->nbody + b2];
    if (k < 0) return;
    double dep = c->dist < 0.0 ? -c->dist : 0.0;
    if (dep > depth[k]) depth[k] = dep;
}

/* The robot geom of a floor contact (its index), or -1 when the contact is not with the floor. */
static int floor_partner(const qs_tick_t *s, const mjContact *c) {
    if (s->geom_floor[c->geom[0]]) return c->geom[1];
    if (s->geom_floor[c->geom[1]]) return c->geom[0];
    return -1;
}

static void probe(const mjModel *m, const mjData *d, qs_tick_t *s) {
    double fn[QS_NFOOT] = {0}, ws[QS_NFOOT * 3] = {0}, first[QS_NFOOT * 3];
    int hit[QS_NFOOT] = {0};
    for (int i = 0; i < d->ncon; i++) {
        const mjContact *c = d->contact + i;
        int g = floor_partner(s, c);
        double n;
        if (g < 0) {
            if (touches(m, d, c, &n)) note_self(m, s, c, s->seen_self);
            continue;
        }
        if (!touches(m, d, c, &n)) continue;
        int k = s->geom_foot[g];
        if (k < 0) {
            int o = s->geom_other[g];
            if (o >= 0) s->seen_other[o] = 1;
            continue;
        }
        if (!hit[k]) memcpy(first + 3 * k, c->pos, 3 * sizeof(double));
        hit[k] = 1;
        fn[k] += n;
        for (int a = 0; a < 3; a++) ws[3 * k + a] += n * c->pos[a];
    }
    for (int k = 0; k < QS_NFOOT; k++) {
        if (!hit[k]) continue;
        s->seen_foot[k] = 1;
        for (int a = 0; a < 3; a++)
            s->seen_point[3 * k + a] = fn[k] > 0.0 ? ws[3 * k + a] / fn[k] : first[3 * k + a];
    }
}

void qs_advance(const mjModel *m, mjData *d, qs_tick_t *s, int n);
void qs_step(const mjModel *m, mjData *d, qs_tick_t *s, int n);
void qs_read(const mjModel *m, mjData *d, qs_tick_t *s);

/* Advance n physics steps, the law recomputed before each (and the probe after each, if on). */
void qs_advance(const mjModel *m, mjData *d, qs_tick_t *s, int n) {
    if (s->probe) {
        memset(s->seen_foot, 0, sizeof s->seen_foot);
        memset(s->seen_other, 0, sizeof s->seen_other);
        for (int k = 0; k < s->npair; k++) s->seen_self[k] = -1.0;
    }
    for (int it = 0; it < n; it++) {
        if (s->law_on) {
            for (int j = 0; j < QS_NJ; j++) {
                double tau = qs_servo_torque(s, s->target[j], d->qpos[s->qadr[j]], d->qvel[s->dadr[j]], s->tau_max[j]);
                d->qfrc_applied[s->dadr[j]] = tau;
                s->last_tau[j] = tau;
            }
        }
        mj_step(m, d);
        if (s->probe) probe(m, d, s);
    }
}

/* qs_advance, then the tick-end quantities (qs_read). */
void qs_step(const mjModel *m, mjData *d, qs_tick_t *s, int n) {
    qs_advance(m, d, s, n);
    qs_read(m, d, s);
}

/* The named quantities at the current state: positions and velocities of the state mj_step left
 * (kinematics recomputed), contacts and their forces as found and solved in the last step. */
void qs_read(const mjModel *m, mjData *d, qs_tick_t *s) {
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_comVel(m, d);
    for (int j = 0; j < QS_NJ; j++) {
        s->q[j] = d->qpos[s->qadr[j]];
        s->qd[j] = d->qvel[s->dadr[j]];
    }
    int b = s->base_body;
    double v6[6];
    memcpy(s->base_pos, d->xpos + 3 * b, 3 * sizeof(double));
    /* MuJoCo's quaternion is w x y z; the adapters speak x y z w. */
    s->base_quat[0] = d->xquat[4 * b + 1];
    s->base_quat[1] = d->xquat[4 * b + 2];
    s->base_quat[2] = d->xquat[4 * b + 3];
    s->base_quat[3] = d->xquat[4 * b + 0];
    /* The base's CoM velocity, world frame (what pybullet's getBaseVelocity gives). */
    mj_objectVelocity(m, d, mjOBJ_XBODY, b, v6, 0);
    memcpy(s->base_ang, v6, 3 * sizeof(double));
    {
        double r[3], wxr[3];
        for (int a = 0; a < 3; a++) r[a] = d->xipos[3 * b + a] - d->xpos[3 * b + a];
        mju_cross(wxr, v6, r);
        for (int a = 0; a < 3; a++) s->base_lin[a] = v6[3 + a] + wxr[a];
    }
    memcpy(s->com, d->subtree_com + 3 * b, 3 * sizeof(double));
    for (int k = 0; k < QS_NFOOT; k++) {
        int fb = s->foot_body[k];
        memcpy(s->foot_pos + 3 * k, d->xpos + 3 * fb, 3 * sizeof(double));
        s->foot_quat[4 * k + 0] = d->xquat[4 * fb + 1];
        s->foot_quat[4 * k + 1] = d->xquat[4 * fb + 2];
        s->foot_quat[4 * k + 2] = d->xquat[4 * fb + 3];
        s->foot_quat[4 * k + 3] = d->xquat[4 * fb + 0];
        mj_objectVelocity(m, d, mjOBJ_XBODY, fb, v6, 0);
        memcpy(s->foot_vel + 3 * k, v6 + 3, 3 * sizeof(double));
    }
    /* Contacts of the last step. */
    memset(s->contact, 0, sizeof s->contact);
    memset(s->other, 0, sizeof s->other);
    memset(s->normal_force, 0, sizeof s->normal_force);
    memset(s->point, 0, sizeof s->point);
    memset(s->friction, 0, sizeof s->friction);
    for (int k = 0; k < s->npair; k++) s->self_now[k] = -1.0;
    for (int k = 0; k < QS_NFOOT; k++) s->gap[k] = -1.0; /* -1: no reported point (Python fills the default) */
    for (int i = 0; i < d->ncon; i++) {
        const mjContact *c = d->contact + i;
        int g = floor_partner(s, c);
        if (g < 0) {
            double fn;
            if (touches(m, d, c, &fn)) note_self(m, s, c, s->self_now);
            continue;
        }
        int k = s->geom_foot[g];
        if (k >= 0 && (s->gap[k] < -0.5 || c->dist < s->gap[k])) s->gap[k] = c->dist;
        double fn;
        if (!touches(m, d, c, &fn)) continue;
        if (k < 0) {
            int o = s->geom_other[g];
            if (o >= 0) s->other[o] = 1;
            continue;
        }
        if (!s->contact[k]) memcpy(s->first + 3 * k, c->pos, 3 * sizeof(double));
        s->contact[k] = 1;
        s->normal_force[k] += fn;
        for (int a = 0; a < 3; a++) s->point[3 * k + a] += fn * c->pos[a];
        if (c->efc_address >= 0) {
            double f[6];
            mj_contactForce(m, d, i, f);
            /* The contact frame's force acts on geom[1] (its normal points from geom[0] to geom[1]). */
            double sign = (c->geom[1] == g) ? 1.0 : -1.0;
            for (int a = 0; a < 3; a++)
                s->friction[3 * k + a] += sign * (f[1] * c->frame[3 + a] + f[2] * c->frame[6 + a]);
        }
    }
    for (int k = 0; k < QS_NFOOT; k++) {
        if (!s->contact[k]) continue;
        for (int a = 0; a < 3; a++)
            s->point[3 * k + a] = s->normal_force[k] > 0.0 ? s->point[3 * k + a] / s->normal_force[k] : s->first[3 * k + a];
    }
}
