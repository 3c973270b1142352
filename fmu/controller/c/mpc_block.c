/*
 * The MPC as the model of a block (block_model.h): the inputs are the measurements (by the plant's
 * output names), the set points, the mode and a reset; the outputs the commands (by the plant's input
 * names) and the step's status. The order of both is the core's (htauv_mpc_config.h); block_config.h
 * names the variables in the same order, which the checks below hold to the core's sizes.
 */
#include <math.h>
#include <string.h>

#include "block_config.h"
#include "block_model.h"
#include "htauv_mpc_internal.h"

/* Real outputs: u, solve time, filtered states, disturbance estimates, the phase logic's view. */
#define OUT_U0 0
#define OUT_SOLVE_TIME HTAUV_MPC_NU
#define OUT_X_HAT0 (OUT_SOLVE_TIME + 1)
#define OUT_D_HAT0 (OUT_X_HAT0 + HTAUV_MPC_NX)
#define OUT_NAV0 (OUT_D_HAT0 + HTAUV_MPC_ND)
/* ... and what the Python controller logs besides: the QP's first input, the phase's elevator bounds, the
   envelope slacks and the one-step prediction the QP starts from. */
#define OUT_QP_U0 (OUT_NAV0 + 3)
#define OUT_ELEVATOR0 (OUT_QP_U0 + HTAUV_MPC_NU)
#define OUT_SLACK0 (OUT_ELEVATOR0 + 2)
#define OUT_X_PRED0 (OUT_SLACK0 + 2)
#define N_REAL_OUT_MPC (OUT_X_PRED0 + HTAUV_MPC_NX)
/* Integer outputs. */
#define OUT_PHASE 0
#define OUT_QP_STATUS 1
#define OUT_ITERATIONS 2
#define OUT_FALLBACK 3
#define OUT_DROPOUTS 4
#define N_INT_OUT_MPC 5

typedef char block_layout_matches_the_core[
    (N_REAL_IN == HTAUV_MPC_NY + HTAUV_MPC_NSP && N_INT_IN == 2 && N_REAL_OUT == N_REAL_OUT_MPC
     && N_INT_OUT == N_INT_OUT_MPC && RESET_INPUT == 1) ? 1 : -1];

#define IN_MODE 0

int block_model_init(BlockData *data)
{
    return htauv_mpc_init(&data->mpc);
}

void block_model_release(BlockData *data)
{
    htauv_mpc_release(&data->mpc);
}

void block_model_reset(BlockData *data)
{
    htauv_mpc_reset(&data->mpc, NULL);
}

/* Until the first command: the initial phase's trim input (the core's own start command). */
void block_model_initial_outputs(const BlockData *data, double *real_out, int *int_out)
{
    const htauv_mpc_phase_data *ph = &htauv_mpc_phases[htauv_mpc_initial_phase];
    size_t i;
    (void)data;
    for (i = 0; i < N_REAL_OUT; i++) {
        real_out[i] = 0.0;
    }
    for (i = 0; i < HTAUV_MPC_NU; i++) {
        real_out[OUT_U0 + i] = ph->u_trim[i];
    }
    for (i = 0; i < N_INT_OUT; i++) {
        int_out[i] = 0;
    }
    int_out[OUT_PHASE] = ph->phase;
}

int block_model_step(BlockData *data, double t, const double *real_in, const int *int_in, double *real_out,
                     int *int_out)
{
    htauv_mpc_status status;
    double u[HTAUV_MPC_NU];
    size_t i;
    int code = htauv_mpc_step(&data->mpc, t, real_in, NULL, int_in[IN_MODE], real_in + HTAUV_MPC_NY, u, &status);
    if (code != HTAUV_MPC_OK) {
        return code;
    }
    for (i = 0; i < HTAUV_MPC_NU; i++) {
        real_out[OUT_U0 + i] = u[i];
    }
    real_out[OUT_SOLVE_TIME] = status.solve_time;
    for (i = 0; i < HTAUV_MPC_NX; i++) {
        real_out[OUT_X_HAT0 + i] = status.x_hat[i];
    }
    for (i = 0; i < HTAUV_MPC_ND; i++) {
        real_out[OUT_D_HAT0 + i] = status.d_hat[i];
    }
    real_out[OUT_NAV0] = status.nav.depth;
    real_out[OUT_NAV0 + 1] = status.nav.depth_rate;
    real_out[OUT_NAV0 + 2] = status.nav.distance;
    for (i = 0; i < HTAUV_MPC_NU; i++) {
        real_out[OUT_QP_U0 + i] = status.qp_u[i];
    }
    real_out[OUT_ELEVATOR0] = status.elevator_low;
    real_out[OUT_ELEVATOR0 + 1] = status.elevator_high;
    real_out[OUT_SLACK0] = status.slack_pitch;
    real_out[OUT_SLACK0 + 1] = status.slack_depth;
    for (i = 0; i < HTAUV_MPC_NX; i++) {
        real_out[OUT_X_PRED0 + i] = status.x_pred[i];
    }
    int_out[OUT_PHASE] = status.phase;
    int_out[OUT_QP_STATUS] = status.qp_status;
    int_out[OUT_ITERATIONS] = status.iterations;
    int_out[OUT_FALLBACK] = status.fallback;
    int_out[OUT_DROPOUTS] = status.dropouts;
    return 0;
}

const char *block_model_message(int code)
{
    return htauv_mpc_message(code);
}
