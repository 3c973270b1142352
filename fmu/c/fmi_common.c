/* The FMI logic both FMUs share, in either FMI version (see fmi_common.h). */
#include "fmi_common.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define MESSAGE_SIZE 1024
#define TIME_TOLERANCE 1e-9 /* relative tolerance of communication points (s per s) */

void fmi_base_init(FmiBase *base, const char *name, InterfaceType type, int logging_on, LogSink sink,
                   void *sink_data)
{
    base->name = name;
    base->type = type;
    base->logging_on = logging_on;
    base->sink = sink;
    base->sink_data = sink_data;
    base->mode = Instantiated;
    base->time = 0.0;
    base->n_states = 0;
}

const char *fmi_mode_name(Mode mode)
{
    switch (mode) {
    case StartAndEnd: return "start";
    case Instantiated: return "instantiated";
    case InitializationMode: return "initialization mode";
    case EventMode: return "event mode";
    case ContinuousTimeMode: return "continuous-time mode";
    case StepMode: return "step mode";
    case Terminated: return "terminated";
    case ErrorState: return "error";
    }
    return "unknown";
}

static void vlog(const FmiBase *base, Status status, const char *category, const char *format, va_list args)
{
    char message[MESSAGE_SIZE];
    if (base == NULL || base->sink == NULL || (status < StatusWarning && !base->logging_on)) {
        return;
    }
    vsnprintf(message, sizeof(message), format, args);
    base->sink(base, status, category, message);
}

void fmi_log(const FmiBase *base, Status status, const char *category, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vlog(base, status, category, format, args);
    va_end(args);
}

void fmi_log_detached(LogSink sink, void *sink_data, const char *name, const char *format, ...)
{
    FmiBase tmp;
    va_list args;
    memset(&tmp, 0, sizeof(tmp));
    tmp.name = name;
    tmp.sink = sink;
    tmp.sink_data = sink_data;
    va_start(args, format);
    vlog(&tmp, StatusError, "logStatusError", format, args);
    va_end(args);
}

static void log_function_error(FmiBase *base, const char *function, const char *format, va_list args)
{
    char message[MESSAGE_SIZE];
    vsnprintf(message, sizeof(message), format, args);
    fmi_log(base, StatusError, "logStatusError", "%s: %s", function, message);
}

Status fmi_fail(FmiBase *base, const char *function, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    log_function_error(base, function, format, args);
    va_end(args);
    base->mode = ErrorState;
    return StatusError;
}

Status fmi_refuse(FmiBase *base, const char *function, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    log_function_error(base, function, format, args);
    va_end(args);
    return StatusError;
}

int fmi_allowed(FmiBase *base, const char *function, int modes)
{
    if (base->mode & modes) {
        if (base->logging_on) {
            fmi_log(base, StatusOK, "logCalls", "%s in %s", function, fmi_mode_name(base->mode));
        }
        return 1;
    }
    if (base->mode == ErrorState) {
        /* Already failed: report without moving anywhere else. */
        fmi_log(base, StatusError, "logStatusError",
                "%s: Illegal call sequence: the instance is in the error state (only reset and free are allowed)",
                function);
        return 0;
    }
    fmi_fail(base, function, "Illegal call sequence: not allowed in %s", fmi_mode_name(base->mode));
    return 0;
}

int fmi_interface(FmiBase *base, const char *function, InterfaceType type)
{
    if (base->type != type) {
        fmi_fail(base, function, "only allowed for %s instances",
                 type == ModelExchange ? "Model Exchange" : "Co-Simulation");
        return 0;
    }
    return 1;
}

int fmi_not_null(FmiBase *base, const char *function, const char *what, const void *ptr, size_t n)
{
    if (ptr == NULL && n > 0) {
        fmi_fail(base, function, "argument %s must not be NULL (%zu values expected)", what, n);
        return 0;
    }
    return 1;
}

int fmi_same_count(FmiBase *base, const char *function, size_t nvr, size_t n_values)
{
    if (nvr != n_values) {
        fmi_fail(base, function, "expected nValues = nValueReferences = %zu (all variables are scalars), got %zu", nvr,
                 n_values);
        return 0;
    }
    return 1;
}

int fmi_known_vrs(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr, unsigned int count)
{
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= count) {
            fmi_fail(base, function, "unknown value reference %u (valid: 0 to %u)", vr[i], count - 1u);
            return 0;
        }
    }
    return 1;
}

Status fmi_unknown_vrs(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr)
{
    if (nvr == 0) {
        return StatusOK;
    }
    if (!fmi_not_null(base, function, "valueReferences", vr, nvr)) {
        return StatusError;
    }
    return fmi_fail(base, function, "unknown value reference %u: the model has no variable of this type", vr[0]);
}

Status fmi_check_start(FmiBase *base, const char *function, double start_time)
{
    if (!isfinite(start_time)) {
        return fmi_fail(base, function, "startTime must be finite, got %.17g", start_time);
    }
    return StatusOK;
}

double fmi_time_tolerance(const FmiBase *base)
{
    return TIME_TOLERANCE * (fabs(base->time) > 1.0 ? fabs(base->time) : 1.0);
}

int fmi_at_time(FmiBase *base, const char *function, double current_point)
{
    if (!isfinite(current_point) || fabs(current_point - base->time) > fmi_time_tolerance(base)) {
        fmi_fail(base, function, "currentCommunicationPoint = %.17g s does not match the time of the FMU, %.17g s",
                 current_point, base->time);
        return 0;
    }
    return 1;
}
