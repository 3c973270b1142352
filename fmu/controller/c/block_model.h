/*
 * The model interface the block layer (block.c) is written against: a workspace type BlockData and
 * these functions. The MPC's implementation (mpc_block.c) wraps the generated core of htauv_mpc.h.
 * None of them may allocate memory.
 */
#ifndef HTAUV_BLOCK_MODEL_H
#define HTAUV_BLOCK_MODEL_H

#include <stddef.h>

#include "block_data.h"

/* Set up the workspace (once, at instantiation). Returns 0, else a code block_model_message explains. */
int block_model_init(BlockData *data);

/* Forget the workspace before its memory is freed. */
void block_model_release(BlockData *data);

/* Restart from the beginning (initialisation, fmiReset, the reset input). */
void block_model_reset(BlockData *data);

/* The outputs before the first step (the command that acts until the first computed one does). */
void block_model_initial_outputs(const BlockData *data, double *real_out, int *int_out);

/* One sample at time t: inputs -> outputs. Returns 0, else a negative code block_model_message explains
   (the outputs are then left as they were). */
int block_model_step(BlockData *data, double t, const double *real_in, const int *int_in, double *real_out,
                     int *int_out);

/* One line for a code of block_model_init or block_model_step. */
const char *block_model_message(int code);

#endif /* HTAUV_BLOCK_MODEL_H */
