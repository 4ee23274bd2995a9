#include <math.h>
#include <string.h>

#include "sensors.h"

double sensor_quantise(double value, double resolution)
{
    return resolution > 0.0 ? resolution * floor(value / resolution + 0.5) : value;
}

/* The sample point at or before `t` [s] (1e-6 of a period absorbs the rounding of k * step). */
static int64_t sample_point(double t, double period) { return (int64_t)floor(t / period + 1e-6); }

void sensor_hold_start(SensorHold *hold, const double value[SENSOR_CHANNELS])
{
    memcpy(hold->value, value, sizeof hold->value);
    hold->index = 0;
    hold->placed = 0;
}

void sensor_hold_at(SensorHold *hold, double start, double t, double period, double value[SENSOR_CHANNELS])
{
    int64_t target;
    if (!(period > 0.0)) return;
    if (!hold->placed) {
        hold->index = sample_point(start, period);
        hold->placed = 1;
    }
    target = sample_point(t, period);
    if (target > hold->index) {
        memcpy(hold->value, value, sizeof hold->value);
        hold->index = target;
    } else {
        memcpy(value, hold->value, sizeof hold->value);
    }
}
