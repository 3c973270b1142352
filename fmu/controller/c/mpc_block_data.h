/* The workspace of the MPC block: one controller instance of the generated core (htauv_mpc.h). */
#ifndef HTAUV_BLOCK_DATA_H
#define HTAUV_BLOCK_DATA_H

#include "htauv_mpc.h"

typedef struct {
    htauv_mpc mpc;
} BlockData;

#endif /* HTAUV_BLOCK_DATA_H */
