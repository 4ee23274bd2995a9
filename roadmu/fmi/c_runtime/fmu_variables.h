/* Description of one FMI scalar variable, as the generated variables.h tables it. */
#ifndef FMU_VARIABLES_H
#define FMU_VARIABLES_H

#include <stddef.h>

typedef enum { VAR_REAL, VAR_INTEGER, VAR_BOOLEAN } VariableKind;
typedef enum { CAUSALITY_INPUT, CAUSALITY_OUTPUT, CAUSALITY_PARAMETER, CAUSALITY_LOCAL } VariableCausality;

typedef struct {
    const char *name;
    VariableKind kind;
    VariableCausality causality;
    size_t offset;      /* offset of the value inside ModelVariables */
    int has_min;
    double min;
    int has_max;
    double max;
} VariableInfo;

#endif /* FMU_VARIABLES_H */
