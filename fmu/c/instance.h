/*
 * One FMU instance and the logic shared by the FMI 2.0 and FMI 3.0 layers:
 * the state machine, logging, value access by value reference, the
 * Co-Simulation step, directional derivatives and FMU-state snapshots.
 * Every function returns a Status and, on failure, logs a message with the
 * offending values at full precision and puts the instance in the error state.
 */
#ifndef HTAUV_INSTANCE_H
#define HTAUV_INSTANCE_H

#include <stddef.h>
#include "model.h"

typedef enum { StatusOK = 0, StatusWarning = 1, StatusDiscard = 2, StatusError = 3, StatusFatal = 4 } Status;

typedef enum { ModelExchange = 0, CoSimulation = 1 } InterfaceType;

/* Modes of the FMI state machine, one bit each, so that each function can name the modes it is allowed in. */
typedef enum {
    StartAndEnd        = 1 << 0,
    Instantiated       = 1 << 1,
    InitializationMode = 1 << 2,
    EventMode          = 1 << 3,
    ContinuousTimeMode = 1 << 4,
    StepMode           = 1 << 5,
    Terminated         = 1 << 6,
    ErrorState         = 1 << 7
} Mode;

#define ANY_MODE (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated | ErrorState)
#define RUNNING_MODES (InitializationMode | EventMode | ContinuousTimeMode | StepMode)

struct Instance;
/* Delivers one formatted message to the importer's logger (set by the FMI 2.0 or 3.0 layer). */
typedef void (*LogSink)(const struct Instance *inst, Status status, const char *category, const char *message);

typedef struct Instance {
    char *name;
    char *resource_location;
    InterfaceType type;
    Mode mode;
    int logging_on;
    LogSink sink;
    void *sink_data;
    double start_time;
    double stop_time;
    int stop_time_defined;
    double time;
    double x[NX];
    double u[NU];
    double p[NP];
    double xdot[NX];
    double y[NY];
    int dirty; /* xdot and y must be recomputed */
    ModelWork work;
} Instance;

/* The data of an FMU state: copies of the instance's variables, nothing else. */
typedef struct {
    unsigned int magic;
    unsigned int sizes[3]; /* NX, NU, NP */
    Mode mode;
    double time;
    double x[NX];
    double u[NU];
    double p[NP];
} Snapshot;

Instance *instance_new(const char *name, const char *resource_location, InterfaceType type, int logging_on,
                       LogSink sink, void *sink_data);
void instance_free(Instance *inst);
void instance_reset(Instance *inst);

void instance_log(const Instance *inst, Status status, const char *category, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* Logs the failure, moves the instance to the error state and returns StatusError. */
Status instance_fail(Instance *inst, const char *function, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* Checks that `function` may be called in the current mode ("Illegal call sequence" otherwise). */
int instance_allowed(Instance *inst, const char *function, int modes);
/* Checks a pointer argument; logs and fails if it is NULL while n > 0. */
int instance_not_null(Instance *inst, const char *function, const char *what, const void *ptr, size_t n);

Status instance_setup(Instance *inst, const char *function, double start_time, int stop_time_defined,
                      double stop_time);
Status instance_get_real(Instance *inst, const char *function, const unsigned int vr[], size_t nvr,
                         double value[], size_t n_values);
Status instance_set_real(Instance *inst, const char *function, const unsigned int vr[], size_t nvr,
                         const double value[], size_t n_values);
Status instance_unknown_vrs(Instance *inst, const char *function, const unsigned int vr[], size_t nvr);
Status instance_do_step(Instance *inst, const char *function, double current_point, double step_size);
Status instance_set_time(Instance *inst, const char *function, double time);
Status instance_set_states(Instance *inst, const char *function, const double x[], size_t nx);
Status instance_get_states(Instance *inst, const char *function, double x[], size_t nx);
Status instance_get_derivatives(Instance *inst, const char *function, double dx[], size_t nx);
Status instance_get_nominals(Instance *inst, const char *function, double nominals[], size_t nx);
Status instance_directional(Instance *inst, const char *function, const unsigned int unknowns[], size_t n_unknowns,
                            const unsigned int knowns[], size_t n_knowns, const double seed[], size_t n_seed,
                            double sensitivity[], size_t n_sensitivity, int adjoint);

Status instance_get_state(Instance *inst, const char *function, void **state);
Status instance_set_state(Instance *inst, const char *function, const void *state);
Status instance_free_state(Instance *inst, const char *function, void **state);
Status instance_serialized_size(Instance *inst, const char *function, const void *state, size_t *size);
Status instance_serialize(Instance *inst, const char *function, const void *state, unsigned char *bytes,
                          size_t size);
Status instance_deserialize(Instance *inst, const char *function, const unsigned char *bytes, size_t size,
                            void **state);

#endif /* HTAUV_INSTANCE_H */
