/* Input plausibility checks, statement for statement as inputs.py (InputGuard.check and its per-signal
 * checks, _range_fault, _stuck). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "guard.h"

static const char *const WHEEL_NAMES[N_WHEELS] = {"fl", "fr", "rl", "rr"};

void guard_reset(GuardState *state)
{
    int i;
    state->last_vx = 0.0;
    state->last_mass = INITIAL_MASS;
    for (i = 0; i < N_WHEELS; i++) {
        state->last_omega[i] = 0.0;
        state->last_pressure[i] = 0.0;
        state->suspect_since[i] = NAN;
        state->stuck[i] = 0;
    }
}

/* Python's format(value, "g"): C's %g, except that every NaN prints as "nan" (glibc: "-nan"). */
static const char *format_g(double value, char *text, size_t size)
{
    if (isnan(value))
        snprintf(text, size, "nan");
    else
        snprintf(text, size, "%g", value);
    return text;
}

/* Append "; "-separated printf text to the problem list (truncated, never overflowing). */
static void add_problem(CheckedSample *out, const char *format, const char *name, const char *value,
                        const char *unit)
{
    size_t used = strlen(out->problems);
    if (used + 2 >= sizeof out->problems) return;
    if (used) {
        strcpy(out->problems + used, "; ");
        used += 2;
    }
    snprintf(out->problems + used, sizeof out->problems - used, format, name, value, unit);
}

static int is_stuck(GuardState *state, int i, double t, double vx, double omega, double pressure, int trusted,
                    const GuardLimits *limits)
{
    int at_zero = fabs(omega) <= STUCK_OMEGA;
    if (state->stuck[i]) {
        state->stuck[i] = at_zero;
        return at_zero;
    }
    if (trusted && at_zero && vx > STUCK_SPEED && pressure < limits->brake_pressure_threshold) {
        if (isnan(state->suspect_since[i])) state->suspect_since[i] = t;
        if (t - state->suspect_since[i] >= STUCK_TIME) {
            state->stuck[i] = 1;
            state->suspect_since[i] = NAN;
            return 1;
        }
    } else {
        state->suspect_since[i] = NAN;
    }
    return 0;
}

/* The fault bit of value: NONFINITE, low_code if value * scale < low, high_code if above high, else 0. */
static int range_fault(double value, double scale, double low, double high, int low_code, int high_code)
{
    if (!isfinite(value)) return FAULT_NONFINITE;
    if (value * scale < low) return low_code;
    if (value * scale > high) return high_code;
    return 0;
}

/* Each check below returns its fault bits and replaces a rejected value by the last accepted one. */
static int check_vehicle_speed(GuardState *state, double *vx, CheckedSample *out)
{
    char value[32];
    int code = range_fault(*vx, 1.0, -SPEED_TOLERANCE, SPEED_MAX, FAULT_NEGATIVE_SPEED, FAULT_ABSURD_SPEED);
    if (!code) {
        state->last_vx = *vx;
        return 0;
    }
    if (code == FAULT_NONFINITE)
        add_problem(out, "%s = %s%s", "vx", format_g(*vx, value, sizeof value), "");
    else
        add_problem(out, "%s = %s %s", "vx", format_g(*vx, value, sizeof value), "m/s");
    *vx = state->last_vx;
    return code;
}

static int check_mass(GuardState *state, double *mass, CheckedSample *out)
{
    char value[32];
    int code = FAULT_BAD_MASS | (isfinite(*mass) ? 0 : FAULT_NONFINITE);
    if (isfinite(*mass) && 0.0 < *mass && *mass <= MASS_MAX) {
        state->last_mass = *mass;
        return 0;
    }
    add_problem(out, "%s = %s %s", "mass", format_g(*mass, value, sizeof value), "kg");
    *mass = state->last_mass;
    return code;
}

/* One wheel's signal (wheel speed or pressure) against its range: kept and remembered when
 * plausible; otherwise the problem is written as "<prefix><wheel> = <value> <unit>" and the last
 * plausible value is held. */
typedef struct {
    const char *prefix, *unit;
    double scale, low, high;
    int low_code, high_code;
} WheelSignal;

static int check_wheel_signal(const WheelSignal *signal, int i, double *x, double *last, CheckedSample *out)
{
    char value[32], name[16];
    int code = range_fault(*x, signal->scale, signal->low, signal->high, signal->low_code, signal->high_code);
    if (!code) {
        *last = *x;
        return 0;
    }
    snprintf(name, sizeof name, "%s%s", signal->prefix, WHEEL_NAMES[i]);
    add_problem(out, "%s = %s %s", name, format_g(*x, value, sizeof value), signal->unit);
    *x = *last;
    return code;
}

void guard_check(GuardState *state, const GuardLimits *limits, double t, double vx, const double omega[N_WHEELS],
                 const double pressure[N_WHEELS], double mass, CheckedSample *out)
{
    char value[32], name[16];
    int code, mass_code, vehicle_ok, i;
    const WheelSignal wheel_speed = {"omega_", "rad/s", limits->wheel_radius, -SPEED_TOLERANCE, SPEED_MAX,
                                     FAULT_NEGATIVE_SPEED, FAULT_ABSURD_SPEED};
    const WheelSignal wheel_pressure = {"p_", "bar", 1.0, -PRESSURE_TOLERANCE, limits->pressure_max,
                                        FAULT_NEGATIVE_PRESSURE, FAULT_ABSURD_PRESSURE};
    out->problems[0] = '\0';
    code = check_vehicle_speed(state, &vx, out);
    mass_code = check_mass(state, &mass, out);
    vehicle_ok = !code && !mass_code;
    code |= mass_code;
    for (i = 0; i < N_WHEELS; i++) {
        double w = omega[i], p = pressure[i];
        int wheel_code = check_wheel_signal(&wheel_speed, i, &w, &state->last_omega[i], out);
        int pressure_code = check_wheel_signal(&wheel_pressure, i, &p, &state->last_pressure[i], out);
        if (is_stuck(state, i, t, vx, w, p, wheel_code == 0 && vehicle_ok, limits)) {
            wheel_code |= FAULT_STUCK_WHEEL;
            snprintf(name, sizeof name, "omega_%s", WHEEL_NAMES[i]);
            add_problem(out, "%s stuck at zero at vx = %s %s", name, format_g(vx, value, sizeof value), "m/s");
        }
        out->wheel_ok[i] = vehicle_ok && !wheel_code && !pressure_code;
        code |= wheel_code | pressure_code;
        out->omega[i] = w;
        out->pressure[i] = p;
    }
    out->vx = vx;
    out->mass = mass;
    out->fault_code = code;
}

void guard_describe_faults(int code, char *text, unsigned size)
{
    size_t used = 0;
    int bit;
    if (!size) return;
    text[0] = '\0';
    for (bit = 0; bit < N_FAULTS; bit++) {
        if (!(code & (1 << bit))) continue;
        used += (size_t)snprintf(text + used, size > used ? size - used : 0, "%s%s", used ? ", " : "",
                                 FAULT_NAMES[bit]);
        if (used >= size) return;
    }
    if (!used) snprintf(text, size, "none");
}
