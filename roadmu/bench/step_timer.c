/* Bare step of FrictionEstimatorNative: model_do_step called directly in a loop, no FMI wrapper,
 * no importer. Compiled by roadmu/bench/bare_step.py against the sources/ folder of the built FMU
 * (same flags as the FMU, without -shared), so it times exactly the code the FMU runs.
 *
 *     step_timer TRACE.bin ROWS REPEATS STEP
 *
 * TRACE.bin: ROWS x 10 doubles (vx, omega fl..rr, p fl..rr, mass), row k is the sample at k*STEP.
 * Prints one line of JSON: ns per model_do_step (best of REPEATS passes over the trace), ns per
 * evaluation of the network for four wheels, and a checksum of the outputs.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmu_model.h"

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

int main(int argc, char **argv)
{
    static ModelData model; /* ~100 kB of buffers: not on the stack */
    FmuLogger log = {0};
    double *trace, step, best = 1e300, checksum = 0.0, start, network_ns;
    const double features[N_FEATURES] = {20.0, -6.0, 0.05, 2150.0, 60.0, 300.0};
    const NetworkWeights *net;
    long rows, repeats, r, k, n_net = 200000;
    volatile double sink = 0.0;
    FILE *file;
    if (argc != 5) {
        fprintf(stderr, "usage: %s TRACE.bin ROWS REPEATS STEP\n", argv[0]);
        return 2;
    }
    rows = atol(argv[2]);
    repeats = atol(argv[3]);
    step = atof(argv[4]);
    trace = (double *)malloc(sizeof(double) * 10 * (size_t)rows);
    file = fopen(argv[1], "rb");
    if (!trace || !file || fread(trace, sizeof(double) * 10, (size_t)rows, file) != (size_t)rows) {
        fprintf(stderr, "cannot read %ld rows from %s\n", rows, argv[1]);
        return 1;
    }
    fclose(file);
    for (r = 0; r < repeats; r++) {
        double elapsed;
        model_reset(&model);
        if (model_initialize(&model, &log) != fmi2OK) return 1;
        start = now_ns();
        for (k = 0; k < rows; k++) {
            set_inputs(&model.var, trace + 10 * k);
            model_do_step(&model, k * step, step, &log);
        }
        elapsed = now_ns() - start;
        if (elapsed < best) best = elapsed;
        checksum += model.var.mu_hat_fl + model.var.mu_hat_rr + model.var.road_class_rl;
    }
    net = network_for_input_set(model.var.input_set);
    start = now_ns();
    for (k = 0; k < n_net; k++) {
        int wheel;
        for (wheel = 0; wheel < N_WHEELS; wheel++) sink += network_evaluate(net, wheel, features);
    }
    network_ns = (now_ns() - start) / n_net;
    printf("{\"ns_per_step\": %.3f, \"ns_per_network_4_wheels\": %.3f, \"rows\": %ld, \"checksum\": %.17g, "
           "\"messages\": %ld}\n",
           best / rows, network_ns, rows, checksum + 0.0 * sink, messages);
    free(trace);
    return 0;
}
