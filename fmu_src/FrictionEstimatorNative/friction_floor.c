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

void friction_floor_init(FrictionFloor *floor, int active, double sample_time, int buffer_length)
{
    const double blocks = nearbyint(FLOOR_WINDOW / FLOOR_BLOCKS / sample_time); /* Python's round */
    floor->active = active;
    floor->block_samples = blocks > 1.0 ? (int)blocks : 1;
    floor->hold_samples = buffer_length;
    clear(floor);
}

/* FrictionFloor._age_blocks: every block_samples grid samples the oldest block floors give way. */
static void age_blocks(FrictionFloor *floor)
{
    int i, b;
    floor->age++;
    if (floor->age < floor->block_samples) return;
    floor->age = 0;
    for (i = 0; i < N_WHEELS; i++) {
        for (b = FLOOR_BLOCKS - 1; b > 0; b--) floor->evidence[i][b] = floor->evidence[i][b - 1];
        floor->evidence[i][0] = 0.0;
    }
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
    age_blocks(floor);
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
