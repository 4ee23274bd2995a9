/* Plausibility checks of the raw input signals (mirrors fmu_src/estimator/inputs.py).
 *
 * guard_check() takes one raw sample and returns a sanitised copy plus a per-wheel "usable" mask:
 * a rejected value is replaced by the last accepted value of the same signal, so nothing
 * non-finite or absurd reaches the feature buffers. The fault bits (FAULT_* in the generated
 * estimator_constants.h) are OR-ed into one code, the FMU's input_fault_code output.
 * Faults of vx or mass make every wheel unusable; faults of one wheel's omega or pressure only
 * that wheel; a wheel speed stuck at zero while the car moves unbraked is flagged after STUCK_TIME.
 */
#ifndef GUARD_H
#define GUARD_H

#include "estimator_constants.h"

#define PROBLEMS_CAPACITY 640 /* bytes of the "; "-joined problem list (10 signals at most) */

typedef struct {
    double wheel_radius;             /* [m] converts omega to a circumferential speed */
    double pressure_max;             /* [bar] larger pressures are absurd */
    double brake_pressure_threshold; /* [bar] a wheel below this is not braked (cannot lock) */
} GuardLimits;

/* Plain data: the last accepted values and the stuck-wheel detector. */
typedef struct {
    double last_vx, last_omega[N_WHEELS], last_pressure[N_WHEELS], last_mass;
    double suspect_since[N_WHEELS]; /* [s] since when a wheel looks stuck; NaN: it does not */
    int stuck[N_WHEELS];
} GuardState;

/* One sanitised sample and what was wrong with the raw one. */
typedef struct {
    double vx, omega[N_WHEELS], pressure[N_WHEELS], mass;
    int wheel_ok[N_WHEELS];
    int fault_code;
    char problems[PROBLEMS_CAPACITY]; /* e.g. "vx = nan; p_rl = -1e+09 bar", as inputs.py words them */
} CheckedSample;

void guard_reset(GuardState *state);

/* Check the raw sample at time t [s]: vx [m/s], omega [rad/s], pressure [bar], mass [kg]. */
void guard_check(GuardState *state, const GuardLimits *limits, double t, double vx, const double omega[N_WHEELS],
                 const double pressure[N_WHEELS], double mass, CheckedSample *out);

/* ", "-joined names of the faults in `code` ("none" for 0), as inputs.describe_faults. */
void guard_describe_faults(int code, char *text, unsigned size);

#endif /* GUARD_H */
