/* A small portable FMI 2.0 Co-Simulation host: the same C file is built with gcc (dlopen, the linux64
 * binary) and with the win64 cross compiler (LoadLibrary, the win64 DLL, run under wine) by
 * test_cross_binaries.py, so the two platforms' binaries of one FMU are compared through one program.
 *
 *     dll_host BINARY GUID TRACE.csv OUT.csv INPUT_VRS OUTPUT_VRS
 *
 * INPUT_VRS: comma-separated value references of the Real inputs, in TRACE.csv's column order after
 * time; OUTPUT_VRS: those of the Real outputs to record. The host sets row k's inputs, steps from
 * time[k] to time[k+1] and writes time[k+1] and the outputs with %.17g (exact doubles) to OUT.csv.
 * Loading, stepping and logging: fmi2_host.h, shared with native_c_host.c.
 */
#include <stdio.h>
#include <stdlib.h>

#include "fmi2_host.h"

#define MAX_ROWS 20000
#define MAX_VRS 64

/* Parse "1,2,3" into vrs; return the count, or -1 if there are too many. */
static int parse_vrs(const char *text, fmi2ValueReference vrs[MAX_VRS])
{
    int n = 0;
    char *end;
    while (*text) {
        if (n == MAX_VRS) return -1;
        vrs[n++] = (fmi2ValueReference)strtoul(text, &end, 10);
        text = *end == ',' ? end + 1 : end;
        if (end == text && *end) return -1;
    }
    return n;
}

int main(int argc, char **argv)
{
    static double rows[MAX_ROWS * (1 + MAX_VRS)];
    fmi2ValueReference input_vrs[MAX_VRS], output_vrs[MAX_VRS];
    fmi2Real outputs[MAX_VRS];
    int n_inputs, n_outputs, i;
    long n, k;
    HostApi api;
    FILE *out;
    fmi2Component c;
    if (argc != 7 || (n_inputs = parse_vrs(argv[5], input_vrs)) < 1 || (n_outputs = parse_vrs(argv[6], output_vrs)) < 1) {
        fprintf(stderr, "usage: %s BINARY GUID TRACE.csv OUT.csv INPUT_VRS OUTPUT_VRS\n", argv[0]);
        return 2;
    }
    if (host_load(argv[1], &api)) return 1;
    n = host_read_trace(argv[3], rows, 1 + n_inputs, MAX_ROWS);
    if (n < 1 || !(c = host_start(&api, argv[2], "", fmi2False, rows[0]))) return 1;
    out = fopen(argv[4], "w");
    if (!out) return 1;
    for (k = 0; k + 1 < n; k++) {
        const double *row = &rows[k * (1 + n_inputs)], next_time = row[1 + n_inputs];
        if (host_step(&api, c, input_vrs, n_inputs, row, next_time) > fmi2Warning) return 1;
        if (api.fmi2GetReal(c, output_vrs, n_outputs, outputs) != fmi2OK) return 1;
        fprintf(out, "%.17g", next_time);
        for (i = 0; i < n_outputs; i++) fprintf(out, ",%.17g", outputs[i]);
        fprintf(out, "\n");
    }
    fclose(out);
    host_stop(&api, c);
    printf("%ld steps\n", n - 1);
    return 0;
}
