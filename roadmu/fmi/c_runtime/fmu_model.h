/* The contract between the generic FMI 2 Co-Simulation wrapper (fmi2_cosim.c) and a model.
 *
 * Each C FMU provides a "model.h" that includes its generated "variables.h", defines
 * ModelData (plain data only, no pointers: the FMU state is a byte copy of it) with a
 * ModelVariables member named `var`, and implements the three functions below.
 */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include "fmi2Functions.h"

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    const char *instance_name;
    int logging_on;
} FmuLogger;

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
