/* The plant FMU logic shared by fmi2Functions.c and fmi3Functions.c (see instance.h). */
#include "instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SNAPSHOT_MAGIC 0x48544155u /* "HTAU" */
#define TIME_TOLERANCE 1e-9        /* relative tolerance of internal steps (s per s) */

static char *copy_string(const char *s)
{
    size_t n;
    char *out;
    if (s == NULL) {
        s = "";
    }
    n = strlen(s) + 1;
    out = (char *)malloc(n);
    if (out != NULL) {
        memcpy(out, s, n);
    }
    return out;
}

static void set_start_values(Instance *inst)
{
    memcpy(inst->x, STATE_START, sizeof(inst->x));
    memcpy(inst->u, INPUT_START, sizeof(inst->u));
    memcpy(inst->p, PARAMETER_START, sizeof(inst->p));
    inst->base.time = 0.0;
    inst->start_time = 0.0;
    inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
    inst->dirty = 1;
}

Instance *instance_new(const char *name, const char *resource_location, InterfaceType type, int logging_on,
                       LogSink sink, void *sink_data)
{
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    if (inst == NULL) {
        return NULL;
    }
    inst->name = copy_string(name);
    inst->resource_location = copy_string(resource_location);
    if (inst->name == NULL || inst->resource_location == NULL) {
        free(inst->name);
        free(inst->resource_location);
        free(inst);
        return NULL;
    }
    fmi_base_init(&inst->base, inst->name, type, logging_on, sink, sink_data);
    inst->base.n_states = NX;
    set_start_values(inst);
    return inst;
}

void fmi_free(FmiBase *base)
{
    Instance *inst = (Instance *)base;
    if (inst == NULL) {
        return;
    }
    free(inst->name);
    free(inst->resource_location);
    free(inst);
}

void fmi_reset(FmiBase *base)
{
    Instance *inst = (Instance *)base;
    set_start_values(inst);
    inst->base.mode = Instantiated;
}

static int update(Instance *inst, const char *function)
{
    if (!inst->dirty) {
        return 1;
    }
    if (model_derivatives(&inst->work, inst->x, inst->u, inst->p, inst->xdot) != 0
        || model_outputs(&inst->work, inst->x, inst->u, inst->p, inst->y) != 0) {
        fmi_fail(&inst->base, function, "evaluation of the model failed at t = %.17g s", inst->base.time);
        return 0;
    }
    inst->dirty = 0;
    return 1;
}

Status fmi_setup(FmiBase *base, const char *function, double start_time, int stop_time_defined, double stop_time)
{
    Instance *inst = (Instance *)base;
    if (fmi_check_start(&inst->base, function, start_time) != StatusOK) {
        return StatusError;
    }
    if (stop_time_defined && !(isfinite(stop_time) && stop_time >= start_time)) {
        return fmi_fail(&inst->base, function, "stopTime must be finite and >= startTime = %.17g, got %.17g",
                        start_time, stop_time);
    }
    inst->start_time = start_time;
    inst->base.time = start_time;
    inst->stop_time_defined = stop_time_defined;
    inst->stop_time = stop_time;
    inst->dirty = 1;
    return StatusOK;
}

/* Checks nvr against n_values and every value reference before anything is read or written. */
static int check_vrs(Instance *inst, const char *function, const unsigned int vr[], size_t nvr, size_t n_values)
{
    return fmi_same_count(&inst->base, function, nvr, n_values)
           && fmi_not_null(&inst->base, function, "valueReferences", vr, nvr)
           && fmi_known_vrs(&inst->base, function, vr, nvr, VR_COUNT);
}

Status instance_get_real(Instance *inst, const char *function, const unsigned int vr[], size_t nvr,
                         double value[], size_t n_values)
{
    size_t i;
    if (!check_vrs(inst, function, vr, nvr, n_values) || !fmi_not_null(&inst->base, function, "values", value, nvr)) {
        return StatusError;
    }
    if (nvr == 0) {
        return StatusOK;
    }
    if (!update(inst, function)) {
        return StatusError;
    }
    for (i = 0; i < nvr; i++) {
        unsigned int r = vr[i];
        if (r == VR_TIME) {
            value[i] = inst->base.time;
        } else if (r < VR_DERIVATIVE0) {
            value[i] = inst->x[r - VR_STATE0];
        } else if (r < VR_INPUT0) {
            value[i] = inst->xdot[r - VR_DERIVATIVE0];
        } else if (r < VR_OUTPUT0) {
            value[i] = inst->u[r - VR_INPUT0];
        } else if (r < VR_PARAMETER0) {
            value[i] = inst->y[OUTPUT_ROW[r - VR_OUTPUT0]];
        } else {
            value[i] = inst->p[r - VR_PARAMETER0];
        }
    }
    return StatusOK;
}

/* Checks that variable `r` may be set to `v` in the current mode; logs and fails otherwise. */
static int check_settable(Instance *inst, const char *function, unsigned int r, double v)
{
    const int before_init = Instantiated | InitializationMode;
    if (r == VR_TIME) {
        fmi_fail(&inst->base, function, "value reference %u is the independent variable time; it cannot be set", r);
        return 0;
    }
    if (r < VR_DERIVATIVE0) {
        if (!(inst->base.mode & before_init)) {
            fmi_fail(&inst->base, function,
                     "state %s (value reference %u) can only be set before initialization ends, not in %s",
                     STATE_NAMES[r - VR_STATE0], r, fmi_mode_name(inst->base.mode));
            return 0;
        }
    } else if (r < VR_INPUT0) {
        fmi_fail(&inst->base, function, "derivative der(%s) (value reference %u) is calculated and cannot be set",
                 STATE_NAMES[r - VR_DERIVATIVE0], r);
        return 0;
    } else if (r < VR_OUTPUT0) {
        /* inputs may be set in every mode that reaches here */
    } else if (r < VR_PARAMETER0) {
        fmi_fail(&inst->base, function, "output %s (value reference %u) is calculated and cannot be set",
                 OUTPUT_NAMES[r - VR_OUTPUT0], r);
        return 0;
    } else {
        size_t k = r - VR_PARAMETER0;
        int allowed = PARAMETER_TUNABLE[k] ? (before_init | EventMode | StepMode) : before_init;
        if (!(inst->base.mode & allowed)) {
            fmi_fail(&inst->base, function, "%s parameter %s (value reference %u) cannot be set in %s",
                     PARAMETER_TUNABLE[k] ? "tunable" : "fixed", PARAMETER_NAMES[k], r, fmi_mode_name(inst->base.mode));
            return 0;
        }
        if (isfinite(v) && (v < PARAMETER_MIN[k] || v > PARAMETER_MAX[k]
                            || (PARAMETER_MIN_OPEN[k] && v == PARAMETER_MIN[k]))) {
            fmi_fail(&inst->base, function, "parameter %s (value reference %u) must be in %s%.17g, %.17g], got %.17g",
                     PARAMETER_NAMES[k], r, PARAMETER_MIN_OPEN[k] ? "(" : "[", PARAMETER_MIN[k],
                     PARAMETER_MAX[k], v);
            return 0;
        }
    }
    if (!isfinite(v)) {
        fmi_fail(&inst->base, function, "value reference %u must be set to a finite number, got %.17g", r, v);
        return 0;
    }
    return 1;
}

Status instance_set_real(Instance *inst, const char *function, const unsigned int vr[], size_t nvr,
                         const double value[], size_t n_values)
{
    size_t i;
    if (!check_vrs(inst, function, vr, nvr, n_values) || !fmi_not_null(&inst->base, function, "values", value, nvr)) {
        return StatusError;
    }
    for (i = 0; i < nvr; i++) {
        if (!check_settable(inst, function, vr[i], value[i])) {
            return StatusError;
        }
    }
    for (i = 0; i < nvr; i++) {
        unsigned int r = vr[i];
        if (r < VR_DERIVATIVE0) {
            inst->x[r - VR_STATE0] = value[i];
        } else if (r < VR_OUTPUT0) {
            inst->u[r - VR_INPUT0] = value[i];
        } else {
            inst->p[r - VR_PARAMETER0] = value[i];
        }
        if (inst->base.logging_on) {
            fmi_log(&inst->base, StatusOK, "logCalls", "%s: value reference %u = %.17g", function, r, value[i]);
        }
    }
    inst->dirty = 1;
    return StatusOK;
}

static int all_finite(const double *v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

/* The Co-Simulation step of the plant: fixed RK4 steps with the inputs held. */
Status fmi_do_step(FmiBase *base, const char *function, double current_point, double step_size)
{
    Instance *inst = (Instance *)base;
    double tolerance = fmi_time_tolerance(&inst->base);
    double end, rest;
    double x_next[NX];
    long n, k;
    if (!isfinite(step_size) || step_size <= 0.0) {
        return fmi_fail(&inst->base, function, "communicationStepSize must be a positive number, got %.17g", step_size);
    }
    if (!fmi_at_time(&inst->base, function, current_point)) {
        return StatusError;
    }
    end = current_point + step_size;
    if (inst->stop_time_defined && end > inst->stop_time + tolerance) {
        return fmi_fail(&inst->base, function, "the step to %.17g s goes past stopTime = %.17g s", end,
                        inst->stop_time);
    }
    if (step_size / FIXED_STEP_SIZE > (double)MAX_INTERNAL_STEPS) {
        return fmi_fail(&inst->base, function,
                        "a communication step of %.17g s needs %.17g internal steps of %.17g s; at most %ld per "
                        "doStep", step_size, ceil(step_size / FIXED_STEP_SIZE), FIXED_STEP_SIZE,
                        MAX_INTERNAL_STEPS);
    }
    /* Whole fixed steps, then one shorter step for a remainder (a step size that is not a multiple). */
    n = (long)floor(step_size / FIXED_STEP_SIZE + TIME_TOLERANCE);
    rest = step_size - (double)n * FIXED_STEP_SIZE;
    if (rest < TIME_TOLERANCE * FIXED_STEP_SIZE) {
        rest = 0.0;
    }
    for (k = 0; k <= n; k++) {
        double h = k < n ? FIXED_STEP_SIZE : rest;
        if (h <= 0.0) {
            break;
        }
        if (model_rk4_step(&inst->work, inst->x, inst->u, inst->p, h, x_next) != 0 || !all_finite(x_next, NX)) {
            return fmi_fail(&inst->base, function, "the state became non-finite in the step from %.17g s (h = %.17g s)",
                            current_point, h);
        }
        memcpy(inst->x, x_next, sizeof(x_next));
    }
    inst->base.time = end;
    inst->dirty = 1;
    return StatusOK;
}

Status instance_set_time(Instance *inst, const char *function, double time)
{
    if (!isfinite(time)) {
        return fmi_fail(&inst->base, function, "time must be finite, got %.17g", time);
    }
    inst->base.time = time;
    inst->dirty = 1;
    return StatusOK;
}

static int check_nx(Instance *inst, const char *function, const char *what, const void *ptr, size_t nx)
{
    if (nx != NX) {
        fmi_fail(&inst->base, function, "expected %s of %d continuous states, got %zu", what, NX, nx);
        return 0;
    }
    return fmi_not_null(&inst->base, function, what, ptr, nx);
}

Status instance_set_states(Instance *inst, const char *function, const double x[], size_t nx)
{
    size_t i;
    if (!check_nx(inst, function, "continuousStates", x, nx)) {
        return StatusError;
    }
    for (i = 0; i < NX; i++) {
        if (!isfinite(x[i])) {
            return fmi_fail(&inst->base, function, "state %s must be finite, got %.17g", STATE_NAMES[i], x[i]);
        }
    }
    memcpy(inst->x, x, sizeof(inst->x));
    inst->dirty = 1;
    return StatusOK;
}

Status instance_get_states(Instance *inst, const char *function, double x[], size_t nx)
{
    if (!check_nx(inst, function, "continuousStates", x, nx)) {
        return StatusError;
    }
    memcpy(x, inst->x, sizeof(inst->x));
    return StatusOK;
}

Status instance_get_derivatives(Instance *inst, const char *function, double dx[], size_t nx)
{
    if (!check_nx(inst, function, "derivatives", dx, nx) || !update(inst, function)) {
        return StatusError;
    }
    memcpy(dx, inst->xdot, sizeof(inst->xdot));
    return StatusOK;
}

Status instance_get_nominals(Instance *inst, const char *function, double nominals[], size_t nx)
{
    size_t i;
    if (!check_nx(inst, function, "nominals", nominals, nx)) {
        return StatusError;
    }
    for (i = 0; i < NX; i++) {
        nominals[i] = 1.0;
    }
    return StatusOK;
}

/* Row of an unknown in the Jacobian d(f, h)/d(x, u), or -1. */
static int unknown_row(unsigned int r)
{
    if (r >= VR_STATE0 && r < VR_DERIVATIVE0) {
        int row = STATE_OUTPUT_ROW[r - VR_STATE0];
        return row < 0 ? -1 : NX + row;
    }
    if (r >= VR_DERIVATIVE0 && r < VR_INPUT0) {
        return (int)(r - VR_DERIVATIVE0);
    }
    if (r >= VR_OUTPUT0 && r < VR_PARAMETER0) {
        return NX + OUTPUT_ROW[r - VR_OUTPUT0];
    }
    return -1;
}

/* Column of a known in the Jacobian d(f, h)/d(x, u), or -1. */
static int known_column(unsigned int r)
{
    if (r >= VR_STATE0 && r < VR_DERIVATIVE0) {
        return (int)(r - VR_STATE0);
    }
    if (r >= VR_INPUT0 && r < VR_OUTPUT0) {
        return NX + (int)(r - VR_INPUT0);
    }
    return -1;
}

Status instance_directional(Instance *inst, const char *function, const unsigned int unknowns[], size_t n_unknowns,
                            const unsigned int knowns[], size_t n_knowns, const double seed[], size_t n_seed,
                            double sensitivity[], size_t n_sensitivity, int adjoint)
{
    double jac[(NX + NY) * (NX + NU)];
    size_t i, j;
    size_t n_in = adjoint ? n_unknowns : n_knowns;
    size_t n_out = adjoint ? n_knowns : n_unknowns;
    if (n_seed != n_in || n_sensitivity != n_out) {
        return fmi_fail(&inst->base, function, "expected nSeed = %zu and nSensitivity = %zu, got %zu and %zu", n_in,
                        n_out, n_seed, n_sensitivity);
    }
    if (!fmi_not_null(&inst->base, function, "unknowns", unknowns, n_unknowns)
   || !fmi_not_null(&inst->base, function, "knowns", knowns, n_knowns)
   || !fmi_not_null(&inst->base, function, "seed", seed, n_seed)
   || !fmi_not_null(&inst->base, function, "sensitivity", sensitivity, n_sensitivity)) {
        return StatusError;
    }
    for (i = 0; i < n_unknowns; i++) {
        if (unknown_row(unknowns[i]) < 0) {
            return fmi_fail(&inst->base, function,
                            "value reference %u is not an unknown (a derivative or an output)", unknowns[i]);
        }
    }
    for (j = 0; j < n_knowns; j++) {
        if (known_column(knowns[j]) < 0) {
            return fmi_fail(&inst->base, function, "value reference %u is not a known (a state or an input)",
                            knowns[j]);
        }
    }
    if (!all_finite(seed, n_seed)) {
        return fmi_fail(&inst->base, function, "the seed must be finite");
    }
    if (model_jacobian(&inst->work, inst->x, inst->u, inst->p, jac) != 0) {
        return fmi_fail(&inst->base, function, "evaluation of the Jacobian failed at t = %.17g s", inst->base.time);
    }
    for (i = 0; i < n_out; i++) {
        sensitivity[i] = 0.0;
    }
    for (i = 0; i < n_unknowns; i++) {
        int row = unknown_row(unknowns[i]);
        for (j = 0; j < n_knowns; j++) {
            double d = jac[(size_t)known_column(knowns[j]) * (NX + NY) + (size_t)row];
            if (adjoint) {
                sensitivity[j] += d * seed[i];
            } else {
                sensitivity[i] += d * seed[j];
            }
        }
    }
    return StatusOK;
}

static void snapshot_take(const Instance *inst, Snapshot *s)
{
    s->magic = SNAPSHOT_MAGIC;
    s->sizes[0] = NX;
    s->sizes[1] = NU;
    s->sizes[2] = NP;
    s->mode = inst->base.mode;
    s->time = inst->base.time;
    memcpy(s->x, inst->x, sizeof(s->x));
    memcpy(s->u, inst->u, sizeof(s->u));
    memcpy(s->p, inst->p, sizeof(s->p));
}

static int snapshot_valid(const Snapshot *s)
{
    return s->magic == SNAPSHOT_MAGIC && s->sizes[0] == NX && s->sizes[1] == NU && s->sizes[2] == NP;
}

Status instance_get_state(Instance *inst, const char *function, void **state)
{
    Snapshot *s;
    if (state == NULL) {
        return fmi_fail(&inst->base, function, "argument FMUState must not be NULL");
    }
    s = (Snapshot *)*state;
    if (s == NULL) {
        s = (Snapshot *)calloc(1, sizeof(Snapshot));
        if (s == NULL) {
            return fmi_fail(&inst->base, function, "out of memory allocating %zu bytes", sizeof(Snapshot));
        }
    } else if (!snapshot_valid(s)) {
        return fmi_fail(&inst->base, function, "FMUState was not created by this FMU");
    }
    snapshot_take(inst, s);
    *state = s;
    return StatusOK;
}

Status instance_set_state(Instance *inst, const char *function, const void *state)
{
    const Snapshot *s = (const Snapshot *)state;
    if (s == NULL || !snapshot_valid(s)) {
        return fmi_fail(&inst->base, function, "FMUState is NULL or was not created by this FMU");
    }
    inst->base.mode = s->mode;
    inst->base.time = s->time;
    memcpy(inst->x, s->x, sizeof(inst->x));
    memcpy(inst->u, s->u, sizeof(inst->u));
    memcpy(inst->p, s->p, sizeof(inst->p));
    inst->dirty = 1;
    return StatusOK;
}

Status instance_free_state(Instance *inst, const char *function, void **state)
{
    (void)inst;
    (void)function;
    if (state != NULL) {
        free(*state);
        *state = NULL;
    }
    return StatusOK;
}

Status instance_serialized_size(Instance *inst, const char *function, const void *state, size_t *size)
{
    if (state == NULL || size == NULL) {
        return fmi_fail(&inst->base, function, "arguments FMUState and size must not be NULL");
    }
    *size = sizeof(Snapshot);
    return StatusOK;
}

Status instance_serialize(Instance *inst, const char *function, const void *state, unsigned char *bytes,
                          size_t size)
{
    if (state == NULL || !snapshot_valid((const Snapshot *)state)) {
        return fmi_fail(&inst->base, function, "FMUState is NULL or was not created by this FMU");
    }
    if (bytes == NULL || size != sizeof(Snapshot)) {
        return fmi_fail(&inst->base, function, "expected a buffer of %zu bytes, got %zu", sizeof(Snapshot), size);
    }
    memcpy(bytes, state, sizeof(Snapshot));
    return StatusOK;
}

Status instance_deserialize(Instance *inst, const char *function, const unsigned char *bytes, size_t size,
                            void **state)
{
    Snapshot tmp;
    if (bytes == NULL || size != sizeof(Snapshot) || state == NULL) {
        return fmi_fail(&inst->base, function, "expected a serialized FMU state of %zu bytes, got %zu",
                        sizeof(Snapshot), size);
    }
    memcpy(&tmp, bytes, sizeof(Snapshot));
    if (!snapshot_valid(&tmp) || !all_finite(tmp.x, NX) || !all_finite(tmp.u, NU) || !all_finite(tmp.p, NP)
        || !isfinite(tmp.time) || !(tmp.mode & ANY_MODE)
        || (tmp.mode & (tmp.mode - 1)) != 0) {
        return fmi_fail(&inst->base, function, "the serialized FMU state was not written by this FMU");
    }
    if (*state == NULL) {
        *state = calloc(1, sizeof(Snapshot));
        if (*state == NULL) {
            return fmi_fail(&inst->base, function, "out of memory allocating %zu bytes", sizeof(Snapshot));
        }
    }
    memcpy(*state, &tmp, sizeof(Snapshot));
    return StatusOK;
}
