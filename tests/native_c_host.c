/* A minimal FMI 2.0 Co-Simulation host in C, with no Python: the test_native_c_host.py check that
 * FrictionEstimatorNative.fmu runs where pythonfmu FMUs cannot (see docs/toolchain.md).
 *
 *     native_c_host BINARY.so GUID RESOURCE_URI TRACE.csv OUT.csv
 *
 * host_layout.h (written by the test from the modelDescription) gives the value references:
 * N_INPUTS and INPUT_VRS, N_REALS / REAL_VRS, N_INTS / INT_VRS, N_BOOLS / BOOL_VRS of the outputs,
 * and OUTPUT_HEADER, the CSV header of the outputs (reals, then booleans, then integers).
 * TRACE.csv: a header line, then rows "time,<inputs in INPUT_VRS order>". The host dlopens the
 * binary, instantiates it with a logger that prints to stderr, sets the inputs of row k, steps from
 * time[k] to time[k+1] and writes time[k+1] and every output to OUT.csv. Its stdout is one line of
 * JSON, which says among others whether libpython is mapped into the process. Loading, stepping and
 * logging: fmi2_host.h, shared with dll_host.c.
 */
#include <stdio.h>
#include <string.h>

#include "fmi2_host.h"
#include "host_layout.h"

#define MAX_ROWS 200000
#define COLUMNS (1 + N_INPUTS)

static int python_mapped(void)
{
    char line[512];
    int found = 0;
    FILE *maps = fopen("/proc/self/maps", "r");
    if (!maps) return -1;
    while (fgets(line, sizeof line, maps))
        if (strstr(line, "libpython")) found = 1;
    fclose(maps);
    return found;
}

/* Read every output of c and write them as one CSV row at time [s]: reals, booleans, integers. */
static int write_outputs(const HostApi *api, fmi2Component c, double time, FILE *out)
{
    fmi2Real real_out[N_REALS];
    fmi2Integer int_out[N_INTS];
    fmi2Boolean bool_out[N_BOOLS];
    int i;
    if (api->fmi2GetReal(c, REAL_VRS, N_REALS, real_out) != fmi2OK ||
        api->fmi2GetInteger(c, INT_VRS, N_INTS, int_out) != fmi2OK ||
        api->fmi2GetBoolean(c, BOOL_VRS, N_BOOLS, bool_out) != fmi2OK)
        return 1;
    fprintf(out, "%.17g", time);
    for (i = 0; i < N_REALS; i++) fprintf(out, ",%.17g", real_out[i]);
    for (i = 0; i < N_BOOLS; i++) fprintf(out, ",%d", bool_out[i] ? 1 : 0);
    for (i = 0; i < N_INTS; i++) fprintf(out, ",%d", int_out[i]);
    fprintf(out, "\n");
    return 0;
}

int main(int argc, char **argv)
{
    static double rows[MAX_ROWS * COLUMNS];
    long n, k;
    int warning_steps = 0;
    HostApi api;
    FILE *out;
    fmi2Component c;
    if (argc != 6) {
        fprintf(stderr, "usage: %s BINARY.so GUID RESOURCE_URI TRACE.csv OUT.csv\n", argv[0]);
        return 2;
    }
    if (host_load(argv[1], &api)) return 1;
    n = host_read_trace(argv[4], rows, COLUMNS, MAX_ROWS);
    if (n < 1 || !(c = host_start(&api, argv[2], argv[3], fmi2True, rows[0]))) return 1;
    out = fopen(argv[5], "w");
    if (!out) return 1;
    fprintf(out, "time,%s\n", OUTPUT_HEADER);
    for (k = 0; k + 1 < n; k++) {
        const double *row = &rows[k * COLUMNS], next_time = row[COLUMNS];
        fmi2Status status = host_step(&api, c, INPUT_VRS, N_INPUTS, row, next_time);
        if (status > fmi2Warning) return 1;
        warning_steps += status == fmi2Warning;
        if (write_outputs(&api, c, next_time, out)) return 1;
    }
    fclose(out);
    host_stop(&api, c);
    printf("{\"steps\": %ld, \"warning_steps\": %d, \"logged_warnings\": %d, \"python_mapped\": %d}\n", n - 1,
           warning_steps, host_warnings, python_mapped());
    return 0;
}
