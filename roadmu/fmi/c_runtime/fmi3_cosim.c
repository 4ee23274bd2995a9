/* The FMI 3.0 Co-Simulation API of the project's C FMUs: a mapping onto the version-neutral core
 * of fmu_instance.c, the same core fmi2_cosim.c maps FMI 2.0 onto.
 *
 * A C FMU's model.c (behind the three functions of fmu_model.h) and its generated variables.h
 * compile unchanged against either layer; the build picks one. Both versions share the allowed-
 * phase masks (PHASES_ of fmu_instance.h), the error phase (any fmi3Error moves the instance
 * there; only the getters, the FMU-state functions, fmi3SetDebugLogging, fmi3Reset and
 * fmi3FreeInstance remain; restoring an earlier FMU state or fmi3Reset brings it back) and every
 * check on values, so an FMI 3 run steps exactly the FMI 2 run. fmi3Status values are those of
 * fmi2Status (OK 0 .. Fatal 4); the layer casts.
 *
 * What FMI 3 adds here: variables are Float64 (Real), Int32 (Integer) and Boolean (C bool, stored
 * as int), nValues must equal nValueReferences (all variables are scalars), and the independent
 * variable `time` [s] has value reference N_VARIABLES (read-only; model_description_fmi3.py).
 * Only Step Mode is supported: hasEventMode, intermediate updates and early return are off.
 */
#include "fmi3Functions.h"
#include "fmu_instance.h"

#define VR_TIME N_VARIABLES /* the independent variable (model_description_fmi3.py) */

#define BEGIN(function, mask) FMU_BEGIN(fmi3Status, instance, function, mask)
#define END() FMU_END(fmi3Status)

static void log_to_importer(const FmuLogger *log, fmi2Status status, const char *category, const char *message)
{
    fmi3LogMessageCallback log_message = (fmi3LogMessageCallback)log->callback;
    log_message(log->environment, (fmi3Status)status, category, message);
}

/* ---------------------------------------------------------------- common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    BEGIN("fmi3SetDebugLogging", PHASES_ALIVE);
    (void)nCategories, (void)categories, (void)fn;
    inst->log.logging_on = loggingOn;
    END();
}

/* The logger of an instance-to-be: messages before fmi3Instantiate* returns go through it too. */
static FmuLogger importer_log(fmi3String instanceName, fmi3Boolean loggingOn, fmi3InstanceEnvironment environment,
                              fmi3LogMessageCallback logMessage)
{
    FmuLogger log;
    log.sink = log_to_importer;
    log.callback = (void (*)(void))logMessage;
    log.environment = environment;
    log.instance_name = instanceName ? instanceName : "";
    log.logging_on = loggingOn;
    return log;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage)
{
    FmuLogger log = importer_log(instanceName, loggingOn, instanceEnvironment, logMessage);
    (void)instantiationToken, (void)resourcePath, (void)visible;
    fmu_log(&log, fmi2Error, "logStatusError", "fmi3InstantiateModelExchange: this FMU supports Co-Simulation only");
    return NULL;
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
    const char *fn = "fmi3InstantiateCoSimulation";
    FmuLogger log = importer_log(instanceName, loggingOn, instanceEnvironment, logMessage);
    (void)resourcePath, (void)visible, (void)requiredIntermediateVariables, (void)intermediateUpdate;
    if (eventModeUsed || earlyReturnAllowed || nRequiredIntermediateVariables > 0) {
        fmu_log(&log, fmi2Error, "logStatusError",
                "%s: this FMU has no Event Mode, early return or intermediate variables", fn);
        return NULL;
    }
    return fmu_instantiate(3, fn, instanceName, instantiationToken, &log);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    FmuLogger log = importer_log(instanceName, loggingOn, instanceEnvironment, logMessage);
    (void)instantiationToken, (void)resourcePath, (void)visible;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    fmu_log(&log, fmi2Error, "logStatusError",
            "fmi3InstantiateScheduledExecution: this FMU supports Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { fmu_free_instance((Instance *)instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    BEGIN("fmi3EnterInitializationMode", PHASE_INSTANTIATED);
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    status = fmu_set_start_time(inst, fn, startTime);
    if (status == fmi2OK) status = fmu_enter_initialization(inst);
    END();
}

FMU_INSTANCE_FUNCTION(fmi3Status, fmi3Instance, fmi3ExitInitializationMode, PHASE_INITIALIZATION,
                      fmu_exit_initialization)

FMU_INSTANCE_FUNCTION(fmi3Status, fmi3Instance, fmi3Terminate, PHASE_STEP_COMPLETE, fmu_terminate)

FMU_INSTANCE_FUNCTION(fmi3Status, fmi3Instance, fmi3Reset, PHASES_ALIVE, fmu_reset)

/* ---------------------------------------------------------------- get and set */

/* fmi2Error unless nValues matches (every variable is a scalar). */
static fmi2Status check_counts(const Instance *inst, const char *function, size_t nvr, size_t nValues)
{
    if (nvr == nValues) return fmi2OK;
    return fmu_error(inst, function, "nValues = %zu differs from nValueReferences = %zu (all variables are scalars)",
                     nValues, nvr);
}

/* Float64 getter: the core's Real loop, with the independent variable `time` answered here. */
static fmi2Status get_float64(Instance *inst, const char *function, const fmi3ValueReference vr[], size_t nvr,
                              fmi3Float64 values[])
{
    size_t i;
    if (nvr > 0 && (!vr || !values)) return fmu_error(inst, function, "vr and value must not be NULL");
    for (i = 0; i < nvr; i++) {
        fmi2Status status = fmi2OK;
        if (vr[i] == VR_TIME) values[i] = inst->now.time;
        else status = fmu_get_values(inst, function, VAR_REAL, &vr[i], 1, &values[i]);
        if (status != fmi2OK) return status;
    }
    return fmi2OK;
}

static fmi2Status set_float64(Instance *inst, const char *function, const fmi3ValueReference vr[], size_t nvr,
                              const fmi3Float64 values[])
{
    size_t i;
    for (i = 0; vr && i < nvr; i++)
        if (vr[i] == VR_TIME) return fmu_error(inst, function, "time is the independent variable and cannot be set");
    return fmu_set_values(inst, function, VAR_REAL, vr, nvr, values);
}

/* Boolean values are C bool in FMI 3 and int in the core: converted one at a time. */
static fmi2Status get_boolean(Instance *inst, const char *function, const fmi3ValueReference vr[], size_t nvr,
                              fmi3Boolean values[])
{
    size_t i;
    if (nvr > 0 && (!vr || !values)) return fmu_error(inst, function, "vr and value must not be NULL");
    for (i = 0; i < nvr; i++) {
        int value;
        fmi2Status status = fmu_get_values(inst, function, VAR_BOOLEAN, &vr[i], 1, &value);
        if (status != fmi2OK) return status;
        values[i] = value != 0;
    }
    return fmi2OK;
}

static fmi2Status set_boolean(Instance *inst, const char *function, const fmi3ValueReference vr[], size_t nvr,
                              const fmi3Boolean values[])
{
    fmi2Status status = fmi2OK;
    size_t i;
    if (nvr > 0 && (!vr || !values)) return fmu_error(inst, function, "vr and value must not be NULL");
    for (i = 0; i < nvr && status <= fmi2Warning; i++) {
        int value = values[i] ? 1 : 0;
        fmi2Status one = fmu_set_values(inst, function, VAR_BOOLEAN, &vr[i], 1, &value);
        status = one > status ? one : status;
    }
    return status;
}

#define ACCESS(function, mask, call)                                                                                 \
    BEGIN(function, mask);                                                                                           \
    status = check_counts(inst, fn, nvr, nValues);                                                                   \
    if (status == fmi2OK) status = call;                                                                             \
    END()

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    ACCESS("fmi3GetFloat64", PHASES_GET, get_float64(inst, fn, vr, nvr, values));
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues)
{
    ACCESS("fmi3GetInt32", PHASES_GET, fmu_get_values(inst, fn, VAR_INTEGER, vr, nvr, values));
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    ACCESS("fmi3GetBoolean", PHASES_GET, get_boolean(inst, fn, vr, nvr, values));
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues)
{
    ACCESS("fmi3SetFloat64", PHASES_SET, set_float64(inst, fn, vr, nvr, values));
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues)
{
    ACCESS("fmi3SetInt32", PHASES_SET, fmu_set_values(inst, fn, VAR_INTEGER, vr, nvr, values));
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues)
{
    ACCESS("fmi3SetBoolean", PHASES_SET, set_boolean(inst, fn, vr, nvr, values));
}

/* The types this FMU has no variables of: an empty call is fine, any value reference is unknown. */
#define NO_VARIABLES_OF(function, ctype, constness, mask)                                                            \
    fmi3Status function(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, constness ctype values[],  \
                        size_t nValues)                                                                              \
    {                                                                                                                \
        BEGIN(#function, mask);                                                                                      \
        (void)vr, (void)values, (void)nValues;                                                                       \
        if (nvr > 0) status = fmu_error(inst, fn, "this FMU has no variables of this type");                         \
        END();                                                                                                       \
    }

#define NOTHING
NO_VARIABLES_OF(fmi3GetFloat32, fmi3Float32, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3GetInt8, fmi3Int8, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3GetUInt8, fmi3UInt8, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3GetInt16, fmi3Int16, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3GetUInt16, fmi3UInt16, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3GetUInt32, fmi3UInt32, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3GetInt64, fmi3Int64, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3GetUInt64, fmi3UInt64, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3GetString, fmi3String, NOTHING, PHASES_GET)
NO_VARIABLES_OF(fmi3SetFloat32, fmi3Float32, const, PHASES_SET)
NO_VARIABLES_OF(fmi3SetInt8, fmi3Int8, const, PHASES_SET)
NO_VARIABLES_OF(fmi3SetUInt8, fmi3UInt8, const, PHASES_SET)
NO_VARIABLES_OF(fmi3SetInt16, fmi3Int16, const, PHASES_SET)
NO_VARIABLES_OF(fmi3SetUInt16, fmi3UInt16, const, PHASES_SET)
NO_VARIABLES_OF(fmi3SetUInt32, fmi3UInt32, const, PHASES_SET)
NO_VARIABLES_OF(fmi3SetInt64, fmi3Int64, const, PHASES_SET)
NO_VARIABLES_OF(fmi3SetUInt64, fmi3UInt64, const, PHASES_SET)
NO_VARIABLES_OF(fmi3SetString, fmi3String, const, PHASES_SET)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    BEGIN("fmi3GetBinary", PHASES_GET);
    (void)vr, (void)valueSizes, (void)values, (void)nValues;
    if (nvr > 0) status = fmu_error(inst, fn, "this FMU has no Binary variables");
    END();
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    BEGIN("fmi3SetBinary", PHASES_SET);
    (void)vr, (void)valueSizes, (void)values, (void)nValues;
    if (nvr > 0) status = fmu_error(inst, fn, "this FMU has no Binary variables");
    END();
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    BEGIN("fmi3GetClock", PHASES_ALIVE);
    (void)vr, (void)values;
    if (nvr > 0) status = fmu_error(inst, fn, "this FMU has no clocks");
    END();
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    BEGIN("fmi3SetClock", PHASES_ALIVE);
    (void)vr, (void)values;
    if (nvr > 0) status = fmu_error(inst, fn, "this FMU has no clocks");
    END();
}

/* ---------------------------------------------------------------- FMU state */

FMU_STATE_FUNCTIONS(fmi3Status, fmi3Instance, fmi3Byte, fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState,
                    fmi3SerializedFMUStateSize, fmi3SerializeFMUState, fmi3DeserializeFMUState)

/* ---------------------------------------------------------------- co-simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    BEGIN("fmi3EnterStepMode", 0); /* without Event Mode the FMU is in Step Mode after initialisation */
    (void)fn;
    END();
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    BEGIN("fmi3DoStep", PHASES_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    status = fmu_do_step(inst, fn, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->now.time;
    END();
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    BEGIN("fmi3GetOutputDerivatives", PHASE_STEP_COMPLETE | PHASE_TERMINATED | PHASE_ERROR);
    (void)vr, (void)nvr, (void)orders, (void)values, (void)nValues;
    status = fmu_error(inst, fn, "maxOutputDerivativeOrder is 0");
    END();
}

/* ---------------------------------------------------------------- not provided by this FMU */

/* Functions of capabilities the modelDescription declares false: fmi3Error with a message. */
#define NOT_PROVIDED(function, reason, ...)                                                                          \
    fmi3Status function(fmi3Instance instance, __VA_ARGS__)                                                          \
    {                                                                                                                \
        BEGIN(#function, PHASES_ALIVE);                                                                              \
        status = fmu_error(inst, fn, reason);                                                                        \
        END();                                                                                                       \
    }

#define NOT_PROVIDED0(function, reason)                                                                              \
    fmi3Status function(fmi3Instance instance)                                                                       \
    {                                                                                                                \
        BEGIN(#function, PHASES_ALIVE);                                                                              \
        status = fmu_error(inst, fn, reason);                                                                        \
        END();                                                                                                       \
    }

#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif

NOT_PROVIDED0(fmi3EnterEventMode, "hasEventMode is false")
NOT_PROVIDED0(fmi3EnterConfigurationMode, "this FMU has no structural parameters")
NOT_PROVIDED0(fmi3ExitConfigurationMode, "this FMU has no structural parameters")
NOT_PROVIDED0(fmi3EvaluateDiscreteStates, "providesEvaluateDiscreteStates is false")
NOT_PROVIDED0(fmi3EnterContinuousTimeMode, "this FMU supports Co-Simulation only")
NOT_PROVIDED(fmi3GetNumberOfVariableDependencies, "dependencies are in the modelDescription only",
             fmi3ValueReference valueReference, size_t *nDependencies)
NOT_PROVIDED(fmi3GetVariableDependencies, "dependencies are in the modelDescription only", fmi3ValueReference dependent,
             size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
             size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[], size_t nDependencies)
NOT_PROVIDED(fmi3GetDirectionalDerivative, "providesDirectionalDerivatives is false", const fmi3ValueReference unknowns[],
             size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
             fmi3Float64 sensitivity[], size_t nSensitivity)
NOT_PROVIDED(fmi3GetAdjointDerivative, "providesAdjointDerivatives is false", const fmi3ValueReference unknowns[],
             size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
             fmi3Float64 sensitivity[], size_t nSensitivity)
NOT_PROVIDED(fmi3GetIntervalDecimal, "this FMU has no clocks", const fmi3ValueReference vr[], size_t nvr,
             fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
NOT_PROVIDED(fmi3GetIntervalFraction, "this FMU has no clocks", const fmi3ValueReference vr[], size_t nvr,
             fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
NOT_PROVIDED(fmi3GetShiftDecimal, "this FMU has no clocks", const fmi3ValueReference vr[], size_t nvr,
             fmi3Float64 shifts[])
NOT_PROVIDED(fmi3GetShiftFraction, "this FMU has no clocks", const fmi3ValueReference vr[], size_t nvr,
             fmi3UInt64 counters[], fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3SetIntervalDecimal, "this FMU has no clocks", const fmi3ValueReference vr[], size_t nvr,
             const fmi3Float64 intervals[])
NOT_PROVIDED(fmi3SetIntervalFraction, "this FMU has no clocks", const fmi3ValueReference vr[], size_t nvr,
             const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3SetShiftDecimal, "this FMU has no clocks", const fmi3ValueReference vr[], size_t nvr,
             const fmi3Float64 shifts[])
NOT_PROVIDED(fmi3SetShiftFraction, "this FMU has no clocks", const fmi3ValueReference vr[], size_t nvr,
             const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3UpdateDiscreteStates, "hasEventMode is false", fmi3Boolean *discreteStatesNeedUpdate,
             fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
             fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
NOT_PROVIDED(fmi3CompletedIntegratorStep, "this FMU supports Co-Simulation only",
             fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
NOT_PROVIDED(fmi3SetTime, "this FMU supports Co-Simulation only", fmi3Float64 time)
NOT_PROVIDED(fmi3SetContinuousStates, "this FMU supports Co-Simulation only", const fmi3Float64 continuousStates[],
             size_t nContinuousStates)
NOT_PROVIDED(fmi3GetContinuousStateDerivatives, "this FMU supports Co-Simulation only", fmi3Float64 derivatives[],
             size_t nContinuousStates)
NOT_PROVIDED(fmi3GetEventIndicators, "this FMU supports Co-Simulation only", fmi3Float64 eventIndicators[],
             size_t nEventIndicators)
NOT_PROVIDED(fmi3GetContinuousStates, "this FMU supports Co-Simulation only", fmi3Float64 continuousStates[],
             size_t nContinuousStates)
NOT_PROVIDED(fmi3GetNominalsOfContinuousStates, "this FMU supports Co-Simulation only", fmi3Float64 nominals[],
             size_t nContinuousStates)
NOT_PROVIDED(fmi3GetNumberOfEventIndicators, "this FMU supports Co-Simulation only", size_t *nEventIndicators)
NOT_PROVIDED(fmi3GetNumberOfContinuousStates, "this FMU supports Co-Simulation only", size_t *nContinuousStates)
NOT_PROVIDED(fmi3ActivateModelPartition, "this FMU supports Co-Simulation only", fmi3ValueReference clockReference,
             fmi3Float64 activationTime)
