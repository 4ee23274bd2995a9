/* VehicleDynamics: planar two-track vehicle for braking on roads of per-wheel friction.
 *
 * Body: longitudinal, lateral and yaw motion (3 DOF) in the body frame (x forward, y left,
 * yaw positive counter-clockwise). Load transfer front/rear and left/right from the CG height,
 * with a first-order pitch/roll lag (load_transfer_lag, 0 for quasi-static). Four wheel spins
 * with inertia and a per-wheel rolling radius, tyres of a selectable force law (tyre.c), brake hydraulics and ABS
 * (brakes.c), rear-wheel drive with torque and power limits, aerodynamic drag and rolling
 * resistance. The road gives each wheel the friction at that wheel's own road position.
 *
 * Integration: fixed sub-steps of at most SUBSTEP seconds inside every communication step.
 * The wheel spin is integrated semi-implicitly (the tyre's slip stiffness enters the step
 * denominator), so the stiff wheel mode is stable at every speed; brake and rolling-resistance
 * torques act as friction: they can stop a wheel and hold it locked but never spin it backwards.
 */
#include <math.h>
#include <string.h>

#include "fmu_model.h"
#include "tyre.h"

#define GRAVITY 9.80665
#define SUBSTEP 2.5e-4            /* [s] largest internal step */
#define SLIP_MIN_SPEED 0.5        /* [m/s] slip denominators never fall below this */
#define STANDSTILL_SPEED 0.02     /* [m/s] below this with no throttle the car is held at rest */
#define WHEEL_ACCEL_FILTER 0.005  /* [s] time constant of the ABS wheel-acceleration signal */
#define ROLL_SHARE_FRONT 0.55     /* share of the lateral load transfer taken by the front axle */

static const int IS_FRONT[N_WHEELS] = {1, 1, 0, 0};
static const int IS_LEFT[N_WHEELS] = {1, 0, 1, 0};

/* ---------------------------------------------------------------- parameter checks */

typedef struct {
    const char *name;
    double value;
    double lower;
    int lower_inclusive;
} Bound;

static fmi2Status check_bounds(const Bound *bounds, int n, const FmuLogger *log)
{
    fmi2Status status = fmi2OK;
    int i;
    for (i = 0; i < n; i++) {
        double v = bounds[i].value;
        int ok = bounds[i].lower_inclusive ? v >= bounds[i].lower : v > bounds[i].lower;
        if (!isfinite(v) || !ok) {
            fmu_log(log, fmi2Error, "logStatusError", "parameter %s = %g is invalid: it must be %s %g", bounds[i].name,
                    v, bounds[i].lower_inclusive ? ">=" : ">", bounds[i].lower);
            status = fmi2Error;
        }
    }
    return status;
}

/* Parameters of a closed range [lower, upper]. */
typedef struct {
    const char *name;
    double value, lower, upper;
} Range;

static fmi2Status check_ranges(const Range *ranges, int n, const FmuLogger *log)
{
    fmi2Status status = fmi2OK;
    int i;
    for (i = 0; i < n; i++) {
        double v = ranges[i].value;
        if (!isfinite(v) || v < ranges[i].lower || v > ranges[i].upper) {
            fmu_log(log, fmi2Error, "logStatusError", "parameter %s = %g is invalid: it must lie in [%g, %g]",
                    ranges[i].name, v, ranges[i].lower, ranges[i].upper);
            status = fmi2Error;
        }
    }
    return status;
}

/* The ABS logic and its parameters, the sensor behaviour. */
static fmi2Status check_abs_and_sensors(const ModelVariables *v, const FmuLogger *log)
{
    const Range ranges[] = {
        {"abs_slip_target", v->abs_slip_target, 0.01, 0.3},
        {"abs_dump_floor", v->abs_dump_floor, 0.0, 0.9},
        {"abs_reapply_time", v->abs_reapply_time, 0.02, 2.0},
        {"omega_resolution", v->omega_resolution, 0.0, 10.0},
        {"sensor_period", v->sensor_period, 0.0, 1.0},
    };
    fmi2Status status = check_ranges(ranges, (int)(sizeof ranges / sizeof ranges[0]), log);
    if (v->abs_logic < 0 || v->abs_logic >= ABS_LOGIC_COUNT) {
        fmu_log(log, fmi2Error, "logStatusError", "parameter abs_logic = %d is invalid: it must be 0, 1 or 2",
                v->abs_logic);
        status = fmi2Error;
    }
    return status;
}

static fmi2Status check_parameters(const ModelVariables *v, const FmuLogger *log)
{
    const Bound bounds[] = {
        {"v0", v->v0, 0.0, 1},
        {"vehicle_mass", v->vehicle_mass, 0.0, 0},
        {"wheel_radius", v->wheel_radius, 0.0, 0},
        {"mu_left", v->mu_left, 0.0, 1},
        {"mu_right", v->mu_right, 0.0, 1},
        {"mu_left_after", v->mu_left_after, 0.0, 1},
        {"mu_right_after", v->mu_right_after, 0.0, 1},
        {"x_jump", v->x_jump, -INFINITY, 0},
        {"mass_error", v->mass_error, -1.0, 0},
        {"noise_vx", v->noise_vx, 0.0, 1},
        {"noise_omega", v->noise_omega, 0.0, 1},
        {"noise_p", v->noise_p, 0.0, 1},
        {"wheelbase", v->wheelbase, 0.0, 0},
        {"cg_to_front", v->cg_to_front, 0.0, 0},
        {"cg_height", v->cg_height, 0.0, 1},
        {"track_width", v->track_width, 0.0, 0},
        {"yaw_inertia", v->yaw_inertia, 0.0, 0},
        {"wheel_inertia", v->wheel_inertia, 0.0, 0},
        {"load_transfer_lag", v->load_transfer_lag, 0.0, 1},
        {"brake_gain_front", v->brake_gain_front, 0.0, 1},
        {"brake_gain_rear", v->brake_gain_rear, 0.0, 1},
        {"brake_lag", v->brake_lag, 0.0, 1},
        {"brake_build_rate", v->brake_build_rate, 0.0, 0},
        {"brake_dump_rate", v->brake_dump_rate, 0.0, 0},
        {"abs_slip_dump", v->abs_slip_dump, 0.0, 0},
        {"abs_wheel_decel", v->abs_wheel_decel, 0.0, 0},
        {"abs_reapply_rate", v->abs_reapply_rate, 0.0, 0},
        {"drive_torque_max", v->drive_torque_max, 0.0, 1},
        {"drive_power_max", v->drive_power_max, 0.0, 1},
        {"drag_area", v->drag_area, 0.0, 1},
        {"rolling_resistance", v->rolling_resistance, 0.0, 1},
        {"cornering_stiffness_ratio", v->cornering_stiffness_ratio, 0.0, 0},
        {"tyre_stiffness_scale", v->tyre_stiffness_scale, 0.0, 0},
        {"tyre_shape_scale", v->tyre_shape_scale, 0.0, 0},
        {"radius_error_fl", v->radius_error_fl, -1.0, 0},
        {"radius_error_fr", v->radius_error_fr, -1.0, 0},
        {"radius_error_rl", v->radius_error_rl, -1.0, 0},
        {"radius_error_rr", v->radius_error_rr, -1.0, 0},
    };
    fmi2Status status = check_bounds(bounds, (int)(sizeof bounds / sizeof bounds[0]), log);
    if (check_abs_and_sensors(v, log) != fmi2OK) status = fmi2Error;
    if (v->tyre_model < 0 || v->tyre_model >= TYRE_MODEL_COUNT) {
        fmu_log(log, fmi2Error, "logStatusError", "parameter tyre_model = %d is invalid: it must be 0, 1, 2, 3 or 4",
                v->tyre_model);
        status = fmi2Error;
    }
    if (status == fmi2OK && v->cg_to_front >= v->wheelbase) {
        fmu_log(log, fmi2Error, "logStatusError", "parameter cg_to_front = %g must be smaller than wheelbase = %g",
                v->cg_to_front, v->wheelbase);
        status = fmi2Error;
    }
    return status;
}

/* ---------------------------------------------------------------- geometry and road */

static void wheel_position(const ModelVariables *v, int i, double *lx, double *ly)
{
    *lx = IS_FRONT[i] ? v->cg_to_front : v->cg_to_front - v->wheelbase;
    *ly = IS_LEFT[i] ? 0.5 * v->track_width : -0.5 * v->track_width;
}

static double road_mu(const ModelVariables *v, int left, double road_x)
{
    if (road_x < v->x_jump) return left ? v->mu_left : v->mu_right;
    return left ? v->mu_left_after : v->mu_right_after;
}

static void update_road(const ModelVariables *v, VehicleState *s)
{
    int i;
    double lx, ly;
    for (i = 0; i < N_WHEELS; i++) {
        wheel_position(v, i, &lx, &ly);
        s->mu[i] = road_mu(v, IS_LEFT[i], s->x + cos(s->heading) * lx - sin(s->heading) * ly);
    }
}

/* Static plus transferred normal load of each wheel [N]. */
static void normal_loads(const ModelVariables *v, const VehicleState *s, double load[N_WHEELS])
{
    double m = v->vehicle_mass, L = v->wheelbase, h = v->cg_height;
    double b = L - v->cg_to_front;
    double axle_front = m * (GRAVITY * b - s->ax_lagged * h) / L;
    double axle_rear = m * (GRAVITY * v->cg_to_front + s->ax_lagged * h) / L;
    double lateral = m * s->ay_lagged * h / v->track_width; /* ay > 0 (turning left) loads the right wheels */
    int i;
    load[0] = 0.5 * axle_front - ROLL_SHARE_FRONT * lateral;
    load[1] = 0.5 * axle_front + ROLL_SHARE_FRONT * lateral;
    load[2] = 0.5 * axle_rear - (1.0 - ROLL_SHARE_FRONT) * lateral;
    load[3] = 0.5 * axle_rear + (1.0 - ROLL_SHARE_FRONT) * lateral;
    for (i = 0; i < N_WHEELS; i++)
        if (load[i] < 0.0) load[i] = 0.0;
}

/* ---------------------------------------------------------------- one sub-step */

/* What one wheel contributes to a sub-step. */
typedef struct {
    double vx, vy;    /* [m/s] wheel-centre velocity in the wheel's own (steered) frame */
    double v_den;     /* [m/s] slip denominator, never below SLIP_MIN_SPEED */
    double radius;    /* [m] the wheel's true rolling radius */
    double fx, fy;    /* [N] tyre force along and across the wheel heading */
    TyreCurve curve;
} WheelStep;

/* Rolling radius of wheel i [m]: the nominal wheel_radius with the wheel's own rolling-radius error. */
static double rolling_radius(const ModelVariables *v, int i)
{
    const double error[N_WHEELS] = {v->radius_error_fl, v->radius_error_fr, v->radius_error_rl, v->radius_error_rr};
    return v->wheel_radius * (1.0 + error[i]);
}

static double drive_torque_per_wheel(const ModelVariables *v, const VehicleState *s)
{
    double omega_axle = 0.5 * (s->omega[2] + s->omega[3]);
    double torque = v->drive_torque_max;
    if (omega_axle > 1e-3 && v->drive_power_max / omega_axle < torque) torque = v->drive_power_max / omega_axle;
    return 0.5 * v->throttle * torque;
}

/* Kinematics: wheel i's velocity over the ground in its own frame. */
static void wheel_kinematics(const ModelVariables *v, const VehicleState *s, int i, double cos_steer,
                             double sin_steer, WheelStep *w)
{
    double lx, ly, vx_w, vy_w;
    wheel_position(v, i, &lx, &ly);
    vx_w = s->vx - s->yaw_rate * ly;
    vy_w = s->vy + s->yaw_rate * lx;
    if (IS_FRONT[i]) { /* into the steered wheel's frame */
        w->vx = vx_w * cos_steer + vy_w * sin_steer;
        w->vy = -vx_w * sin_steer + vy_w * cos_steer;
    } else {
        w->vx = vx_w;
        w->vy = vy_w;
    }
    w->v_den = fabs(w->vx) > SLIP_MIN_SPEED ? fabs(w->vx) : SLIP_MIN_SPEED;
    w->radius = rolling_radius(v, i);
}

/* Tyre: slip and forces of wheel i under its load [N]; records the slip in the state. */
static void tyre_step(const ModelVariables *v, VehicleState *s, int i, double load, WheelStep *w)
{
    const TyreParams tyre = {v->tyre_model, v->tyre_stiffness_scale, v->tyre_shape_scale};
    double kappa = (s->omega[i] * w->radius - w->vx) / w->v_den;
    /* the curve of models 0 and 1 depends on the road mu alone: made again only when that changes;
     * Burckhardt's, the brush's and TMsimple's depend on the load too: made at every step */
    if (v->tyre_model == TYRE_BURCKHARDT || v->tyre_model == TYRE_BRUSH || v->tyre_model == TYRE_TMSIMPLE ||
        !s->curve_ready[i] || s->curve_mu[i] != s->mu[i]) {
        s->curve[i] = tyre_curve(&tyre, s->mu[i], load);
        s->curve_mu[i] = s->mu[i];
        s->curve_ready[i] = 1;
    }
    w->curve = s->curve[i];
    tyre_forces(&w->curve, load, kappa, w->vy / w->v_den, v->cornering_stiffness_ratio, &w->fx, &w->fy);
    s->slip[i] = -kappa;
}

/* Brakes: wheel i's pressure and ABS phase over dt [s]. */
static void brake_wheel(const ModelVariables *v, VehicleState *s, int i, const WheelStep *w, double dt)
{
    const BrakeConfig config = {v->brake_lag,        v->brake_build_rate, v->brake_dump_rate,
                                v->abs_enabled,      v->abs_slip_dump,    v->abs_wheel_decel,
                                v->abs_reapply_rate, v->abs_logic,        v->abs_slip_target,
                                v->abs_dump_floor,   v->abs_reapply_time};
    WheelSignals signals;
    signals.slip = s->slip[i];
    signals.wheel_accel = s->wheel_accel[i];
    signals.vehicle_accel = s->ax;
    signals.speed = fabs(w->vx);
    brake_step(&config, &s->brake[i], v->p_demand, &signals, dt);
}

/* Wheel spin, semi-implicit in the tyre's initial slip stiffness (slope * Fz): drive torque [N.m]
 * against the tyre force, brake and rolling-resistance torques as friction. */
static void wheel_spin(const ModelVariables *v, VehicleState *s, int i, double load, double drive,
                       const WheelStep *w, double dt)
{
    const double R = w->radius, J = v->wheel_inertia;
    double stiffness = w->curve.slope * load;
    double denominator = 1.0 + dt * stiffness * R * R / (J * w->v_den);
    double resisting_torque = (IS_FRONT[i] ? v->brake_gain_front : v->brake_gain_rear) * s->brake[i].pressure +
                              v->rolling_resistance * load * R;
    double omega_old = s->omega[i];
    double free_omega = omega_old + dt * (drive - w->fx * R) / (J * denominator);
    double friction_impulse = dt * resisting_torque / (J * denominator);
    if (fabs(free_omega) <= friction_impulse)
        s->omega[i] = 0.0; /* brake holds the wheel (static friction) */
    else
        s->omega[i] = free_omega - (free_omega > 0.0 ? friction_impulse : -friction_impulse);
    s->wheel_accel[i] += (dt / (WHEEL_ACCEL_FILTER + dt)) * ((s->omega[i] - omega_old) * R / dt - s->wheel_accel[i]);
}

/* Body: integrate the planar motion under the summed tyre forces [N] and yaw moment [N.m]. */
static void body_step(const ModelVariables *v, VehicleState *s, double force_x, double force_y, double moment_z,
                      double dt)
{
    double drag = v->drag_area * s->vx * fabs(s->vx);
    double prev_vx = s->vx;
    int i;
    s->ax = (force_x - drag) / v->vehicle_mass;
    s->ay = force_y / v->vehicle_mass;
    s->vx += dt * (s->ax + s->yaw_rate * s->vy);
    s->vy += dt * (s->ay - s->yaw_rate * s->vx);
    s->yaw_rate += dt * moment_z / v->yaw_inertia;
    if (prev_vx >= 0.0 && s->vx < 0.0) s->vx = 0.0; /* braking forces stop the car, they do not reverse it */
    if (s->vx < STANDSTILL_SPEED && v->throttle <= 0.0) {
        s->vx = 0.0;
        s->vy = 0.0;
        s->yaw_rate = 0.0;
        s->ax = 0.0;
        s->ay = 0.0;
        for (i = 0; i < N_WHEELS; i++) s->omega[i] = 0.0;
    }
    s->heading += dt * s->yaw_rate;
    s->x += dt * (s->vx * cos(s->heading) - s->vy * sin(s->heading));
    s->y += dt * (s->vx * sin(s->heading) + s->vy * cos(s->heading));

    if (v->load_transfer_lag > 0.0) {
        double w = dt / (v->load_transfer_lag + dt);
        s->ax_lagged += w * (s->ax - s->ax_lagged);
        s->ay_lagged += w * (s->ay - s->ay_lagged);
    } else {
        s->ax_lagged = s->ax;
        s->ay_lagged = s->ay;
    }
}

static void substep(ModelData *model, double dt)
{
    const ModelVariables *v = &model->var;
    VehicleState *s = &model->state;
    double load[N_WHEELS];
    double force_x = 0.0, force_y = 0.0, moment_z = 0.0;
    double drive = drive_torque_per_wheel(v, s);
    double cos_steer = cos(v->steer), sin_steer = sin(v->steer);
    int i;

    update_road(v, s);
    normal_loads(v, s, load);
    for (i = 0; i < N_WHEELS; i++) {
        WheelStep w;
        double lx, ly, fx_body, fy_body;
        wheel_kinematics(v, s, i, cos_steer, sin_steer, &w);
        tyre_step(v, s, i, load[i], &w);
        brake_wheel(v, s, i, &w, dt);
        wheel_spin(v, s, i, load[i], IS_FRONT[i] ? 0.0 : drive, &w, dt);
        if (IS_FRONT[i]) {
            fx_body = w.fx * cos_steer - w.fy * sin_steer;
            fy_body = w.fx * sin_steer + w.fy * cos_steer;
        } else {
            fx_body = w.fx;
            fy_body = w.fy;
        }
        wheel_position(v, i, &lx, &ly);
        force_x += fx_body;
        force_y += fy_body;
        moment_z += lx * fy_body - ly * fx_body;
    }
    body_step(v, s, force_x, force_y, moment_z, dt);
}

/* ---------------------------------------------------------------- outputs */

static double measured(double value, double sigma, double z)
{
    const double sample = sigma > 0.0 ? value + sigma * z : value;
    return sample > 0.0 ? sample : 0.0; /* speed and pressure sensors report magnitudes */
}

/* The noise level of each channel of noise.h: vx, then omega and p of each wheel. */
static void noise_sigmas(const ModelVariables *v, double sigma[NOISE_CHANNELS])
{
    int i;
    sigma[0] = v->noise_vx;
    for (i = 0; i < N_WHEELS; i++) {
        sigma[1 + 2 * i] = v->noise_omega;
        sigma[2 + 2 * i] = v->noise_p;
    }
}

/* The measured signals in noise.h's channel order (vx, then omega and p of each wheel): noise, the
 * pressure offset, the clip at zero and the wheel-speed quantisation. */
static void measure(const ModelData *model, double value[SENSOR_CHANNELS])
{
    const ModelVariables *v = &model->var;
    const VehicleState *s = &model->state;
    const double *z = model->noise.z;
    int i;
    value[0] = measured(s->vx, v->noise_vx, z[0]);
    for (i = 0; i < N_WHEELS; i++) {
        value[1 + 2 * i] = sensor_quantise(measured(s->omega[i], v->noise_omega, z[1 + 2 * i]), v->omega_resolution);
        value[2 + 2 * i] = measured(s->brake[i].pressure + v->pressure_offset, v->noise_p, z[2 + 2 * i]);
    }
}

/* Outputs: the measured signals `value` (as sensor_hold_at gives them) and the state's true values. */
static void write_outputs(ModelData *model, const double value[SENSOR_CHANNELS])
{
    ModelVariables *v = &model->var;
    const VehicleState *s = &model->state;
    double *omega_out[N_WHEELS] = {&v->omega_fl, &v->omega_fr, &v->omega_rl, &v->omega_rr};
    double *p_out[N_WHEELS] = {&v->p_fl, &v->p_fr, &v->p_rl, &v->p_rr};
    double *mu_out[N_WHEELS] = {&v->mu_fl, &v->mu_fr, &v->mu_rl, &v->mu_rr};
    double *slip_out[N_WHEELS] = {&v->slip_fl, &v->slip_fr, &v->slip_rl, &v->slip_rr};
    int i, abs_active = 0;

    v->vx = value[0];
    v->vx_true = s->vx;
    for (i = 0; i < N_WHEELS; i++) {
        *omega_out[i] = value[1 + 2 * i];
        *p_out[i] = value[2 + 2 * i];
        *mu_out[i] = s->mu[i];
        *slip_out[i] = s->slip[i];
        if (s->brake[i].phase != ABS_OFF) abs_active = 1;
    }
    v->abs_active = abs_active;
    v->mass = v->vehicle_mass * (1.0 + v->mass_error);
    v->ax = s->ax;
    v->ay = s->ay;
    v->yaw_rate = s->yaw_rate;
    v->x = s->x;
    v->y = s->y;
}

/* ---------------------------------------------------------------- fmu_model.h */

void model_reset(ModelData *model)
{
    memset(model, 0, sizeof *model);
    set_start_values(&model->var);
}

fmi2Status model_initialize(ModelData *model, const FmuLogger *log)
{
    ModelVariables *v = &model->var;
    VehicleState *s = &model->state;
    double sigma[NOISE_CHANNELS], value[SENSOR_CHANNELS];
    int i;
    if (check_parameters(v, log) != fmi2OK) return fmi2Error;
    memset(s, 0, sizeof *s);
    s->vx = v->v0;
    for (i = 0; i < N_WHEELS; i++) s->omega[i] = v->v0 / rolling_radius(v, i); /* free rolling */
    update_road(v, s);
    noise_sigmas(v, sigma);
    sensor_noise_start(&model->noise, v->noise_seed, sigma);
    measure(model, value);
    sensor_hold_start(&model->hold, value);
    write_outputs(model, value);
    return fmi2OK;
}

fmi2Status model_do_step(ModelData *model, double time, double step, const FmuLogger *log)
{
    /* The step is rounded to whole nanoseconds: importers that count time in integer nanoseconds
     * (libcosim) pass 1 ms as 0.0010000000000000009 s, fmpy as 0.001 s. Without the rounding the
     * sub-steps differ in the last bit, and an ABS threshold crossed one sub-step earlier makes the
     * trajectories drift apart; with it, every importer computes the same trajectory. */
    double quantised = step >= 1e-9 ? floor(step * 1e9 + 0.5) * 1e-9 : step;
    int n = (int)ceil(quantised / SUBSTEP * (1.0 - 1e-12));
    double dt, sigma[NOISE_CHANNELS], value[SENSOR_CHANNELS];
    int k;
    if (n < 1) n = 1;
    dt = quantised / n;
    for (k = 0; k < n; k++) substep(model, dt);
    if (!isfinite(model->state.vx) || !isfinite(model->state.yaw_rate) || !isfinite(model->state.omega[0])) {
        fmu_log(log, fmi2Error, "logStatusError", "the vehicle state became non-finite at t = %g s", time + step);
        return fmi2Error;
    }
    noise_sigmas(&model->var, sigma);
    sensor_noise_at(&model->noise, time, time + step, sigma);
    measure(model, value);
    sensor_hold_at(&model->hold, time, time + step, model->var.sensor_period, value);
    write_outputs(model, value);
    return fmi2OK;
}
