/*
 * The HTAUV pitch MPC core: filter, phase rule, target, QP, fallback chain, projection.
 *
 * Every number comes from the exported tables (htauv_mpc_data.c) and every QP from OSQP's
 * generated workspaces; this file holds the discrete logic once. It mirrors
 * controller.mpc.controller.MpcController.step step by step (the Python controller runs this
 * file through its "c" backend).
 */
#if !defined(HTAUV_MPC_NO_CLOCK) && !defined(_POSIX_C_SOURCE)
#define _POSIX_C_SOURCE 199309L
#endif

#include <math.h>
#include <string.h>

#include "htauv_mpc_internal.h"
#include "osqp.h"

#ifndef HTAUV_MPC_NO_CLOCK
#include <time.h>
static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
#else
static double now(void) { return 0.0; }
#endif

#define MAGIC 0x4d504331
#define NAUG (HTAUV_MPC_NX + HTAUV_MPC_ND)

/* Which instance's solver state each phase's static workspace holds (NULL: the exported one). */
static htauv_mpc *owner[HTAUV_MPC_NPHASES];
static int pristine_saved[HTAUV_MPC_NPHASES];
static double pristine[HTAUV_MPC_NPHASES][HTAUV_MPC_SOLVER_STATE_DOUBLES];

static void copy_regions(const htauv_mpc_phase_data *ph, double *state, int save) {
    unsigned char *p = (unsigned char *)state;
    int r;
    for (r = 0; r < ph->n_regions; r++) {
        const htauv_mpc_region *g = &ph->regions[r];
        if (save) memcpy(p, g->data, g->size);
        else memcpy(g->data, p, g->size);
        p += (g->size + 7u) / 8u * 8u;
    }
}

/* The static workspace of phase i holds c's solver state. */
static void acquire(htauv_mpc *c, int i) {
    const htauv_mpc_phase_data *ph = &htauv_mpc_phases[i];
    if (owner[i] == c) return;
    if (owner[i] != NULL) copy_regions(ph, owner[i]->solver_state[i], 1);
    copy_regions(ph, c->solver_state[i], 0);
    owner[i] = c;
}

static double clip(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }
static double max2(double a, double b) { return a >= b ? a : b; }
static double min2(double a, double b) { return a <= b ? a : b; }

/* out = M v for an (rows x cols) row-major M, summed over the columns in index order: the order of
   controller.mpc.ordered.matvec, so both compute the same bits. */
static void matvec(const double *M, const double *v, int rows, int cols, double *out) {
    int i, j;
    for (i = 0; i < rows; i++) {
        double s = cols > 0 ? M[i * cols] * v[0] : 0.0;
        for (j = 1; j < cols; j++) s += M[i * cols + j] * v[j];
        out[i] = s;
    }
}

unsigned long htauv_mpc_size(void) { return (unsigned long)sizeof(htauv_mpc); }

const char *htauv_mpc_message(int code) {
    switch (code) {
    case HTAUV_MPC_OK: return "ok";
    case HTAUV_MPC_ERR_ARGUMENT: return "a NULL argument or a workspace htauv_mpc_init has not set up";
    case HTAUV_MPC_ERR_MODE: return "unknown mode: expected one of HTAUV_MPC_MODE_DIVE, _CLIMB, _LEVEL, _HOVER, _GLIDE";
    case HTAUV_MPC_ERR_SETPOINT: return "set points no exported phase holds (they need a new trim: export with them)";
    case HTAUV_MPC_ERR_PHASE: return "phase index outside [0, HTAUV_MPC_NPHASES)";
    case HTAUV_MPC_ERR_SEQUENCE: return "htauv_mpc_control needs htauv_mpc_estimate first";
    case HTAUV_MPC_ERR_SOLVER: return "the solver's workspace could not be set up (its KKT matrix is not quasi-definite)";
    default: return "unknown return code";
    }
}

int htauv_mpc_init(htauv_mpc *c) {
    int i;
    if (c == NULL) return HTAUV_MPC_ERR_ARGUMENT;
    for (i = 0; i < HTAUV_MPC_NPHASES; i++) {
        if (owner[i] == c) owner[i] = NULL;
        if (!pristine_saved[i]) {  /* before any solve: the workspace as exported */
            const htauv_mpc_phase_data *ph = &htauv_mpc_phases[i];
            /* The generated workspace prints its numbers with 20 decimals (small ones lose digits):
               the exact matrices again, scaled and factorised by OSQP's own update, give the
               workspace of the Python solver's setup to the bit. */
            if (osqp_update_data_mat((OSQPSolver *)ph->solver, ph->P_x, OSQP_NULL, ph->nnz_P, ph->A_x, OSQP_NULL,
                                     ph->nnz_A) != 0)
                return HTAUV_MPC_ERR_SOLVER;
            copy_regions(ph, pristine[i], 1);
            pristine_saved[i] = 1;
        }
        memcpy(c->solver_state[i], pristine[i], sizeof(pristine[i]));
    }
    c->magic = MAGIC;
    htauv_mpc_reset(c, NULL);
    return HTAUV_MPC_OK;
}

void htauv_mpc_release(htauv_mpc *c) {
    int i;
    if (c == NULL) return;
    for (i = 0; i < HTAUV_MPC_NPHASES; i++)
        if (owner[i] == c) owner[i] = NULL;  /* its state goes with it; the next user loads its own */
    c->magic = 0;
}

void htauv_mpc_reset(htauv_mpc *c, const double *x0) {
    const htauv_mpc_phase_data *ph;
    if (c == NULL || c->magic != MAGIC) return;
    c->started = 0;
    c->estimated = 0;
    c->phase = htauv_mpc_initial_phase;
    ph = &htauv_mpc_phases[c->phase];
    c->has_x0 = x0 != NULL;
    memcpy(c->x0, x0 != NULL ? x0 : htauv_mpc_x0, sizeof(c->x0));
    memcpy(c->u_prev, ph->u_trim, sizeof(c->u_prev));
    c->has_plan = 0;
    c->plan_age = 0;
    c->failures = 0;
    c->dropouts_total = 0;
    c->distance = 0.0;
    memset(&c->nav, 0, sizeof(c->nav));
}

int htauv_mpc_phase(const htauv_mpc *c) { return c != NULL ? c->phase : HTAUV_MPC_ERR_ARGUMENT; }
long htauv_mpc_failures(const htauv_mpc *c) { return c != NULL ? c->failures : 0; }

/* The filter's time update with the input u (nu) from x_hat, d_hat. */
static void predict(htauv_mpc *c, const double *u) {
    const htauv_mpc_phase_data *ph = &htauv_mpc_phases[c->phase];
    double dx[HTAUV_MPC_NX], du[HTAUV_MPC_NU], Ax[HTAUV_MPC_NX], Bu[HTAUV_MPC_NX], Bdd[HTAUV_MPC_NX];
    int i;
    for (i = 0; i < HTAUV_MPC_NX; i++) dx[i] = c->x_hat[i] - ph->x_trim[i];
    for (i = 0; i < HTAUV_MPC_NU; i++) du[i] = u[i] - ph->u_trim[i];
    matvec(ph->A, dx, HTAUV_MPC_NX, HTAUV_MPC_NX, Ax);
    matvec(ph->B, du, HTAUV_MPC_NX, HTAUV_MPC_NU, Bu);
    matvec(ph->Bd, c->d_hat, HTAUV_MPC_NX, HTAUV_MPC_ND, Bdd);
    for (i = 0; i < HTAUV_MPC_NX; i++) c->x_pred[i] = ph->x_trim[i] + Ax[i] + Bu[i] + ph->c[i] + Bdd[i];
    memcpy(c->d_pred, c->d_hat, sizeof(c->d_pred));
}

/* z_dot, V, zeta at the prediction states x. */
static void navigation(htauv_mpc *c, const double *x, double *out) {
    double full[HTAUV_MPC_MODEL_NX];
    int i;
    memset(full, 0, sizeof(full));
    for (i = 0; i < HTAUV_MPC_NX; i++) full[htauv_mpc_state_of_model[i]] = x[i];
    htauv_mpc_navigation(full, out, c->nav_work);
}

int htauv_mpc_estimate(htauv_mpc *c, double t, const double *y, const int *y_valid, htauv_mpc_nav *nav) {
    const htauv_mpc_phase_data *ph;
    double innovation[HTAUV_MPC_NY], Cx[HTAUV_MPC_NY], gain[NAUG], out[3], travelled;
    int avail[HTAUV_MPC_NY], idx[HTAUV_MPC_NY];
    int i, j, k, mask = 0, na = 0;
    if (c == NULL || y == NULL || c->magic != MAGIC) return HTAUV_MPC_ERR_ARGUMENT;
    ph = &htauv_mpc_phases[c->phase];
    c->dropouts = 0;
    for (i = 0; i < HTAUV_MPC_NY; i++) {
        avail[i] = (y_valid == NULL || y_valid[i]) && isfinite(y[i]);
        c->y[i] = avail[i] ? y[i] : NAN;
        if (avail[i]) { mask |= 1 << i; idx[na++] = i; }
        else c->dropouts++;
    }
    c->dropouts_total += c->dropouts;
    if (!c->started) {  /* from the start state, the measured states as measured */
        memcpy(c->x_pred, c->x0, sizeof(c->x_pred));
        for (i = 0; i < HTAUV_MPC_NY; i++)
            if (htauv_mpc_measured_state[i] >= 0 && avail[i]) c->x_pred[htauv_mpc_measured_state[i]] = y[i];
        memset(c->d_pred, 0, sizeof(c->d_pred));
        memcpy(c->x_hat, c->x_pred, sizeof(c->x_hat));
        memset(c->d_hat, 0, sizeof(c->d_hat));
        c->started = 1;
    }
    /* measurement update with the gain on the available subset */
    matvec(ph->C, c->x_pred, HTAUV_MPC_NY, HTAUV_MPC_NX, Cx);
    for (k = 0; k < na; k++) innovation[k] = y[idx[k]] - Cx[idx[k]] - ph->y_offset[idx[k]];
    matvec(ph->gains + ph->gain_offset[mask], innovation, NAUG, na, gain);
    for (i = 0; i < HTAUV_MPC_NX; i++) c->x_hat[i] = c->x_pred[i] + gain[i];
    for (j = 0; j < ph->n_held; j++) c->x_hat[ph->held[j]] = ph->x_trim[ph->held[j]];
    for (i = 0; i < HTAUV_MPC_ND; i++) c->d_hat[i] = c->d_pred[i] + gain[HTAUV_MPC_NX + i];
    /* the view of the phase logic: now, or (computational delay) where the command takes effect */
    memcpy(c->x_plan, c->x_hat, sizeof(c->x_plan));
    navigation(c, c->x_hat, out);
    travelled = out[1] * cos(out[2]) * HTAUV_MPC_SAMPLE_TIME;
    c->nav.t = t;
    c->nav.depth = c->x_hat[HTAUV_MPC_Z_INDEX];
    c->nav.depth_rate = out[0];
    c->nav.distance = c->distance;
    if (HTAUV_MPC_COMMAND_DELAY) {
        predict(c, c->u_prev);  /* the command acting over [t, t + Ts) */
        memcpy(c->x_plan, c->x_pred, sizeof(c->x_plan));
        navigation(c, c->x_plan, out);
        c->nav.t = t + HTAUV_MPC_SAMPLE_TIME;
        c->nav.depth = c->x_plan[HTAUV_MPC_Z_INDEX];
        c->nav.depth_rate = out[0];
        c->nav.distance = c->distance + travelled;
    }
    c->distance += travelled;
    c->estimated = 1;
    if (nav != NULL) *nav = c->nav;
    return HTAUV_MPC_OK;
}

static int same(double value, double baked) {
    return fabs(value - baked) <= HTAUV_MPC_SETPOINT_TOLERANCE * (1.0 + fabs(baked));
}

/* Whether phase i is one the mode and set points name. */
static int matches(int i, int phase, const double *sp) {
    const htauv_mpc_phase_data *ph = &htauv_mpc_phases[i];
    if (ph->phase != phase) return 0;
    if (phase == HTAUV_MPC_MODE_DIVE || phase == HTAUV_MPC_MODE_CLIMB)
        return same(sp[HTAUV_MPC_SP_GLIDE_ANGLE], ph->glide_angle);
    if (phase == HTAUV_MPC_MODE_LEVEL)
        return same(sp[HTAUV_MPC_SP_DEPTH], ph->depth) && same(sp[HTAUV_MPC_SP_SPEED], ph->speed)
               && same(sp[HTAUV_MPC_SP_PITCH], ph->pitch);
    return same(sp[HTAUV_MPC_SP_DEPTH], ph->depth);
}

/* The phase of a mode: the current one if it matches, else the first baked one that does. */
static int find(int current, int phase, const double *sp) {
    int i;
    if (matches(current, phase, sp)) return current;
    for (i = 0; i < HTAUV_MPC_NPHASES; i++)
        if (matches(i, phase, sp)) return i;
    return HTAUV_MPC_ERR_SETPOINT;
}

int htauv_mpc_select(const htauv_mpc *c, int mode, const double *setpoints, const htauv_mpc_nav *nav) {
    int current, dive, climb, phase;
    double ahead;
    if (c == NULL || setpoints == NULL || nav == NULL || c->magic != MAGIC) return HTAUV_MPC_ERR_ARGUMENT;
    current = c->phase;
    if (mode == HTAUV_MPC_MODE_DIVE || mode == HTAUV_MPC_MODE_CLIMB || mode == HTAUV_MPC_MODE_LEVEL
        || mode == HTAUV_MPC_MODE_HOVER)
        return find(current, mode, setpoints);
    if (mode != HTAUV_MPC_MODE_GLIDE) return HTAUV_MPC_ERR_MODE;
    dive = find(current, HTAUV_MPC_MODE_DIVE, setpoints);
    climb = find(current, HTAUV_MPC_MODE_CLIMB, setpoints);
    if (dive < 0 || climb < 0) return HTAUV_MPC_ERR_SETPOINT;
    if (current != dive && current != climb)  /* a glide begins climbing below its deep depth */
        return nav->depth < setpoints[HTAUV_MPC_SP_DEEP_DEPTH] ? dive : climb;
    /* the turn rule (controller.modes.phases.turn) */
    phase = htauv_mpc_phases[current].phase;
    ahead = nav->depth + nav->depth_rate * HTAUV_MPC_TURN_LEAD_TIME;
    if (phase == HTAUV_MPC_MODE_DIVE && ahead >= setpoints[HTAUV_MPC_SP_DEEP_DEPTH]) return climb;
    if (phase == HTAUV_MPC_MODE_CLIMB && ahead <= setpoints[HTAUV_MPC_SP_SHALLOW_DEPTH]) return dive;
    return current;
}

/* At a phase change: warm-start the new QP from the last plan shifted by one step. */
static void switch_phase(htauv_mpc *c, int next) {
    const htauv_mpc_phase_data *old = &htauv_mpc_phases[c->phase], *ph = &htauv_mpc_phases[next];
    double v[HTAUV_MPC_NV_MAX], full[HTAUV_MPC_NU];
    int b, j, k, stage;
    if (c->has_plan) {
        memset(v, 0, sizeof(v));
        for (b = 0; b < ph->nb; b++) {
            stage = ph->block_start[b] + 1;  /* the shifted plan's row */
            if (stage > HTAUV_MPC_HORIZON - 1) stage = HTAUV_MPC_HORIZON - 1;
            memcpy(full, old->held_u, sizeof(full));
            for (k = 0; k < old->nu_free; k++) full[old->free[k]] = c->plan[stage * HTAUV_MPC_NU + k];
            for (j = 0; j < ph->nu_free; j++) {
                double value = clip(full[ph->free[j]], ph->free_low[j], ph->free_high[j]);
                v[b * ph->nu_free + j] = (value - ph->qp_u_trim[j]) / ph->input_scale[j];
            }
        }
        acquire(c, next);
        osqp_warm_start((OSQPSolver *)ph->solver, v, OSQP_NULL);
    }
    c->has_plan = 0;
    c->phase = next;
}

static int qp_status(int status_val) {
    int k;
    for (k = 0; k < HTAUV_MPC_N_OSQP_STATUSES; k++)
        if (htauv_mpc_qp_status_of_osqp[k][0] == status_val) return htauv_mpc_qp_status_of_osqp[k][1];
    return HTAUV_MPC_QP_FAILED;
}

static double largest(const double *v, int n) {
    double m;
    int i;
    if (n == 0) return 0.0;
    m = v[0];
    for (i = 1; i < n; i++) if (v[i] > m) m = v[i];
    return max2(m, 0.0);
}

int htauv_mpc_control(htauv_mpc *c, int phase_index, double *u, htauv_mpc_status *status) {
    const htauv_mpc_phase_data *ph;
    const htauv_mpc_actuator *a;
    OSQPSolver *solver;
    double x_use[HTAUV_MPC_NX], u_prev[HTAUV_MPC_NU], rhs[HTAUV_MPC_NX + HTAUV_MPC_NU], sol[HTAUV_MPC_NX + HTAUV_MPC_NU];
    double ps[NAUG + 3 * HTAUV_MPC_NU + 1 + HTAUV_MPC_NX], plan0[HTAUV_MPC_NU], v[HTAUV_MPC_NV_MAX];
    double xi[HTAUV_MPC_NX + HTAUV_MPC_NU], Kxi[HTAUV_MPC_NU], raw[HTAUV_MPC_NU], out[HTAUV_MPC_NU], Bdd[HTAUV_MPC_NX];
    double *xs, *us, start, lo, hi;
    int i, j, k, n, nc, qstat, iterations, fallback, finite;
    if (c == NULL || u == NULL || c->magic != MAGIC) return HTAUV_MPC_ERR_ARGUMENT;
    if (!c->estimated) return HTAUV_MPC_ERR_SEQUENCE;
    if (phase_index < 0 || phase_index >= HTAUV_MPC_NPHASES) return HTAUV_MPC_ERR_PHASE;
    c->estimated = 0;
    if (phase_index != c->phase) switch_phase(c, phase_index);
    ph = &htauv_mpc_phases[c->phase];
    n = ph->n_cost;
    /* the travel reachable in one sample counts from inside the end stops */
    memcpy(x_use, c->x_plan, sizeof(x_use));
    for (j = 0; j < HTAUV_MPC_NU; j++) {
        a = &htauv_mpc_actuators[j];
        if (a->rate_driven) x_use[a->state] = clip(x_use[a->state], a->travel_low, a->travel_high);
    }
    for (j = 0; j < HTAUV_MPC_NU; j++) u_prev[j] = min2(max2(c->u_prev[j], ph->box_low[j]), ph->box_high[j]);
    /* the steady-state target against the disturbance estimate */
    matvec(ph->target_Bd, c->d_hat, n, HTAUV_MPC_ND, Bdd);
    for (i = 0; i < n; i++) rhs[i] = -Bdd[i];
    for (j = 0; j < ph->nu_free; j++) rhs[n + j] = ph->target_ref[j];
    matvec(ph->target_inverse, rhs, n + ph->nu_free, n + ph->nu_free, sol);
    xs = sol;
    us = sol + n;
    /* ps = (dx0, d, xs, us, du_prev, 1) */
    k = 0;
    for (i = 0; i < HTAUV_MPC_NX; i++) ps[k++] = x_use[i] - ph->x_trim[i];
    for (i = 0; i < HTAUV_MPC_ND; i++) ps[k++] = c->d_hat[i];
    for (i = 0; i < n; i++) ps[k++] = xs[i];
    for (j = 0; j < ph->nu_free; j++) ps[k++] = us[j];
    for (j = 0; j < ph->nu_free; j++) ps[k++] = u_prev[ph->free[j]] - ph->qp_u_trim[j];
    ps[k++] = 1.0;
    /* the QP's vectors, the solve */
    start = now();
    nc = ph->nc;
    matvec(ph->Fq, ps, ph->nbu, ph->nps, c->q);
    for (i = 0; i < 2 * ph->ns; i++) c->q[ph->nbu + i] = ph->q_slack[i];
    matvec(ph->L, ps, nc, ph->nps, c->u);
    for (i = 0; i < nc; i++) {
        double bias = c->u[i];
        c->l[i] = max2(ph->l0[i] + bias, -OSQP_INFTY);
        c->u[i] = min2(ph->u0[i] + bias, OSQP_INFTY);
    }
    solver = (OSQPSolver *)ph->solver;
    acquire(c, c->phase);
    osqp_update_data_vec(solver, c->q, c->l, c->u);
    osqp_solve(solver);
    qstat = qp_status((int)solver->info->status_val);
    iterations = (int)solver->info->iter;
    finite = 1;
    for (i = 0; i < ph->nv; i++) {
        v[i] = solver->solution->x[i];
        if (!isfinite(v[i])) finite = 0;
    }
    if (!finite) {
        memset(v, 0, sizeof(v));
        if (qstat == HTAUV_MPC_QP_SOLVED) qstat = HTAUV_MPC_QP_FAILED;
    }
    if (status != NULL) status->solve_time = now() - start;
    for (j = 0; j < ph->nu_free; j++) plan0[j] = v[j] * ph->scale_tiled[j] + ph->qp_u_trim[j];
    /* the QP's first input, or the shifted previous plan, or the clipped unconstrained law */
    if (qstat == HTAUV_MPC_QP_SOLVED) {
        for (k = 0; k < HTAUV_MPC_HORIZON; k++) {
            int b = ph->block_of_stage[k];
            for (j = 0; j < ph->nu_free; j++)
                c->plan[k * HTAUV_MPC_NU + j] = v[b * ph->nu_free + j] * ph->scale_tiled[b * ph->nu_free + j]
                                                + ph->qp_u_trim[j];
        }
        c->has_plan = 1;
        c->plan_age = 0;
        memcpy(raw, plan0, sizeof(raw));
        fallback = HTAUV_MPC_FALLBACK_NONE;
    } else {
        c->failures++;
        c->plan_age++;
        if (c->has_plan && c->plan_age < HTAUV_MPC_HORIZON) {
            for (j = 0; j < ph->nu_free; j++) raw[j] = c->plan[c->plan_age * HTAUV_MPC_NU + j];
            fallback = HTAUV_MPC_FALLBACK_PLAN;
        } else {
            for (i = 0; i < n; i++) xi[i] = (x_use[ph->cost_idx[i]] - ph->x_trim[ph->cost_idx[i]]) - xs[i];
            for (j = 0; j < ph->nu_free; j++) xi[n + j] = (u_prev[ph->free[j]] - ph->qp_u_trim[j]) - us[j];
            matvec(ph->K, xi, ph->nu_free, n + ph->nu_free, Kxi);
            for (j = 0; j < ph->nu_free; j++) raw[j] = (ph->qp_u_trim[j] + us[j]) - Kxi[j];
            fallback = HTAUV_MPC_FALLBACK_LQR;
        }
    }
    /* projection onto the phase's bounds, the command rate and the reachable travel */
    memcpy(out, ph->held_u, sizeof(out));
    for (j = 0; j < ph->nu_free; j++) out[ph->free[j]] = raw[j];
    for (j = 0; j < HTAUV_MPC_NU; j++) {
        a = &htauv_mpc_actuators[j];
        lo = ph->box_low[j];
        hi = ph->box_high[j];
        if (a->rate_limited) {
            lo = max2(lo, u_prev[j] - a->rate_limit * HTAUV_MPC_SAMPLE_TIME);
            hi = min2(hi, u_prev[j] + a->rate_limit * HTAUV_MPC_SAMPLE_TIME);
        } else if (a->rate_driven) {
            lo = max2(lo, (a->travel_low - x_use[a->state]) / HTAUV_MPC_SAMPLE_TIME);
            hi = min2(hi, (a->travel_high - x_use[a->state]) / HTAUV_MPC_SAMPLE_TIME);
        }
        u[j] = min2(max2(out[j], lo), hi);
    }
    if (!HTAUV_MPC_COMMAND_DELAY) predict(c, u);
    memcpy(c->u_prev, u, sizeof(c->u_prev));
    if (status != NULL) {
        status->phase = ph->phase;
        status->phase_index = c->phase;
        status->qp_status = qstat;
        status->iterations = iterations;
        status->fallback = fallback;
        status->dropouts = c->dropouts;
        memcpy(status->qp_u, ph->held_u, sizeof(status->qp_u));
        for (j = 0; j < ph->nu_free; j++) status->qp_u[ph->free[j]] = plan0[j];
        status->elevator_low = ph->elevator_low;
        status->elevator_high = ph->elevator_high;
        status->slack_pitch = HTAUV_MPC_SLACK_UNIT * largest(v + ph->nbu, ph->ns);
        status->slack_depth = HTAUV_MPC_SLACK_UNIT * largest(v + ph->nbu + ph->ns, ph->ns);
        memcpy(status->x_hat, c->x_hat, sizeof(status->x_hat));
        memcpy(status->d_hat, c->d_hat, sizeof(status->d_hat));
        memcpy(status->x_pred, c->x_plan, sizeof(status->x_pred));
        status->nav = c->nav;
    }
    return HTAUV_MPC_OK;
}

int htauv_mpc_step(htauv_mpc *c, double t, const double *y, const int *y_valid, int mode,
                   const double *setpoints, double *u, htauv_mpc_status *status) {
    int code, phase;
    if (c == NULL || setpoints == NULL || u == NULL || c->magic != MAGIC) return HTAUV_MPC_ERR_ARGUMENT;
    code = htauv_mpc_select(c, mode, setpoints, &c->nav);  /* mode and set points checked first */
    if (code < 0) return code;
    code = htauv_mpc_estimate(c, t, y, y_valid, NULL);
    if (code != HTAUV_MPC_OK) return code;
    phase = htauv_mpc_select(c, mode, setpoints, &c->nav);
    if (phase < 0) {
        c->estimated = 0;
        return phase;
    }
    return htauv_mpc_control(c, phase, u, status);
}
