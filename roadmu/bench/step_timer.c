/* Bare step of FrictionEstimatorNative: model_do_step called directly in a loop, no FMI wrapper,
 * no importer. Compiled by roadmu/bench/bare_step.py against the sources/ folder of the built FMU
 * (same flags as the FMU, without -shared), so it times exactly the code the FMU runs.
 *
 *     step_timer TRACE.bin ROWS REPEATS STEP [MU_HAT.bin]
 *
 * TRACE.bin: ROWS x 10 doubles (vx, omega fl..rr, p fl..rr, mass), row k is the sample at k*STEP.
 * Prints one line of JSON: ns per model_do_step (best of REPEATS passes over the trace), ns per
 * evaluation of the network for four wheels (best block of 50), the same for a reference network
 * that calls libm's tanh wheel by wheel (the implementation before the vectorised one, timed
 * alternately with it so that both see the same machine load), and a checksum of the outputs.
 * MU_HAT.bin, if given, receives ROWS x 4 doubles: mu_hat fl..rr after each step of the first pass
 * (written after the timing, from a buffer allocated before it). Built with -DESTIMATOR_FLOAT32, it
 * times and records the float network (see network.h).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmu_model.h"

/* Heap calls while the model steps: bare_step.py links with -Wl,--wrap=malloc,... so that every
 * malloc, calloc and realloc of the model code lands here. The estimator must make none. */
static long heap_calls;
static int counting;
void *__real_malloc(size_t size);
void *__real_calloc(size_t count, size_t size);
void *__real_realloc(void *pointer, size_t size);
void *__wrap_malloc(size_t size)
{
    heap_calls += counting;
    return __real_malloc(size);
}
void *__wrap_calloc(size_t count, size_t size)
{
    heap_calls += counting;
    return __real_calloc(count, size);
}
void *__wrap_realloc(void *pointer, size_t size)
{
    heap_calls += counting;
    return __real_realloc(pointer, size);
}

#define NETWORK_BLOCK 50
#define NETWORK_BLOCKS 4000

static long messages;

void fmu_log(const FmuLogger *log, fmi2Status status, const char *category, const char *format, ...)
{
    (void)log;
    (void)status;
    (void)category;
    (void)format;
    messages++;
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static void set_inputs(ModelVariables *v, const double *row)
{
    v->vx = row[0];
    v->omega_fl = row[1];
    v->omega_fr = row[2];
    v->omega_rl = row[3];
    v->omega_rr = row[4];
    v->p_fl = row[5];
    v->p_fr = row[6];
    v->p_rl = row[7];
    v->p_rr = row[8];
    v->mass = row[9];
}

/* One wheel's eq. 5 with libm's tanh, scalar: the reference the vectorised network is timed against.
 * Reads the same weight tables (layout [rows][cols][n_sets], see network.h). */
static double reference_layer(const real_t *W, const real_t *b, int rows, int cols, int sets, int wheel,
                              const double *in, double *out, int apply_tanh)
{
    int r, c;
    double sum = 0.0;
    for (r = 0; r < rows; r++) {
        sum = 0.0;
        for (c = 0; c < cols; c++) sum += W[((size_t)r * cols + c) * sets + wheel] * in[c];
        sum += b[(size_t)r * sets + wheel];
        out[r] = apply_tanh ? tanh(sum) : sum;
    }
    return sum;
}

static double reference_network(const NetworkWeights *net, int wheel, const double *features)
{
    const int n = net->n_features, H = NET_HIDDEN, sets = net->n_sets, k = sets == 1 ? 0 : wheel;
    double x[N_FEATURES], h1[NET_HIDDEN], h2[NET_HIDDEN];
    int i;
    for (i = 0; i < n; i++) x[i] = features[i] / net->feature_max[i];
    reference_layer(net->W1, net->b1, H, n, sets, k, x, h1, 1);
    reference_layer(net->W2, net->b2, H, H, sets, k, h1, h2, 1);
    reference_layer(net->W3, net->b3, H, H, sets, k, h2, h1, 1);
    return reference_layer(net->W4, net->b4, 1, H, sets, k, h1, h2, 0);
}

/* Mean ns of one four-wheel network evaluation, vectorised (`reference` 0) or the libm reference. */
static double time_network(const NetworkWeights *net, const double features[N_WHEELS][N_FEATURES], long count,
                           int reference, volatile double *sink)
{
    double mu[N_WHEELS], start = now_ns();
    long k;
    int wheel;
    for (k = 0; k < count; k++) {
        if (reference)
            for (wheel = 0; wheel < N_WHEELS; wheel++) mu[wheel] = reference_network(net, wheel, features[wheel]);
        else
            network_evaluate(net, features, mu);
        *sink += mu[0] + mu[3];
    }
    return (now_ns() - start) / count;
}

/* The trace file's ROWS x 10 doubles (malloc'ed), or NULL after saying why on stderr. */
static double *read_trace(const char *path, long rows)
{
    double *trace = (double *)malloc(sizeof(double) * 10 * (size_t)rows);
    FILE *file = fopen(path, "rb");
    if (!trace || !file || fread(trace, sizeof(double) * 10, (size_t)rows, file) != (size_t)rows) {
        fprintf(stderr, "cannot read %ld rows from %s\n", rows, path);
        return NULL;
    }
    fclose(file);
    return trace;
}

/* Best ns of `repeats` passes of model_do_step over the trace; mu_hat (if not NULL) receives the
 * first pass's estimates, checksum the sum of some outputs after each pass. -1 if initialising fails. */
static double time_steps(ModelData *model, const double *trace, long rows, long repeats, double step,
                         double *mu_hat, double *checksum)
{
    FmuLogger log = {0};
    double best = 1e300;
    long r, k;
    for (r = 0; r < repeats; r++) {
        double elapsed, start;
        model_reset(model);
        if (model_initialize(model, &log) != fmi2OK) return -1.0;
        counting = 1;
        start = now_ns();
        for (k = 0; k < rows; k++) {
            set_inputs(&model->var, trace + 10 * k);
            model_do_step(model, k * step, step, &log);
            if (mu_hat && r == 0) {
                double *out = mu_hat + N_WHEELS * k;
                out[0] = model->var.mu_hat_fl;
                out[1] = model->var.mu_hat_fr;
                out[2] = model->var.mu_hat_rl;
                out[3] = model->var.mu_hat_rr;
            }
        }
        elapsed = now_ns() - start;
        counting = 0;
        if (elapsed < best) best = elapsed;
        *checksum += model->var.mu_hat_fl + model->var.mu_hat_rr + model->var.road_class_rl;
    }
    return best;
}

/* Blocks of NETWORK_BLOCK evaluations, the two networks alternately; the best block of each is one
 * the other processes on this shared machine did not interrupt. Mean ns per evaluation of each. */
static void time_networks(const NetworkWeights *net, volatile double *sink, double *network_ns,
                          double *reference_ns)
{
    /* Four wheels of a braking on snow (V0, dVx, slip, mass, P, dP in the features.py units). */
    const double features[N_WHEELS][N_FEATURES] = {{20.0, -6.0, 0.05, 2150.0, 60.0, 300.0},
                                                   {20.0, -6.0, 0.06, 2150.0, 58.0, 280.0},
                                                   {20.0, -6.0, 0.03, 2150.0, 35.0, 150.0},
                                                   {20.0, -6.0, 0.035, 2150.0, 36.0, 160.0}};
    long r;
    *network_ns = *reference_ns = 1e300;
    for (r = 0; r < NETWORK_BLOCKS; r++) {
        double ns = time_network(net, features, NETWORK_BLOCK, 0, sink);
        if (ns < *network_ns) *network_ns = ns;
        ns = time_network(net, features, NETWORK_BLOCK, 1, sink);
        if (ns < *reference_ns) *reference_ns = ns;
    }
}

int main(int argc, char **argv)
{
    static ModelData model; /* ~100 kB of buffers: not on the stack */
    double *trace, step, best, checksum = 0.0, network_ns, network_ref_ns;
    long rows, repeats;
    volatile double sink = 0.0;
    double *mu_hat = NULL;
    FILE *file;
    if (argc != 5 && argc != 6) {
        fprintf(stderr, "usage: %s TRACE.bin ROWS REPEATS STEP [MU_HAT.bin]\n", argv[0]);
        return 2;
    }
    rows = atol(argv[2]);
    repeats = atol(argv[3]);
    step = atof(argv[4]);
    if (!(trace = read_trace(argv[1], rows))) return 1;
    if (argc == 6 && !(mu_hat = (double *)malloc(sizeof(double) * N_WHEELS * (size_t)rows))) return 1;
    best = time_steps(&model, trace, rows, repeats, step, mu_hat, &checksum);
    if (best < 0.0) return 1;
    time_networks(network_for_input_set(model.var.input_set), &sink, &network_ns, &network_ref_ns);
    printf("{\"ns_per_step\": %.3f, \"ns_per_network_4_wheels\": %.3f, \"ns_per_reference_network_4_wheels\": "
           "%.3f, \"rows\": %ld, \"steps_run\": %ld, \"heap_calls_in_steps\": %ld, \"checksum\": %.17g, "
           "\"messages\": %ld}\n",
           best / rows, network_ns, network_ref_ns, rows, rows * repeats, heap_calls, checksum + 0.0 * sink,
           messages);
    if (mu_hat) {
        file = fopen(argv[5], "wb");
        if (!file || fwrite(mu_hat, sizeof(double) * N_WHEELS, (size_t)rows, file) != (size_t)rows) return 1;
        fclose(file);
        free(mu_hat);
    }
    free(trace);
    return 0;
}
