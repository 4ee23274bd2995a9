/* Brake hydraulics and ABS.
 *
 * Hydraulics: each wheel's pressure follows its target with a first-order lag, limited to
 * build_rate on the way up and dump_rate on the way down.
 *
 * ABS (per wheel, a classic build/hold/dump cycle on wheel deceleration and slip thresholds):
 *   - normal (ABS_OFF): the target is the driver's demand;
 *   - a wheel decelerating abs_wheel_decel faster than the car is passing its friction peak:
 *     HOLD the pressure;
 *   - slip above abs_slip_dump, or a held wheel still decelerating twice as fast: DUMP at
 *     dump_rate until the wheel stops decelerating relative to the car;
 *   - RECOVER (hold) while the wheel spins back up, then REAPPLY at abs_reapply_rate (the
 *     averaged stepped rebuild of real ABS) until the wheel decelerates again;
 *   - the cycle ends when the driver's demand falls below the wheel pressure or the car is
 *     slower than ABS_MIN_SPEED (real ABS stops regulating near standstill).
 * On low friction this cycles the pressure several times a second.
 */
#include "brakes.h"

#define ABS_MIN_SPEED 1.5     /* [m/s] */
#define ABS_RELEASE_SHARE 0.6 /* after a dump, hold until the slip is below this share of abs_slip_dump */
#define ABS_RECOVER_MAX 0.08  /* [s] ... or at most this long */

static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

static double follow(const BrakeConfig *config, double pressure, double target, double rise_limit, double dt)
{
    double rate = config->lag > 0.0 ? (target - pressure) / config->lag : (target - pressure) / dt;
    rate = clamp(rate, -config->dump_rate, rise_limit);
    pressure += rate * dt;
    /* never overshoot the target inside one step */
    if ((rate > 0.0 && pressure > target) || (rate < 0.0 && pressure < target)) pressure = target;
    return pressure;
}

void brake_step(const BrakeConfig *config, BrakeState *state, double p_demand, const WheelSignals *wheel, double dt)
{
    double excess_decel = wheel->vehicle_accel - wheel->wheel_accel; /* > 0: wheel slows faster than the car */
    int regulating = config->abs_enabled && wheel->speed > ABS_MIN_SPEED;

    if (!regulating || (state->phase != ABS_OFF && p_demand <= state->pressure && state->phase != ABS_DUMP))
        state->phase = ABS_OFF;

    if (regulating) {
        AbsPhase before = state->phase;
        switch (state->phase) {
        case ABS_OFF:
        case ABS_REAPPLY:
            if (wheel->slip > config->abs_slip_dump)
                state->phase = ABS_DUMP;
            else if (excess_decel > config->abs_wheel_decel)
                state->phase = ABS_HOLD;
            break;
        case ABS_HOLD:
            if (wheel->slip > config->abs_slip_dump || excess_decel > 2.0 * config->abs_wheel_decel)
                state->phase = ABS_DUMP;
            else if (excess_decel < 0.2 * config->abs_wheel_decel)
                state->phase = ABS_REAPPLY;
            break;
        case ABS_DUMP:
            if (excess_decel < 0.0) state->phase = ABS_RECOVER;
            break;
        case ABS_RECOVER:
            if (excess_decel > config->abs_wheel_decel)
                state->phase = ABS_DUMP;
            else if ((wheel->slip < ABS_RELEASE_SHARE * config->abs_slip_dump &&
                      excess_decel > -0.2 * config->abs_wheel_decel) ||
                     state->phase_time > ABS_RECOVER_MAX)
                state->phase = ABS_REAPPLY;
            break;
        }
        state->phase_time = state->phase == before ? state->phase_time + dt : 0.0;
    }

    switch (state->phase) {
    case ABS_OFF:
        state->pressure = follow(config, state->pressure, p_demand, config->build_rate, dt);
        break;
    case ABS_REAPPLY:
        state->pressure = follow(config, state->pressure, p_demand, config->abs_reapply_rate, dt);
        break;
    case ABS_HOLD:
    case ABS_RECOVER:
        break;
    case ABS_DUMP:
        state->pressure = clamp(state->pressure - config->dump_rate * dt, 0.0, state->pressure);
        break;
    }
    if (state->pressure < 0.0) state->pressure = 0.0;
}
