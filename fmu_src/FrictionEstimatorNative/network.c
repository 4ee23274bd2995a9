/* Eq. 5 in plain C99 for the four wheels at once: three tanh layers and a linear output neuron, then
 * the output clip. The arithmetic follows network.py (normalise, matrix-vector product, add bias,
 * tanh), with two differences: the order of the additions inside a dot product (a few ulp), and the
 * activation, network_tanh below instead of libm's tanh (at most 1e-10 relative).
 *
 * Why not libm: eq. 5 for four wheels is 156 tanh calls and 4 x 481 multiply-adds at input set 7;
 * libm's tanh (10-18 ns a call here, scalar, with branches on the argument) was 90 % of the network's
 * time and keeps the compiler from running the four wheels in the lanes of one vector register.
 * network_tanh is branch-free straight-line arithmetic that gcc -O2 vectorises (SSE2 on x86-64, NEON
 * on ARM).
 *
 * network_tanh(x), and the error bound. For a = min(|x|, 20) and y = -2a:
 *
 *   1. k = round(y / ln 2) by the shifter trick (y / ln 2 + 1.5 * 2^52: the sum's low mantissa bits
 *      hold k; round-to-nearest, the FPU default), and r = y - k ln 2, so |r| <= ln 2 / 2 + 1e-15.
 *   2. p = r (1 + r/2! + ... + r^8/9!) ~ expm1(r), the Taylor polynomial of degree 9. Its remainder
 *      is e^xi r^10 / 10! (|xi| <= |r|) and |expm1(r)| >= |r| e^-|r|, so the relative error is
 *      rho <= |r|^9 e^(2|r|) / 10! <= 0.3466^9 * 2 / 3628800 = 4.0e-11. It is evaluated as
 *      p = r + r^2 ((c2 + c3 r + r^2 (c4 + c5 r)) + r^4 ((c6 + c7 r) + r^2 (c8 + c9 r))), c_j = 1/j!
 *      (Estrin's scheme: 6 dependent multiply-add steps after r instead of Horner's 9, the same
 *      polynomial; every partial sum is positive for |r| <= 0.35, so its roundings stay a few ulp).
 *   3. expm1(y) = s p + (s - 1) with s = 2^k, built from k's bits (k >= -58, a normal number).
 *      For k = 0 that is p itself; for k <= -1, s |expm1(r)| <= 0.207 and |expm1(y)| >= 0.293, so
 *      the error of em = expm1(y) is at most rho |em| in every case.
 *   4. tanh(a) = q / (2 - q) with q = -expm1(-2a) in [0, 1). A relative error d of q gives
 *      d * 2 / (2 - q) in the quotient, at most 1.41 d on the range of step 3 (for k <= -1 the
 *      error of em is even smaller than rho |em|; it shrinks by half with every further k).
 *   5. tanh(x) = copysign(tanh(a), x); for |x| >= 20, tanh(x) = +-1 within 2 e^-40 = 8.5e-18.
 *
 * So |network_tanh(x) - tanh(x)| <= 1.41 * 4.0e-11 + (about 30 roundings) <= 1e-10 |tanh(x)| for
 * every double x (so also at most 1e-10 absolute), tiny (k = 0: no cancellation, p carries r's
 * relative precision) or large. NaN gives NaN, +-inf gives +-1, -0 gives -0.
 * tests/test_native_network.py checks it against libm's tanh on millions of points from 1e-300 to
 * 1e300 and at the seams (|x| = (j + 1/2) ln 2 / 2 and 20). In the float build (-DESTIMATOR_FLOAT32)
 * the same steps run in float: the truncation error is the same, the roundings give a few float ulp
 * (measured in that test). */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "network.h"
#include "estimator_weights.h"

#define NW N_WHEELS

#ifdef ESTIMATOR_FLOAT32
typedef uint32_t real_bits;
#define REAL(c) c##f
#define EXPONENT_BIAS 127u
#define MANTISSA_BITS 23
#define SHIFTER 0x1.8p23f
#define ABS(x) fabsf(x)
#define COPYSIGN(x, y) copysignf(x, y)
#else
typedef uint64_t real_bits;
#define REAL(c) c
#define EXPONENT_BIAS 1023u
#define MANTISSA_BITS 52
#define SHIFTER 0x1.8p52
#define ABS(x) fabs(x)
#define COPYSIGN(x, y) copysign(x, y)
#endif

/* On x86-64 ELF (Linux) builds with gcc, the network is compiled twice, for the x86-64 baseline
 * (SSE2: two doubles a vector) and for AVX2 (four: the four wheels in one register), and the loader
 * picks the one the CPU runs (gcc's target_clones, an ifunc). Both run the same IEEE operations in
 * the same order (-std=c99 implies -ffp-contract=off: no fused multiply-adds), so their results are
 * bit-identical. Other targets (Windows, ARM: NEON) and -DESTIMATOR_BASELINE_ISA get one plain build. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__) && \
    !defined(ESTIMATOR_BASELINE_ISA)
#define VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define VECTOR_CLONES
#endif

/* The layer code below must be inlined into each clone with its constants (rows, weight sets), and
 * the loop over the 13 rows unrolled, so that the 13 rows' accumulators are 13 vector registers;
 * gcc would otherwise keep them in memory (a load, an add and a store for each multiply-add).
 * Other compilers get plain C99 (`inline`, no pragma) and the same results. */
#if defined(__GNUC__) || defined(__clang__)
#define ALWAYS_INLINE __attribute__((always_inline)) inline
#elif defined(_MSC_VER)
#define ALWAYS_INLINE __forceinline
#else
#define ALWAYS_INLINE inline
#endif
#if defined(__clang__)
#define UNROLL_ROWS _Pragma("unroll 16")
#elif defined(__GNUC__) && __GNUC__ >= 8
#define UNROLL_ROWS _Pragma("GCC unroll 16")
#else
#define UNROLL_ROWS
#endif

#define TANH_CLAMP REAL(20.0)
#define INV_LN2 REAL(1.4426950408889634)
#define LN2 REAL(0.69314718055994531)

/* min(|x|, TANH_CLAMP); NaN stays NaN and reaches the result of tanh_core. gcc turns exactly this
 * form into a vector min when it stands alone in a loop; followed by arithmetic in the same loop it
 * becomes a branch that -ftrapping-math (the default) forbids to if-convert, hence two loops (with
 * C99's quiet isgreater instead of > it stays a branch too, 2.5x slower: measured). */
static ALWAYS_INLINE real_t clamped_abs(real_t x)
{
    const real_t a = ABS(x);
    return a > TANH_CLAMP ? TANH_CLAMP : a;
}

/* Steps 1-5 above for a = clamped_abs(x); straight-line, so that the loops below vectorise it.
 * a * (-2 / ln 2) is (-2a) / ln 2 rounded the same way (the factor 2 is exact). */
static ALWAYS_INLINE real_t tanh_core(real_t a, real_t x)
{
    const real_t y = -2 * a;
    real_t kd = a * (-2 * INV_LN2) + SHIFTER, r, r2, r4, p23, p45, p67, p89, p, s, em;
    real_bits bits;
    memcpy(&bits, &kd, sizeof bits); /* low bits: k (two's complement) + the shifter's */
    kd -= SHIFTER;
    r = y - kd * LN2;
    r2 = r * r;
    r4 = r2 * r2;
    p23 = REAL(1.0) / 2 + r * (REAL(1.0) / 6);
    p45 = REAL(1.0) / 24 + r * (REAL(1.0) / 120);
    p67 = REAL(1.0) / 720 + r * (REAL(1.0) / 5040);
    p89 = REAL(1.0) / 40320 + r * (REAL(1.0) / 362880);
    p = (p23 + r2 * p45) + r4 * (p67 + r2 * p89);
    p = r + r2 * p;
    bits = (bits + EXPONENT_BIAS) << MANTISSA_BITS; /* 2^k: the shifter's bits are shifted out */
    memcpy(&s, &bits, sizeof s);
    em = s * p + (s - 1);
    return COPYSIGN((0 - em) / (2 + em), x);
}

real_t network_tanh(real_t x) { return tanh_core(clamped_abs(x), x); }

const NetworkWeights *network_for_input_set(int input_set)
{
    size_t i;
    for (i = 0; i < sizeof NETWORKS / sizeof NETWORKS[0]; i++)
        if (NETWORKS[i].input_set == input_set) return &NETWORKS[i];
    return NULL;
}

/* One layer for the four wheels: out[r][w] = f(sum_c W[r][c][w'] in[c][w] + b[r][w']) for r < rows,
 * with w' = w for one set of weights per wheel (sets = NW) and w' = 0 for weights shared by the
 * wheels (sets = 1), and f = tanh (activation 1) or the identity (0). The column loop is outermost
 * and the rows are unrolled inside it: every (row, wheel) sum is its own chain of additions (13
 * independent vector chains hide the adder's latency), each wheel loop is one vector operation, and
 * in[c] is read once. The bias is added after the sum, as numpy does (W x + b), then the activation
 * runs over the whole layer. Inlined with constant rows, sets and activation. */
static ALWAYS_INLINE void layer(const real_t *W, const real_t *b, const int rows, int cols, const real_t in[][NW],
                                real_t out[][NW], const int sets, const int activation)
{
    const int lane = sets > 1;
    const size_t row = (size_t)cols * sets;
    real_t acc[NET_HIDDEN][NW];
    int r, c, w;
    for (r = 0; r < rows; r++)
        for (w = 0; w < NW; w++) acc[r][w] = 0;
    for (c = 0; c < cols; c++) {
        UNROLL_ROWS
        for (r = 0; r < rows; r++)
            for (w = 0; w < NW; w++) acc[r][w] += W[r * row + (size_t)c * sets + w * lane] * in[c][w];
    }
    if (!activation) {
        for (r = 0; r < rows; r++)
            for (w = 0; w < NW; w++) out[r][w] = acc[r][w] + b[(size_t)r * sets + w * lane];
        return;
    }
    for (r = 0; r < rows; r++)
        for (w = 0; w < NW; w++) {
            acc[r][w] += b[(size_t)r * sets + w * lane];
            out[r][w] = clamped_abs(acc[r][w]); /* the clamp's own loop (see clamped_abs) */
        }
    for (r = 0; r < rows; r++)
        for (w = 0; w < NW; w++) out[r][w] = tanh_core(out[r][w], acc[r][w]);
}

/* The whole of eq. 5 (normalisation, the four layers, the output clip) in one function, so that the
 * CPU dispatch happens once per evaluation and the normalisation's divisions run four wheels a
 * vector too. */
static ALWAYS_INLINE void evaluate(const NetworkWeights *net, const double features[N_WHEELS][N_FEATURES],
                                   double mu_hat[N_WHEELS], const int sets)
{
    const int n = net->n_features;
    real_t x[N_FEATURES][NW], h1[NET_HIDDEN][NW], h2[NET_HIDDEN][NW], mu[1][NW];
    int c, w;
    for (c = 0; c < n; c++)
        for (w = 0; w < NW; w++) x[c][w] = (real_t)features[w][c] / net->feature_max[c];
    layer(net->W1, net->b1, NET_HIDDEN, n, x, h1, sets, 1);
    layer(net->W2, net->b2, NET_HIDDEN, NET_HIDDEN, h1, h2, sets, 1);
    layer(net->W3, net->b3, NET_HIDDEN, NET_HIDDEN, h2, h1, sets, 1);
    layer(net->W4, net->b4, 1, NET_HIDDEN, h1, mu, sets, 0);
    for (w = 0; w < NW; w++) {
        double m = mu[0][w];
        /* np.minimum(np.maximum(mu, low), high) */
        if (!(m >= net->output_low)) m = net->output_low;
        if (m > net->output_high) m = net->output_high;
        mu_hat[w] = m;
    }
}

/* One set of weights per wheel (all shipped input sets). */
VECTOR_CLONES static void evaluate_per_wheel(const NetworkWeights *net, const double features[N_WHEELS][N_FEATURES],
                                             double mu_hat[N_WHEELS])
{
    evaluate(net, features, mu_hat, NW);
}

/* Weights shared by the four wheels. */
VECTOR_CLONES static void evaluate_shared(const NetworkWeights *net, const double features[N_WHEELS][N_FEATURES],
                                          double mu_hat[N_WHEELS])
{
    evaluate(net, features, mu_hat, 1);
}

void network_evaluate(const NetworkWeights *net, const double features[N_WHEELS][N_FEATURES],
                      double mu_hat[N_WHEELS])
{
    if (net->n_sets == 1)
        evaluate_shared(net, features, mu_hat);
    else
        evaluate_per_wheel(net, features, mu_hat);
}
