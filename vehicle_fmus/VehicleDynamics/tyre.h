/* Magic-Formula tyre whose curve shape follows the road's peak friction. */
#ifndef TYRE_H
#define TYRE_H

typedef struct {
    double stiffness; /* B */
    double shape;     /* C */
    double peak;      /* D, the road's peak friction coefficient */
    double curvature; /* E */
} TyreCurve;

/* Coefficients for a road of peak friction `mu` (see tyre.c for the sources). */
TyreCurve tyre_curve_for_mu(double mu);

/* Normalised force F/Fz for a total slip `slip` >= 0. */
double tyre_force_ratio(const TyreCurve *curve, double slip);

/* Combined-slip forces of one wheel.
 * kappa: longitudinal slip (omega*R - v)/v, negative when braking; tan_alpha: tangent of the slip angle
 * (positive when the wheel moves to its left); lateral_ratio: lateral over longitudinal slip stiffness.
 * Writes the force along the wheel heading (fx, positive forward) and to its left (fy) [N]. */
void tyre_forces(const TyreCurve *curve, double normal_load, double kappa, double tan_alpha, double lateral_ratio,
                 double *fx, double *fy);

#endif
