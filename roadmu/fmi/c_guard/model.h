/* The guard's side of the C runtime's model contract (fmu_model.h): the guard has no model of its own,
 * only the interface's variables, whose copy in ModelData lets the runtime check every value
 * reference, type and causality as it does for a C FMU. The values that count are the Python slave's.
 *
 * Inputs are the Python slave's business (it flags and warns on non-finite values itself), so a NaN
 * or infinite input is passed through as the native estimator passes it to its model; a parameter
 * must still be finite.
 */
#ifndef GUARD_MODEL_H
#define GUARD_MODEL_H

#include "variables.h" /* generated from the FMU's interface.toml */

#define MODEL_ACCEPTS_NONFINITE_INPUTS 1

typedef struct {
    ModelVariables var;
} ModelData;

#endif /* GUARD_MODEL_H */
