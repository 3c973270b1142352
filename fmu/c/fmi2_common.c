/* The FMI 2.0 functions both FMUs implement alike, and the FMI 2.0 logger sink (see fmi_common.h). */
#include "fmi2Functions.h"
#include "fmi_common.h"

/* Every FMU's instance starts with its FmiBase. */
typedef struct {
    FmiBase base;
} Head;

#define BEGIN(function, modes) \
    Head *inst = (Head *)(c);  \
    FMI_BEGIN(inst, function, modes, fmi2Error)
#define CS_ONLY(function)                                       \
    if (!fmi_interface(&inst->base, function, CoSimulation)) { \
        return fmi2Error;                                       \
    }

void fmi2_sink(const FmiBase *base, Status status, const char *category, const char *message)
{
    const fmi2CallbackFunctions *cb = (const fmi2CallbackFunctions *)base->sink_data;
    char escaped[2048];
    size_t i = 0, j = 0;
    if (cb == NULL || cb->logger == NULL) {
        return;
    }
    /* The FMI 2.0 logger takes a printf format: a literal % must be doubled. */
    while (message[i] != '\0' && j + 2 < sizeof(escaped)) {
        if (message[i] == '%') {
            escaped[j++] = '%';
        }
        escaped[j++] = message[i++];
    }
    escaped[j] = '\0';
    cb->logger(cb->componentEnvironment, base->name, (fmi2Status)status, category, escaped);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    BEGIN("fmi2SetDebugLogging", ANY_MODE)
    (void)nCategories;
    (void)categories;
    inst->base.logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (c != NULL) {
        fmi_free(&((Head *)c)->base);
    }
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    BEGIN("fmi2SetupExperiment", Instantiated)
    (void)toleranceDefined;
    (void)tolerance;
    return (fmi2Status)fmi_setup(&inst->base, fn, startTime, stopTimeDefined ? 1 : 0, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    BEGIN("fmi2EnterInitializationMode", Instantiated)
    inst->base.mode = InitializationMode;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    BEGIN("fmi2ExitInitializationMode", InitializationMode)
    inst->base.mode = inst->base.type == ModelExchange ? EventMode : StepMode;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    BEGIN("fmi2Terminate", EventMode | ContinuousTimeMode | StepMode)
    inst->base.mode = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    BEGIN("fmi2Reset", ANY_MODE)
    fmi_reset(&inst->base);
    return fmi2OK;
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    BEGIN("fmi2SetRealInputDerivatives", Instantiated | InitializationMode | StepMode)
    CS_ONLY(fn)
    (void)vr;
    (void)order;
    (void)value;
    return (fmi2Status)fmi_fail(&inst->base, fn, "input derivatives are not supported (canInterpolateInputs=false), "
                                                 "got %zu", nvr);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint)
{
    BEGIN("fmi2DoStep", StepMode)
    CS_ONLY(fn)
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    return (fmi2Status)fmi_do_step(&inst->base, fn, currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    BEGIN("fmi2CancelStep", StepMode)
    CS_ONLY(fn)
    return (fmi2Status)fmi_fail(&inst->base, fn, "doStep never returns fmi2Pending, so there is no step to cancel");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    BEGIN("fmi2GetStatus", StepMode | Terminated)
    CS_ONLY(fn)
    (void)value;
    return (fmi2Status)fmi_fail(&inst->base, fn, "status kind %d is not provided (doStep is synchronous)", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    BEGIN("fmi2GetRealStatus", StepMode | Terminated)
    CS_ONLY(fn)
    if (s == fmi2LastSuccessfulTime && value != NULL) {
        *value = inst->base.time;
        return fmi2OK;
    }
    return (fmi2Status)fmi_fail(&inst->base, fn, "status kind %d is not provided (only fmi2LastSuccessfulTime)",
                                (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    BEGIN("fmi2GetIntegerStatus", StepMode | Terminated)
    CS_ONLY(fn)
    (void)value;
    return (fmi2Status)fmi_fail(&inst->base, fn, "status kind %d is not provided", (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    BEGIN("fmi2GetBooleanStatus", StepMode | Terminated)
    CS_ONLY(fn)
    if (s == fmi2Terminated && value != NULL) {
        *value = fmi2False;
        return fmi2OK;
    }
    return (fmi2Status)fmi_fail(&inst->base, fn, "status kind %d is not provided (only fmi2Terminated)", (int)s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    BEGIN("fmi2GetStringStatus", StepMode | Terminated)
    CS_ONLY(fn)
    (void)value;
    return (fmi2Status)fmi_fail(&inst->base, fn, "status kind %d is not provided", (int)s);
}
