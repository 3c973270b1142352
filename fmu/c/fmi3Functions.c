/* The FMI 3.0 interface (Model Exchange and Co-Simulation) of the plant FMU on top of instance.c; the functions
   both FMUs implement alike are in fmi3_common.c. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "instance.h"

#define BEGIN(function, modes)               \
    Instance *inst = (Instance *)(instance); \
    FMI_BEGIN(inst, function, modes, fmi3Error)
#define ME_ONLY(function)                                        \
    if (!fmi_interface(&inst->base, function, ModelExchange)) { \
        return fmi3Error;                                        \
    }
#define CS_ONLY(function)                                       \
    if (!fmi_interface(&inst->base, function, CoSimulation)) { \
        return fmi3Error;                                       \
    }

static Instance *instantiate(const char *function, fmi3String instanceName, fmi3String instantiationToken,
                             fmi3String resourcePath, fmi3Boolean loggingOn, InterfaceType type, int available,
                             fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage)
{
    Fmi3Callbacks *cb = (Fmi3Callbacks *)calloc(1, sizeof(Fmi3Callbacks));
    const char *name = instanceName ? instanceName : "?";
    Instance *inst;
    if (cb == NULL) {
        return NULL;
    }
    cb->environment = instanceEnvironment;
    cb->log_message = logMessage;
    if (instanceName == NULL || instanceName[0] == '\0') {
        fmi_log_detached(fmi3_sink, cb, name, "%s: instanceName must be a non-empty string", function);
    } else if (instantiationToken == NULL || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0) {
        fmi_log_detached(fmi3_sink, cb, name, "%s: expected instantiationToken %s, got %s", function,
                         INSTANTIATION_TOKEN, instantiationToken ? instantiationToken : "NULL");
    } else if (!available) {
        fmi_log_detached(fmi3_sink, cb, name, "%s: this FMU does not implement this interface type",
                         function);
    } else {
        inst = instance_new(instanceName, resourcePath, type, loggingOn ? 1 : 0, fmi3_sink, cb);
        if (inst != NULL) {
            return inst;
        }
        fmi_log_detached(fmi3_sink, cb, name, "%s: out of memory", function);
    }
    free(cb);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)visible;
    return instantiate("fmi3InstantiateModelExchange", instanceName, instantiationToken, resourcePath, loggingOn,
                       ModelExchange, HAS_MODEL_EXCHANGE, instanceEnvironment, logMessage);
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
    (void)visible;
    (void)eventModeUsed;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    return instantiate("fmi3InstantiateCoSimulation", instanceName, instantiationToken, resourcePath, loggingOn,
                       CoSimulation, HAS_CO_SIMULATION, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)visible;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return instantiate("fmi3InstantiateScheduledExecution", instanceName, instantiationToken, resourcePath, loggingOn,
                       CoSimulation, 0, instanceEnvironment, logMessage);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    BEGIN("fmi3EnterEventMode", EventMode | ContinuousTimeMode)
    ME_ONLY(fn)
    inst->base.mode = EventMode;
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues)
{
    BEGIN("fmi3GetFloat64", GETTABLE)
    return (fmi3Status)instance_get_real(inst, fn, valueReferences, nValueReferences, values, nValues);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues)
{
    BEGIN("fmi3SetFloat64", SETTABLE)
    return (fmi3Status)instance_set_real(inst, fn, valueReferences, nValueReferences, values, nValues);
}

/* The getters and setters of the types the model has no variables of: any value reference is unknown. */
Status fmi3_no_variables(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr)
{
    return fmi_unknown_vrs(base, function, vr, nvr);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues)
{
    BEGIN("fmi3GetInt32", GETTABLE)
    (void)values;
    (void)nValues;
    return (fmi3Status)fmi_unknown_vrs(&inst->base, fn, valueReferences, nValueReferences);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues)
{
    BEGIN("fmi3SetInt32", SETTABLE)
    (void)values;
    (void)nValues;
    return (fmi3Status)fmi_unknown_vrs(&inst->base, fn, valueReferences, nValueReferences);
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    BEGIN("fmi3GetBinary", GETTABLE)
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return (fmi3Status)fmi_unknown_vrs(&inst->base, fn, valueReferences, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    BEGIN("fmi3SetBinary", SETTABLE)
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return (fmi3Status)fmi_unknown_vrs(&inst->base, fn, valueReferences, nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[])
{
    BEGIN("fmi3GetClock", GETTABLE)
    (void)values;
    return (fmi3Status)fmi_unknown_vrs(&inst->base, fn, valueReferences, nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[])
{
    BEGIN("fmi3SetClock", SETTABLE)
    (void)values;
    return (fmi3Status)fmi_unknown_vrs(&inst->base, fn, valueReferences, nValueReferences);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    BEGIN("fmi3GetNumberOfVariableDependencies", ANY_MODE)
    (void)nDependencies;
    return (fmi3Status)fmi_fail(&inst->base, fn, "not supported (providesPerElementDependencies=false), asked for "
                                "value reference %u", valueReference);
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    BEGIN("fmi3GetVariableDependencies", ANY_MODE)
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return (fmi3Status)fmi_fail(&inst->base, fn, "not supported (providesPerElementDependencies=false), asked for "
                                "value reference %u", dependent);
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    BEGIN("fmi3GetFMUState", ANY_MODE)
    return (fmi3Status)instance_get_state(inst, fn, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    BEGIN("fmi3SetFMUState", ANY_MODE & ~ErrorState)
    return (fmi3Status)instance_set_state(inst, fn, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    BEGIN("fmi3FreeFMUState", ANY_MODE)
    return (fmi3Status)instance_free_state(inst, fn, FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    BEGIN("fmi3SerializedFMUStateSize", ANY_MODE)
    return (fmi3Status)instance_serialized_size(inst, fn, FMUState, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    BEGIN("fmi3SerializeFMUState", ANY_MODE)
    return (fmi3Status)instance_serialize(inst, fn, FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    BEGIN("fmi3DeserializeFMUState", ANY_MODE & ~ErrorState)
    return (fmi3Status)instance_deserialize(inst, fn, serializedState, size, FMUState);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    BEGIN("fmi3GetDirectionalDerivative", InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated)
    return (fmi3Status)instance_directional(inst, fn, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity,
                                            nSensitivity, 0);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    BEGIN("fmi3GetAdjointDerivative", InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated)
    return (fmi3Status)instance_directional(inst, fn, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity,
                                            nSensitivity, 1);
}

/* ------------------------------------------------------------------ configuration and clocks (none) */

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    BEGIN("fmi3EnterConfigurationMode", Instantiated | StepMode | EventMode)
    return (fmi3Status)fmi_fail(&inst->base, fn, "the model has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    BEGIN("fmi3ExitConfigurationMode", ANY_MODE)
    return (fmi3Status)fmi_fail(&inst->base, fn, "the model has no configuration mode");
}

/* The clock functions (fmi3_common.c): the model has no clocks, so any value reference is unknown. */
Status fmi3_no_clocks(FmiBase *base, const char *function, const unsigned int vr[], size_t nvr)
{
    if (!fmi_allowed(base, function, ANY_MODE)) {
        return StatusError;
    }
    return fmi_unknown_vrs(base, function, vr, nvr);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    BEGIN("fmi3EvaluateDiscreteStates", EventMode | StepMode)
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    BEGIN("fmi3UpdateDiscreteStates", EventMode)
    if (discreteStatesNeedUpdate == NULL || terminateSimulation == NULL || nominalsOfContinuousStatesChanged == NULL
        || valuesOfContinuousStatesChanged == NULL || nextEventTimeDefined == NULL || nextEventTime == NULL) {
        return (fmi3Status)fmi_fail(&inst->base, fn, "all output arguments must be non-NULL");
    }
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

/* ------------------------------------------------------------------ Model Exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    BEGIN("fmi3EnterContinuousTimeMode", EventMode)
    ME_ONLY(fn)
    inst->base.mode = ContinuousTimeMode;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    BEGIN("fmi3CompletedIntegratorStep", ContinuousTimeMode)
    ME_ONLY(fn)
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        return (fmi3Status)fmi_fail(&inst->base, fn,
                                    "arguments enterEventMode and terminateSimulation must not be NULL");
    }
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    BEGIN("fmi3SetTime", EventMode | ContinuousTimeMode)
    ME_ONLY(fn)
    return (fmi3Status)instance_set_time(inst, fn, time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    BEGIN("fmi3SetContinuousStates", ContinuousTimeMode)
    ME_ONLY(fn)
    return (fmi3Status)instance_set_states(inst, fn, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    BEGIN("fmi3GetContinuousStateDerivatives",
          InitializationMode | EventMode | ContinuousTimeMode | Terminated | ErrorState)
    ME_ONLY(fn)
    return (fmi3Status)instance_get_derivatives(inst, fn, derivatives, nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    BEGIN("fmi3GetEventIndicators", InitializationMode | EventMode | ContinuousTimeMode | Terminated | ErrorState)
    ME_ONLY(fn)
    (void)eventIndicators;
    if (nEventIndicators != 0) {
        return (fmi3Status)fmi_fail(&inst->base, fn, "expected 0 event indicators, got %zu", nEventIndicators);
    }
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    BEGIN("fmi3GetContinuousStates", InitializationMode | EventMode | ContinuousTimeMode | Terminated | ErrorState)
    ME_ONLY(fn)
    return (fmi3Status)instance_get_states(inst, fn, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    BEGIN("fmi3GetNominalsOfContinuousStates",
          InitializationMode | EventMode | ContinuousTimeMode | Terminated | ErrorState)
    ME_ONLY(fn)
    return (fmi3Status)instance_get_nominals(inst, fn, nominals, nContinuousStates);
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    BEGIN("fmi3GetOutputDerivatives", StepMode | Terminated | ErrorState)
    CS_ONLY(fn)
    (void)valueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    return (fmi3Status)fmi_fail(&inst->base, fn, "output derivatives are not provided (maxOutputDerivativeOrder=0), "
                                "asked for %zu", nValueReferences);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    BEGIN("fmi3ActivateModelPartition", ANY_MODE)
    (void)activationTime;
    return (fmi3Status)fmi_fail(&inst->base, fn, "Scheduled Execution is not supported (clock %u)", clockReference);
}
