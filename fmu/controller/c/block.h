/*
 * A discrete-time block as a Co-Simulation FMU: the instance and the logic shared by its FMI 2.0 and
 * FMI 3.0 layers (value access by value reference, the step; the state machine, logging and the
 * argument checks are the FMI front end both FMUs share, fmi_common.h). It steps once per
 * communication step, which must be its sample time: the outputs a doStep(t, h) computes from the
 * inputs at t are available from t + h, as a sampled controller's are.
 *
 * The block knows nothing of what it computes: block_config.h (generated) gives the sizes, value
 * references, start values, names and the sample time; block_model.h the functions of the model (the
 * MPC core around htauv_mpc_step) whose workspace BlockData the instance holds by value, so an instance
 * is one allocation at instantiation and nothing is allocated afterwards. FMU states are not offered:
 * the core's solver workspaces are shared between instances and swapped in around a solve, so a copy
 * of an instance is not its whole state.
 */
#ifndef HTAUV_BLOCK_H
#define HTAUV_BLOCK_H

#include <stddef.h>

#include "block_config.h"
#include "fmi_common.h"
#include "block_model.h"

typedef struct Block {
    FmiBase base;   /* first: the FMI layers reach it from the instance pointer */
    char name[128]; /* base.name points here */
    int stepped;    /* a doStep ran since the initialisation */
    double real_in[N_REAL_IN + 1];
    int int_in[N_INT_IN + 1];
    double real_out[N_REAL_OUT + 1];
    int int_out[N_INT_OUT + 1];
    unsigned char real_in_set[N_REAL_IN + 1]; /* the master set this input since the instantiation */
    BlockData data;
} Block;

Block *block_new(const char *name, int logging_on, LogSink sink, void *sink_data);

Status block_get_real(Block *b, const char *function, const unsigned int vr[], size_t nvr, double value[]);
Status block_set_real(Block *b, const char *function, const unsigned int vr[], size_t nvr, const double value[]);
Status block_get_int(Block *b, const char *function, const unsigned int vr[], size_t nvr, int value[]);
Status block_set_int(Block *b, const char *function, const unsigned int vr[], size_t nvr, const int value[]);

#endif /* HTAUV_BLOCK_H */
