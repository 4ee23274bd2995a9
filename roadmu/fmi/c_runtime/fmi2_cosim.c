/* Generic FMI 2.0 Co-Simulation wrapper shared by the project's C FMUs.
 *
 * It owns the FMI state machine, get/set by value reference through the generated VARIABLES
 * table, input checks (NaN/Inf rejected, declared min/max enforced with a warning), logging
 * and FMU state get/set/serialisation (a byte copy of ModelData). The physics or the estimator
 * lives in the model's own model.c behind the three functions of fmu_model.h.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_model.h"

#ifndef MODEL_GUID
#error "MODEL_GUID must be defined by the build (it is the modelDescription's guid)"
#endif

typedef enum { PHASE_INSTANTIATED, PHASE_INITIALIZATION, PHASE_STEPPING, PHASE_TERMINATED, PHASE_ERROR } Phase;

typedef struct {
    ModelData model;
    double time;
    Phase phase;
} Snapshot;

typedef struct {
    Snapshot now;
    FmuLogger log;
    fmi2CallbackFunctions callbacks;
    char *instance_name;
} Instance;

#define SERIAL_MAGIC 0x524d5531u /* "RMU1" */

typedef struct {
    unsigned int magic;
    unsigned int size;
    char guid[64];
} SerialHeader;

void fmu_log(const FmuLogger *log, fmi2Status status, const char *category, const char *format, ...)
{
    char message[1024];
    va_list args;
    if (!log || !log->logger) return;
    if (!log->logging_on && status == fmi2OK) return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    log->logger(log->environment, log->instance_name, status, category, "%s", message);
}

static fmi2Status fail(Instance *inst, const char *function, const char *format, const char *detail)
{
    char message[512];
    snprintf(message, sizeof message, format, detail);
    fmu_log(&inst->log, fmi2Error, "logStatusError", "%s: %s", function, message);
    return fmi2Error;
}

static fmi2Status worst(fmi2Status a, fmi2Status b) { return a > b ? a : b; }

static void *value_address(Instance *inst, const VariableInfo *info)
{
    return (char *)&inst->now.model.var + info->offset;
}

/* ---------------------------------------------------------------- common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    (void)nCategories;
    (void)categories;
    ((Instance *)c)->log.logging_on = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: this FMU supports Co-Simulation only");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: GUID %s does not match this binary (%s)", fmuGUID ? fmuGUID : "(null)",
                          MODEL_GUID);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->instance_name = (char *)malloc(strlen(instanceName ? instanceName : "") + 1);
    if (!inst->instance_name) {
        free(inst);
        return NULL;
    }
    strcpy(inst->instance_name, instanceName ? instanceName : "");
    inst->callbacks = *functions;
    inst->log.logger = functions->logger;
    inst->log.environment = functions->componentEnvironment;
    inst->log.instance_name = inst->instance_name;
    inst->log.logging_on = loggingOn;
    model_reset(&inst->now.model);
    inst->now.phase = PHASE_INSTANTIATED;
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (!inst) return;
    free(inst->instance_name);
    free(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = (Instance *)c;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (inst->now.phase != PHASE_INSTANTIATED)
        return fail(inst, "fmi2SetupExperiment", "%s", "only allowed after fmi2Instantiate");
    inst->now.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst->now.phase != PHASE_INSTANTIATED)
        return fail(inst, "fmi2EnterInitializationMode", "%s", "only allowed after fmi2Instantiate");
    inst->now.phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    fmi2Status status;
    if (inst->now.phase != PHASE_INITIALIZATION)
        return fail(inst, "fmi2ExitInitializationMode", "%s", "only allowed in initialization mode");
    status = model_initialize(&inst->now.model, &inst->log);
    inst->now.phase = status == fmi2Error || status == fmi2Fatal ? PHASE_ERROR : PHASE_STEPPING;
    return status;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ((Instance *)c)->now.phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    memset(&inst->now, 0, sizeof inst->now);
    model_reset(&inst->now.model);
    inst->now.phase = PHASE_INSTANTIATED;
    return fmi2OK;
}

/* ---------------------------------------------------------------- get and set */

static const VariableInfo *lookup(Instance *inst, const char *function, fmi2ValueReference vr, VariableKind kind)
{
    char detail[64];
    if (vr >= N_VARIABLES || VARIABLES[vr].kind != kind) {
        snprintf(detail, sizeof detail, "%u", (unsigned)vr);
        fail(inst, function, "no variable of this type has value reference %s", detail);
        return NULL;
    }
    return &VARIABLES[vr];
}

static fmi2Status check_settable(Instance *inst, const char *function, const VariableInfo *info)
{
    if (info->causality == CAUSALITY_OUTPUT || info->causality == CAUSALITY_LOCAL)
        return fail(inst, function, "%s is not settable", info->name);
    if (info->causality == CAUSALITY_PARAMETER && inst->now.phase != PHASE_INSTANTIATED &&
        inst->now.phase != PHASE_INITIALIZATION)
        return fail(inst, function, "parameter %s can only be set before initialization ends", info->name);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        const VariableInfo *info = lookup(inst, "fmi2GetReal", vr[i], VAR_REAL);
        if (!info) return fmi2Error;
        value[i] = *(double *)value_address(inst, info);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        const VariableInfo *info = lookup(inst, "fmi2GetInteger", vr[i], VAR_INTEGER);
        if (!info) return fmi2Error;
        value[i] = *(int *)value_address(inst, info);
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        const VariableInfo *info = lookup(inst, "fmi2GetBoolean", vr[i], VAR_BOOLEAN);
        if (!info) return fmi2Error;
        value[i] = *(int *)value_address(inst, info) ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)vr;
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail((Instance *)c, "fmi2GetString", "%s", "this FMU has no String variables");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    fmi2Status status = fmi2OK;
    size_t i;
    for (i = 0; i < nvr; i++) {
        const VariableInfo *info = lookup(inst, "fmi2SetReal", vr[i], VAR_REAL);
        double v = value[i];
        if (!info) return fmi2Error;
        if (check_settable(inst, "fmi2SetReal", info) != fmi2OK) return fmi2Error;
#ifdef MODEL_ACCEPTS_NONFINITE_INPUTS
        /* The model checks its inputs itself (flags, warns and holds its outputs on bad values). */
        if (!isfinite(v) && info->causality == CAUSALITY_INPUT) {
            *(double *)value_address(inst, info) = v;
            continue;
        }
#endif
        if (!isfinite(v)) {
            /* Keep the previous value: a NaN must never reach the outputs. */
            fmu_log(&inst->log, fmi2Error, "logStatusError", "fmi2SetReal: %s = %g is not finite; value rejected",
                    info->name, v);
            status = fmi2Error;
            continue;
        }
        if (info->causality == CAUSALITY_INPUT && info->has_min && v < info->min) {
            fmu_log(&inst->log, fmi2Warning, "logStatusWarning", "fmi2SetReal: %s = %g below its minimum %g; clipped",
                    info->name, v, info->min);
            v = info->min;
            status = worst(status, fmi2Warning);
        }
        if (info->causality == CAUSALITY_INPUT && info->has_max && v > info->max) {
            fmu_log(&inst->log, fmi2Warning, "logStatusWarning", "fmi2SetReal: %s = %g above its maximum %g; clipped",
                    info->name, v, info->max);
            v = info->max;
            status = worst(status, fmi2Warning);
        }
        *(double *)value_address(inst, info) = v;
    }
    return status;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        const VariableInfo *info = lookup(inst, "fmi2SetInteger", vr[i], VAR_INTEGER);
        if (!info) return fmi2Error;
        if (check_settable(inst, "fmi2SetInteger", info) != fmi2OK) return fmi2Error;
        *(int *)value_address(inst, info) = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        const VariableInfo *info = lookup(inst, "fmi2SetBoolean", vr[i], VAR_BOOLEAN);
        if (!info) return fmi2Error;
        if (check_settable(inst, "fmi2SetBoolean", info) != fmi2OK) return fmi2Error;
        *(int *)value_address(inst, info) = value[i] ? 1 : 0;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)vr;
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail((Instance *)c, "fmi2SetString", "%s", "this FMU has no String variables");
}

/* ---------------------------------------------------------------- FMU state */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Instance *inst = (Instance *)c;
    Snapshot *copy = (Snapshot *)(*state ? *state : malloc(sizeof(Snapshot)));
    if (!copy) return fail(inst, "fmi2GetFMUstate", "%s", "out of memory");
    *copy = inst->now;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    Instance *inst = (Instance *)c;
    if (!state) return fail(inst, "fmi2SetFMUstate", "%s", "null state");
    inst->now = *(Snapshot *)state;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    (void)c;
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    (void)c;
    (void)state;
    *size = sizeof(SerialHeader) + sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Instance *inst = (Instance *)c;
    SerialHeader header;
    if (size < sizeof header + sizeof(Snapshot))
        return fail(inst, "fmi2SerializeFMUstate", "%s", "buffer too small");
    memset(&header, 0, sizeof header);
    header.magic = SERIAL_MAGIC;
    header.size = (unsigned)sizeof(Snapshot);
    strncpy(header.guid, MODEL_GUID, sizeof header.guid - 1);
    memcpy(bytes, &header, sizeof header);
    memcpy(bytes + sizeof header, state, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    Instance *inst = (Instance *)c;
    SerialHeader header;
    Snapshot *copy;
    if (size != sizeof header + sizeof(Snapshot))
        return fail(inst, "fmi2DeSerializeFMUstate", "%s", "serialized state has the wrong size");
    memcpy(&header, bytes, sizeof header);
    if (header.magic != SERIAL_MAGIC || header.size != sizeof(Snapshot) || strcmp(header.guid, MODEL_GUID) != 0)
        return fail(inst, "fmi2DeSerializeFMUstate", "%s", "serialized state belongs to another FMU or build");
    copy = (Snapshot *)(*state ? *state : malloc(sizeof(Snapshot)));
    if (!copy) return fail(inst, "fmi2DeSerializeFMUstate", "%s", "out of memory");
    memcpy(copy, bytes + sizeof header, sizeof(Snapshot));
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown;
    (void)nUnknown;
    (void)vKnown;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return fail((Instance *)c, "fmi2GetDirectionalDerivative", "%s", "not provided");
}

/* ---------------------------------------------------------------- co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return fail((Instance *)c, "fmi2SetRealInputDerivatives", "%s", "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return fail((Instance *)c, "fmi2GetRealOutputDerivatives", "%s", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    fmi2Status status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst->now.phase != PHASE_STEPPING)
        return fail(inst, "fmi2DoStep", "%s",
                    inst->now.phase == PHASE_ERROR ? "the FMU is in error state (see earlier messages)"
                                                   : "only allowed after initialization");
    if (!(communicationStepSize > 0.0) || !isfinite(communicationStepSize))
        return fail(inst, "fmi2DoStep", "%s", "the communication step size must be positive");
    status = model_do_step(&inst->now.model, currentCommunicationPoint, communicationStepSize, &inst->log);
    inst->now.time = currentCommunicationPoint + communicationStepSize;
    if (status == fmi2Error || status == fmi2Fatal) inst->now.phase = PHASE_ERROR;
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return fail((Instance *)c, "fmi2CancelStep", "%s", "fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    return fail((Instance *)c, "fmi2GetStatus", "%s", "asynchronous stepping is not supported");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = (Instance *)c;
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->now.time;
        return fmi2OK;
    }
    return fail(inst, "fmi2GetRealStatus", "%s", "only fmi2LastSuccessfulTime is available");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    return fail((Instance *)c, "fmi2GetIntegerStatus", "%s", "not available");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *inst = (Instance *)c;
    if (s == fmi2Terminated) {
        *value = inst->now.phase == PHASE_TERMINATED;
        return fmi2OK;
    }
    return fail(inst, "fmi2GetBooleanStatus", "%s", "only fmi2Terminated is available");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    return fail((Instance *)c, "fmi2GetStringStatus", "%s", "not available");
}
