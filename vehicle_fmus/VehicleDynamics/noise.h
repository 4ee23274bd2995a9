/* Reproducible Gaussian sensor noise: xorshift64* generator with Box-Muller. Plain data, so the
 * FMU state (a byte copy) restores the noise sequence too. */
#ifndef NOISE_H
#define NOISE_H

#include <stdint.h>

typedef struct {
    uint64_t state;
} NoiseSource;

void noise_seed(NoiseSource *source, int seed);

/* A standard-normal sample. */
double noise_gaussian(NoiseSource *source);

#endif
