/* Tyre force laws. Five formulations, chosen per vehicle by the parameter tyre_model; in each the
 * resultant force never exceeds mu*Fz and reaches it at the curve's peak.
 *
 * 0: Magic Formula (Pacejka) F = D Fz sin(C atan(B s - E (B s - atan(B s)))) shaped by the road.
 *    Surfaces differ in more than the peak D: the slip stiffness B, the shape C and the curvature E
 *    change too. The anchor sets below are the "typical" Magic Formula coefficients for dry tarmac,
 *    wet tarmac, snow and ice tabulated in the MathWorks Simscape Driveline documentation of the
 *    "Tire-Road Interaction (Magic Formula)" block (after Pacejka, Tire and Vehicle Dynamics):
 *
 *     surface      B     C     D     E
 *     dry tarmac  10    1.9   1.0   0.97
 *     wet tarmac  12    2.3   0.82  1.0
 *     snow         5    2.0   0.3   1.0
 *     ice          4    2.0   0.1   1.0
 *
 *    For a road of peak friction mu, D = mu exactly and B, C, E are interpolated linearly in mu
 *    between the neighbouring anchors (held constant outside [0.1, 1.0]): a road of mu 0.6 gets a
 *    curve close to wet tarmac, not a scaled dry one.
 * 1: Magic Formula whose peak alone follows the road: C and E of dry tarmac, D = mu and
 *    B = 10 / mu, so the slip stiffness B*C*D*Fz is dry tarmac's on every road and only the peak
 *    (and the slip at which it is reached) tells the roads apart: the hardest case for an
 *    estimator that reads friction from the slope.
 * 2: Burckhardt curve mu(s) = c1 (1 - exp(-c2 s)) - c3 s (Burckhardt 1993, as tabulated in Kiencke
 *    and Nielsen, Automotive Control Systems), normalised to peak exactly mu:
 *    F/Fz = mu h(s) / max h, h(s) = 1 - exp(-c2' s) - (c3/c1) s, held at its locked value beyond
 *    s = 1. c2 and c3/c1 are interpolated in mu between Burckhardt's surfaces (anchored at their own
 *    peaks: ice 0.05, snow 0.19, wet asphalt 0.80, dry asphalt 1.17). Load dependence of its own:
 *    c2' = c2 (Fz / 4000 N)^-0.3, so a heavily loaded tyre is softer per newton of load (the slip
 *    stiffness grows like Fz^0.7, the exponent typical of measured passenger-car tyres).
 *
 * 3: brush model with a parabolic contact pressure (Pacejka, Tyre and Vehicle Dynamics, ch. 3): the
 *    tread's bristles stick in the front of the contact patch and slide in its rear; with z = k s / (3 mu)
 *    F/Fz = mu (1 - (1 - z)^3) up to full sliding at z = 1 (slip s* = 3 mu / k), where it reaches mu;
 *    beyond it the sliding friction falls linearly to (1 - BRUSH_FALL) mu at s = 1 (rubber slides with
 *    less friction than it grips). The slip stiffness k = BRUSH_STIFFNESS (Fz / 4000 N)^-0.15 is the
 *    carcass', the same on every road as in model 1, but the approach to the peak is a cubic that ends in
 *    a corner, and the load dependence is its own. A training law (with models 0 and 1); models 2 and 4
 *    are kept for the foreign-vehicle suite.
 * 4: TMsimple (Hirschberg, Rill and Weinfurter, "User-appropriate tyre-modelling for vehicle dynamics
 *    in standard and limit situations", Vehicle System Dynamics 38(2), 2002; TMeasy's longitudinal
 *    characteristic): F/Fz = K sin(B (1 - exp(-s / A))) with K = mu (the peak), B = pi - asin(r)
 *    from the ratio r of the sliding friction (s -> infinity) to the peak, and A = K B / k, so that
 *    the initial slope is k. The peak lies at s = -A ln(1 - pi / (2 B)), in proportion to mu. The
 *    slope k and the sliding ratio r are the tyre's, the same on every road (only the peak and the
 *    slip of the peak tell roads apart, as in models 1 and 3); each follows TMsimple's degressive load
 *    rule: a characteristic value Y(Fz) = a (2 Y1 - Y2 / 2 - a (Y1 - Y2 / 2)), a = Fz / Fz_N, from
 *    its values at the nominal load and at twice it, which per newton of load is linear in a:
 *    k = 18 - 3 (a - 1) and r = 0.8 - 0.05 (a - 1) (Fz_N = 4000 N). A rounded peak (unlike the
 *    brush's corner), a slow fall towards r mu beyond it and a linear load law: foreign-only, never
 *    in training.
 *
 * stiffness_scale and shape_scale vary a vehicle's tyre around these curves: they multiply B and C
 * (models 0, 1), c2 and c3 (model 2) or k and the fall (models 3 and 4: BRUSH_FALL, 1 - r); 1 leaves
 * the curve as above.
 *
 * Combined slip: the longitudinal slip kappa and the scaled lateral slip q*tan(alpha) form one
 * slip vector of length s; the force magnitude is the curve of s and points against the slip
 * vector. The resultant therefore never exceeds mu*Fz (friction circle), and each component
 * reduces to the pure-slip curve when the other slip is zero.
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

#define DRY_STIFFNESS 10.0 /* B of dry tarmac, peak 1.0 (tyre_model 1) */
#define DRY_SHAPE 1.9
#define DRY_CURVATURE 0.97
#define PEAK_SCALED_MIN_MU 0.01 /* B = 10 / mu is bounded here; below it the force is negligible anyway */

typedef struct {
    double mu, stiffness, falling; /* Burckhardt: peak of the surface's own curve, c2, c3 / c1 */
} BurckhardtAnchor;

static const BurckhardtAnchor BURCKHARDT[] = {
    {0.05, 306.39, 0.0},              /* ice: c1 0.05, c2 306.39, c3 0 */
    {0.19, 94.129, 0.0646 / 0.1946},  /* snow: c1 0.1946, c2 94.129, c3 0.0646 */
    {0.80, 33.822, 0.347 / 0.857},    /* wet asphalt: c1 0.857, c2 33.822, c3 0.347 */
    {1.17, 23.99, 0.52 / 1.2801}      /* dry asphalt: c1 1.2801, c2 23.99, c3 0.52 */
};
#define N_BURCKHARDT (sizeof BURCKHARDT / sizeof BURCKHARDT[0])
#define BURCKHARDT_LOAD_REF 4000.0  /* [N] wheel load at which c2 is Burckhardt's */
#define BURCKHARDT_LOAD_EXPONENT 0.3
#define BURCKHARDT_LOAD_MIN 400.0   /* [N] the load factor is held below this (an unloaded wheel) */

#define BRUSH_STIFFNESS 20.0       /* [1] k at BRUSH_LOAD_REF: slip stiffness C_x / Fz of a passenger-car tyre */
#define BRUSH_LOAD_REF 4000.0      /* [N] */
#define BRUSH_LOAD_EXPONENT 0.15   /* k ~ Fz^-0.15: C_x grows like Fz^0.85 */
#define BRUSH_LOAD_MIN 400.0       /* [N] the load factor is held below this */
#define BRUSH_FALL 0.15            /* share of the peak lost from full sliding to a locked wheel */
#define BRUSH_SLIDING_MIN 1e-3     /* [1] smallest slip of full sliding (a road of mu ~ 0) */

#define TMSIMPLE_LOAD_REF 4000.0   /* [N] Fz_N, the nominal load of TMsimple's load rule */
#define TMSIMPLE_STIFFNESS 18.0    /* [1] k = dF0 / Fz at Fz_N ... */
#define TMSIMPLE_STIFFNESS_2 15.0  /* [1] ... and at 2 Fz_N (dF0 72 kN and 120 kN: degressive) */
#define TMSIMPLE_SLIDING 0.8       /* [1] r = sliding friction / peak at Fz_N ... */
#define TMSIMPLE_SLIDING_2 0.75    /* [1] ... and at 2 Fz_N */
#define TMSIMPLE_LOAD_MIN 0.1      /* a = Fz / Fz_N is held in [0.1, 3]: an unloaded wheel, and k, r > 0 */
#define TMSIMPLE_LOAD_MAX 3.0
#define TMSIMPLE_SLIDING_MAX 0.99  /* r below 1: the curve has a peak (B > pi / 2) */
#define TMSIMPLE_SLIDING_MIN 0.05

TyreCurve tyre_curve_for_mu(double mu)
{
    TyreCurve curve;
    unsigned i = 1;
    double w;
    curve.model = TYRE_MF_MU_SHAPED;
    curve.peak = mu > 0.0 ? mu : 0.0;
    if (mu <= ANCHORS[0].mu) {
        curve.stiffness = ANCHORS[0].stiffness;
        curve.shape = ANCHORS[0].shape;
        curve.curvature = ANCHORS[0].curvature;
    } else if (mu > ANCHORS[N_ANCHORS - 1].mu) {
        curve.stiffness = ANCHORS[N_ANCHORS - 1].stiffness;
        curve.shape = ANCHORS[N_ANCHORS - 1].shape;
        curve.curvature = ANCHORS[N_ANCHORS - 1].curvature;
    } else {
        while (mu > ANCHORS[i].mu) i++;
        w = (mu - ANCHORS[i - 1].mu) / (ANCHORS[i].mu - ANCHORS[i - 1].mu);
        curve.stiffness = ANCHORS[i - 1].stiffness + w * (ANCHORS[i].stiffness - ANCHORS[i - 1].stiffness);
        curve.shape = ANCHORS[i - 1].shape + w * (ANCHORS[i].shape - ANCHORS[i - 1].shape);
        curve.curvature = ANCHORS[i - 1].curvature + w * (ANCHORS[i].curvature - ANCHORS[i - 1].curvature);
    }
    curve.slope = curve.stiffness * curve.shape * curve.peak;
    return curve;
}

static TyreCurve burckhardt_curve(const TyreParams *tyre, double mu, double normal_load)
{
    TyreCurve curve;
    unsigned i = 1;
    double w, load, s_peak;
    curve.model = TYRE_BURCKHARDT;
    curve.peak = mu > 0.0 ? mu : 0.0;
    if (mu <= BURCKHARDT[0].mu) {
        curve.stiffness = BURCKHARDT[0].stiffness;
        curve.shape = BURCKHARDT[0].falling;
    } else {
        while (i < N_BURCKHARDT - 1 && mu > BURCKHARDT[i].mu) i++;
        w = (mu - BURCKHARDT[i - 1].mu) / (BURCKHARDT[i].mu - BURCKHARDT[i - 1].mu);
        if (w > 1.0) w = 1.0;
        curve.stiffness = BURCKHARDT[i - 1].stiffness + w * (BURCKHARDT[i].stiffness - BURCKHARDT[i - 1].stiffness);
        curve.shape = BURCKHARDT[i - 1].falling + w * (BURCKHARDT[i].falling - BURCKHARDT[i - 1].falling);
    }
    load = normal_load > BURCKHARDT_LOAD_MIN ? normal_load : BURCKHARDT_LOAD_MIN;
    curve.stiffness *= tyre->stiffness_scale * pow(load / BURCKHARDT_LOAD_REF, -BURCKHARDT_LOAD_EXPONENT);
    curve.shape *= tyre->shape_scale;
    /* peak of h(s) = 1 - exp(-c2 s) - r s: h' = 0 at s = ln(c2 / r) / c2, or at s = 1 if that is beyond */
    s_peak = curve.shape > 0.0 ? log(curve.stiffness / curve.shape) / curve.stiffness : 1.0;
    if (!(s_peak > 0.0) || s_peak > 1.0) s_peak = 1.0;
    curve.curvature = 1.0 / (1.0 - exp(-curve.stiffness * s_peak) - curve.shape * s_peak);
    curve.slope = curve.peak * curve.stiffness * curve.curvature;
    return curve;
}

static TyreCurve brush_curve(const TyreParams *tyre, double mu, double normal_load)
{
    TyreCurve curve;
    const double load = normal_load > BRUSH_LOAD_MIN ? normal_load : BRUSH_LOAD_MIN;
    curve.model = TYRE_BRUSH;
    curve.peak = mu > 0.0 ? mu : 0.0;
    curve.stiffness = BRUSH_STIFFNESS * tyre->stiffness_scale * pow(load / BRUSH_LOAD_REF, -BRUSH_LOAD_EXPONENT);
    curve.shape = BRUSH_FALL * tyre->shape_scale;
    curve.curvature = 3.0 * curve.peak / curve.stiffness; /* full sliding: z = 1 */
    if (curve.curvature > 1.0) curve.curvature = 1.0;
    if (curve.curvature < BRUSH_SLIDING_MIN) curve.curvature = BRUSH_SLIDING_MIN;
    curve.slope = 3.0 * curve.peak / curve.curvature; /* = k unless the sliding slip is bounded */
    return curve;
}

static double brush_force_ratio(const TyreCurve *curve, double slip)
{
    const double sliding = curve->curvature;
    double rest;
    if (slip < sliding) {
        rest = 1.0 - slip / sliding;
        return curve->peak * (1.0 - rest * rest * rest);
    }
    if (sliding >= 1.0) return curve->peak;
    return curve->peak * (1.0 - curve->shape * ((slip < 1.0 ? slip : 1.0) - sliding) / (1.0 - sliding));
}

static TyreCurve tmsimple_curve(const TyreParams *tyre, double mu, double normal_load)
{
    TyreCurve curve;
    double a = normal_load / TMSIMPLE_LOAD_REF, sliding;
    if (!(a > TMSIMPLE_LOAD_MIN)) a = TMSIMPLE_LOAD_MIN;
    if (a > TMSIMPLE_LOAD_MAX) a = TMSIMPLE_LOAD_MAX;
    curve.model = TYRE_TMSIMPLE;
    curve.peak = mu > 0.0 ? mu : 0.0;
    curve.stiffness = tyre->stiffness_scale * (TMSIMPLE_STIFFNESS - (a - 1.0) * (TMSIMPLE_STIFFNESS - TMSIMPLE_STIFFNESS_2));
    sliding = 1.0 - tyre->shape_scale * (1.0 - (TMSIMPLE_SLIDING - (a - 1.0) * (TMSIMPLE_SLIDING - TMSIMPLE_SLIDING_2)));
    if (sliding > TMSIMPLE_SLIDING_MAX) sliding = TMSIMPLE_SLIDING_MAX;
    if (sliding < TMSIMPLE_SLIDING_MIN) sliding = TMSIMPLE_SLIDING_MIN;
    curve.shape = 3.14159265358979323846 - asin(sliding);
    curve.curvature = curve.peak * curve.shape / curve.stiffness;
    curve.slope = curve.stiffness;
    return curve;
}

static double tmsimple_force_ratio(const TyreCurve *curve, double slip)
{
    if (!(curve->curvature > 0.0)) return 0.0; /* a road of mu 0 */
    return curve->peak * sin(curve->shape * (1.0 - exp(-slip / curve->curvature)));
}

TyreCurve tyre_curve(const TyreParams *tyre, double mu, double normal_load)
{
    TyreCurve curve;
    if (tyre->model == TYRE_TMSIMPLE) return tmsimple_curve(tyre, mu, normal_load);
    if (tyre->model == TYRE_BURCKHARDT) return burckhardt_curve(tyre, mu, normal_load);
    if (tyre->model == TYRE_BRUSH) return brush_curve(tyre, mu, normal_load);
    if (tyre->model == TYRE_MF_PEAK_SCALED) {
        curve.model = TYRE_MF_PEAK_SCALED;
        curve.peak = mu > 0.0 ? mu : 0.0;
        curve.stiffness = DRY_STIFFNESS / (mu > PEAK_SCALED_MIN_MU ? mu : PEAK_SCALED_MIN_MU);
        curve.shape = DRY_SHAPE;
        curve.curvature = DRY_CURVATURE;
    } else {
        curve = tyre_curve_for_mu(mu);
    }
    curve.stiffness *= tyre->stiffness_scale;
    curve.shape *= tyre->shape_scale;
    curve.slope = curve.stiffness * curve.shape * curve.peak;
    return curve;
}

double tyre_force_ratio(const TyreCurve *curve, double slip)
{
    double bs;
    if (curve->model == TYRE_BRUSH) return brush_force_ratio(curve, slip);
    if (curve->model == TYRE_TMSIMPLE) return tmsimple_force_ratio(curve, slip);
    if (curve->model == TYRE_BURCKHARDT) {
        double s = slip < 1.0 ? slip : 1.0;
        return curve->peak * curve->curvature * (1.0 - exp(-curve->stiffness * s) - curve->shape * s);
    }
    bs = curve->stiffness * slip;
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
