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
