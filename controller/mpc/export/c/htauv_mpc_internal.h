/*
 * The exported tables of the HTAUV MPC core (htauv_mpc_data.c, generated) as the core
 * (htauv_mpc.c) reads them. Matrices are row-major. Deviations are from the phase's trim.
 */
#ifndef HTAUV_MPC_INTERNAL_H
#define HTAUV_MPC_INTERNAL_H

#include "htauv_mpc.h"

/* One region of a phase's generated solver workspace that solves write (swapped per instance). */
typedef struct {
    void *data;
    unsigned long size;  /* bytes */
} htauv_mpc_region;

/* Everything one baked phase needs; n = HTAUV_MPC_NX, nd = HTAUV_MPC_ND, ny = HTAUV_MPC_NY. */
typedef struct {
    int phase;                 /* HTAUV_MPC_MODE_DIVE .. _HOVER */
    double glide_angle;        /* rad, the selectors of htauv_mpc_select (NaN where the mode has none) */
    double depth, speed, pitch;
    /* the filter: x+ = x_trim + A (x - x_trim) + B (u - u_trim) + c + Bd d, y = C x + y_offset */
    const double *A, *B, *c, *Bd, *C, *y_offset, *x_trim, *u_trim;
    const double *gains;       /* the gain on each subset of the measurements (mask bit i: y_i available) */
    const int *gain_offset;    /* [1 << ny]: where a mask's (n + nd) x popcount(mask) gain starts */
    int n_held;
    const int *held;           /* states the filter holds at the trim */
    /* inputs */
    int nu_free;
    const int *free;           /* the free inputs' positions among the model's */
    const double *held_u;      /* (nu): every input, the held ones at their value */
    const double *box_low, *box_high;  /* (nu): the phase's input bounds */
    const double *free_low, *free_high;  /* (nu_free) */
    double elevator_low, elevator_high;
    /* the QP: v = [blocked scaled inputs (nbu), slacks (2 ns)], rows l <= A v <= u */
    int nv, nc, nps, nbu, ns, n_cost;
    const double *Fq;          /* (nbu x nps): q[:nbu] = Fq ps */
    const double *q_slack;     /* (2 ns) */
    const double *L;           /* (nc x nps): l = l0 + L ps, u = u0 + L ps */
    const double *l0, *u0;     /* (nc), with infinities */
    const double *scale_tiled; /* (nbu) */
    const double *input_scale; /* (nu_free) */
    const double *qp_u_trim;   /* (nu_free) */
    const int *block_of_stage; /* (N) */
    const int *block_start;    /* (nb) */
    int nb;
    const int *cost_idx;       /* (n_cost) */
    const double *K;           /* (nu_free x (n_cost + nu_free)): the unconstrained law */
    const double *target_inverse;  /* (n_cost + nu_free)^2 */
    const double *target_Bd;   /* (n_cost x nd) */
    const double *target_ref;  /* (nu_free) */
    void *solver;              /* the phase's generated OSQPSolver */
    const double *P_x, *A_x;   /* the QP's matrices exactly (CSC values as the solver was set up with) */
    int nnz_P, nnz_A;
    const htauv_mpc_region *regions;
    int n_regions;
} htauv_mpc_phase_data;

/* One actuator, by input position. */
typedef struct {
    int rate_limited;          /* a position command with a rate limit */
    double rate_limit;         /* its rate (unit/s) */
    int rate_driven;           /* a rate command driving a state with end stops */
    int state;                 /* that state's position among the prediction states */
    double travel_low, travel_high;
} htauv_mpc_actuator;

extern const htauv_mpc_phase_data htauv_mpc_phases[HTAUV_MPC_NPHASES];
extern const htauv_mpc_actuator htauv_mpc_actuators[HTAUV_MPC_NU];
extern const double htauv_mpc_x0[HTAUV_MPC_NX];         /* the mission's start */
extern const int htauv_mpc_measured_state[HTAUV_MPC_NY];  /* the state a measurement is, or -1 */
extern const int htauv_mpc_state_of_model[HTAUV_MPC_NX];  /* each prediction state's model state */
extern const int htauv_mpc_initial_phase;
extern const int htauv_mpc_qp_status_of_osqp[HTAUV_MPC_N_OSQP_STATUSES][2];  /* {OSQP status_val, HTAUV_MPC_QP_*} */

/* The phase logic's navigation outputs (z_dot, V, zeta) of the model state (CasADi generated). */
int htauv_mpc_navigation(const double *x_model, double *out, double *work);

#endif /* HTAUV_MPC_INTERNAL_H */
