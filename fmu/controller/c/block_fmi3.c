/* The FMI 3.0 Co-Simulation interface of a block (block.c); the functions both FMUs implement alike are in
   fmi3_common.c. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "block.h"

#define BEGIN(function, modes)      \
    Block *b = (Block *)(instance); \
    FMI_BEGIN(b, function, modes, fmi3Error)

/* A function this FMU does not offer: logged, and the instance moves to the error state. */
#define UNSUPPORTED(function, why)                                                   \
    {                                                                                \
        Block *b = (Block *)(instance);                                              \
        if (b == NULL) {                                                             \
            return fmi3Error;                                                        \
        }                                                                            \
        return (fmi3Status)fmi_fail(&b->base, function, "%s", why);                  \
    }

#define CS_ONLY_TEXT "this FMU implements Co-Simulation only (a sampled controller)"
#define NO_STATES_TEXT "FMU states are not supported (canGetAndSetFMUState=false)"

static void log_refusal(const Fmi3Callbacks *cb, const char *message)
{
    fmi_log_detached(fmi3_sink, (void *)cb, "?", "%s", message);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Fmi3Callbacks *cb = (Fmi3Callbacks *)calloc(1, sizeof(Fmi3Callbacks));
    Block *b;
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (cb == NULL) {
        return NULL;
    }
    cb->environment = instanceEnvironment;
    cb->log_message = logMessage;
    if (instanceName == NULL || instanceName[0] == '\0') {
        log_refusal(cb, "fmi3InstantiateCoSimulation: instanceName must be a non-empty string");
    } else if (instantiationToken == NULL || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0) {
        log_refusal(cb, "fmi3InstantiateCoSimulation: the instantiationToken is not this FMU's " INSTANTIATION_TOKEN);
    } else if (eventModeUsed) {
        log_refusal(cb, "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode=false)");
    } else {
        b = block_new(instanceName, loggingOn ? 1 : 0, fmi3_sink, cb);
        if (b != NULL) {
            return b;
        }
        log_refusal(cb, "fmi3InstantiateCoSimulation: the instance could not be created");
    }
    free(cb);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    Fmi3Callbacks cb = {instanceEnvironment, logMessage};
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    log_refusal(&cb, "fmi3InstantiateModelExchange: " CS_ONLY_TEXT);
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    Fmi3Callbacks cb = {instanceEnvironment, logMessage};
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    log_refusal(&cb, "fmi3InstantiateScheduledExecution: " CS_ONLY_TEXT);
    return NULL;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) UNSUPPORTED("fmi3EnterEventMode", "event mode is not supported")

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues)
{
    BEGIN("fmi3GetFloat64", GETTABLE)
    if (!fmi_same_count(&b->base, fn, nValueReferences, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)block_get_real(b, fn, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues)
{
    BEGIN("fmi3SetFloat64", SETTABLE)
    if (!fmi_same_count(&b->base, fn, nValueReferences, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)block_set_real(b, fn, valueReferences, nValueReferences, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues)
{
    BEGIN("fmi3GetInt32", GETTABLE)
    if (!fmi_same_count(&b->base, fn, nValueReferences, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)block_get_int(b, fn, valueReferences, nValueReferences, (int *)values);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues)
{
    BEGIN("fmi3SetInt32", SETTABLE)
    if (!fmi_same_count(&b->base, fn, nValueReferences, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)block_set_int(b, fn, valueReferences, nValueReferences, (const int *)values);
}

/* The getters and setters of the types the block has no variables of (fmi3_common.c). */
Status fmi3_no_variables(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr)
{
    (void)vr;
    if (nvr == 0) {
        return StatusOK;
    }
    return fmi_fail(base, function, "this FMU has no variables of this type");
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    UNSUPPORTED("fmi3GetBinary", "this FMU has no Binary variables")
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    UNSUPPORTED("fmi3SetBinary", "this FMU has no Binary variables")
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)values;
    UNSUPPORTED("fmi3GetClock", "this FMU has no clocks")
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)values;
    UNSUPPORTED("fmi3SetClock", "this FMU has no clocks")
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    UNSUPPORTED("fmi3GetNumberOfVariableDependencies", "not supported (providesPerElementDependencies=false)")
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    UNSUPPORTED("fmi3GetVariableDependencies", "not supported (providesPerElementDependencies=false)")
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)FMUState;
    UNSUPPORTED("fmi3GetFMUState", NO_STATES_TEXT)
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    (void)FMUState;
    UNSUPPORTED("fmi3SetFMUState", NO_STATES_TEXT)
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)FMUState;
    UNSUPPORTED("fmi3FreeFMUState", NO_STATES_TEXT)
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)FMUState;
    (void)size;
    UNSUPPORTED("fmi3SerializedFMUStateSize", NO_STATES_TEXT)
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    (void)FMUState;
    (void)serializedState;
    (void)size;
    UNSUPPORTED("fmi3SerializeFMUState", NO_STATES_TEXT)
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    (void)serializedState;
    (void)size;
    (void)FMUState;
    UNSUPPORTED("fmi3DeserializeFMUState", NO_STATES_TEXT)
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    UNSUPPORTED("fmi3GetDirectionalDerivative", "directional derivatives are not provided (a sampled controller)")
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    UNSUPPORTED("fmi3GetAdjointDerivative", "adjoint derivatives are not provided (a sampled controller)")
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
    UNSUPPORTED("fmi3EnterConfigurationMode", "the FMU has no structural parameters")

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
    UNSUPPORTED("fmi3ExitConfigurationMode", "the FMU has no configuration mode")

/* The clock functions (fmi3_common.c). */
Status fmi3_no_clocks(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr)
{
    (void)vr;
    (void)nvr;
    return fmi_fail(base, function, "this FMU has no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
    UNSUPPORTED("fmi3EvaluateDiscreteStates", "event mode is not supported")

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate;
    (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined;
    (void)nextEventTime;
    UNSUPPORTED("fmi3UpdateDiscreteStates", "event mode is not supported")
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
    UNSUPPORTED("fmi3EnterContinuousTimeMode", CS_ONLY_TEXT)

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    UNSUPPORTED("fmi3CompletedIntegratorStep", CS_ONLY_TEXT)
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    UNSUPPORTED("fmi3SetTime", CS_ONLY_TEXT)
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    UNSUPPORTED("fmi3SetContinuousStates", CS_ONLY_TEXT)
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives;
    (void)nContinuousStates;
    UNSUPPORTED("fmi3GetContinuousStateDerivatives", CS_ONLY_TEXT)
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    (void)eventIndicators;
    (void)nEventIndicators;
    UNSUPPORTED("fmi3GetEventIndicators", CS_ONLY_TEXT)
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    UNSUPPORTED("fmi3GetContinuousStates", CS_ONLY_TEXT)
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    (void)nominals;
    (void)nContinuousStates;
    UNSUPPORTED("fmi3GetNominalsOfContinuousStates", CS_ONLY_TEXT)
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    UNSUPPORTED("fmi3GetOutputDerivatives", "output derivatives are not provided (maxOutputDerivativeOrder=0)")
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference;
    (void)activationTime;
    UNSUPPORTED("fmi3ActivateModelPartition", "Scheduled Execution is not supported")
}
