/* The whole per-step friction estimator (mirrors fmu_src/estimator/estimator.py), free of FMI:
 * an ECU integration calls estimator_init once and estimator_step every cycle.
 *
 * Each step checks the raw inputs (guard.c), feeds the sanitised sample to eq. 1-4 (preprocessing.c)
 * and, for the wheels whose features were refreshed, runs the eq. 5 network (network.c).
 * Outputs per wheel (fl, fr, rl, rr): mu_hat [1], held outside the braking window and mu_default
 * before the wheel's first estimate; valid, true while the estimate is backed by the current
 * braking and in domain; in_domain, the mass and the wheel's features inside the weights' training
 * domain (domain.c); road_class (0 until the first estimate, then 1 ice .. 4 asphalt); and fault_code.
 */
#ifndef ESTIMATOR_H
#define ESTIMATOR_H

#include "preprocessing.h"
#include "guard.h"
#include "network.h"
#include "domain.h"
#include "friction_ceiling.h"
#include "friction_floor.h"

typedef struct {
    double wheel_radius;             /* [m] */
    int input_set;                   /* 4, 5 or 6: the paper's Fig. 1 classifiers */
    int buffer_length;               /* the paper's N */
    double sample_time;              /* [s] */
    double brake_pressure_threshold; /* [bar] */
    double brake_release_time;       /* [s] */
    double estimate_min_speed;       /* [m/s] */
    double mu_default;               /* [1] */
    double pressure_max;             /* [bar] */
    /* Vehicle calibration (calibration.py); wheel_radius above is its first entry. */
    double wheel_inertia;            /* [kg.m2] */
    double brake_gain_front;         /* [N.m/bar] */
    double brake_gain_rear;          /* [N.m/bar] */
    double wheelbase;                /* [m] */
    double cg_to_front;              /* [m] */
    double cg_height;                /* [m] */
} EstimatorParams;

/* What a step changed in the fault state, for the log (estimator.py's _report). */
typedef enum { EVENT_NONE = 0, EVENT_FAULT, EVENT_CLEARED } EstimatorEvent;

/* road_memory.py RoadMemory: the front wheels' estimates over the last wheelbase of road. */
typedef struct {
    int active;                           /* 1 with the physics input set and a wheelbase <= ROAD_WHEELBASE_MAX */
    int size;                             /* bins in use */
    double distance;                      /* [m] travelled since the first sample */
    long long filled;                     /* the last bin written (absolute index); -1 before */
    double front[ROAD_BINS_MAX][2];       /* per bin: the fl and fr estimates [1] */
    double front_floor[ROAD_BINS_MAX][2]; /* per bin: the fl and fr friction floors [1] (0: none) */
} RoadMemory;

/* Plain data: a byte copy is a complete snapshot (the network is looked up by input_set). */
typedef struct {
    EstimatorParams params;
    GuardLimits limits;
    FeatureParams feature_params;
    GuardState guard;
    FeatureState features;
    double mu_net[N_WHEELS]; /* the network's own estimates; mu_hat publishes them (floor, ceiling, road memory) */
    FrictionFloor floor;
    FrictionCeiling ceiling;
    RoadMemory memory;
    double mu_hat[N_WHEELS];
    int estimated[N_WHEELS];
    int road_class[N_WHEELS];
    int valid[N_WHEELS];
    int in_domain[N_WHEELS];
    int fault_code;
} Estimator;

/* Check `params` as EstimatorParams.__post_init__ does. Returns 0 if they are valid, else writes
 * the first problem (worded as the Python ValueError) into `error` and returns -1. */
int estimator_check_params(const EstimatorParams *params, char *error, unsigned size);

/* The calibration of `params` in CALIBRATION_NAMES order. */
void estimator_calibration(const EstimatorParams *params, double calibration[N_CALIBRATION]);

/* Start from scratch with `params` (checked or not: invalid ones are clamped to stay safe). */
void estimator_init(Estimator *est, const EstimatorParams *params);

/* Process the raw inputs at time t [s]: vx [m/s], omega [rad/s], pressure [bar], mass [kg].
 * Returns the fault code (0: plausible); `sample` receives the checked sample (its problem list
 * is the log text), `event` whether a fault appeared or changed, or cleared. */
int estimator_step(Estimator *est, double t, double vx, const double omega[N_WHEELS],
                   const double pressure[N_WHEELS], double mass, CheckedSample *sample, EstimatorEvent *event);

/* features.py FeatureExtractor.sample_times: the grid indices [*first, *end) inside the communication
 * step [t, t + h) [s] not sampled yet; estimator_sample_time gives the time [s] of index k. */
void estimator_step_span(const Estimator *est, double t, double h, long long *first, long long *end);
double estimator_sample_time(const Estimator *est, double t, long long k);

/* estimator.py long_step_warning: the one-time message for a step h [s] longer than sample_time. */
void estimator_long_step_warning(const Estimator *est, double h, char *text, unsigned size);

/* The log message of `event` at time t [s], worded as estimator.py's. */
void estimator_message(const Estimator *est, double t, EstimatorEvent event, const CheckedSample *sample,
                       char *text, unsigned size);

#endif /* ESTIMATOR_H */
