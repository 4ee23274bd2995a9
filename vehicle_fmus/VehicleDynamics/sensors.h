/* Sensor behaviour beyond noise: wheel-speed quantisation and signals sampled and held at a bus period.
 *
 * Quantisation: a wheel-speed signal of resolution `omega_resolution` [rad/s] reads the multiple of it
 * nearest to the (noisy) speed, as an encoder's edge count per period or a fixed-point bus signal does.
 * Sample and hold: with `sensor_period` > 0 the measured signals (vx, omega_*, p_*) are sampled at the
 * times k * sensor_period of simulation time (each sample taken at the first communication point at
 * or after it) and held in between, as signals that reach the estimator over a bus (CAN at 10-20 ms).
 * Plain data, so the FMU state (a byte copy) restores the held samples too.
 */
#ifndef SENSORS_H
#define SENSORS_H

#include <stdint.h>

#include "noise.h"

#define SENSOR_CHANNELS NOISE_CHANNELS /* vx, then omega and p of each wheel, noise.h's order */

typedef struct {
    double value[SENSOR_CHANNELS]; /* the held samples */
    int64_t index;                 /* the sample point k of value */
    int placed;                    /* 0 until the first step tells which sample point value belongs to */
} SensorHold;

/* `value` [rad/s] on a grid of `resolution` [rad/s] (0: unchanged). */
double sensor_quantise(double value, double resolution);

/* Start holding `value` (the signals at the start). */
void sensor_hold_start(SensorHold *hold, const double value[SENSOR_CHANNELS]);

/* The signals to output at time `t` [s] of a step that began at `start` [s]: `value` (the fresh
 * measurement) when t passed a new sample point of `period` [s] (or period <= 0), else the held
 * samples, copied into `value`. */
void sensor_hold_at(SensorHold *hold, double start, double t, double period, double value[SENSOR_CHANNELS]);

#endif
