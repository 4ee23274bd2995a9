/* Input plausibility checks, statement for statement as inputs.py (InputGuard.check, _stuck). */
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

void guard_check(GuardState *state, const GuardLimits *limits, double t, double vx, const double omega[N_WHEELS],
                 const double pressure[N_WHEELS], double mass, CheckedSample *out)
{
    const double radius = limits->wheel_radius;
    char value[32], name[16];
    int code = 0, vehicle_ok = 1, i;
    out->problems[0] = '\0';

    if (!isfinite(vx)) {
        code |= FAULT_NONFINITE;
        add_problem(out, "%s = %s%s", "vx", format_g(vx, value, sizeof value), "");
    } else if (vx < -SPEED_TOLERANCE) {
        code |= FAULT_NEGATIVE_SPEED;
        add_problem(out, "%s = %s %s", "vx", format_g(vx, value, sizeof value), "m/s");
    } else if (vx > SPEED_MAX) {
        code |= FAULT_ABSURD_SPEED;
        add_problem(out, "%s = %s %s", "vx", format_g(vx, value, sizeof value), "m/s");
    }
    if (code) {
        vehicle_ok = 0;
        vx = state->last_vx;
    } else {
        state->last_vx = vx;
    }

    if (!(isfinite(mass) && 0.0 < mass && mass <= MASS_MAX)) {
        code |= FAULT_BAD_MASS | (isfinite(mass) ? 0 : FAULT_NONFINITE);
        add_problem(out, "%s = %s %s", "mass", format_g(mass, value, sizeof value), "kg");
        vehicle_ok = 0;
        mass = state->last_mass;
    } else {
        state->last_mass = mass;
    }

    for (i = 0; i < N_WHEELS; i++) {
        double w = omega[i], p = pressure[i];
        int wheel_code = 0, pressure_code = 0;
        if (!isfinite(w))
            wheel_code = FAULT_NONFINITE;
        else if (w * radius < -SPEED_TOLERANCE)
            wheel_code = FAULT_NEGATIVE_SPEED;
        else if (w * radius > SPEED_MAX)
            wheel_code = FAULT_ABSURD_SPEED;
        if (wheel_code) {
            snprintf(name, sizeof name, "omega_%s", WHEEL_NAMES[i]);
            add_problem(out, "%s = %s %s", name, format_g(w, value, sizeof value), "rad/s");
            w = state->last_omega[i];
        } else {
            state->last_omega[i] = w;
        }

        if (!isfinite(p))
            pressure_code = FAULT_NONFINITE;
        else if (p < -PRESSURE_TOLERANCE)
            pressure_code = FAULT_NEGATIVE_PRESSURE;
        else if (p > limits->pressure_max)
            pressure_code = FAULT_ABSURD_PRESSURE;
        if (pressure_code) {
            snprintf(name, sizeof name, "p_%s", WHEEL_NAMES[i]);
            add_problem(out, "%s = %s %s", name, format_g(p, value, sizeof value), "bar");
            p = state->last_pressure[i];
        } else {
            state->last_pressure[i] = p;
        }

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
