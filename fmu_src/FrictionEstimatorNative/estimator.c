/* The per-step estimator, statement for statement as estimator.py (FrictionEstimator.step) and
 * features.process_sample. */
#include <math.h>
#include <stdio.h>

#include "estimator.h"

#define FINITE_POSITIVE(x) (isfinite(x) && (x) > 0)

void estimator_calibration(const EstimatorParams *p, double calibration[N_CALIBRATION])
{
    calibration[0] = p->wheel_radius;
    calibration[1] = p->wheel_inertia;
    calibration[2] = p->brake_gain_front;
    calibration[3] = p->brake_gain_rear;
    calibration[4] = p->wheelbase;
    calibration[5] = p->cg_to_front;
    calibration[6] = p->cg_height;
}

/* calibration.py calibration_problem: the first impossible entry, in CALIBRATION_NAMES order. */
static int calibration_problem(const EstimatorParams *p, char *error, unsigned size)
{
    double c[N_CALIBRATION];
    int i;
    estimator_calibration(p, c);
    for (i = 0; i < N_CALIBRATION; i++) {
        if (i == CALIBRATION_CG_TO_FRONT) {
            if (!(isfinite(c[i]) && 0 < c[i] && c[i] < p->wheelbase)) {
                snprintf(error, size,
                         "cg_to_front must lie strictly inside the wheelbase (0 < cg_to_front < %.6g m), got %.6g",
                         p->wheelbase, c[i]);
                return 1;
            }
        } else if (!FINITE_POSITIVE(c[i])) {
            snprintf(error, size, "%s must be finite and > 0, got %.6g", CALIBRATION_NAMES[i], c[i]);
            return 1;
        }
    }
    return 0;
}

int estimator_check_params(const EstimatorParams *p, char *error, unsigned size)
{
    /* The order of EstimatorParams.__post_init__: input set, mu_default, FeatureParams, InputLimits. */
    if (p->input_set < INPUT_SET_MIN || p->input_set > INPUT_SET_MAX || !network_for_input_set(p->input_set))
        snprintf(error, size, "input_set must be one of %s, got %d", INPUT_SETS_TEXT, p->input_set);
    else if (!isfinite(p->mu_default))
        snprintf(error, size, "mu_default must be finite, got %g", p->mu_default);
    else if (p->buffer_length < 2 || p->buffer_length > BUFFER_LENGTH_MAX)
        snprintf(error, size, "buffer_length must be an integer >= 2 (and <= %d in C), got %d", BUFFER_LENGTH_MAX,
                 p->buffer_length);
    else if (!FINITE_POSITIVE(p->wheel_radius))
        snprintf(error, size, "wheel_radius must be finite and > 0, got %g", p->wheel_radius);
    else if (!FINITE_POSITIVE(p->sample_time))
        snprintf(error, size, "sample_time must be finite and > 0, got %g", p->sample_time);
    else if (!FINITE_POSITIVE(p->brake_pressure_threshold))
        snprintf(error, size, "brake_pressure_threshold must be finite and > 0, got %g", p->brake_pressure_threshold);
    else if (!(isfinite(p->brake_release_time) && p->brake_release_time >= 0))
        snprintf(error, size, "brake_release_time must be >= 0, got %g", p->brake_release_time);
    else if (!(isfinite(p->estimate_min_speed) && p->estimate_min_speed >= 0))
        snprintf(error, size, "estimate_min_speed must be >= 0, got %g", p->estimate_min_speed);
    else if (calibration_problem(p, error, size))
        ;
    else if (!(p->pressure_max > 0))
        snprintf(error, size, "pressure_max must be > 0, got %g", p->pressure_max);
    else
        return 0;
    return -1;
}

/* road_memory.py RoadMemory.__init__; `physics`: the input set reads more than the paper's features. */
static void road_memory_init(RoadMemory *m, const EstimatorParams *p, int physics)
{
    const double length = p->wheelbase < ROAD_WHEELBASE_MAX ? p->wheelbase : ROAD_WHEELBASE_MAX;
    int k;
    m->active = physics && p->wheelbase <= ROAD_WHEELBASE_MAX;
    m->size = (int)ceil(length / ROAD_BIN_LENGTH) + 2;
    if (!(m->size <= ROAD_BINS_MAX)) m->size = ROAD_BINS_MAX; /* a NaN wheelbase: refused by the checks */
    m->distance = 0.0;
    m->filled = -1;
    for (k = 0; k < ROAD_BINS_MAX; k++) {
        m->front[k][0] = m->front[k][1] = p->mu_default;
        m->front_floor[k][0] = m->front_floor[k][1] = 0.0;
    }
}

/* road_memory.py RoadMemory.follow: record the front estimates of mu (the floored network estimates) and
 * the front floors at this sample, publish into mu_hat the rear ones lowered to the same-side front's ice
 * reading of the road under them and raised to the front's floor there. */
static void road_memory_follow(RoadMemory *m, double wheelbase, double sample_time, const double mu[N_WHEELS],
                               const double floors[N_WHEELS], double vx, double mu_hat[N_WHEELS])
{
    long long current, k;
    double behind;
    int side;
    for (side = 0; side < N_WHEELS; side++) mu_hat[side] = mu[side];
    if (!m->active) return; /* a paper input set or an overlong wheelbase: nothing recorded */
    m->distance += (vx > 0.0 ? vx : 0.0) * sample_time;
    current = (long long)floor(m->distance / ROAD_BIN_LENGTH);
    for (k = m->filled + 1 > current - m->size + 1 ? m->filled + 1 : current - m->size + 1; k <= current; k++) {
        m->front[k % m->size][0] = mu[0];
        m->front[k % m->size][1] = mu[1];
        m->front_floor[k % m->size][0] = floors[0];
        m->front_floor[k % m->size][1] = floors[1];
    }
    m->filled = current;
    behind = m->distance - wheelbase;
    if (behind < 0.0) return;
    k = (long long)floor(behind / ROAD_BIN_LENGTH) % m->size;
    for (side = 0; side < 2; side++) {
        const double front = m->front[k][side], floor_value = m->front_floor[k][side];
        if (front < ROAD_ICE_MAX && front < mu_hat[2 + side]) mu_hat[2 + side] = front;
        if (floor_value > mu_hat[2 + side]) mu_hat[2 + side] = floor_value;
    }
}

void estimator_init(Estimator *est, const EstimatorParams *params)
{
    int i;
    est->params = *params;
    if (est->params.buffer_length < 2) est->params.buffer_length = 2;
    if (est->params.buffer_length > BUFFER_LENGTH_MAX) est->params.buffer_length = BUFFER_LENGTH_MAX;
    est->limits.wheel_radius = params->wheel_radius;
    est->limits.pressure_max = params->pressure_max;
    est->limits.brake_pressure_threshold = params->brake_pressure_threshold;
    est->feature_params.wheel_radius = params->wheel_radius;
    est->feature_params.buffer_length = est->params.buffer_length;
    est->feature_params.sample_time = params->sample_time;
    est->feature_params.brake_pressure_threshold = params->brake_pressure_threshold;
    est->feature_params.brake_release_time = params->brake_release_time;
    est->feature_params.estimate_min_speed = params->estimate_min_speed;
    est->feature_params.wheel_inertia = params->wheel_inertia;
    est->feature_params.brake_gain_front = params->brake_gain_front;
    est->feature_params.brake_gain_rear = params->brake_gain_rear;
    est->feature_params.wheelbase = params->wheelbase;
    est->feature_params.cg_to_front = params->cg_to_front;
    est->feature_params.cg_height = params->cg_height;
    guard_reset(&est->guard);
    features_reset(&est->features);
    {
        const NetworkWeights *net = network_for_input_set(params->input_set);
        const int physics = net && net->n_features > N_PAPER_FEATURES;
        friction_floor_init(&est->floor, physics, params->sample_time, est->params.buffer_length);
        friction_ceiling_init(&est->ceiling, physics, params->sample_time, est->params.buffer_length);
        road_memory_init(&est->memory, params, physics);
    }
    for (i = 0; i < N_WHEELS; i++) {
        est->mu_net[i] = params->mu_default;
        est->mu_hat[i] = params->mu_default;
        est->estimated[i] = 0;
        est->road_class[i] = ROAD_CLASS_UNKNOWN;
        est->valid[i] = 0;
        est->in_domain[i] = 1;
    }
    est->fault_code = 0;
}

/* road_class.py: ROAD_CLASS_FIRST + the number of boundaries <= mu (searchsorted, side="right"). */
static int road_class_of(double mu)
{
    int code = ROAD_CLASS_FIRST, i;
    for (i = 0; i < N_ROAD_CLASS_BOUNDARIES; i++) code += ROAD_CLASS_BOUNDARIES[i] <= mu;
    return code;
}

int estimator_step(Estimator *est, double t, double vx, const double omega[N_WHEELS],
                   const double pressure[N_WHEELS], double mass, CheckedSample *sample, EstimatorEvent *event)
{
    FeatureState *fs = &est->features;
    /* process_sample: time rounded to whole nanoseconds (round half to even, as Python's round). */
    const double t_ns = nearbyint(t * 1e9) / 1e9;
    int i;

    *event = EVENT_NONE;
    if (!features_due(fs, &est->feature_params, t_ns)) { /* between two points of the sample grid */
        features_skip(fs);
        return est->fault_code;
    }
    guard_check(&est->guard, &est->limits, t_ns, vx, omega, pressure, mass, sample);
    features_update(fs, &est->feature_params, t_ns, sample->vx, sample->omega, sample->pressure, sample->mass,
                    sample->wheel_ok);
    if (fs->any_updated) {
        const NetworkWeights *net = network_for_input_set(est->params.input_set);
        double mu[N_WHEELS];
        /* All four wheels in one vectorised pass (as network.py does); only the refreshed ones are kept. */
        if (net) network_evaluate(net, (const double(*)[N_FEATURES])fs->features, mu);
        for (i = 0; i < N_WHEELS; i++) {
            if (fs->updated[i] && net) {
                est->mu_net[i] = mu[i];
                est->estimated[i] = 1;
            }
        }
    }
    {
        double limited[N_WHEELS], floors[N_WHEELS];
        friction_floor_apply(&est->floor, est->mu_net, fs->braking, (const double(*)[N_FEATURES])fs->features,
                             fs->updated, limited);
        friction_ceiling_apply(&est->ceiling, limited, fs->braking, (const double(*)[N_FEATURES])fs->features,
                               fs->updated);
        for (i = 0; i < N_WHEELS; i++) floors[i] = est->ceiling.capped[i] ? 0.0 : est->floor.floors[i];
        road_memory_follow(&est->memory, est->params.wheelbase, est->params.sample_time, limited, floors,
                           sample->vx, est->mu_hat);
    }
    for (i = 0; i < N_WHEELS; i++)
        est->road_class[i] = est->estimated[i] ? road_class_of(est->mu_hat[i]) : ROAD_CLASS_UNKNOWN;
    {
        const NetworkDomain *domain = domain_for_input_set(est->params.input_set);
        if (domain)
            domain_check(domain, (const double(*)[N_FEATURES])fs->features, sample->mass, est->estimated,
                         est->in_domain);
    }
    for (i = 0; i < N_WHEELS; i++)
        est->valid[i] = fs->braking && fs->published[i] && sample->wheel_ok[i] &&
                        fs->clean[i] >= est->params.buffer_length && est->in_domain[i];
    if (sample->fault_code != est->fault_code) {
        *event = sample->fault_code ? EVENT_FAULT : EVENT_CLEARED;
        est->fault_code = sample->fault_code;
    }
    return sample->fault_code;
}

void estimator_message(const Estimator *est, double t, EstimatorEvent event, const CheckedSample *sample,
                       char *text, unsigned size)
{
    char faults[256];
    if (event == EVENT_FAULT) {
        guard_describe_faults(sample->fault_code, faults, sizeof faults);
        snprintf(text, size,
                 "t = %.6g s: implausible input (%s: %s); affected wheels hold their estimate and are flagged not "
                 "valid",
                 t, faults, sample->problems);
    } else if (event == EVENT_CLEARED) {
        snprintf(text, size, "t = %.6g s: inputs plausible again; estimates resume after %d clean samples", t,
                 est->params.buffer_length);
    } else if (size) {
        text[0] = '\0';
    }
}

void estimator_step_span(const Estimator *est, double t, double h, long long *first, long long *end)
{
    const FeatureState *fs = &est->features;
    const double ts = est->feature_params.sample_time;
    const double t0 = isnan(fs->t0) ? t : fs->t0;
    const double start = ceil((t - t0) / ts - GRID_TOLERANCE);
    *first = fs->sample_index + 1 > (long long)start ? fs->sample_index + 1 : (long long)start;
    *end = (long long)ceil((t + h - t0) / ts - GRID_TOLERANCE);
}

double estimator_sample_time(const Estimator *est, double t, long long k)
{
    const double ts = est->feature_params.sample_time;
    const double t0 = isnan(est->features.t0) ? t : est->features.t0;
    const double grid_time = t0 + (double)k * ts;
    return fabs(grid_time - t) <= GRID_TOLERANCE * ts ? t : grid_time;
}

void estimator_long_step_warning(const Estimator *est, double h, char *text, unsigned size)
{
    const double ts = est->feature_params.sample_time;
    snprintf(text, size,
             "communication step %g ms is longer than sample_time %g ms: the inputs of a step are held for the "
             "up to %d samples it spans, so the estimate lags the inputs by up to %g ms (this is logged once)",
             h * 1e3, ts * 1e3, (int)ceil(h / ts - 1e-6), h * 1e3);
}
