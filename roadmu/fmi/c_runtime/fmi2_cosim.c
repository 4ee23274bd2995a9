/* The FMI 2.0 Co-Simulation API of the project's C FMUs: a mapping onto the version-neutral core
 * of fmu_instance.c, which fmi3_cosim.c shares.
 *
 * Every function starts with BEGIN: a NULL instance is fmi2Error, and so is a call outside the
 * phases its mask allows (FMI 2.0.4 section 4.2.4, the Co-Simulation state table; the masks both
 * versions share are the PHASES_ of fmu_instance.h); it ends with END, which moves the instance to
 * the error phase on any fmi2Error (fatal on fmi2Fatal). In the error phase only the getters (for
 * debugging), the FMU-state functions, fmi2SetDebugLogging, fmi2Reset and fmi2FreeInstance are
 * allowed, as the standard says; fmi2SetFMUstate with a state taken before the error, or
 * fmi2Reset, brings the instance back. The physics or the estimator lives in the model's own
 * model.c behind the three functions of fmu_model.h.
 */
#include "fmu_instance.h"

#define MASK_fmi2SetDebugLogging PHASES_ALIVE
#define MASK_fmi2SetupExperiment PHASE_INSTANTIATED
#define MASK_fmi2EnterInitializationMode PHASE_INSTANTIATED
#define MASK_fmi2ExitInitializationMode PHASE_INITIALIZATION
#define MASK_fmi2Terminate PHASE_STEP_COMPLETE
#define MASK_fmi2Reset PHASES_ALIVE
#define MASK_fmi2GetDirectionalDerivative PHASES_GET
#define MASK_fmi2SetRealInputDerivatives PHASES_SET
#define MASK_fmi2GetRealOutputDerivatives (PHASE_STEP_COMPLETE | PHASE_TERMINATED | PHASE_ERROR)
#define MASK_fmi2CancelStep 0 /* only in stepInProgress, which never occurs */
#define MASK_STATUS (PHASE_STEP_COMPLETE | PHASE_TERMINATED | PHASE_ERROR)

#define BEGIN(function, mask) FMU_BEGIN(fmi2Status, c, function, mask)
#define END() FMU_END(fmi2Status)

static void log_to_importer(const FmuLogger *log, fmi2Status status, const char *category, const char *message)
{
    fmi2CallbackLogger logger = (fmi2CallbackLogger)log->callback;
    logger(log->environment, log->instance_name, status, category, "%s", message);
}

/* ---------------------------------------------------------------- common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    BEGIN("fmi2SetDebugLogging", MASK_fmi2SetDebugLogging);
    (void)nCategories;
    (void)categories;
    (void)fn;
    inst->log.logging_on = loggingOn;
    END();
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    FmuLogger log;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    log.sink = log_to_importer;
    log.callback = (void (*)(void))functions->logger;
    log.environment = functions->componentEnvironment;
    log.instance_name = instanceName ? instanceName : "";
    log.logging_on = loggingOn;
    if (fmuType != fmi2CoSimulation) {
        fmu_log(&log, fmi2Error, "logStatusError", "fmi2Instantiate: this FMU supports Co-Simulation only");
        return NULL;
    }
    return fmu_instantiate(2, "fmi2Instantiate", instanceName, fmuGUID, &log);
}

void fmi2FreeInstance(fmi2Component c) { fmu_free_instance((Instance *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    BEGIN("fmi2SetupExperiment", MASK_fmi2SetupExperiment);
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    status = fmu_set_start_time(inst, fn, startTime);
    END();
}

FMU_INSTANCE_FUNCTION(fmi2Status, fmi2Component, fmi2EnterInitializationMode, MASK_fmi2EnterInitializationMode,
                      fmu_enter_initialization)

FMU_INSTANCE_FUNCTION(fmi2Status, fmi2Component, fmi2ExitInitializationMode, MASK_fmi2ExitInitializationMode,
                      fmu_exit_initialization)

FMU_INSTANCE_FUNCTION(fmi2Status, fmi2Component, fmi2Terminate, MASK_fmi2Terminate, fmu_terminate)

FMU_INSTANCE_FUNCTION(fmi2Status, fmi2Component, fmi2Reset, MASK_fmi2Reset, fmu_reset)

/* ---------------------------------------------------------------- get and set */

#define GET(function, kind)                                                                                          \
    BEGIN(function, PHASES_GET);                                                                                       \
    status = fmu_get_values(inst, fn, kind, vr, nvr, value);                                                         \
    END()

#define SET(function, kind)                                                                                          \
    BEGIN(function, PHASES_SET);                                                                                       \
    status = fmu_set_values(inst, fn, kind, vr, nvr, value);                                                         \
    END()

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    GET("fmi2GetReal", VAR_REAL);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    GET("fmi2GetInteger", VAR_INTEGER);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    GET("fmi2GetBoolean", VAR_BOOLEAN);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    SET("fmi2SetReal", VAR_REAL);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    SET("fmi2SetInteger", VAR_INTEGER);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    SET("fmi2SetBoolean", VAR_BOOLEAN);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    BEGIN("fmi2GetString", PHASES_GET);
    (void)vr;
    (void)value;
    if (nvr) status = fmu_error(inst, fn, "this FMU has no String variables");
    END();
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    BEGIN("fmi2SetString", PHASES_SET);
    (void)vr;
    (void)value;
    if (nvr) status = fmu_error(inst, fn, "this FMU has no String variables");
    END();
}

/* ---------------------------------------------------------------- FMU state */

FMU_STATE_FUNCTIONS(fmi2Status, fmi2Component, fmi2Byte, fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate,
                    fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate)

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    BEGIN("fmi2GetDirectionalDerivative", MASK_fmi2GetDirectionalDerivative);
    (void)vUnknown;
    (void)nUnknown;
    (void)vKnown;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    status = fmu_error(inst, fn, "providesDirectionalDerivative is false");
    END();
}

/* ---------------------------------------------------------------- co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    BEGIN("fmi2SetRealInputDerivatives", MASK_fmi2SetRealInputDerivatives);
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    status = fmu_error(inst, fn, "canInterpolateInputs is false");
    END();
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    BEGIN("fmi2GetRealOutputDerivatives", MASK_fmi2GetRealOutputDerivatives);
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    status = fmu_error(inst, fn, "maxOutputDerivativeOrder is 0");
    END();
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    BEGIN("fmi2DoStep", PHASES_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    status = fmu_do_step(inst, fn, currentCommunicationPoint, communicationStepSize);
    END();
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    BEGIN("fmi2CancelStep", MASK_fmi2CancelStep);
    (void)fn;
    END();
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    BEGIN("fmi2GetStatus", MASK_STATUS);
    (void)s;
    (void)value;
    status = fmu_error(inst, fn, "fmi2DoStep never returns fmi2Pending, so there is no status to ask for");
    END();
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    BEGIN("fmi2GetRealStatus", MASK_STATUS);
    if (!value) status = fmu_error(inst, fn, "value must not be NULL");
    else if (s != fmi2LastSuccessfulTime) status = fmu_error(inst, fn, "only fmi2LastSuccessfulTime is available");
    else *value = inst->now.time;
    END();
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    BEGIN("fmi2GetIntegerStatus", MASK_STATUS);
    (void)s;
    (void)value;
    status = fmu_error(inst, fn, "no Integer status is available");
    END();
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    BEGIN("fmi2GetBooleanStatus", MASK_STATUS);
    if (!value) status = fmu_error(inst, fn, "value must not be NULL");
    else if (s != fmi2Terminated) status = fmu_error(inst, fn, "only fmi2Terminated is available");
    else *value = inst->now.phase == PHASE_TERMINATED;
    END();
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    BEGIN("fmi2GetStringStatus", MASK_STATUS);
    (void)s;
    (void)value;
    status = fmu_error(inst, fn, "no String status is available");
    END();
}
