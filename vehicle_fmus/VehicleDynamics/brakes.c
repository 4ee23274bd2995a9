/* Brake hydraulics and ABS.
 *
 * Hydraulics: each wheel's pressure follows its target with a first-order lag, limited to
 * build_rate on the way up and dump_rate on the way down.
 *
 * ABS, per wheel, one of three control logics (abs_logic). Every logic regulates on the wheel's true
 * slip and acceleration, never raises the pressure above the driver's demand, and stops regulating
 * when the car is slower than ABS_MIN_SPEED (real ABS stops near standstill).
 *
 * 0, cycle (the default): a classic build/hold/dump cycle on wheel deceleration and slip thresholds:
 *   - normal (ABS_OFF): the target is the driver's demand;
 *   - a wheel decelerating abs_wheel_decel faster than the car is passing its friction peak:
 *     HOLD the pressure;
 *   - slip above abs_slip_dump, or a held wheel still decelerating twice as fast: DUMP at
 *     dump_rate until the wheel stops decelerating relative to the car;
 *   - RECOVER (hold) while the wheel spins back up, then REAPPLY at abs_reapply_rate (the
 *     averaged stepped rebuild of real ABS) until the wheel decelerates again;
 *   - the cycle ends when the driver's demand falls below the wheel pressure.
 *   On low friction this cycles the pressure several times a second; a wheel visits its peak and
 *   passes it (slip up to abs_slip_dump) in every cycle.
 * 1, slip target: continuous wheel-slip control (the logic of slip-controlled brake-by-wire and
 *   of ABS with proportional valves): once the slip predicted SLIP_RATE_TIME ahead exceeds
 *   abs_slip_target, the pressure moves at the relative rate
 *       dp/dt = -SLIP_GAIN max(p, SLIP_PRESSURE_MIN) (e + SLIP_RATE_TIME de/dt),  e = slip - target,
 *   limited to -dump_rate and +abs_reapply_rate (a PD law on the slip error acting on the pressure's
 *   rate, i.e. PI on the pressure). The relative rate makes the loop's speed the same on every road:
 *   below the peak the slip grows in proportion to the pressure, so the slip error decays at the rate
 *   SLIP_GAIN * target whatever the road's friction. The wheel sits near the target slip with a
 *   smoothly modulated pressure: below its tyre's peak when the peak lies at a larger slip (a soft
 *   tyre, or any tyre on a high-friction road: the road's peak friction is then never transmitted),
 *   at or just beyond the peak when the peak lies below the target (a stiff tyre, low friction).
 *   It ends when the driver's demand is below the pressure and the wheel is under its target.
 * 2, slow cycle: few deep cycles (an early or low-cost ABS with a slow modulator): a slip above
 *   abs_slip_dump DUMPs to abs_dump_floor times the pressure the dump started at (a stage deeper
 *   whenever the slip is still above abs_slip_dump SLOW_DUMP_WAIT after a dump: a wheel slow to
 *   recover, as on ice, needs less), the pressure is held (RECOVER) until the wheel has spun up to
 *   below SLOW_RECOVER_SHARE * abs_slip_dump (or for at most SLOW_RECOVER_MAX once below
 *   abs_slip_dump), then REAPPLY rises at the rate that regains the pressure of the cycle's first
 *   dump in abs_reapply_time, on until the wheel locks up again. A cycle lasts about abs_reapply_time
 *   plus the recovery (2-4 Hz with the defaults); the wheel spends long intervals well below its
 *   peak and short ones past it (slip up to abs_slip_dump).
 */
#include "brakes.h"

#define ABS_MIN_SPEED 1.5     /* [m/s] */
#define ABS_RELEASE_SHARE 0.6 /* after a dump, hold until the slip is below this share of abs_slip_dump */
#define ABS_RECOVER_MAX 0.08  /* [s] ... or at most this long */

#define SLIP_GAIN 400.0        /* [1/s] relative pressure rate per unit of slip error (logic 1) */
#define SLIP_RATE_TIME 0.015   /* [s] the slip error is predicted this far ahead (logic 1) */
#define SLIP_PRESSURE_MIN 2.0  /* [bar] the relative rate acts on at least this pressure (logic 1) */

#define SLOW_RECOVER_SHARE 0.2 /* logic 2: hold the floor until the slip is below this share of abs_slip_dump ... */
#define SLOW_RECOVER_MAX 0.15  /* [s] ... or at most this long once it is below abs_slip_dump */
#define SLOW_DUMP_WAIT 0.04    /* [s] logic 2: a wheel still above abs_slip_dump this long after a dump is dumped again */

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

/* Logic 0's phase transitions. */
static AbsPhase cycle_phase(const BrakeConfig *config, const BrakeState *state, const WheelSignals *wheel)
{
    double excess_decel = wheel->vehicle_accel - wheel->wheel_accel; /* > 0: wheel slows faster than the car */
    switch (state->phase) {
    case ABS_OFF:
    case ABS_REAPPLY:
        if (wheel->slip > config->abs_slip_dump) return ABS_DUMP;
        if (excess_decel > config->abs_wheel_decel) return ABS_HOLD;
        break;
    case ABS_HOLD:
        if (wheel->slip > config->abs_slip_dump || excess_decel > 2.0 * config->abs_wheel_decel) return ABS_DUMP;
        if (excess_decel < 0.2 * config->abs_wheel_decel) return ABS_REAPPLY;
        break;
    case ABS_DUMP:
        if (excess_decel < 0.0) return ABS_RECOVER;
        break;
    case ABS_RECOVER:
        if (excess_decel > config->abs_wheel_decel) return ABS_DUMP;
        if ((wheel->slip < ABS_RELEASE_SHARE * config->abs_slip_dump &&
             excess_decel > -0.2 * config->abs_wheel_decel) ||
            state->phase_time > ABS_RECOVER_MAX)
            return ABS_REAPPLY;
        break;
    default:
        break;
    }
    return state->phase;
}

/* Logic 0's pressure in its phase. */
static void cycle_pressure(const BrakeConfig *config, BrakeState *state, double p_demand, double dt)
{
    switch (state->phase) {
    case ABS_OFF:
        state->pressure = follow(config, state->pressure, p_demand, config->build_rate, dt);
        break;
    case ABS_REAPPLY:
        state->pressure = follow(config, state->pressure, p_demand, config->abs_reapply_rate, dt);
        break;
    case ABS_DUMP:
        state->pressure = clamp(state->pressure - config->dump_rate * dt, 0.0, state->pressure);
        break;
    default: /* ABS_HOLD, ABS_RECOVER */
        break;
    }
}

/* Logic 1: the slip error predicted SLIP_RATE_TIME ahead [1]. */
static double predicted_slip_error(const BrakeConfig *config, const WheelSignals *wheel)
{
    const double speed = wheel->speed > ABS_MIN_SPEED ? wheel->speed : ABS_MIN_SPEED;
    /* slip = 1 - omega R / v: its rate from the wheel's and the car's accelerations */
    const double slip_rate = ((1.0 - wheel->slip) * wheel->vehicle_accel - wheel->wheel_accel) / speed;
    return wheel->slip - config->abs_slip_target + SLIP_RATE_TIME * slip_rate;
}

static void slip_target_step(const BrakeConfig *config, BrakeState *state, double p_demand, const WheelSignals *wheel,
                             double dt, int regulating)
{
    const double error = predicted_slip_error(config, wheel);
    if (!regulating || (state->phase == ABS_REGULATE && p_demand <= state->pressure && error < 0.0))
        state->phase = ABS_OFF;
    else if (state->phase == ABS_OFF && error > 0.0)
        state->phase = ABS_REGULATE;
    if (state->phase == ABS_OFF) {
        state->pressure = follow(config, state->pressure, p_demand, config->build_rate, dt);
        return;
    }
    {
        const double base = state->pressure > SLIP_PRESSURE_MIN ? state->pressure : SLIP_PRESSURE_MIN;
        const double rate = clamp(-SLIP_GAIN * base * error, -config->dump_rate, config->abs_reapply_rate);
        state->pressure = clamp(state->pressure + rate * dt, 0.0, p_demand > 0.0 ? p_demand : 0.0);
    }
}

/* Logic 2's phase transitions; a dump remembers the pressure it starts at. */
static AbsPhase slow_cycle_phase(const BrakeConfig *config, BrakeState *state, const WheelSignals *wheel)
{
    switch (state->phase) {
    case ABS_OFF:
    case ABS_REAPPLY:
        if (wheel->slip > config->abs_slip_dump) {
            state->dump_pressure = state->pressure;
            state->floor_pressure = config->abs_dump_floor * state->pressure;
            return ABS_DUMP;
        }
        break;
    case ABS_DUMP:
        if (state->pressure <= state->floor_pressure) return ABS_RECOVER;
        break;
    case ABS_RECOVER:
        if (wheel->slip > config->abs_slip_dump && state->phase_time > SLOW_DUMP_WAIT) {
            state->floor_pressure = config->abs_dump_floor * state->pressure; /* not recovering: a stage deeper */
            return ABS_DUMP;
        }
        if (wheel->slip < SLOW_RECOVER_SHARE * config->abs_slip_dump ||
            (wheel->slip < config->abs_slip_dump && state->phase_time > SLOW_RECOVER_MAX)) {
            /* regain the last dump's pressure in abs_reapply_time from here */
            const double rise = state->dump_pressure - state->pressure;
            state->reapply_rate = (rise > 0.0 ? rise : state->dump_pressure) / config->abs_reapply_time;
            return ABS_REAPPLY;
        }
        break;
    default:
        break;
    }
    return state->phase;
}

static void slow_cycle_pressure(const BrakeConfig *config, BrakeState *state, double p_demand, double dt)
{
    switch (state->phase) {
    case ABS_OFF:
        state->pressure = follow(config, state->pressure, p_demand, config->build_rate, dt);
        break;
    case ABS_REAPPLY:
        state->pressure = follow(config, state->pressure, p_demand, state->reapply_rate, dt);
        break;
    case ABS_DUMP:
        state->pressure = clamp(state->pressure - config->dump_rate * dt, state->floor_pressure, state->pressure);
        break;
    default: /* ABS_RECOVER */
        break;
    }
}

void brake_step(const BrakeConfig *config, BrakeState *state, double p_demand, const WheelSignals *wheel, double dt)
{
    int regulating = config->abs_enabled && wheel->speed > ABS_MIN_SPEED;
    AbsPhase before = state->phase;

    if (config->abs_logic == ABS_LOGIC_SLIP_TARGET) {
        slip_target_step(config, state, p_demand, wheel, dt, regulating);
        if (regulating) state->phase_time = state->phase == before ? state->phase_time + dt : 0.0;
        return;
    }
    if (!regulating || (state->phase != ABS_OFF && p_demand <= state->pressure && state->phase != ABS_DUMP))
        state->phase = ABS_OFF;
    if (regulating) {
        before = state->phase;
        state->phase = config->abs_logic == ABS_LOGIC_SLOW_CYCLE ? slow_cycle_phase(config, state, wheel)
                                                                 : cycle_phase(config, state, wheel);
        state->phase_time = state->phase == before ? state->phase_time + dt : 0.0;
    }
    if (config->abs_logic == ABS_LOGIC_SLOW_CYCLE)
        slow_cycle_pressure(config, state, p_demand, dt);
    else
        cycle_pressure(config, state, p_demand, dt);
    if (state->pressure < 0.0) state->pressure = 0.0;
}
