/* Input set 7's friction floor, statement for statement as friction_floor.py (whose docstring records
 * the rule and how it was chosen): a wheel that has just used more friction than a road class allows
 * is not on that class. */
#include "friction_floor.h"

#include <math.h>

/* FrictionFloor.clear: forget every wheel's evidence (a braking ended). */
static void clear(FrictionFloor *floor)
{
    int i, b;
    for (i = 0; i < N_WHEELS; i++) {
        for (b = 0; b < FLOOR_BLOCKS; b++) floor->evidence[i][b] = 0.0;
        floor->settle[i] = 0;
        floor->runs[i][0] = floor->runs[i][1] = 0;
    }
    floor->age = 0;
    floor->armed = 0;
}

int friction_block_samples(double sample_time)
{
    const double blocks = nearbyint(FLOOR_WINDOW / FLOOR_BLOCKS / sample_time); /* Python's round */
    return blocks > 1.0 ? (int)blocks : 1;
}

int friction_blocks_age(double evidence[N_WHEELS][FLOOR_BLOCKS], int age, int samples)
{
    int i, b;
    if (++age < samples) return age;
    for (i = 0; i < N_WHEELS; i++) {
        for (b = FLOOR_BLOCKS - 1; b > 0; b--) evidence[i][b] = evidence[i][b - 1];
        evidence[i][0] = 0.0;
    }
    return 0;
}

void friction_floor_init(FrictionFloor *floor, int active, double sample_time, int buffer_length)
{
    floor->active = active;
    floor->block_samples = friction_block_samples(sample_time);
    floor->hold_samples = buffer_length;
    clear(floor);
}

/* FrictionFloor._take: a refreshed sample of wheel i; its saturation or lock drops the evidence, else its
 * used friction counts once it has lasted hold_samples refreshed samples in a row. */
static void take(FrictionFloor *floor, int i, const double row[N_FEATURES])
{
    const double used = row[FEATURE_MU_USED];
    double value;
    int b;
    if (row[FEATURE_BRAKE_NORM] - used > FLOOR_SATURATION_MARGIN || row[FEATURE_SLIP] > FLOOR_LOCK_SLIP) {
        for (b = 0; b < FLOOR_BLOCKS; b++) floor->evidence[i][b] = 0.0;
        floor->settle[i] = floor->hold_samples;
        floor->runs[i][0] = floor->runs[i][1] = 0;
        return;
    }
    if (floor->settle[i]) return;
    floor->runs[i][0] = used >= ROAD_ICE_MAX ? floor->runs[i][0] + 1 : 0;
    floor->runs[i][1] = used >= ROAD_SNOW_MAX ? floor->runs[i][1] + 1 : 0;
    if (floor->runs[i][1] >= floor->hold_samples)
        value = REFERENCE_MU_ASPHALT;
    else if (floor->runs[i][0] >= floor->hold_samples)
        value = REFERENCE_MU_SNOW;
    else
        return;
    if (value > floor->evidence[i][0]) floor->evidence[i][0] = value;
}

void friction_floor_apply(FrictionFloor *floor, const double mu[N_WHEELS], int braking,
                          const double (*features)[N_FEATURES], const int updated[N_WHEELS],
                          double published[N_WHEELS])
{
    int i, b;
    for (i = 0; i < N_WHEELS; i++) {
        published[i] = mu[i];
        floor->floors[i] = 0.0;
    }
    if (!floor->active) return;
    if (!braking) {
        if (floor->armed) clear(floor);
        return;
    }
    floor->armed = 1;
    floor->age = friction_blocks_age(floor->evidence, floor->age, floor->block_samples);
    for (i = 0; i < N_WHEELS; i++) {
        double value;
        if (floor->settle[i]) floor->settle[i]--;
        if (updated[i]) take(floor, i, features[i]);
        value = floor->evidence[i][0];
        for (b = 1; b < FLOOR_BLOCKS; b++)
            if (floor->evidence[i][b] > value) value = floor->evidence[i][b];
        floor->floors[i] = value;
        if (value > published[i]) published[i] = value;
    }
}
