/*
 * The HTAUV pitch MPC as a C library: one controller instance per htauv_mpc workspace.
 *
 * The sizes, the name tables and the baked settings come from htauv_mpc_config.h, which
 * `htauv mpc export` generates with the matrices of one parameter set, settings file and mission.
 * Nothing here allocates: the caller owns each htauv_mpc (static, on the stack or allocated once),
 * and init/reset/step touch only it and the solver's generated workspaces. Several instances per
 * process are independent; they must not step concurrently from several threads (the solver's
 * generated workspace of a phase is shared static data, swapped to the instance that solves).
 *
 * Signals (SI units, rad for angles):
 *   y[HTAUV_MPC_NY]         the measurements, by the plant's output names HTAUV_MPC_MEASUREMENT_NAMES;
 *                           an entry with y_valid[i] == 0 or a non-finite value is a sensor dropout
 *                           (the filter corrects with the others); y_valid may be NULL (all valid)
 *   u[HTAUV_MPC_NU]         the commands, by the plant's input names HTAUV_MPC_INPUT_NAMES
 *                           (delta_cmd [rad], piston_speed_cmd [m/s], thrust_cmd [N] for the htauv)
 *   mode                    HTAUV_MPC_MODE_DIVE, _CLIMB, _LEVEL, _HOVER (one phase), or
 *                           HTAUV_MPC_MODE_GLIDE: dive/climb cycles, turning where the depth,
 *                           extrapolated HTAUV_MPC_TURN_LEAD_TIME ahead, reaches a depth limit
 *   setpoints[HTAUV_MPC_NSP] by index HTAUV_MPC_SP_* (names HTAUV_MPC_SETPOINT_NAMES): the glides'
 *                           depth limits (free) and glide angle, the level depth, speed and pitch,
 *                           the hover depth. The glide angle and the level and hover set points
 *                           select one of the phases baked at export (their trims); set points no
 *                           baked phase has are refused with HTAUV_MPC_ERR_SETPOINT.
 *
 * Each sample: htauv_mpc_step = htauv_mpc_estimate (filter the measurements) + the mode's phase
 * rule + htauv_mpc_control (target, QP, fallback chain, projection onto the limits and rates,
 * filter time update). A host with its own phase logic calls the two halves itself.
 */
#ifndef HTAUV_MPC_H
#define HTAUV_MPC_H

#include "htauv_mpc_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Return codes (htauv_mpc_message gives a line for each). */
#define HTAUV_MPC_OK 0
#define HTAUV_MPC_ERR_ARGUMENT (-1)  /* a NULL pointer, or an uninitialised workspace */
#define HTAUV_MPC_ERR_MODE (-2)      /* a mode that is none of HTAUV_MPC_MODE_* */
#define HTAUV_MPC_ERR_SETPOINT (-3)  /* set points no baked phase of the mode holds (a new trim) */
#define HTAUV_MPC_ERR_PHASE (-4)     /* a phase index outside [0, HTAUV_MPC_NPHASES) */
#define HTAUV_MPC_ERR_SEQUENCE (-5)  /* htauv_mpc_control without htauv_mpc_estimate before it */
#define HTAUV_MPC_ERR_SOLVER (-6)    /* htauv_mpc_init: a solver workspace could not be set up */

/* Fallback in use (the status' fallback). */
#define HTAUV_MPC_FALLBACK_NONE 0  /* the QP's solution */
#define HTAUV_MPC_FALLBACK_PLAN 1  /* the previous plan, shifted */
#define HTAUV_MPC_FALLBACK_LQR 2   /* the clipped unconstrained (LQR) law */

/* What the filter gives the phase logic. */
typedef struct {
    double t;           /* s: the time the view is at (t, or t + one sample with the computational delay) */
    double depth;       /* m, positive down */
    double depth_rate;  /* m/s */
    double distance;    /* m: horizontal distance dead-reckoned through the water since the reset */
} htauv_mpc_nav;

/* What one step did. */
typedef struct {
    int phase;                         /* HTAUV_MPC_MODE_DIVE .. _HOVER of the phase flown */
    int phase_index;                   /* its index among the baked phases */
    int qp_status;                     /* HTAUV_MPC_QP_* (only HTAUV_MPC_QP_SOLVED is applied) */
    int iterations;                    /* the solver's iterations */
    double solve_time;                 /* s: wall time of the QP's vector update and solve (0 without a clock) */
    int fallback;                      /* HTAUV_MPC_FALLBACK_* */
    int dropouts;                      /* measurements missing at this step */
    double qp_u[HTAUV_MPC_NU];         /* the QP's first input before the projection (model order) */
    double elevator_low, elevator_high;  /* rad: the phase's elevator bounds */
    double slack_pitch, slack_depth;   /* rad, m: the largest envelope slacks */
    double x_hat[HTAUV_MPC_NX];        /* the filtered states (HTAUV_MPC_STATE_NAMES) */
    double d_hat[HTAUV_MPC_ND];        /* the disturbance estimates (HTAUV_MPC_DISTURBANCE_NAMES) */
    double x_pred[HTAUV_MPC_NX];       /* the one-step prediction the QP starts from (the computational delay) */
    htauv_mpc_nav nav;                 /* the phase logic's view */
} htauv_mpc_status;

/* One controller instance. Its fields are the implementation's: use the functions. */
typedef struct htauv_mpc {
    int magic;          /* set by htauv_mpc_init */
    int started;        /* the filter has its initial state */
    int estimated;      /* htauv_mpc_estimate ran since the last htauv_mpc_control */
    int phase;          /* the current phase's index */
    int has_x0;
    double x0[HTAUV_MPC_NX];
    double x_pred[HTAUV_MPC_NX], d_pred[HTAUV_MPC_ND];
    double x_hat[HTAUV_MPC_NX], d_hat[HTAUV_MPC_ND];
    double x_plan[HTAUV_MPC_NX];
    double y[HTAUV_MPC_NY];
    int dropouts;
    double u_prev[HTAUV_MPC_NU];
    double plan[HTAUV_MPC_HORIZON * HTAUV_MPC_NU];
    int has_plan, plan_age;
    double distance;
    htauv_mpc_nav nav;
    long failures;       /* steps whose QP was not solved */
    long dropouts_total; /* measurements missing since the reset */
    double q[HTAUV_MPC_NV_MAX], l[HTAUV_MPC_NC_MAX], u[HTAUV_MPC_NC_MAX];
    double nav_work[HTAUV_MPC_NAV_WORK];
    double solver_state[HTAUV_MPC_NPHASES][HTAUV_MPC_SOLVER_STATE_DOUBLES];
} htauv_mpc;

/* Set up an instance: its solver workspaces as exported, then htauv_mpc_reset(c, NULL). */
int htauv_mpc_init(htauv_mpc *c);

/* Forget an instance before its memory is freed or reused (its solver state goes with it). */
void htauv_mpc_release(htauv_mpc *c);

/* Restart the phase logic, the filter and the plan, from the prediction states x0
   (HTAUV_MPC_NX, HTAUV_MPC_STATE_NAMES; NULL: the exported mission's start). The measured states
   replace x0's at the first step. The solvers keep their warm start and step size. */
void htauv_mpc_reset(htauv_mpc *c, const double *x0);

/* One sample: measurements -> commands u (HTAUV_MPC_NU), the status (may be NULL). */
int htauv_mpc_step(htauv_mpc *c, double t, const double *y, const int *y_valid, int mode,
                   const double *setpoints, double *u, htauv_mpc_status *status);

/* The first half of a step: the filter's measurement update, and the phase logic's view. */
int htauv_mpc_estimate(htauv_mpc *c, double t, const double *y, const int *y_valid, htauv_mpc_nav *nav);

/* The second half: switch to the baked phase phase_index (if not current) and compute u. */
int htauv_mpc_control(htauv_mpc *c, int phase_index, double *u, htauv_mpc_status *status);

/* The baked phase a mode and its set points select (>= 0), given the current phase and view
   (the glide's turn rule), or a negative HTAUV_MPC_ERR_* code. */
int htauv_mpc_select(const htauv_mpc *c, int mode, const double *setpoints, const htauv_mpc_nav *nav);

/* The current phase's index; the number of QP failures since init. */
int htauv_mpc_phase(const htauv_mpc *c);
long htauv_mpc_failures(const htauv_mpc *c);

/* One line for a return code. */
const char *htauv_mpc_message(int code);

/* sizeof(htauv_mpc), for hosts that allocate the workspace themselves. */
unsigned long htauv_mpc_size(void);

#ifdef __cplusplus
}
#endif

#endif /* HTAUV_MPC_H */
