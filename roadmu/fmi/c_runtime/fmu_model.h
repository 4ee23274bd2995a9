/* The contract between the FMI layers of the C runtime (fmi2_cosim.c, fmi3_cosim.c, both on the
 * version-neutral core fmu_instance.c) and a model.
 *
 * Each C FMU provides a "model.h" that includes its generated "variables.h", defines
 * ModelData (plain data only, no pointers: the FMU state is a byte copy of it) with a
 * ModelVariables member named `var`, and implements the three functions below. The contract
 * speaks fmi2Status, whose numbering (OK, Warning, Discard, Error, Fatal = 0..4) FMI 3's
 * fmi3Status shares, so one model.c serves both FMI versions.
 */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include "fmi2Functions.h"

typedef struct FmuLogger FmuLogger;

/* How an FMI layer hands one formatted message to the importer's logger. */
typedef void (*FmuLogSink)(const FmuLogger *log, fmi2Status status, const char *category, const char *message);

struct FmuLogger {
    FmuLogSink sink;
    /* The importer's callback as the layer received it (fmi2CallbackLogger or
     * fmi3LogMessageCallback); only the layer's own sink casts it back and calls it. */
    void (*callback)(void);
    void *environment;
    const char *instance_name;
    int logging_on;
};

/* printf-style message to the importer's logger (always for warnings and errors). */
void fmu_log(const FmuLogger *log, fmi2Status status, const char *category, const char *format, ...);

#include "model.h"

/* Set every variable to its start value and clear the internal state. */
void model_reset(ModelData *model);

/* Check the parameters and compute the initial state and outputs (fmi2ExitInitializationMode).
 * Returns fmi2Error, after logging which parameter is wrong, if the model cannot start. */
fmi2Status model_initialize(ModelData *model, const FmuLogger *log);

/* Advance the model from `time` by `step` seconds. */
fmi2Status model_do_step(ModelData *model, double time, double step, const FmuLogger *log);

#endif /* FMU_MODEL_H */
