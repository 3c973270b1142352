/*
 * One instance of the plant FMU and the logic its FMI 2.0 and FMI 3.0 layers
 * share: value access by value reference, the Co-Simulation step, directional
 * derivatives and FMU-state snapshots (the state machine, logging and the
 * argument checks both FMUs share are in fmi_common.h). Every function returns
 * a Status and, on failure, logs a message with the offending values at full
 * precision and puts the instance in the error state.
 */
#ifndef HTAUV_INSTANCE_H
#define HTAUV_INSTANCE_H

#include <stddef.h>

#include "fmi_common.h"
#include "model.h"

typedef struct Instance {
    FmiBase base; /* first: the FMI layers reach it from the instance pointer */
    char *name;   /* owned copy; base.name points here */
    char *resource_location;
    double start_time;
    double stop_time;
    int stop_time_defined;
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
Status instance_get_real(Instance *inst, const char *function, const unsigned int vr[], size_t nvr,
                         double value[], size_t n_values);
Status instance_set_real(Instance *inst, const char *function, const unsigned int vr[], size_t nvr,
                         const double value[], size_t n_values);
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
