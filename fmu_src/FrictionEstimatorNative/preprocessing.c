/* Eq. 1-4, statement for statement as features.py (FeatureExtractor.update, _push, _track_braking):
 * the decisions (grid index, window, braking onset and end) use the same double operations in the
 * same order, so they switch at exactly the same samples as the Python estimator. */
#include <math.h>

#include "preprocessing.h"

void features_reset(FeatureState *state)
{
    int i, j;
    state->t0 = NAN;
    state->sample_index = -1;
    state->prev_t = NAN;
    state->prev_vx = 0.0;
    state->head = 0;
    state->braking = 0;
    state->v0 = 0.0;
    state->release_since = NAN;
    state->any_updated = 0;
    for (i = 0; i < N_WHEELS; i++) {
        state->prev_p[i] = 0.0;
        state->prev_omega[i] = 0.0;
        state->prev_ok[i] = 0;
        state->clean[i] = 0;
        state->published[i] = 0;
        state->updated[i] = 0;
        state->slip_offset[i] = 0.0;
        state->offset_count[i] = 0;
        for (j = 0; j < N_FEATURES; j++) state->features[i][j] = 0.0;
    }
    for (i = 0; i < BUFFER_LENGTH_MAX; i++)
        for (j = 0; j < N_BUFFER_COLUMNS; j++) state->buffer[i][j] = 0.0;
}

static double clip_unit(double x) { return x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x); }

/* Buffer one sample; its slip ratio per wheel [1] goes to slip. */
static void push(FeatureState *s, const FeatureParams *params, double t, double vx, const double omega[N_WHEELS],
                 const double pressure[N_WHEELS], const int wheel_ok[N_WHEELS], double slip[N_WHEELS])
{
    const double dt = t - s->prev_t;
    const int has_prev = dt > 0; /* false on the first push (prev_t is NaN) */
    const double speed = fabs(vx) > SLIP_SPEED_FLOOR ? fabs(vx) : SLIP_SPEED_FLOOR;
    const double scale = 1.0 / speed;
    const int n = params->buffer_length;
    double *row = s->buffer[s->head];
    int i;
    row[0] = has_prev ? (vx - s->prev_vx) / dt : 0.0;
    for (i = 0; i < N_WHEELS; i++) {
        row[1 + i] = slip[i] = clip_unit((vx - omega[i] * params->wheel_radius) * scale);
        row[5 + i] = pressure[i];
        row[9 + i] = has_prev ? (pressure[i] - s->prev_p[i]) / dt : 0.0;
        row[13 + i] = has_prev ? (omega[i] - s->prev_omega[i]) / dt : 0.0;
    }
    s->head = (s->head + 1) % n;
    for (i = 0; i < N_WHEELS; i++) {
        /* An entry is usable if this sample and (for the gradients) the previous one are. */
        const int ok = wheel_ok[i] != 0;
        s->clean[i] = has_prev && ok && s->prev_ok[i] ? (s->clean[i] + 1 < n ? s->clean[i] + 1 : n) : 0;
        s->prev_p[i] = pressure[i];
        s->prev_omega[i] = omega[i];
        s->prev_ok[i] = ok;
    }
    s->prev_t = t;
    s->prev_vx = vx;
}

static double clip(double x, double limit) { return x < -limit ? -limit : (x > limit ? limit : x); }

/* physics.py wheel_friction_features: mu_used, brake_norm, slip_slope, slip_adapted of every wheel into
 * out[i][0..3], from the buffer means (dVx, slip, P, domega), the free-rolling slips and the mass [kg]. */
static void friction_features(const FeatureParams *params, double mass, const double means[N_BUFFER_COLUMNS],
                              const double slip_offset[N_WHEELS], double out[N_WHEELS][N_PHYSICS])
{
    const double length = params->wheelbase, a = params->cg_to_front, h = params->cg_height, ax = means[0];
    const double floor_load = FZ_FLOOR_SHARE * mass * GRAVITY / 4.0;
    const double front = mass * (GRAVITY * (length - a) - ax * h) / (2.0 * length);
    const double rear = mass * (GRAVITY * a + ax * h) / (2.0 * length);
    const double load_front = floor_load > front ? floor_load : front;
    const double load_rear = floor_load > rear ? floor_load : rear;
    int i;
    for (i = 0; i < N_WHEELS; i++) {
        const double gain = i < 2 ? params->brake_gain_front : params->brake_gain_rear;
        const double load = i < 2 ? load_front : load_rear;
        const double pressure = means[5 + i], slip = means[1 + i] - slip_offset[i];
        const double brake_force = gain * pressure / params->wheel_radius;
        const double road_force = (gain * pressure + params->wheel_inertia * means[13 + i]) / params->wheel_radius;
        const double mu_used = clip(road_force / load, MU_USED_MAX);
        out[i][0] = mu_used;
        out[i][1] = clip(brake_force / load, MU_USED_MAX);
        out[i][2] = clip(mu_used / (slip > SLOPE_SLIP_FLOOR ? slip : SLOPE_SLIP_FLOOR), SLOPE_MAX);
        out[i][3] = slip;
    }
}

/* free_rolling.py: while the car rolls free (not braking, fast, buffer-mean |dVx| small), the slip of
 * this sample updates the free-rolling slip of each wheel whose buffer is clean: a running mean, then
 * exponential. */
static void adapt_radius(FeatureState *s, const FeatureParams *params, double vx, const double slip[N_WHEELS])
{
    const int n = params->buffer_length;
    const double memory_real = floor(FREE_ROLLING_TIME / params->sample_time + 0.5);
    const int memory = memory_real > 1.0 ? (int)memory_real : 1;
    double total = 0.0, dvx;
    int r, i;
    if (s->braking || !(vx >= FREE_ROLLING_MIN_SPEED)) return; /* braking or slow: no buffer sum */
    for (r = 0; r < n; r++) total += s->buffer[r][0];
    dvx = total / n;
    if (!(dvx >= -FREE_ROLLING_MAX_ACCEL) || !(dvx <= FREE_ROLLING_MAX_ACCEL)) return;
    for (i = 0; i < N_WHEELS; i++) {
        if (s->clean[i] < n) continue; /* dVx is a mean of real samples only then */
        s->offset_count[i] = s->offset_count[i] < memory ? s->offset_count[i] + 1 : memory;
        s->slip_offset[i] = s->slip_offset[i] + (slip[i] - s->slip_offset[i]) / s->offset_count[i];
    }
}

static void track_braking(FeatureState *s, const FeatureParams *params, double t, double vx,
                          const double pressure[N_WHEELS])
{
    double largest = pressure[0];
    int i;
    for (i = 1; i < N_WHEELS; i++)
        if (pressure[i] > largest) largest = pressure[i];
    if (largest >= params->brake_pressure_threshold) {
        s->release_since = NAN;
        if (!s->braking) {
            s->braking = 1;
            s->v0 = vx;
            for (i = 0; i < N_WHEELS; i++) s->published[i] = 0;
        }
    } else if (s->braking) {
        if (isnan(s->release_since)) s->release_since = t;
        if (t - s->release_since >= params->brake_release_time - GRID_TOLERANCE * params->sample_time) {
            s->braking = 0;
            s->release_since = NAN;
        }
    }
}

int features_due(const FeatureState *s, const FeatureParams *params, double t)
{
    if (isnan(s->t0)) return 1;
    return floor((t - s->t0) / params->sample_time + GRID_TOLERANCE) > (double)s->sample_index;
}

void features_skip(FeatureState *s)
{
    int i;
    if (s->any_updated) {
        for (i = 0; i < N_WHEELS; i++) s->updated[i] = 0;
        s->any_updated = 0;
    }
}

int features_update(FeatureState *s, const FeatureParams *params, double t, double vx,
                    const double omega[N_WHEELS], const double pressure[N_WHEELS], double mass,
                    const int wheel_ok[N_WHEELS])
{
    double k, slip[N_WHEELS];
    int i, any_ready = 0, ready[N_WHEELS];
    if (s->any_updated) {
        for (i = 0; i < N_WHEELS; i++) s->updated[i] = 0;
        s->any_updated = 0;
    }
    if (isnan(s->t0)) s->t0 = t;
    k = floor((t - s->t0) / params->sample_time + GRID_TOLERANCE);
    if (k <= (double)s->sample_index) return 0;
    s->sample_index = (long long)k;
    push(s, params, t, vx, omega, pressure, wheel_ok, slip);
    track_braking(s, params, t, vx, pressure);
    adapt_radius(s, params, vx, slip);
    if (s->braking && fmax(V_STOP, params->estimate_min_speed) < vx && vx < WINDOW_FRACTION * s->v0) {
        const int n = params->buffer_length;
        for (i = 0; i < N_WHEELS; i++) any_ready |= ready[i] = s->clean[i] >= n;
        if (any_ready) {
            double means[N_BUFFER_COLUMNS] = {0.0}, physics[N_WHEELS][N_PHYSICS];
            int r, c;
            /* buffer.mean(axis=0): rows summed in index order, then divided by N */
            for (r = 0; r < n; r++)
                for (c = 0; c < N_BUFFER_COLUMNS; c++) means[c] += s->buffer[r][c];
            for (c = 0; c < N_BUFFER_COLUMNS; c++) means[c] /= n;
            friction_features(params, mass, means, s->slip_offset, physics);
            for (i = 0; i < N_WHEELS; i++) {
                s->updated[i] = ready[i];
                if (!ready[i]) continue;
                s->features[i][0] = s->v0;
                s->features[i][1] = means[0];
                s->features[i][2] = means[1 + i];
                s->features[i][3] = mass;
                s->features[i][4] = means[5 + i];
                s->features[i][5] = means[9 + i];
                s->features[i][6] = physics[i][0];
                s->features[i][7] = physics[i][1];
                s->features[i][8] = physics[i][2];
                s->features[i][9] = physics[i][3];
                s->published[i] = 1;
            }
            s->any_updated = 1;
        }
    }
    return 1;
}
