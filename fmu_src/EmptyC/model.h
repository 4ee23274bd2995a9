#ifndef EMPTYC_MODEL_H
#define EMPTYC_MODEL_H

#include "variables.h"

typedef struct {
    ModelVariables var;
} ModelData;

#endif
