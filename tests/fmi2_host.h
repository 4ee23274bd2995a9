/* What the test hosts dll_host.c and native_c_host.c share: loading an FMI 2.0 Co-Simulation binary
 * (dlopen, or LoadLibrary when built for Windows), a logger that prints to stderr and counts the
 * warnings, reading a CSV trace, and instantiating, stepping and freeing one instance named "host".
 * Header-only: each host is one C file its test compiles with a single gcc (or mingw-w64) command.
 */
#ifndef FMI2_HOST_H
#define FMI2_HOST_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef _WIN32
#include <windows.h>
#define HOST_OPEN(path) ((void *)LoadLibraryA(path))
#define HOST_SYMBOL(library, name) ((void *)GetProcAddress((HMODULE)(library), name))
#define HOST_LOAD_ERROR() "LoadLibrary failed"
#else
#include <dlfcn.h>
#define HOST_OPEN(path) dlopen(path, RTLD_NOW | RTLD_LOCAL)
#define HOST_SYMBOL(library, name) dlsym(library, name)
#define HOST_LOAD_ERROR() dlerror()
#endif

#include "fmi2Functions.h"

/* The FMI functions the hosts call, loaded from the binary by host_load. */
typedef struct {
    fmi2InstantiateTYPE *fmi2Instantiate;
    fmi2SetupExperimentTYPE *fmi2SetupExperiment;
    fmi2EnterInitializationModeTYPE *fmi2EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *fmi2ExitInitializationMode;
    fmi2SetRealTYPE *fmi2SetReal;
    fmi2DoStepTYPE *fmi2DoStep;
    fmi2GetRealTYPE *fmi2GetReal;
    fmi2GetIntegerTYPE *fmi2GetInteger;
    fmi2GetBooleanTYPE *fmi2GetBoolean;
    fmi2TerminateTYPE *fmi2Terminate;
    fmi2FreeInstanceTYPE *fmi2FreeInstance;
} HostApi;

static int host_warnings; /* messages the FMU logged with status fmi2Warning */

static void host_log(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                     fmi2String message, ...)
{
    va_list args;
    (void)env;
    if (status == fmi2Warning) host_warnings++;
    fprintf(stderr, "[%s] %d %s: ", instance, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fprintf(stderr, "\n");
}

static const fmi2CallbackFunctions host_callbacks = {host_log, calloc, free, NULL, NULL};

/* Load the binary at path and every function of api; 0 on success, else 1 after saying why on stderr. */
static int host_load(const char *path, HostApi *api)
{
    void *library = HOST_OPEN(path);
    if (!library) {
        fprintf(stderr, "cannot load %s: %s\n", path, HOST_LOAD_ERROR());
        return 1;
    }
#define HOST_LOAD(name)                                                                                      \
    if (!(api->name = (name##TYPE *)HOST_SYMBOL(library, #name))) {                                          \
        fprintf(stderr, "missing symbol %s\n", #name);                                                       \
        return 1;                                                                                            \
    }
    HOST_LOAD(fmi2Instantiate)
    HOST_LOAD(fmi2SetupExperiment)
    HOST_LOAD(fmi2EnterInitializationMode)
    HOST_LOAD(fmi2ExitInitializationMode)
    HOST_LOAD(fmi2SetReal)
    HOST_LOAD(fmi2DoStep)
    HOST_LOAD(fmi2GetReal)
    HOST_LOAD(fmi2GetInteger)
    HOST_LOAD(fmi2GetBoolean)
    HOST_LOAD(fmi2Terminate)
    HOST_LOAD(fmi2FreeInstance)
#undef HOST_LOAD
    return 0;
}

/* Read a CSV trace (a header line, then rows of `columns` numbers: time [s], then the inputs) into
 * rows[max_rows * columns], row-major; return the number of rows, or -1 if the file cannot be read. */
static long host_read_trace(const char *path, double *rows, int columns, long max_rows)
{
    char header[4096];
    long n = 0;
    FILE *in = fopen(path, "r");
    if (!in) return -1;
    if (!fgets(header, sizeof header, in)) {
        fclose(in);
        return -1;
    }
    while (n < max_rows) {
        int i, got = 0;
        for (i = 0; i < columns; i++) got += fscanf(in, i ? ",%lf" : "%lf", &rows[n * columns + i]);
        if (got != columns) break;
        n++;
    }
    fclose(in);
    return n;
}

/* Instantiate "host" and initialise it for a run from start_time [s]; NULL if a call fails. */
static fmi2Component host_start(const HostApi *api, const char *guid, const char *resource_uri, fmi2Boolean logging,
                                double start_time)
{
    fmi2Component c =
        api->fmi2Instantiate("host", fmi2CoSimulation, guid, resource_uri, &host_callbacks, fmi2False, logging);
    if (!c) return NULL;
    if (api->fmi2SetupExperiment(c, fmi2False, 0.0, start_time, fmi2False, 0.0) != fmi2OK ||
        api->fmi2EnterInitializationMode(c) != fmi2OK || api->fmi2ExitInitializationMode(c) != fmi2OK)
        return NULL;
    return c;
}

/* Set the n Real inputs vrs to row[1..n], step from row[0] to next_time [s]; the failing status of
 * fmi2SetReal (above fmi2Warning), else fmi2DoStep's. */
static fmi2Status host_step(const HostApi *api, fmi2Component c, const fmi2ValueReference *vrs, size_t n,
                            const double *row, double next_time)
{
    fmi2Status status = api->fmi2SetReal(c, vrs, n, row + 1);
    if (status > fmi2Warning) return status;
    return api->fmi2DoStep(c, row[0], next_time - row[0], fmi2True);
}

static void host_stop(const HostApi *api, fmi2Component c)
{
    api->fmi2Terminate(c);
    api->fmi2FreeInstance(c);
}

#endif
