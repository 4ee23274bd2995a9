/* Per-wheel brake hydraulics with an ABS pressure modulator. */
#ifndef BRAKES_H
#define BRAKES_H

/* ABS_HOLD: building stopped because the wheel decelerates too fast; ABS_RECOVER: pressure held
 * after a dump while the wheel spins back up. */
typedef enum { ABS_OFF = 0, ABS_HOLD = 1, ABS_DUMP = 2, ABS_RECOVER = 3, ABS_REAPPLY = 4 } AbsPhase;

typedef struct {
    double lag;            /* [s] time constant of the pressure following its target */
    double build_rate;     /* [bar/s] largest pressure rise rate */
    double dump_rate;      /* [bar/s] largest pressure fall rate */
    int abs_enabled;
    double abs_slip_dump;  /* [1] slip above which the pressure is dumped */
    double abs_wheel_decel;/* [m/s2] wheel deceleration beyond the vehicle's that stops building */
    double abs_reapply_rate; /* [bar/s] rebuild rate inside an ABS cycle */
} BrakeConfig;

typedef struct {
    double pressure;       /* [bar] wheel-cylinder pressure */
    AbsPhase phase;
    double phase_time;     /* [s] time spent in the current ABS phase */
} BrakeState;

/* What the ABS sees of one wheel. */
typedef struct {
    double slip;           /* [1] longitudinal slip, positive when braking */
    double wheel_accel;    /* [m/s2] filtered circumferential acceleration omega_dot*R */
    double vehicle_accel;  /* [m/s2] longitudinal vehicle acceleration */
    double speed;          /* [m/s] wheel-centre speed over ground */
} WheelSignals;

/* Advance one wheel's pressure by dt seconds towards the driver demand p_demand [bar]. */
void brake_step(const BrakeConfig *config, BrakeState *state, double p_demand, const WheelSignals *wheel, double dt);

#endif
