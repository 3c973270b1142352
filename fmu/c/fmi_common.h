/*
 * The FMI front end shared by the plant FMU (instance.c) and the controller FMUs (block.c), in FMI 2.0 and
 * 3.0: the state machine, logging through the importer's callback, the argument and value-reference checks
 * and the communication-point check, each with its error message.
 *
 * An FMU's instance starts with an FmiBase, so the FMI functions of fmi2_common.c and fmi3_common.c (those
 * both FMUs implement alike) reach it from the FMI instance pointer. Every check that fails logs a message
 * with the offending values at full precision and puts the instance in the error state (fmi_fail), unless
 * it is a refusal that leaves the instance usable (fmi_refuse).
 */
#ifndef HTAUV_FMI_COMMON_H
#define HTAUV_FMI_COMMON_H

#include <stddef.h>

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
#define BEFORE_INIT (Instantiated | InitializationMode)
#define SETTABLE (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | StepMode)
#define GETTABLE (InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated | ErrorState)

struct FmiBase;
/* Delivers one formatted message to the importer's logger (fmi2_sink or fmi3_sink). */
typedef void (*LogSink)(const struct FmiBase *base, Status status, const char *category, const char *message);

typedef struct FmiBase {
    const char *name; /* the instance's name, as the logger reports it */
    InterfaceType type;
    Mode mode;
    int logging_on;
    LogSink sink;
    void *sink_data; /* the FMI version's callbacks */
    double time;     /* s */
    size_t n_states; /* continuous states */
} FmiBase;

/* Every FMI function starts here: a NULL instance is refused, then the allowed modes are checked.
   `self` is the instance (its FmiBase is `self->base`); `fn` names the function in the messages. */
#define FMI_BEGIN(self, function, modes, error)            \
    static const char *const fn = function;                \
    if ((self) == NULL) {                                  \
        return error;                                      \
    }                                                      \
    if (!fmi_allowed(&(self)->base, fn, (modes))) {        \
        return error;                                      \
    }

const char *fmi_mode_name(Mode mode);

/* A new instance's FmiBase: its name (kept by the caller), interface, logging and logger, in Instantiated
   mode at time 0 with no continuous states. */
void fmi_base_init(FmiBase *base, const char *name, InterfaceType type, int logging_on, LogSink sink,
                   void *sink_data);

void fmi_log(const FmiBase *base, Status status, const char *category, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* Logs an error of a function called before an instance exists (instantiation). */
void fmi_log_detached(LogSink sink, void *sink_data, const char *name, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* Logs the failure, moves the instance to the error state and returns StatusError. */
Status fmi_fail(FmiBase *base, const char *function, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* Logs a refusal that leaves the instance usable (a value the master may not set); returns StatusError. */
Status fmi_refuse(FmiBase *base, const char *function, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Checks that `function` may be called in the current mode ("Illegal call sequence" otherwise). */
int fmi_allowed(FmiBase *base, const char *function, int modes);
/* Checks that the instance is of the interface type a function belongs to ("only allowed for ..."). */
int fmi_interface(FmiBase *base, const char *function, InterfaceType type);
/* Checks a pointer argument; logs and fails if it is NULL while n > 0. */
int fmi_not_null(FmiBase *base, const char *function, const char *what, const void *ptr, size_t n);
/* FMI 3.0 passes nValues beside nValueReferences: all variables are scalars, so they must agree. */
int fmi_same_count(FmiBase *base, const char *function, size_t nvr, size_t n_values);
/* Checks that every value reference is below `count`. */
int fmi_known_vrs(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr, unsigned int count);
/* The answer to value references of a type the FMU has no variables of: none is OK, any is unknown. */
Status fmi_unknown_vrs(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr);

/* Checks a start time (finite). */
Status fmi_check_start(FmiBase *base, const char *function, double start_time);
/* Tolerance (s) of a communication point at the instance's time: relative to it, at least absolute 1e-9 s. */
double fmi_time_tolerance(const FmiBase *base);
/* Checks that a doStep starts at the instance's time (within fmi_time_tolerance). */
int fmi_at_time(FmiBase *base, const char *function, double current_point);

/* The logger sinks of the FMI versions (sink_data is the importer's callbacks). */
void fmi2_sink(const FmiBase *base, Status status, const char *category, const char *message);
void fmi3_sink(const FmiBase *base, Status status, const char *category, const char *message);

/* What each FMU implements (instance.c, block.c) for the FMI functions of fmi2_common.c and fmi3_common.c. */
/* Frees the instance (fmiFreeInstance; the FMI 3.0 callbacks are freed by the caller). */
void fmi_free(FmiBase *base);
/* Back to the start values and the instantiated mode (fmiReset). */
void fmi_reset(FmiBase *base);
/* Takes the experiment's start and stop time (s) before the initialisation. */
Status fmi_setup(FmiBase *base, const char *function, double start_time, int stop_time_defined, double stop_time);
/* One Co-Simulation step from current_point (s) to current_point + step_size. */
Status fmi_do_step(FmiBase *base, const char *function, double current_point, double step_size);

/* What the FMU answers to the FMI 3.0 clock functions (it makes its own mode check, if any) and to the getters
   and setters of the types it has no variables of (after the mode check); each FMU implements these. */
Status fmi3_no_clocks(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr);
Status fmi3_no_variables(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr);

#if defined(fmi3Version)
/* The importer's FMI 3.0 logger and its environment (the sink_data of fmi3_sink). */
typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
} Fmi3Callbacks;
#endif

#endif /* HTAUV_FMI_COMMON_H */
