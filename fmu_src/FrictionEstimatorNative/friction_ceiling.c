/* Input set 7's friction ceiling, statement for statement as friction_ceiling.py (whose docstring
 * records the rule and how it was chosen): an axle whose wheels slip far while using little friction
 * is on ice. */
#include "friction_ceiling.h"

static const int AXLE_MATE[N_WHEELS] = {1, 0, 3, 2}; /* fl <-> fr, rl <-> rr */

/* FrictionCeiling.clear: forget every wheel's evidence (a braking ended). */
static void clear(FrictionCeiling *ceiling)
{
    int i, b;
    for (i = 0; i < N_WHEELS; i++) {
        for (b = 0; b < FLOOR_BLOCKS; b++) ceiling->evidence[i][b] = 0.0;
        ceiling->runs[i] = 0;
        ceiling->slipping[i] = 0;
    }
    ceiling->age = 0;
    ceiling->armed = 0;
}

void friction_ceiling_init(FrictionCeiling *ceiling, int active, double sample_time, int buffer_length)
{
    int i;
    ceiling->active = active;
    ceiling->block_samples = friction_block_samples(sample_time);
    ceiling->hold_samples = buffer_length;
    for (i = 0; i < N_WHEELS; i++) ceiling->capped[i] = 0;
    clear(ceiling);
}

/* FrictionCeiling._take: evidence once wheel i and its axle mate have slipped far at little friction on
 * hold_samples of its refreshed samples in a row. */
static void take(FrictionCeiling *ceiling, int i)
{
    ceiling->runs[i] = ceiling->slipping[i] && ceiling->slipping[AXLE_MATE[i]] ? ceiling->runs[i] + 1 : 0;
    if (ceiling->runs[i] >= ceiling->hold_samples) ceiling->evidence[i][0] = 1.0;
}

void friction_ceiling_apply(FrictionCeiling *ceiling, double mu[N_WHEELS], int braking,
                            const double (*features)[N_FEATURES], const int updated[N_WHEELS])
{
    int i, b;
    for (i = 0; i < N_WHEELS; i++) ceiling->capped[i] = 0;
    if (!ceiling->active) return;
    if (!braking) {
        if (ceiling->armed) clear(ceiling);
        return;
    }
    ceiling->armed = 1;
    ceiling->age = friction_blocks_age(ceiling->evidence, ceiling->age, ceiling->block_samples);
    for (i = 0; i < N_WHEELS; i++)
        if (updated[i])
            ceiling->slipping[i] = features[i][FEATURE_SLIP_ADAPTED] >= CEILING_SLIP_SATURATED &&
                                   features[i][FEATURE_MU_USED] < ROAD_ICE_MAX;
    for (i = 0; i < N_WHEELS; i++) {
        if (updated[i]) take(ceiling, i);
        for (b = 0; b < FLOOR_BLOCKS; b++) ceiling->capped[i] |= ceiling->evidence[i][b] > 0.0;
        if (ceiling->capped[i] && mu[i] > CEILING_MU) mu[i] = CEILING_MU;
    }
}
