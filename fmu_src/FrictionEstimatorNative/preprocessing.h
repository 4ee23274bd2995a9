/* The paper's pre-processing, eq. 1-4, as a streaming per-sample feature extractor (mirrors
 * fmu_src/estimator/features.py, whose module docstring documents every choice: the text's meaning
 * of eq. 2-3 (means of slip and pressure), the fixed sample grid, continuously running buffers,
 * braking onset and end, the window max(0.2 km/h, estimate_min_speed) < vx < 0.99 V0, the slip
 * denominator floor).
 *
 * Per wheel the features are, in this order: V0 [m/s], dVx [m/s2], slip [1], mass [kg],
 * P [bar], dP [bar/s], then the physics features of physics.py: mu_used, brake_norm, slip_slope,
 * slip_adapted [1] (the slip relative to the wheel's free-rolling slip, free_rolling.py).
 * The 4-, 5- and 6-input classifiers use the first 4, 5 or 6, input set 7 all ten.
 */
#ifndef PREPROCESSING_H
#define PREPROCESSING_H

#include "estimator_constants.h"

typedef struct {
    double wheel_radius;             /* [m] */
    int buffer_length;               /* the paper's N, 2..BUFFER_LENGTH_MAX */
    double sample_time;              /* [s] period of the buffer pushes */
    double brake_pressure_threshold; /* [bar] */
    double brake_release_time;       /* [s] */
    double estimate_min_speed;       /* [m/s] features held below this speed */
    /* The rest of the vehicle calibration (calibration.py). */
    double wheel_inertia;            /* [kg.m2] */
    double brake_gain_front;         /* [N.m/bar] */
    double brake_gain_rear;          /* [N.m/bar] */
    double wheelbase;                /* [m] */
    double cg_to_front;              /* [m] */
    double cg_height;                /* [m] */
} FeatureParams;

/* Plain data (no pointers): the FMU state is a byte copy of it. */
typedef struct {
    double t0;                /* [s] origin of the sample grid (time of the first update); NaN before */
    long long sample_index;   /* grid index of the last pushed sample; -1 before */
    double prev_t, prev_vx, prev_p[N_WHEELS], prev_omega[N_WHEELS];
    int prev_ok[N_WHEELS];
    /* Circular buffer, N rows of dVx, slip[4], P[4], dP[4], domega[4]; row `head` is overwritten next. */
    double buffer[BUFFER_LENGTH_MAX][N_BUFFER_COLUMNS];
    int head;
    int clean[N_WHEELS];      /* newest buffer entries built from usable samples only (<= N) */
    int braking;
    double v0;                /* [m/s] vx at the braking onset */
    double release_since;     /* [s] since when every pressure is below the threshold; NaN: not */
    double features[N_WHEELS][N_FEATURES]; /* current, possibly held, features */
    int published[N_WHEELS];  /* wheels that got features during the current braking */
    int updated[N_WHEELS];    /* wheels whose features the last update refreshed */
    int any_updated;
    double slip_offset[N_WHEELS]; /* [1] free-rolling slip per wheel (free_rolling.py) */
    int offset_count[N_WHEELS];   /* samples in its running mean (<= the memory) */
} FeatureState;

void features_reset(FeatureState *state);

/* Feed one sanitised sample at time t [s]; return 1 if it entered the buffers (a grid point).
 * vx [m/s], omega [rad/s], pressure [bar], mass [kg]; wheel_ok marks the usable wheels. */
/* features.py FeatureExtractor.due / skip: does a sample at t enter the buffers; a call between grid
 * points refreshes nothing. */
int features_due(const FeatureState *state, const FeatureParams *params, double t);
void features_skip(FeatureState *state);

int features_update(FeatureState *state, const FeatureParams *params, double t, double vx,
                    const double omega[N_WHEELS], const double pressure[N_WHEELS], double mass,
                    const int wheel_ok[N_WHEELS]);

#endif /* PREPROCESSING_H */
