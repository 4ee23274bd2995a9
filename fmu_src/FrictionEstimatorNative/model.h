/* FrictionEstimatorNative: the variables (generated from the FrictionEstimator's interface.toml)
 * and the estimator state. Plain data only: the FMU state is a byte copy of ModelData. */
#ifndef FRICTIONESTIMATORNATIVE_MODEL_H
#define FRICTIONESTIMATORNATIVE_MODEL_H

#include "estimator.h"
#include "variables.h"

typedef struct {
    ModelVariables var;
    Estimator estimator;
} ModelData;

#endif
