/* The FMI 2.0 Co-Simulation interface of a block (block.c); the functions both FMUs implement alike are in
   fmi2_common.c. */
#include <string.h>

#include "fmi2Functions.h"
#include "block.h"

#define BEGIN(function, modes) \
    Block *b = (Block *)(c);   \
    FMI_BEGIN(b, function, modes, fmi2Error)
fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    void *callbacks = (void *)functions;
    Block *b;
    (void)visible;
    (void)fmuResourceLocation;
    if (functions == NULL) {
        return NULL;
    }
    if (instanceName == NULL || instanceName[0] == '\0') {
        fmi_log_detached(fmi2_sink, callbacks, "?", "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        fmi_log_detached(fmi2_sink, callbacks, "?", "fmi2Instantiate: expected GUID %s, got %s",
                     INSTANTIATION_TOKEN, fmuGUID ? fmuGUID : "NULL");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fmi_log_detached(fmi2_sink, callbacks, "?",
                     "fmi2Instantiate: this FMU implements Co-Simulation only (a sampled controller), got type %d",
                     (int)fmuType);
        return NULL;
    }
    b = block_new(instanceName, loggingOn ? 1 : 0, fmi2_sink, callbacks);
    if (b == NULL) {
        fmi_log_detached(fmi2_sink, callbacks, "?", "fmi2Instantiate: the instance could not be created");
    }
    return b;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    BEGIN("fmi2GetReal", GETTABLE)
    return (fmi2Status)block_get_real(b, fn, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    BEGIN("fmi2GetInteger", GETTABLE)
    return (fmi2Status)block_get_int(b, fn, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    BEGIN("fmi2GetBoolean", GETTABLE)
    (void)value;
    if (nvr == 0) {
        return fmi2OK;
    }
    return (fmi2Status)fmi_fail(&b->base, fn, "value reference %u: this FMU has no Boolean variables", vr ? vr[0] : 0u);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    BEGIN("fmi2GetString", GETTABLE)
    (void)value;
    if (nvr == 0) {
        return fmi2OK;
    }
    return (fmi2Status)fmi_fail(&b->base, fn, "value reference %u: this FMU has no String variables", vr ? vr[0] : 0u);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    BEGIN("fmi2SetReal", SETTABLE)
    return (fmi2Status)block_set_real(b, fn, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    BEGIN("fmi2SetInteger", SETTABLE)
    return (fmi2Status)block_set_int(b, fn, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    BEGIN("fmi2SetBoolean", SETTABLE)
    (void)value;
    if (nvr == 0) {
        return fmi2OK;
    }
    return (fmi2Status)fmi_fail(&b->base, fn, "value reference %u: this FMU has no Boolean variables", vr ? vr[0] : 0u);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    BEGIN("fmi2SetString", SETTABLE)
    (void)value;
    if (nvr == 0) {
        return fmi2OK;
    }
    return (fmi2Status)fmi_fail(&b->base, fn, "value reference %u: this FMU has no String variables", vr ? vr[0] : 0u);
}

/* FMU states are not offered (canGetAndSetFMUstate=false, see block.h). */
static fmi2Status no_states(fmi2Component c, const char *function)
{
    Block *b = (Block *)c;
    if (b == NULL) {
        return fmi2Error;
    }
    return (fmi2Status)fmi_fail(&b->base, function, "FMU states are not supported (canGetAndSetFMUstate=false)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return no_states(c, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    (void)FMUstate;
    return no_states(c, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return no_states(c, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate;
    (void)size;
    return no_states(c, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return no_states(c, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return no_states(c, "fmi2DeSerializeFMUstate");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    BEGIN("fmi2GetDirectionalDerivative", GETTABLE)
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return (fmi2Status)fmi_fail(&b->base, fn, "directional derivatives are not provided (a sampled controller)");
}

/* Model Exchange functions: this FMU is Co-Simulation only. */
static fmi2Status no_model_exchange(fmi2Component c, const char *function)
{
    Block *b = (Block *)c;
    if (b == NULL) {
        return fmi2Error;
    }
    return (fmi2Status)fmi_fail(&b->base, function, "this FMU implements Co-Simulation only");
}

fmi2Status fmi2EnterEventMode(fmi2Component c) { return no_model_exchange(c, "fmi2EnterEventMode"); }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    (void)eventInfo;
    return no_model_exchange(c, "fmi2NewDiscreteStates");
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    return no_model_exchange(c, "fmi2EnterContinuousTimeMode");
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return no_model_exchange(c, "fmi2CompletedIntegratorStep");
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    (void)time;
    return no_model_exchange(c, "fmi2SetTime");
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    (void)x;
    (void)nx;
    return no_model_exchange(c, "fmi2SetContinuousStates");
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    (void)derivatives;
    (void)nx;
    return no_model_exchange(c, "fmi2GetDerivatives");
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    (void)eventIndicators;
    (void)ni;
    return no_model_exchange(c, "fmi2GetEventIndicators");
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    (void)x;
    (void)nx;
    return no_model_exchange(c, "fmi2GetContinuousStates");
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    (void)x_nominal;
    (void)nx;
    return no_model_exchange(c, "fmi2GetNominalsOfContinuousStates");
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    BEGIN("fmi2GetRealOutputDerivatives", GETTABLE)
    (void)vr;
    (void)order;
    (void)value;
    return (fmi2Status)fmi_fail(&b->base, fn, "output derivatives are not supported (maxOutputDerivativeOrder=0), "
                                "got %zu", nvr);
}
