/* The FMI 3.0 functions both FMUs implement alike, and the FMI 3.0 logger sink (see fmi_common.h). */
#include <stdlib.h>

#include "fmi3Functions.h"
#include "fmi_common.h"

/* Every FMU's instance starts with its FmiBase. */
typedef struct {
    FmiBase base;
} Head;

#define BEGIN(function, modes)       \
    Head *inst = (Head *)(instance); \
    FMI_BEGIN(inst, function, modes, fmi3Error)
#define CS_ONLY(function)                                       \
    if (!fmi_interface(&inst->base, function, CoSimulation)) { \
        return fmi3Error;                                       \
    }

void fmi3_sink(const FmiBase *base, Status status, const char *category, const char *message)
{
    const Fmi3Callbacks *cb = (const Fmi3Callbacks *)base->sink_data;
    if (cb == NULL || cb->log_message == NULL) {
        return;
    }
    cb->log_message(cb->environment, (fmi3Status)status, category, message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    BEGIN("fmi3SetDebugLogging", ANY_MODE)
    (void)nCategories;
    (void)categories;
    inst->base.logging_on = loggingOn ? 1 : 0;
    return fmi3OK;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Head *inst = (Head *)instance;
    if (inst == NULL) {
        return;
    }
    free(inst->base.sink_data);
    fmi_free(&inst->base);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    BEGIN("fmi3EnterInitializationMode", Instantiated)
    (void)toleranceDefined;
    (void)tolerance;
    if (fmi_setup(&inst->base, fn, startTime, stopTimeDefined ? 1 : 0, stopTime) != StatusOK) {
        return fmi3Error;
    }
    inst->base.mode = InitializationMode;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    BEGIN("fmi3ExitInitializationMode", InitializationMode)
    inst->base.mode = inst->base.type == ModelExchange ? EventMode : StepMode;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    BEGIN("fmi3Terminate", EventMode | ContinuousTimeMode | StepMode)
    inst->base.mode = Terminated;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    BEGIN("fmi3Reset", ANY_MODE)
    fmi_reset(&inst->base);
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    BEGIN("fmi3GetNumberOfEventIndicators", ANY_MODE)
    if (nEventIndicators == NULL) {
        return (fmi3Status)fmi_fail(&inst->base, fn, "argument nEventIndicators must not be NULL");
    }
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    BEGIN("fmi3GetNumberOfContinuousStates", ANY_MODE)
    if (nContinuousStates == NULL) {
        return (fmi3Status)fmi_fail(&inst->base, fn, "argument nContinuousStates must not be NULL");
    }
    *nContinuousStates = inst->base.n_states;
    return fmi3OK;
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    BEGIN("fmi3EnterStepMode", StepMode)
    CS_ONLY(fn)
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    Status status;
    BEGIN("fmi3DoStep", StepMode)
    CS_ONLY(fn)
    (void)noSetFMUStatePriorToCurrentPoint;
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL
        || lastSuccessfulTime == NULL) {
        return (fmi3Status)fmi_fail(&inst->base, fn, "all output arguments must be non-NULL");
    }
    status = fmi_do_step(&inst->base, fn, currentCommunicationPoint, communicationStepSize);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = inst->base.time;
    return (fmi3Status)status;
}

/* Getters and setters of the types neither FMU has variables of (fmi3_no_variables answers). */
#define NO_VARIABLES_GET(name, type)                                                                            \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                    type values[], size_t nValues)                                                             \
    {                                                                                                          \
        BEGIN(#name, GETTABLE)                                                                                 \
        (void)values;                                                                                          \
        (void)nValues;                                                                                         \
        return (fmi3Status)fmi3_no_variables(&inst->base, fn, valueReferences, nValueReferences);              \
    }
#define NO_VARIABLES_SET(name, type)                                                                            \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                    const type values[], size_t nValues)                                                       \
    {                                                                                                          \
        BEGIN(#name, SETTABLE)                                                                                 \
        (void)values;                                                                                          \
        (void)nValues;                                                                                         \
        return (fmi3Status)fmi3_no_variables(&inst->base, fn, valueReferences, nValueReferences);              \
    }

NO_VARIABLES_GET(fmi3GetFloat32, fmi3Float32)
NO_VARIABLES_GET(fmi3GetInt8, fmi3Int8)
NO_VARIABLES_GET(fmi3GetUInt8, fmi3UInt8)
NO_VARIABLES_GET(fmi3GetInt16, fmi3Int16)
NO_VARIABLES_GET(fmi3GetUInt16, fmi3UInt16)
NO_VARIABLES_GET(fmi3GetUInt32, fmi3UInt32)
NO_VARIABLES_GET(fmi3GetInt64, fmi3Int64)
NO_VARIABLES_GET(fmi3GetUInt64, fmi3UInt64)
NO_VARIABLES_GET(fmi3GetBoolean, fmi3Boolean)
NO_VARIABLES_GET(fmi3GetString, fmi3String)
NO_VARIABLES_SET(fmi3SetFloat32, fmi3Float32)
NO_VARIABLES_SET(fmi3SetInt8, fmi3Int8)
NO_VARIABLES_SET(fmi3SetUInt8, fmi3UInt8)
NO_VARIABLES_SET(fmi3SetInt16, fmi3Int16)
NO_VARIABLES_SET(fmi3SetUInt16, fmi3UInt16)
NO_VARIABLES_SET(fmi3SetUInt32, fmi3UInt32)
NO_VARIABLES_SET(fmi3SetInt64, fmi3Int64)
NO_VARIABLES_SET(fmi3SetUInt64, fmi3UInt64)
NO_VARIABLES_SET(fmi3SetBoolean, fmi3Boolean)
NO_VARIABLES_SET(fmi3SetString, fmi3String)

/* ------------------------------------------------------------------ clocks (none: fmi3_no_clocks answers) */

#define NO_CLOCKS(call)                                                               \
    {                                                                                 \
        Head *inst = (Head *)(instance);                                              \
        if (inst == NULL) {                                                           \
            return fmi3Error;                                                         \
        }                                                                             \
        return (fmi3Status)fmi3_no_clocks(&inst->base, call, valueReferences, nValueReferences); \
    }

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)intervals;
    (void)qualifiers;
    NO_CLOCKS("fmi3GetIntervalDecimal")
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    NO_CLOCKS("fmi3GetIntervalFraction")
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[])
{
    (void)shifts;
    NO_CLOCKS("fmi3GetShiftDecimal")
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    NO_CLOCKS("fmi3GetShiftFraction")
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[])
{
    (void)intervals;
    NO_CLOCKS("fmi3SetIntervalDecimal")
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    NO_CLOCKS("fmi3SetIntervalFraction")
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[])
{
    (void)shifts;
    NO_CLOCKS("fmi3SetShiftDecimal")
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    NO_CLOCKS("fmi3SetShiftFraction")
}
