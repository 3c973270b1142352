/* The workspace of the schedule block: none (the schedule is a constant table, looked up by time). */
#ifndef HTAUV_BLOCK_DATA_H
#define HTAUV_BLOCK_DATA_H

typedef struct {
    int unused;
} BlockData;

#endif /* HTAUV_BLOCK_DATA_H */
