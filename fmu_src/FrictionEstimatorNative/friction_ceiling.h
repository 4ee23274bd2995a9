/* friction_ceiling.py FrictionCeiling: per wheel, whether its axle slipped far at little used friction
 * in the last second of braking, and the ice ceiling that puts over the estimate (input set 7). */
#ifndef FRICTION_CEILING_H
#define FRICTION_CEILING_H

#include "estimator_constants.h"
#include "friction_floor.h"

typedef struct {
    int active;                           /* 1 with the physics input set */
    int block_samples;                    /* grid samples per block */
    int hold_samples;                     /* buffer_length: the persistence */
    double evidence[N_WHEELS][FLOOR_BLOCKS]; /* per wheel: evidence (1) in each block, the newest first */
    int age;                              /* grid samples in the newest block */
    int runs[N_WHEELS];                   /* refreshed samples in a row with the wheel's axle slipping */
    int slipping[N_WHEELS];               /* the wheel's last refreshed sample slipped far at little friction */
    int armed;                            /* a braking is in progress */
    int capped[N_WHEELS];                 /* each wheel held at the ceiling at the last sample */
} FrictionCeiling;

void friction_ceiling_init(FrictionCeiling *ceiling, int active, double sample_time, int buffer_length);

/* FrictionCeiling.apply: take this grid sample's evidence (the feature rows of the updated wheels) and
 * lower `mu` in place to the ceiling where a wheel has evidence (`capped` says which). */
void friction_ceiling_apply(FrictionCeiling *ceiling, double mu[N_WHEELS], int braking,
                            const double (*features)[N_FEATURES], const int updated[N_WHEELS]);

#endif
