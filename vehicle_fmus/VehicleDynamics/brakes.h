/* Per-wheel brake hydraulics with an ABS pressure modulator of a selectable control logic. */
#ifndef BRAKES_H
#define BRAKES_H

/* The ABS control logics (parameter abs_logic; brakes.c documents each). */
typedef enum {
    ABS_LOGIC_CYCLE = 0,       /* build/hold/dump cycle on wheel-deceleration and slip thresholds (the default) */
    ABS_LOGIC_SLIP_TARGET = 1, /* continuous slip control: the pressure regulates the slip to a target */
    ABS_LOGIC_SLOW_CYCLE = 2   /* few deep cycles: dump to a low pressure, hold, slow adaptive reapply */
} AbsLogic;
#define ABS_LOGIC_COUNT 3

/* ABS_HOLD: building stopped because the wheel decelerates too fast; ABS_RECOVER: pressure held
 * after a dump while the wheel spins back up; ABS_REGULATE: logic 1 controls the pressure. */
typedef enum {
    ABS_OFF = 0,
    ABS_HOLD = 1,
    ABS_DUMP = 2,
    ABS_RECOVER = 3,
    ABS_REAPPLY = 4,
    ABS_REGULATE = 5
} AbsPhase;

typedef struct {
    double lag;            /* [s] time constant of the pressure following its target */
    double build_rate;     /* [bar/s] largest pressure rise rate */
    double dump_rate;      /* [bar/s] largest pressure fall rate */
    int abs_enabled;
    double abs_slip_dump;  /* [1] slip above which the pressure is dumped (logics 0 and 2) */
    double abs_wheel_decel;/* [m/s2] wheel deceleration beyond the vehicle's that stops building (logic 0) */
    double abs_reapply_rate; /* [bar/s] rebuild rate inside an ABS cycle (logic 0), largest rise (logic 1) */
    int abs_logic;         /* an AbsLogic */
    double abs_slip_target; /* [1] the slip logic 1 regulates to */
    double abs_dump_floor;  /* [1] logic 2: a dump falls to this share of the pressure it started at */
    double abs_reapply_time; /* [s] logic 2: time to rebuild from the floor to the last dump's pressure */
} BrakeConfig;

typedef struct {
    double pressure;       /* [bar] wheel-cylinder pressure */
    AbsPhase phase;
    double phase_time;     /* [s] time spent in the current ABS phase */
    double dump_pressure;  /* [bar] logic 2: the pressure at which the last cycle's dump started */
    double floor_pressure; /* [bar] logic 2: the pressure the current dump stage ends at */
    double reapply_rate;   /* [bar/s] logic 2: the rise rate of the current reapply */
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
