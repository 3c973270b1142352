/* The FMI logic shared by block_fmi2.c and block_fmi3.c (see block.h). */
#include "block.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MESSAGE_SIZE 1024
#define TIME_TOLERANCE 1e-9 /* relative tolerance of communication points and steps (s per s) */

static const char *mode_name(Mode mode)
{
    switch (mode) {
    case Instantiated: return "instantiated";
    case InitializationMode: return "initialization mode";
    case StepMode: return "step mode";
    case Terminated: return "terminated";
    case ErrorState: return "error";
    }
    return "unknown";
}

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
    b->time = 0.0;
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
    b->logging_on = logging_on;
    b->sink = sink;
    b->sink_data = sink_data;
    b->mode = Instantiated;
    code = block_model_init(&b->data);
    if (code != 0) {
        block_log(b, StatusError, "logStatusError", "instantiation: %s", block_model_message(code));
        free(b);
        return NULL;
    }
    block_model_reset(&b->data);
    set_start_values(b);
    return b;
}

void block_free(Block *b)
{
    if (b == NULL) {
        return;
    }
    block_model_release(&b->data);
    free(b);
}

Status block_reset(Block *b, const char *function)
{
    (void)function;
    block_model_reset(&b->data);
    set_start_values(b);
    b->mode = Instantiated;
    return StatusOK;
}

static void vlog(const Block *b, Status status, const char *category, const char *format, va_list args)
{
    char message[MESSAGE_SIZE];
    if (b == NULL || b->sink == NULL || (status < StatusWarning && !b->logging_on)) {
        return;
    }
    vsnprintf(message, sizeof(message), format, args);
    b->sink(b, status, category, message);
}

void block_log(const Block *b, Status status, const char *category, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vlog(b, status, category, format, args);
    va_end(args);
}

Status block_fail(Block *b, const char *function, const char *format, ...)
{
    char message[MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof(message), format, args);
    va_end(args);
    block_log(b, StatusError, "logStatusError", "%s: %s", function, message);
    b->mode = ErrorState;
    return StatusError;
}

/* A refusal that leaves the instance usable (a value the master may not set). */
static Status refuse(Block *b, const char *function, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static Status refuse(Block *b, const char *function, const char *format, ...)
{
    char message[MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof(message), format, args);
    va_end(args);
    block_log(b, StatusError, "logStatusError", "%s: %s", function, message);
    return StatusError;
}

int block_allowed(Block *b, const char *function, int modes)
{
    if (b->mode & modes) {
        if (b->logging_on) {
            block_log(b, StatusOK, "logCalls", "%s in %s", function, mode_name(b->mode));
        }
        return 1;
    }
    if (b->mode == ErrorState) {
        block_log(b, StatusError, "logStatusError",
                  "%s: Illegal call sequence: the instance is in the error state (only reset and free are allowed)",
                  function);
        return 0;
    }
    block_fail(b, function, "Illegal call sequence: not allowed in %s", mode_name(b->mode));
    return 0;
}

Status block_setup(Block *b, const char *function, double start_time)
{
    if (!isfinite(start_time)) {
        return block_fail(b, function, "startTime must be finite, got %.17g", start_time);
    }
    b->time = start_time;
    return StatusOK;
}

Status block_exit_initialization(Block *b, const char *function)
{
    (void)function;
    b->mode = StepMode;
    return StatusOK;
}

static int check_refs(Block *b, const char *function, const unsigned int vr[], size_t nvr, const void *values)
{
    size_t i;
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        block_fail(b, function, "valueReferences and values must not be NULL (%zu values expected)", nvr);
        return 0;
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= VR_COUNT) {
            block_fail(b, function, "unknown value reference %u (valid: 0 to %u)", vr[i], (unsigned int)VR_COUNT - 1u);
            return 0;
        }
    }
    return 1;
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
            return block_fail(b, function, "value reference %u (%s) is an Integer, not a Real", r, variable_name(r));
        }
        if (r == VR_TIME) {
            value[i] = b->time;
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
            return block_fail(b, function, "value reference %u (%s) is a Real, not an Integer", r, variable_name(r));
        }
        value[i] = r < VR_REAL_OUT0 ? b->int_in[r - VR_INT_IN0] : b->int_out[r - VR_INT_OUT0];
    }
    return StatusOK;
}

/* Only inputs may be set: outputs are calculated, the baked settings are constants of the build. */
static Status check_input(Block *b, const char *function, unsigned int r, int real)
{
    if (r >= VR_CONST0) {
        return refuse(b, function,
                      "'%s' is baked into this FMU at export (value %.17g) and cannot be set; rebuild the FMU "
                      "with other settings (htauv fmu build --controller --settings FILE) to change it",
                      variable_name(r), CONST_VALUES[r - VR_CONST0]);
    }
    if (r == VR_TIME || r >= VR_REAL_OUT0) {
        return refuse(b, function, "'%s' (value reference %u) is %s and cannot be set", variable_name(r), r,
                      r == VR_TIME ? "the independent variable" : "an output");
    }
    if (real != is_real(r)) {
        return block_fail(b, function, "value reference %u (%s) is %s", r, variable_name(r),
                          real ? "an Integer, not a Real" : "a Real, not an Integer");
    }
    return StatusOK;
}

Status block_set_real(Block *b, const char *function, const unsigned int vr[], size_t nvr, const double value[])
{
    size_t i;
    if (!check_refs(b, function, vr, nvr, value)) {
        return StatusError;
    }
    for (i = 0; i < nvr; i++) {
        Status s = check_input(b, function, vr[i], 1);
        if (s != StatusOK) {
            return s;
        }
    }
    for (i = 0; i < nvr; i++) { /* a non-finite measurement is a dropout, taken as it is */
        b->real_in[vr[i] - VR_REAL_IN0] = value[i];
        b->real_in_set[vr[i] - VR_REAL_IN0] = 1;
        if (b->logging_on) {
            block_log(b, StatusOK, "logCalls", "%s: %s = %.17g", function, variable_name(vr[i]), value[i]);
        }
    }
    return StatusOK;
}

Status block_set_int(Block *b, const char *function, const unsigned int vr[], size_t nvr, const int value[])
{
    size_t i;
    if (!check_refs(b, function, vr, nvr, value)) {
        return StatusError;
    }
    for (i = 0; i < nvr; i++) {
        Status s = check_input(b, function, vr[i], 0);
        if (s != StatusOK) {
            return s;
        }
    }
    for (i = 0; i < nvr; i++) {
        b->int_in[vr[i] - VR_INT_IN0] = value[i];
        if (b->logging_on) {
            block_log(b, StatusOK, "logCalls", "%s: %s = %d", function, variable_name(vr[i]), value[i]);
        }
    }
    return StatusOK;
}

Status block_do_step(Block *b, const char *function, double current_point, double step_size)
{
    double tolerance = TIME_TOLERANCE * (fabs(b->time) > 1.0 ? fabs(b->time) : 1.0);
    int code;
    int i; /* signed: a block may have no real inputs */
    if (!isfinite(step_size) || fabs(step_size - SAMPLE_TIME) > TIME_TOLERANCE * SAMPLE_TIME) {
        return block_fail(b, function, "communicationStepSize must be the sample time %.17g s (the block steps "
                          "once per sample), got %.17g", SAMPLE_TIME, step_size);
    }
    if (!isfinite(current_point) || fabs(current_point - b->time) > tolerance) {
        return block_fail(b, function, "currentCommunicationPoint = %.17g s does not match the time of the FMU, "
                          "%.17g s", current_point, b->time);
    }
    if (!b->stepped) {
        for (i = 0; i < N_REAL_IN; i++) {
            if (REAL_IN_REQUIRED[i] && !b->real_in_set[i]) {
                return block_fail(b, function, "the input '%s' was never set: connect it to the plant's output "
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
        return block_fail(b, function, "the step at t = %.17g s failed: %s", current_point,
                          block_model_message(code));
    }
    b->stepped = 1;
    b->time = current_point + step_size;
    return StatusOK;
}
