/* Tyre force laws, selectable per vehicle: five formulations of the longitudinal/combined-slip
 * curve (tyre.c documents each and its sources). */
#ifndef TYRE_H
#define TYRE_H

typedef enum {
    TYRE_MF_MU_SHAPED = 0,  /* Magic Formula, B, C, E interpolated in the road mu (the default) */
    TYRE_MF_PEAK_SCALED = 1, /* Magic Formula whose peak alone follows mu: slip stiffness the same on every road */
    TYRE_BURCKHARDT = 2,     /* Burckhardt curve with load-dependent slip stiffness */
    TYRE_BRUSH = 3,          /* brush model: cubic rise to the peak at full sliding, then a sliding fall */
    TYRE_TMSIMPLE = 4        /* TMsimple: K sin(B (1 - exp(-s/A))), slip stiffness the same on every road */
} TyreModel;
#define TYRE_MODEL_COUNT 5

/* The vehicle's tyre: formulation and per-vehicle variation of its shape (1 = nominal). */
typedef struct {
    int model;              /* a TyreModel */
    double stiffness_scale; /* [1] scales the initial slope (MF: B, Burckhardt: c2, brush and TMsimple: k) */
    double shape_scale;     /* [1] scales the shape (MF: C; Burckhardt: c3, brush and TMsimple: the fall beyond the peak) */
} TyreParams;

/* One wheel's curve on one road. */
typedef struct {
    int model;
    double peak;      /* D: the road's peak friction coefficient [1] */
    double stiffness; /* MF: B; Burckhardt: c2; brush, TMsimple: k, the slip stiffness per newton of load [1] */
    double shape;     /* MF: C; Burckhardt: c3 / c1; brush: share of the peak lost from full sliding to s = 1;
                         TMsimple: B = pi - asin(sliding / peak) [1] */
    double curvature; /* MF: E; Burckhardt: 1 / max of (1 - exp(-c2 s)) - (c3/c1) s; brush: slip of full sliding;
                         TMsimple: A = K B / k [1] */
    double slope;     /* initial slope d(F/Fz)/ds at zero slip [1] */
} TyreCurve;

/* The mu-interpolated Magic-Formula coefficients of a road of peak friction `mu` (tyre_model 0). */
TyreCurve tyre_curve_for_mu(double mu);

/* The curve of `tyre` for a road of peak friction `mu` under a wheel load `normal_load` [N]. */
TyreCurve tyre_curve(const TyreParams *tyre, double mu, double normal_load);

/* Normalised force F/Fz for a total slip `slip` >= 0. */
double tyre_force_ratio(const TyreCurve *curve, double slip);

/* Combined-slip forces of one wheel.
 * kappa: longitudinal slip (omega*R - v)/v, negative when braking; tan_alpha: tangent of the slip angle
 * (positive when the wheel moves to its left); lateral_ratio: lateral over longitudinal slip stiffness.
 * Writes the force along the wheel heading (fx, positive forward) and to its left (fy) [N]. */
void tyre_forces(const TyreCurve *curve, double normal_load, double kappa, double tan_alpha, double lateral_ratio,
                 double *fx, double *fy);

#endif
