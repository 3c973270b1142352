/* The FMI logic shared by block_fmi2.c and block_fmi3.c (see block.h). */
#include "block.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define TIME_TOLERANCE 1e-9 /* relative tolerance of the step size (s per s) */

static void set_start_values(Block *b)
{
    int i; /* signed: a block may have no inputs of a kind */
    for (i = 0; i < N_REAL_IN; i++) {
        b->real_in[i] = REAL_IN_START[i];
        b->real_in_set[i] = 0;
    }
    for (i = 0; i < N_INT_IN; i++) {
        b->int_in[i] = INT_IN_START[i];
    }
    b->base.time = 0.0;
    b->stepped = 0;
    block_model_initial_outputs(&b->data, b->real_out, b->int_out);
}

Block *block_new(const char *name, int logging_on, LogSink sink, void *sink_data)
{
    Block *b = (Block *)calloc(1, sizeof(Block));
    int code;
    if (b == NULL) {
        return NULL;
    }
    snprintf(b->name, sizeof(b->name), "%s", name != NULL ? name : "?");
    fmi_base_init(&b->base, b->name, CoSimulation, logging_on, sink, sink_data);
    code = block_model_init(&b->data);
    if (code != 0) {
        fmi_log(&b->base, StatusError, "logStatusError", "instantiation: %s", block_model_message(code));
        free(b);
        return NULL;
    }
    block_model_reset(&b->data);
    set_start_values(b);
    return b;
}

void fmi_free(FmiBase *base)
{
    Block *b = (Block *)base;
    if (b == NULL) {
        return;
    }
    block_model_release(&b->data);
    free(b);
}

void fmi_reset(FmiBase *base)
{
    Block *b = (Block *)base;
    block_model_reset(&b->data);
    set_start_values(b);
    b->base.mode = Instantiated;
}

/* The block runs until the master stops it: the stop time is not needed. */
Status fmi_setup(FmiBase *base, const char *function, double start_time, int stop_time_defined, double stop_time)
{
    (void)stop_time_defined;
    (void)stop_time;
    if (fmi_check_start(base, function, start_time) != StatusOK) {
        return StatusError;
    }
    base->time = start_time;
    return StatusOK;
}

static int check_refs(Block *b, const char *function, const unsigned int vr[], size_t nvr, const void *values)
{
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        fmi_fail(&b->base, function, "valueReferences and values must not be NULL (%zu values expected)", nvr);
        return 0;
    }
    return fmi_known_vrs(&b->base, function, vr, nvr, VR_COUNT);
}

static const char *variable_name(unsigned int r)
{
    if (r == VR_TIME) {
        return "time";
    }
    if (r < VR_INT_IN0) {
        return REAL_IN_NAMES[r - VR_REAL_IN0];
    }
    if (r < VR_REAL_OUT0) {
        return INT_IN_NAMES[r - VR_INT_IN0];
    }
    if (r < VR_INT_OUT0) {
        return REAL_OUT_NAMES[r - VR_REAL_OUT0];
    }
    if (r < VR_CONST0) {
        return INT_OUT_NAMES[r - VR_INT_OUT0];
    }
    return CONST_NAMES[r - VR_CONST0];
}

static int is_real(unsigned int r)
{
    return r == VR_TIME || (r >= VR_REAL_IN0 && r < VR_INT_IN0) || (r >= VR_REAL_OUT0 && r < VR_INT_OUT0)
           || r >= VR_CONST0;
}

Status block_get_real(Block *b, const char *function, const unsigned int vr[], size_t nvr, double value[])
{
    size_t i;
    if (!check_refs(b, function, vr, nvr, value)) {
        return StatusError;
    }
    for (i = 0; i < nvr; i++) {
        unsigned int r = vr[i];
        if (!is_real(r)) {
            return fmi_fail(&b->base, function, "value reference %u (%s) is an Integer, not a Real", r,
                            variable_name(r));
        }
        if (r == VR_TIME) {
            value[i] = b->base.time;
        } else if (r < VR_INT_IN0) {
            value[i] = b->real_in[r - VR_REAL_IN0];
        } else if (r < VR_INT_OUT0) {
            value[i] = b->real_out[r - VR_REAL_OUT0];
        } else {
            value[i] = CONST_VALUES[r - VR_CONST0];
        }
    }
    return StatusOK;
}

Status block_get_int(Block *b, const char *function, const unsigned int vr[], size_t nvr, int value[])
{
    size_t i;
    if (!check_refs(b, function, vr, nvr, value)) {
        return StatusError;
    }
    for (i = 0; i < nvr; i++) {
        unsigned int r = vr[i];
        if (is_real(r)) {
            return fmi_fail(&b->base, function, "value reference %u (%s) is a Real, not an Integer", r,
                            variable_name(r));
        }
        value[i] = r < VR_REAL_OUT0 ? b->int_in[r - VR_INT_IN0] : b->int_out[r - VR_INT_OUT0];
    }
    return StatusOK;
}

/* Only inputs may be set: outputs are calculated, the baked settings are constants of the build. */
static Status check_input(Block *b, const char *function, unsigned int r, int real)
{
    if (r >= VR_CONST0) {
        return fmi_refuse(&b->base, function,
                          "'%s' is baked into this FMU at export (value %.17g) and cannot be set; rebuild the FMU "
                          "with other settings (htauv fmu build --controller --settings FILE) to change it",
                          variable_name(r), CONST_VALUES[r - VR_CONST0]);
    }
    if (r == VR_TIME || r >= VR_REAL_OUT0) {
        return fmi_refuse(&b->base, function, "'%s' (value reference %u) is %s and cannot be set", variable_name(r), r,
                          r == VR_TIME ? "the independent variable" : "an output");
    }
    if (real != is_real(r)) {
        return fmi_fail(&b->base, function, "value reference %u (%s) is %s", r, variable_name(r),
                        real ? "an Integer, not a Real" : "a Real, not an Integer");
    }
    return StatusOK;
}

/* Checks the arguments and every value reference of a set call before anything is written. */
static Status check_inputs(Block *b, const char *function, const unsigned int vr[], size_t nvr, const void *values,
                           int real)
{
    size_t i;
    if (!check_refs(b, function, vr, nvr, values)) {
        return StatusError;
    }
    for (i = 0; i < nvr; i++) {
        Status s = check_input(b, function, vr[i], real);
        if (s != StatusOK) {
            return s;
        }
    }
    return StatusOK;
}

Status block_set_real(Block *b, const char *function, const unsigned int vr[], size_t nvr, const double value[])
{
    size_t i;
    Status s = check_inputs(b, function, vr, nvr, value, 1);
    if (s != StatusOK) {
        return s;
    }
    for (i = 0; i < nvr; i++) { /* a non-finite measurement is a dropout, taken as it is */
        b->real_in[vr[i] - VR_REAL_IN0] = value[i];
        b->real_in_set[vr[i] - VR_REAL_IN0] = 1;
        if (b->base.logging_on) {
            fmi_log(&b->base, StatusOK, "logCalls", "%s: %s = %.17g", function, variable_name(vr[i]), value[i]);
        }
    }
    return StatusOK;
}

Status block_set_int(Block *b, const char *function, const unsigned int vr[], size_t nvr, const int value[])
{
    size_t i;
    Status s = check_inputs(b, function, vr, nvr, value, 0);
    if (s != StatusOK) {
        return s;
    }
    for (i = 0; i < nvr; i++) {
        b->int_in[vr[i] - VR_INT_IN0] = value[i];
        if (b->base.logging_on) {
            fmi_log(&b->base, StatusOK, "logCalls", "%s: %s = %d", function, variable_name(vr[i]), value[i]);
        }
    }
    return StatusOK;
}

/* The step of the block: one sample of the model. */
Status fmi_do_step(FmiBase *base, const char *function, double current_point, double step_size)
{
    Block *b = (Block *)base;
    int code;
    int i; /* signed: a block may have no real inputs */
    if (!isfinite(step_size) || fabs(step_size - SAMPLE_TIME) > TIME_TOLERANCE * SAMPLE_TIME) {
        return fmi_fail(&b->base, function, "communicationStepSize must be the sample time %.17g s (the block steps "
                        "once per sample), got %.17g", SAMPLE_TIME, step_size);
    }
    if (!fmi_at_time(&b->base, function, current_point)) {
        return StatusError;
    }
    if (!b->stepped) {
        for (i = 0; i < N_REAL_IN; i++) {
            if (REAL_IN_REQUIRED[i] && !b->real_in_set[i]) {
                return fmi_fail(&b->base, function, "the input '%s' was never set: connect it to the plant's output "
                                "of that name (this FMU measures %s)", REAL_IN_NAMES[i], REQUIRED_NAMES);
            }
        }
    }
#if RESET_INPUT >= 0
    if (b->int_in[RESET_INPUT] != 0) {
        block_model_reset(&b->data);
    }
#endif
    code = block_model_step(&b->data, current_point, b->real_in, b->int_in, b->real_out, b->int_out);
    if (code != 0) {
        return fmi_fail(&b->base, function, "the step at t = %.17g s failed: %s", current_point,
                        block_model_message(code));
    }
    b->stepped = 1;
    b->base.time = current_point + step_size;
    return StatusOK;
}
