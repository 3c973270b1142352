/*
 * A mode and set-point schedule as the model of a block (block_model.h): step functions of time from a
 * table (schedule_table.h, generated). Its outputs after doStep(t, h) are the row in force at t + h, so
 * that a controller stepping with it reads at each of its steps the row of that step's time.
 */
#include "block_config.h"
#include "block_model.h"
#include "schedule_table.h"

typedef char schedule_layout_matches[(N_REAL_IN == 0 && N_INT_IN == 0 && N_INT_OUT == 1
                                      && N_REAL_OUT == SCHEDULE_NSP) ? 1 : -1];

/* The last row starting at or before t (times within a millionth of a sample count as reached). */
static int row_at(double t)
{
    int row = 0;
    while (row + 1 < SCHEDULE_ROWS && SCHEDULE_TIME[row + 1] <= t + 1e-6 * SAMPLE_TIME) {
        row++;
    }
    return row;
}

static void write_row(int row, double *real_out, int *int_out)
{
    int i;
    for (i = 0; i < SCHEDULE_NSP; i++) {
        real_out[i] = SCHEDULE_SETPOINTS[row * SCHEDULE_NSP + i];
    }
    int_out[0] = SCHEDULE_MODE[row];
}

int block_model_init(BlockData *data)
{
    data->unused = 0;
    return 0;
}

void block_model_release(BlockData *data)
{
    (void)data;
}

void block_model_reset(BlockData *data)
{
    (void)data;
}

void block_model_initial_outputs(const BlockData *data, double *real_out, int *int_out)
{
    (void)data;
    write_row(row_at(0.0), real_out, int_out);
}

int block_model_step(BlockData *data, double t, const double *real_in, const int *int_in, double *real_out,
                     int *int_out)
{
    (void)data;
    (void)real_in;
    (void)int_in;
    write_row(row_at(t + SAMPLE_TIME), real_out, int_out);
    return 0;
}

const char *block_model_message(int code)
{
    (void)code;
    return "the schedule cannot fail";
}
