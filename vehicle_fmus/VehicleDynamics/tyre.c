/* Magic-Formula tyre (Pacejka): F = D * Fz * sin(C * atan(B*s - E*(B*s - atan(B*s)))).
 *
 * Surfaces differ in more than the peak D: the slip stiffness B, the shape C and the curvature E
 * change too. The anchor sets below are the "typical" Magic Formula coefficients for dry tarmac,
 * wet tarmac, snow and ice tabulated in the MathWorks Simscape Driveline documentation of the
 * "Tire-Road Interaction (Magic Formula)" block (after Pacejka, Tire and Vehicle Dynamics):
 *
 *     surface      B     C     D     E
 *     dry tarmac  10    1.9   1.0   0.97
 *     wet tarmac  12    2.3   0.82  1.0
 *     snow         5    2.0   0.3   1.0
 *     ice          4    2.0   0.1   1.0
 *
 * For a road of peak friction mu, D = mu exactly and B, C, E are interpolated linearly in mu
 * between the neighbouring anchors (held constant outside [0.1, 1.0]): a road of mu 0.6 gets a
 * curve close to wet tarmac, not a scaled dry one.
 *
 * Combined slip: the longitudinal slip kappa and the scaled lateral slip q*tan(alpha) form one
 * slip vector of length s; the force magnitude is the Magic Formula of s and points against the
 * slip vector. The resultant therefore never exceeds mu*Fz (friction circle), and each
 * component reduces to the pure-slip curve when the other slip is zero.
 */
#include <math.h>

#include "tyre.h"

typedef struct {
    double mu, stiffness, shape, curvature;
} Anchor;

static const Anchor ANCHORS[] = {
    {0.10, 4.0, 2.0, 1.0},  /* ice */
    {0.30, 5.0, 2.0, 1.0},  /* snow */
    {0.82, 12.0, 2.3, 1.0}, /* wet tarmac */
    {1.00, 10.0, 1.9, 0.97} /* dry tarmac */
};
#define N_ANCHORS (sizeof ANCHORS / sizeof ANCHORS[0])

TyreCurve tyre_curve_for_mu(double mu)
{
    TyreCurve curve;
    unsigned i;
    double w;
    curve.peak = mu > 0.0 ? mu : 0.0;
    if (mu <= ANCHORS[0].mu) {
        curve.stiffness = ANCHORS[0].stiffness;
        curve.shape = ANCHORS[0].shape;
        curve.curvature = ANCHORS[0].curvature;
        return curve;
    }
    for (i = 1; i < N_ANCHORS; i++) {
        if (mu <= ANCHORS[i].mu) {
            w = (mu - ANCHORS[i - 1].mu) / (ANCHORS[i].mu - ANCHORS[i - 1].mu);
            curve.stiffness = ANCHORS[i - 1].stiffness + w * (ANCHORS[i].stiffness - ANCHORS[i - 1].stiffness);
            curve.shape = ANCHORS[i - 1].shape + w * (ANCHORS[i].shape - ANCHORS[i - 1].shape);
            curve.curvature = ANCHORS[i - 1].curvature + w * (ANCHORS[i].curvature - ANCHORS[i - 1].curvature);
            return curve;
        }
    }
    curve.stiffness = ANCHORS[N_ANCHORS - 1].stiffness;
    curve.shape = ANCHORS[N_ANCHORS - 1].shape;
    curve.curvature = ANCHORS[N_ANCHORS - 1].curvature;
    return curve;
}

double tyre_force_ratio(const TyreCurve *curve, double slip)
{
    double bs = curve->stiffness * slip;
    return curve->peak * sin(curve->shape * atan(bs - curve->curvature * (bs - atan(bs))));
}

void tyre_forces(const TyreCurve *curve, double normal_load, double kappa, double tan_alpha, double lateral_ratio,
                 double *fx, double *fy)
{
    double lateral = lateral_ratio * tan_alpha;
    double slip = sqrt(kappa * kappa + lateral * lateral);
    double magnitude;
    if (slip < 1e-12 || normal_load <= 0.0) {
        *fx = 0.0;
        *fy = 0.0;
        return;
    }
    magnitude = normal_load * tyre_force_ratio(curve, slip);
    *fx = magnitude * kappa / slip;
    *fy = -magnitude * lateral / slip;
}
