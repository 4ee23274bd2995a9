/* friction_floor.py FrictionFloor: per wheel, the friction used over the last second of braking, and
 * the floor it puts under the estimate (input set 7). */
#ifndef FRICTION_FLOOR_H
#define FRICTION_FLOOR_H

#include "estimator_constants.h"

typedef struct {
    int active;                              /* 1 with the physics input set */
    int block_samples;                       /* grid samples per block */
    int hold_samples;                        /* buffer_length: settling after a saturation, persistence */
    double evidence[N_WHEELS][FLOOR_BLOCKS]; /* [1] block floors, the newest first */
    int age;                                 /* grid samples in the newest block */
    int settle[N_WHEELS];                    /* grid samples left without evidence after a saturation */
    int runs[N_WHEELS][2];                   /* refreshed samples in a row beyond the ice band, beyond snow */
    int armed;                               /* a braking is in progress */
    double floors[N_WHEELS];                 /* [1] each wheel's floor at the last sample (0: none) */
} FrictionFloor;

void friction_floor_init(FrictionFloor *floor, int active, double sample_time, int buffer_length);

/* friction_floor.py block_samples: grid samples per block of FLOOR_WINDOW / FLOOR_BLOCKS (at least one). */
int friction_block_samples(double sample_time);

/* friction_floor.py age_blocks: one more grid sample of `evidence` (FLOOR_BLOCKS values per wheel, the
 * newest first) whose newest block holds `age` samples; every `samples` grid samples the oldest blocks
 * give way to empty (0) ones. Returns the new age (the friction ceiling ages its evidence the same way). */
int friction_blocks_age(double evidence[N_WHEELS][FLOOR_BLOCKS], int age, int samples);

/* FrictionFloor.apply: take this grid sample's evidence (the feature rows of the updated wheels) and
 * write into `published` the estimates `mu` raised to each wheel's floor (kept in `floors` for the road
 * memory). */
void friction_floor_apply(FrictionFloor *floor, const double mu[N_WHEELS], int braking,
                          const double (*features)[N_FEATURES], const int updated[N_WHEELS],
                          double published[N_WHEELS]);

#endif
