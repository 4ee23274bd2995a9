/* Reproducible Gaussian sensor noise on a fixed time grid.
 *
 * The generator is xorshift64* with Box-Muller. The sensors are sampled at NOISE_PERIOD (1 kHz): every
 * grid point k*NOISE_PERIOD of simulation time has one set of standard-normal samples, drawn in a fixed
 * order from the seeded stream (set k is the k-th set drawn), and a measured output at time t carries
 * the set of the last grid point at or before t. So the noise at a time is a function of the seed and
 * the time alone, not of the communication steps that reached it: a vehicle stepped at 7 ms shows at
 * t = 7 ms the noise the 1 ms run shows there, and at 1 ms steps each step draws exactly one set, as the
 * generator did before it was put on the grid. Plain data, so the FMU state (a byte copy) restores the
 * noise too.
 */
#ifndef NOISE_H
#define NOISE_H

#include <stdint.h>

#define NOISE_PERIOD 1e-3 /* [s] the sensors' sample period: the grid the noise is drawn on */
#define NOISE_CHANNELS 9  /* vx, then omega and p of each wheel, in the order they are drawn */

typedef struct {
    uint64_t state;
} NoiseSource;

typedef struct {
    NoiseSource source;
    double z[NOISE_CHANNELS]; /* the held standard-normal samples of grid point `index` (0: no noise) */
    int64_t index;            /* the grid point of z */
    int placed;               /* 0 until the first step tells which grid point z belongs to */
} SensorNoise;

void noise_seed(NoiseSource *source, int seed);

/* A standard-normal sample. */
double noise_gaussian(NoiseSource *source);

/* Seed the stream and draw the set of the start time: channel c gets a sample only where
 * sigma[c] > 0 (the others stay 0 and draw nothing). */
void sensor_noise_start(SensorNoise *noise, int seed, const double sigma[NOISE_CHANNELS]);

/* Move the held set to the grid point of time `t` [s]: skip the sets of the grid points passed over
 * and draw that point's set; hold it when `t` is still on the same grid point (steps shorter than
 * NOISE_PERIOD) or earlier. `start` [s] is the step's start time, which places the set drawn at the
 * start on the grid at the first step. */
void sensor_noise_at(SensorNoise *noise, double start, double t, const double sigma[NOISE_CHANNELS]);

#endif
