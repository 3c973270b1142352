/* The FMI 2.0 interface (Model Exchange and Co-Simulation) of the plant FMU on top of instance.c; the functions
   both FMUs implement alike are in fmi2_common.c. */
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

#define BEGIN(function, modes)        \
    Instance *inst = (Instance *)(c); \
    FMI_BEGIN(inst, function, modes, fmi2Error)
#define ME_ONLY(function)                                        \
    if (!fmi_interface(&inst->base, function, ModelExchange)) { \
        return fmi2Error;                                        \
    }
#define CS_ONLY(function)                                       \
    if (!fmi_interface(&inst->base, function, CoSimulation)) { \
        return fmi2Error;                                       \
    }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    const char *name = instanceName ? instanceName : "?";
    void *callbacks = (void *)functions;
    Instance *inst;
    (void)visible;
    if (functions == NULL) {
        return NULL;
    }
    if (instanceName == NULL || instanceName[0] == '\0') {
        fmi_log_detached(fmi2_sink, callbacks, name, "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        fmi_log_detached(fmi2_sink, callbacks, name, "fmi2Instantiate: expected GUID %s, got %s",
                         INSTANTIATION_TOKEN, fmuGUID ? fmuGUID : "NULL");
        return NULL;
    }
    if ((fmuType == fmi2ModelExchange && !HAS_MODEL_EXCHANGE) || (fmuType == fmi2CoSimulation && !HAS_CO_SIMULATION)
        || (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation)) {
        fmi_log_detached(fmi2_sink, callbacks, name,
                         "fmi2Instantiate: this FMU does not implement the requested interface type %d", (int)fmuType);
        return NULL;
    }
    inst = instance_new(instanceName, fmuResourceLocation,
                        fmuType == fmi2ModelExchange ? ModelExchange : CoSimulation, loggingOn ? 1 : 0, fmi2_sink,
                        callbacks);
    if (inst == NULL) {
        fmi_log_detached(fmi2_sink, callbacks, name, "fmi2Instantiate: out of memory");
    }
    return inst;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    BEGIN("fmi2GetReal", GETTABLE)
    return (fmi2Status)instance_get_real(inst, fn, vr, nvr, value, nvr);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    BEGIN("fmi2GetInteger", GETTABLE)
    (void)value;
    return (fmi2Status)fmi_unknown_vrs(&inst->base, fn, vr, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    BEGIN("fmi2GetBoolean", GETTABLE)
    (void)value;
    return (fmi2Status)fmi_unknown_vrs(&inst->base, fn, vr, nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    BEGIN("fmi2GetString", GETTABLE)
    (void)value;
    return (fmi2Status)fmi_unknown_vrs(&inst->base, fn, vr, nvr);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    BEGIN("fmi2SetReal", SETTABLE)
    return (fmi2Status)instance_set_real(inst, fn, vr, nvr, value, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    BEGIN("fmi2SetInteger", SETTABLE)
    (void)value;
    return (fmi2Status)fmi_unknown_vrs(&inst->base, fn, vr, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    BEGIN("fmi2SetBoolean", SETTABLE)
    (void)value;
    return (fmi2Status)fmi_unknown_vrs(&inst->base, fn, vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    BEGIN("fmi2SetString", SETTABLE)
    (void)value;
    return (fmi2Status)fmi_unknown_vrs(&inst->base, fn, vr, nvr);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    BEGIN("fmi2GetFMUstate", ANY_MODE)
    return (fmi2Status)instance_get_state(inst, fn, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    BEGIN("fmi2SetFMUstate", ANY_MODE & ~ErrorState)
    return (fmi2Status)instance_set_state(inst, fn, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    BEGIN("fmi2FreeFMUstate", ANY_MODE)
    return (fmi2Status)instance_free_state(inst, fn, FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    BEGIN("fmi2SerializedFMUstateSize", ANY_MODE)
    return (fmi2Status)instance_serialized_size(inst, fn, FMUstate, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    BEGIN("fmi2SerializeFMUstate", ANY_MODE)
    return (fmi2Status)instance_serialize(inst, fn, FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    BEGIN("fmi2DeSerializeFMUstate", ANY_MODE & ~ErrorState)
    return (fmi2Status)instance_deserialize(inst, fn, (const unsigned char *)serializedState, size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    BEGIN("fmi2GetDirectionalDerivative", InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated)
    return (fmi2Status)instance_directional(inst, fn, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, nKnown,
                                            dvUnknown, nUnknown, 0);
}

/* ------------------------------------------------------------------ Model Exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    BEGIN("fmi2EnterEventMode", EventMode | ContinuousTimeMode)
    ME_ONLY(fn)
    inst->base.mode = EventMode;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    BEGIN("fmi2NewDiscreteStates", EventMode)
    ME_ONLY(fn)
    if (eventInfo == NULL) {
        return (fmi2Status)fmi_fail(&inst->base, fn, "argument eventInfo must not be NULL");
    }
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    BEGIN("fmi2EnterContinuousTimeMode", EventMode)
    ME_ONLY(fn)
    inst->base.mode = ContinuousTimeMode;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    BEGIN("fmi2CompletedIntegratorStep", ContinuousTimeMode)
    ME_ONLY(fn)
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        return (fmi2Status)fmi_fail(&inst->base, fn,
                                    "arguments enterEventMode and terminateSimulation must not be NULL");
    }
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    BEGIN("fmi2SetTime", EventMode | ContinuousTimeMode)
    ME_ONLY(fn)
    return (fmi2Status)instance_set_time(inst, fn, time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    BEGIN("fmi2SetContinuousStates", ContinuousTimeMode)
    ME_ONLY(fn)
    return (fmi2Status)instance_set_states(inst, fn, x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    BEGIN("fmi2GetDerivatives", InitializationMode | EventMode | ContinuousTimeMode | Terminated | ErrorState)
    ME_ONLY(fn)
    return (fmi2Status)instance_get_derivatives(inst, fn, derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    BEGIN("fmi2GetEventIndicators", InitializationMode | EventMode | ContinuousTimeMode | Terminated | ErrorState)
    ME_ONLY(fn)
    (void)eventIndicators;
    if (ni != 0) {
        return (fmi2Status)fmi_fail(&inst->base, fn, "expected 0 event indicators, got %zu", ni);
    }
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    BEGIN("fmi2GetContinuousStates", InitializationMode | EventMode | ContinuousTimeMode | Terminated | ErrorState)
    ME_ONLY(fn)
    return (fmi2Status)instance_get_states(inst, fn, x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    BEGIN("fmi2GetNominalsOfContinuousStates", Instantiated | EventMode | ContinuousTimeMode | Terminated | ErrorState)
    ME_ONLY(fn)
    return (fmi2Status)instance_get_nominals(inst, fn, x_nominal, nx);
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    BEGIN("fmi2GetRealOutputDerivatives", StepMode | Terminated | ErrorState)
    CS_ONLY(fn)
    (void)vr;
    (void)order;
    (void)value;
    return (fmi2Status)fmi_fail(&inst->base, fn, "output derivatives are not supported (maxOutputDerivativeOrder=0), "
                                "got %zu", nvr);
}
