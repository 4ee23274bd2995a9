/* VehicleDynamics: the variables (generated from interface.toml) and the internal state. */
#ifndef VEHICLEDYNAMICS_MODEL_H
#define VEHICLEDYNAMICS_MODEL_H

#include "brakes.h"
#include "noise.h"
#include "sensors.h"
#include "tyre.h"
#include "variables.h"

#define N_WHEELS 4 /* 0 front-left, 1 front-right, 2 rear-left, 3 rear-right */

typedef struct {
    double vx, vy;        /* [m/s] body-frame velocity of the CG */
    double yaw_rate;      /* [rad/s] */
    double heading;       /* [rad] */
    double x, y;          /* [m] road position of the CG */
    double omega[N_WHEELS];        /* [rad/s] wheel spin */
    double wheel_accel[N_WHEELS];  /* [m/s2] filtered circumferential acceleration, for the ABS */
    double ax_lagged, ay_lagged;   /* [m/s2] accelerations seen by the load transfer (pitch/roll lag) */
    double ax, ay;                 /* [m/s2] body accelerations of the last sub-step */
    double slip[N_WHEELS];         /* [1] longitudinal slip, positive when braking */
    double mu[N_WHEELS];           /* [1] road peak friction under each wheel */
    BrakeState brake[N_WHEELS];
    TyreCurve curve[N_WHEELS];     /* each wheel's tyre curve, kept while its road mu stays (models 0, 1) */
    double curve_mu[N_WHEELS];     /* [1] the road mu that curve[] was made for */
    int curve_ready[N_WHEELS];
} VehicleState;

typedef struct {
    ModelVariables var;
    VehicleState state;
    SensorNoise noise;
    SensorHold hold;
} ModelData;

#endif
