#include <math.h>

#include "noise.h"

static uint64_t next(NoiseSource *source)
{
    uint64_t x = source->state;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    source->state = x;
    return x * 0x2545F4914F6CDD1DULL;
}

static double uniform_open(NoiseSource *source)
{
    /* 53 random bits in (0, 1) */
    return ((double)(next(source) >> 11) + 0.5) / 9007199254740992.0;
}

void noise_seed(NoiseSource *source, int seed)
{
    /* splitmix64 of the seed: distinct, never-zero states for neighbouring seeds */
    uint64_t z = (uint64_t)(uint32_t)seed + 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    source->state = z ? z : 0x9E3779B97F4A7C15ULL;
}

double noise_gaussian(NoiseSource *source)
{
    double u1 = uniform_open(source);
    double u2 = uniform_open(source);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

/* The grid point at or before `t` [s] (1e-6 of a period absorbs the rounding of k * step). */
static int64_t grid_point(double t) { return (int64_t)floor(t / NOISE_PERIOD + 1e-6); }

static void draw_set(SensorNoise *noise, const double sigma[NOISE_CHANNELS])
{
    int c;
    for (c = 0; c < NOISE_CHANNELS; c++) noise->z[c] = sigma[c] > 0.0 ? noise_gaussian(&noise->source) : 0.0;
}

/* Pass over one set without computing it: each sample uses two draws of the stream. */
static void skip_set(SensorNoise *noise, const double sigma[NOISE_CHANNELS])
{
    int c;
    for (c = 0; c < NOISE_CHANNELS; c++)
        if (sigma[c] > 0.0) {
            next(&noise->source);
            next(&noise->source);
        }
}

void sensor_noise_start(SensorNoise *noise, int seed, const double sigma[NOISE_CHANNELS])
{
    noise_seed(&noise->source, seed);
    draw_set(noise, sigma);
    noise->index = 0;
    noise->placed = 0;
}

void sensor_noise_at(SensorNoise *noise, double start, double t, const double sigma[NOISE_CHANNELS])
{
    int64_t target = grid_point(t), k;
    if (!noise->placed) {
        noise->index = grid_point(start);
        noise->placed = 1;
    }
    if (target <= noise->index) return;
    for (k = noise->index + 1; k < target; k++) skip_set(noise, sigma);
    draw_set(noise, sigma);
    noise->index = target;
}
