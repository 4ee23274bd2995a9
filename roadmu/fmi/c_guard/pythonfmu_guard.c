/* The FMI 2 binary of a pythonfmu 0.7.0 FMU: the C runtime's call rules in front of pythonfmu's own
 * binary, which the build renames to <Id>_pythonfmu (see roadmu/fmi/pythonfmu_guard.py).
 *
 * pythonfmu 0.7.0's binary forwards every call to Python in any state, dereferences a NULL instance,
 * ignores the GUID, maps do_step to fmi2OK/fmi2Discard only and answers a Python exception with
 * fmi2Fatal after dropping its references to the Python instance and class. This library exports
 * every FMI 2 Co-Simulation function and lets the C runtime's FMI 2 layer (fmi2_cosim.c, included
 * below under the names native_fmi2*, with fmu_instance.c beside it) judge each call first: NULL
 * instance, the state masks, the GUID, h <= 0, value references, types, causality, fixed parameters,
 * the serialized-state header. Only a call the runtime accepts reaches pythonfmu's binary, whose
 * answer then decides:
 *
 * - fmi2Fatal (a Python exception) becomes fmi2Error: the instance goes to the error state as after
 *   any fmi2Error, its Python part is lost (never called again, not even freed: pythonfmu's
 *   destructor would drop the same references a second time), and fmi2Reset makes a new one;
 * - an fmi2Error message logged by the Python side during the call (a refusal of roadmu_fmi2_rules,
 *   e.g. a foreign serialized state) makes the call fmi2Error;
 * - anything else is passed on as pythonfmu answered it.
 *
 * pythonfmu's instance is always made with logging on and the guard filters its messages as the C
 * runtime filters its own: warnings and errors always reach the importer, fmi2OK messages only with
 * logging on (the importer's categories are not used, as in the C runtime). Python's messages are
 * passed on as text (pythonfmu hands them to the logger as a format string).
 */
#define _GNU_SOURCE /* dladdr */

#include "fmi2Functions.h"

#define FMI2_NATIVE_NAMES
#include "fmi2_names.h" /* fmi2X -> native_fmi2X while the runtime's layer is compiled */
#include "fmi2_cosim.c"
#undef FMI2_NATIVE_NAMES
#include "fmi2_names.h" /* the plain names again: the functions below are the exported ones */

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_guid.h"     /* MODEL_GUID */
#include "guard_config.h" /* PYTHON_BINARY: file name of pythonfmu's binary beside this one */

#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif

/* ---------------------------------------------------------------- pythonfmu's binary */

#define PYTHON_FUNCTIONS(X)                                                                                            \
    X(fmi2Instantiate)                                                                                                 \
    X(fmi2FreeInstance)                                                                                                \
    X(fmi2SetupExperiment)                                                                                             \
    X(fmi2EnterInitializationMode)                                                                                     \
    X(fmi2ExitInitializationMode)                                                                                      \
    X(fmi2Terminate)                                                                                                   \
    X(fmi2Reset)                                                                                                       \
    X(fmi2GetReal)                                                                                                     \
    X(fmi2GetInteger)                                                                                                  \
    X(fmi2GetBoolean)                                                                                                  \
    X(fmi2SetReal)                                                                                                     \
    X(fmi2SetInteger)                                                                                                  \
    X(fmi2SetBoolean)                                                                                                  \
    X(fmi2GetFMUstate)                                                                                                 \
    X(fmi2SetFMUstate)                                                                                                 \
    X(fmi2FreeFMUstate)                                                                                                \
    X(fmi2SerializedFMUstateSize)                                                                                      \
    X(fmi2SerializeFMUstate)                                                                                           \
    X(fmi2DeSerializeFMUstate)                                                                                         \
    X(fmi2DoStep)

#define PYTHON_FIELD(name) name##TYPE *name;
typedef struct {
    PYTHON_FUNCTIONS(PYTHON_FIELD)
} PythonApi;

static PythonApi python;
static int python_loaded;
static char load_problem[4096 + 512];

#ifdef _WIN32
typedef HMODULE Library;
/* The folder of pythonfmu's DLL is searched for the DLLs it needs, as if the importer had loaded it. */
static Library open_library(const char *path) { return LoadLibraryExA(path, NULL, LOAD_WITH_ALTERED_SEARCH_PATH); }
static void *library_symbol(Library library, const char *name) { return (void *)GetProcAddress(library, name); }
static const char *library_error(void) { return "LoadLibrary or GetProcAddress failed"; }

static int own_path(char *path, size_t size)
{
    HMODULE self = NULL;
    DWORD n;
    if (!GetModuleHandleExA(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS | GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT,
                            (LPCSTR)(void *)&open_library, &self))
        return 0;
    n = GetModuleFileNameA(self, path, (DWORD)size);
    return n > 0 && n < size;
}
#define SEPARATORS "\\/"
#else
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *library_symbol(Library library, const char *name) { return dlsym(library, name); }
static const char *library_error(void) { return dlerror(); }

static int own_path(char *path, size_t size)
{
    Dl_info info;
    if (!dladdr((void *)&open_library, &info) || !info.dli_fname) return 0;
    return snprintf(path, size, "%s", info.dli_fname) < (int)size;
}
#define SEPARATORS "/"
#endif

/* The path of pythonfmu's binary: this library's folder (binaries/<platform>/) and PYTHON_BINARY. */
static int python_binary_path(char *path, size_t size)
{
    char *end;
    size_t folder = 0;
    if (!own_path(path, size)) return 0;
    for (end = path; *end; end++)
        if (strchr(SEPARATORS, *end)) folder = (size_t)(end - path) + 1;
    if (folder + strlen(PYTHON_BINARY) >= size) return 0;
    strcpy(path + folder, PYTHON_BINARY);
    return 1;
}

/* Load pythonfmu's binary once per process (it is never unloaded: its exit-time finaliser must run
 * at most once); NULL when done, else why not. */
static const char *load_python(void)
{
    char path[4096];
    Library library;
    const char *missing = NULL;
    if (python_loaded) return NULL;
    if (!python_binary_path(path, sizeof path)) return "cannot find this library's own folder";
    library = open_library(path);
    if (!library) {
        snprintf(load_problem, sizeof load_problem, "cannot load %s: %s", path, library_error());
        return load_problem;
    }
#define PYTHON_LOAD(name)                                                                                              \
    if (!(python.name = (name##TYPE *)library_symbol(library, #name)) && !missing) missing = #name;
    PYTHON_FUNCTIONS(PYTHON_LOAD)
    if (missing) {
        snprintf(load_problem, sizeof load_problem, "%s does not export %s", path, missing);
        return load_problem;
    }
    python_loaded = 1;
    return NULL;
}

/* ---------------------------------------------------------------- one guarded instance */

typedef struct {
    Instance *core;             /* the C runtime's instance: state, checks, copies of the values set */
    fmi2Component python;       /* pythonfmu's instance; NULL once a Python exception lost it */
    int errors;                 /* fmi2Error messages pythonfmu logged during the current call */
    size_t core_state_bytes;    /* the runtime's part of a serialized FMU state */
    fmi2Boolean no_set_prior;   /* of the fmi2DoStep being made */
    fmi2Boolean visible;        /* for a new Python instance after one was lost */
    char *resources;
    fmi2CallbackFunctions importer;  /* the importer's callbacks, copied */
    fmi2CallbackFunctions to_core;   /* the runtime's messages -> core_logger */
    fmi2CallbackFunctions to_python; /* pythonfmu's messages -> python_logger */
} Guard;

/* An FMU state: the runtime's snapshot (state, time, values) and pythonfmu's. */
typedef struct {
    void *core;
    fmi2FMUstate python;
} GuardState;

#define CORE(c) ((c) ? ((Guard *)(c))->core : NULL)

static void core_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                        fmi2String message, ...)
{
    const Guard *g = (const Guard *)env;
    char text[1024];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    g->importer.logger(g->importer.componentEnvironment, name, status, category, "%s", text);
}

static void python_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                          fmi2String message, ...)
{
    Guard *g = (Guard *)env;
    if (status == fmi2Fatal) { /* a Python exception, which the guard answers with fmi2Error */
        status = fmi2Error;
        category = "logStatusError";
    }
    if (status == fmi2Error) g->errors++;
    if (status == fmi2OK && !g->core->log.logging_on) return;
    g->importer.logger(g->importer.componentEnvironment, name, status, category, "%s", message ? message : "");
}

/* Before a call into pythonfmu: fmi2Error (with the message) once its instance is lost. */
static fmi2Status python_ready(Guard *g, const char *function)
{
    g->errors = 0;
    if (g->python) return fmi2OK;
    return fmu_error(g->core, function,
                     "the Python slave was lost with the exception reported earlier; only fmi2Reset (which makes "
                     "a new one) and fmi2FreeInstance are possible");
}

/* What the importer sees of pythonfmu's answer (see the top of this file). */
static fmi2Status python_answer(Guard *g, fmi2Status status)
{
    if (status >= fmi2Fatal) {
        g->python = NULL; /* left allocated on purpose */
        return fmi2Error;
    }
    return g->errors && status < fmi2Error ? fmi2Error : status;
}

static fmi2Status worse(fmi2Status a, fmi2Status b) { return a > b ? a : b; }

/* A call the runtime judges first (`judged`) and pythonfmu then answers (`call`, using `g`). */
#define GUARDED(c, function, judged, call)                                                                             \
    do {                                                                                                               \
        Guard *g = (Guard *)(c);                                                                                       \
        fmi2Status accepted = (judged);                                                                                \
        if (accepted > fmi2Warning) return accepted;                                                                   \
        if (python_ready(g, function) != fmi2OK) return fmu_escalate(g->core, fmi2Error);                              \
        return fmu_escalate(g->core, worse(accepted, python_answer(g, python.call)));                                  \
    } while (0)

static fmi2Status python_instantiate(Guard *g, const char *function)
{
    g->errors = 0;
    g->python = python.fmi2Instantiate(g->core->instance_name, fmi2CoSimulation, MODEL_GUID, g->resources,
                                       &g->to_python, g->visible, fmi2True);
    if (g->python) return fmi2OK;
    return fmu_error(g->core, function, "pythonfmu could not make the Python slave (see the message before)");
}

static void free_guard(Guard *g)
{
    native_fmi2FreeInstance(g->core);
    free(g->resources);
    free(g);
}

/* ---------------------------------------------------------------- the model contract */

void model_reset(ModelData *model) { set_start_values(&model->var); }

fmi2Status model_initialize(ModelData *model, const FmuLogger *log)
{
    Guard *g = (Guard *)log->environment;
    (void)model;
    if (python_ready(g, "fmi2ExitInitializationMode") != fmi2OK) return fmi2Error;
    return python_answer(g, python.fmi2ExitInitializationMode(g->python));
}

fmi2Status model_do_step(ModelData *model, double time, double step, const FmuLogger *log)
{
    Guard *g = (Guard *)log->environment;
    (void)model;
    if (python_ready(g, "fmi2DoStep") != fmi2OK) return fmi2Error;
    return python_answer(g, python.fmi2DoStep(g->python, time, step, g->no_set_prior));
}

/* ---------------------------------------------------------------- common functions */

const char *fmi2GetTypesPlatform(void) { return native_fmi2GetTypesPlatform(); }
const char *fmi2GetVersion(void) { return native_fmi2GetVersion(); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    return native_fmi2SetDebugLogging(CORE(c), loggingOn, nCategories, categories);
}

static char *copy_text(const char *text)
{
    char *copy = text ? (char *)malloc(strlen(text) + 1) : NULL;
    return copy ? strcpy(copy, text) : NULL;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Guard *g;
    const char *problem;
    if (!functions || !functions->logger) return NULL;
    g = (Guard *)calloc(1, sizeof(Guard));
    if (!g) return NULL;
    g->importer = g->to_core = g->to_python = *functions;
    g->to_core.logger = core_logger;
    g->to_python.logger = python_logger;
    g->to_core.componentEnvironment = g->to_python.componentEnvironment = g;
    g->core = native_fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &g->to_core, visible,
                                     loggingOn);
    if (!g->core) {
        free(g);
        return NULL;
    }
    g->visible = visible;
    g->resources = copy_text(fmuResourceLocation);
    fmu_serialized_size(g->core, "fmi2Instantiate", g, &g->core_state_bytes);
    problem = !g->resources ? "fmuResourceLocation is missing: the Python slave lives in the resources" : load_python();
    if (problem) fmu_error(g->core, "fmi2Instantiate", "%s", problem);
    if (problem || python_instantiate(g, "fmi2Instantiate") != fmi2OK) {
        free_guard(g);
        return NULL;
    }
    return g;
}

void fmi2FreeInstance(fmi2Component c)
{
    Guard *g = (Guard *)c;
    if (!g) return;
    if (g->python) python.fmi2FreeInstance(g->python);
    free_guard(g);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    GUARDED(c, "fmi2SetupExperiment",
            native_fmi2SetupExperiment(CORE(c), toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime),
            fmi2SetupExperiment(g->python, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    GUARDED(c, "fmi2EnterInitializationMode", native_fmi2EnterInitializationMode(CORE(c)),
            fmi2EnterInitializationMode(g->python));
}

/* pythonfmu is called by model_initialize, inside the runtime's own fmi2ExitInitializationMode. */
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return native_fmi2ExitInitializationMode(CORE(c)); }

fmi2Status fmi2Terminate(fmi2Component c)
{
    GUARDED(c, "fmi2Terminate", native_fmi2Terminate(CORE(c)), fmi2Terminate(g->python));
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Guard *g = (Guard *)c;
    fmi2Status status = native_fmi2Reset(CORE(c));
    if (status > fmi2Warning) return status;
    if (!g->python) return fmu_escalate(g->core, python_instantiate(g, "fmi2Reset"));
    g->errors = 0;
    return fmu_escalate(g->core, python_answer(g, python.fmi2Reset(g->python)));
}

/* ---------------------------------------------------------------- get and set */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    GUARDED(c, "fmi2GetReal", native_fmi2GetReal(CORE(c), vr, nvr, value), fmi2GetReal(g->python, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    GUARDED(c, "fmi2GetInteger", native_fmi2GetInteger(CORE(c), vr, nvr, value),
            fmi2GetInteger(g->python, vr, nvr, value));
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    GUARDED(c, "fmi2GetBoolean", native_fmi2GetBoolean(CORE(c), vr, nvr, value),
            fmi2GetBoolean(g->python, vr, nvr, value));
}

/* The values the runtime took (an input clipped to its min/max with a warning), for pythonfmu. */
static const fmi2Real *values_taken(Guard *g, fmi2Status accepted, const fmi2ValueReference vr[], size_t nvr,
                                    const fmi2Real value[], fmi2Real **copy)
{
    *copy = NULL;
    if (accepted != fmi2Warning || !nvr || !(*copy = (fmi2Real *)malloc(nvr * sizeof(fmi2Real)))) return value;
    fmu_get_values(g->core, "fmi2SetReal", VAR_REAL, vr, nvr, *copy);
    return *copy;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Guard *g = (Guard *)c;
    fmi2Real *copy;
    const fmi2Real *taken;
    fmi2Status status = native_fmi2SetReal(CORE(c), vr, nvr, value);
    if (status > fmi2Warning) return status;
    if (python_ready(g, "fmi2SetReal") != fmi2OK) return fmu_escalate(g->core, fmi2Error);
    taken = values_taken(g, status, vr, nvr, value, &copy);
    status = worse(status, python_answer(g, python.fmi2SetReal(g->python, vr, nvr, taken)));
    free(copy);
    return fmu_escalate(g->core, status);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    GUARDED(c, "fmi2SetInteger", native_fmi2SetInteger(CORE(c), vr, nvr, value),
            fmi2SetInteger(g->python, vr, nvr, value));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    GUARDED(c, "fmi2SetBoolean", native_fmi2SetBoolean(CORE(c), vr, nvr, value),
            fmi2SetBoolean(g->python, vr, nvr, value));
}

/* The interface has no String variables: the runtime answers these itself. */
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    return native_fmi2GetString(CORE(c), vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    return native_fmi2SetString(CORE(c), vr, nvr, value);
}

/* ---------------------------------------------------------------- FMU state */

/* pythonfmu's part of `copy` freed (if its instance can still do it). */
static fmi2Status free_python_state(Guard *g, GuardState *copy)
{
    fmi2Status status = fmi2OK;
    if (copy->python && g->python) {
        g->errors = 0;
        status = python_answer(g, python.fmi2FreeFMUstate(g->python, &copy->python));
    }
    copy->python = NULL;
    return status;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Guard *g = (Guard *)c;
    GuardState *copy;
    fmi2Status status;
    if (!c || !state) return native_fmi2GetFMUstate(CORE(c), state);
    copy = *state ? (GuardState *)*state : (GuardState *)calloc(1, sizeof(GuardState));
    if (!copy) return fmu_escalate(g->core, fmu_error(g->core, "fmi2GetFMUstate", "out of memory"));
    status = native_fmi2GetFMUstate(g->core, &copy->core);
    if (status > fmi2Warning) {
        if (!*state) free(copy);
        return status;
    }
    *state = copy;
    if (python_ready(g, "fmi2GetFMUstate") != fmi2OK) return fmu_escalate(g->core, fmi2Error);
    status = worse(status, free_python_state(g, copy));
    g->errors = 0;
    return fmu_escalate(g->core, worse(status, python_answer(g, python.fmi2GetFMUstate(g->python, &copy->python))));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    Guard *g = (Guard *)c;
    GuardState *copy = (GuardState *)state;
    fmi2Status status = native_fmi2SetFMUstate(CORE(c), copy ? copy->core : NULL);
    if (status > fmi2Warning) return status;
    if (python_ready(g, "fmi2SetFMUstate") != fmi2OK) return fmu_escalate(g->core, fmi2Error);
    if (!copy->python)
        return fmu_escalate(g->core, fmu_error(g->core, "fmi2SetFMUstate", "the state holds no Python slave state"));
    return fmu_escalate(g->core, worse(status, python_answer(g, python.fmi2SetFMUstate(g->python, copy->python))));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Guard *g = (Guard *)c;
    GuardState *copy = state ? (GuardState *)*state : NULL;
    fmi2Status status = native_fmi2FreeFMUstate(CORE(c), copy ? &copy->core : NULL);
    if (status > fmi2Warning || !copy) return status;
    status = worse(status, free_python_state(g, copy));
    free(copy);
    *state = NULL;
    return fmu_escalate(g->core, status);
}

/* A serialized state: the runtime's (its header names the build), the length of pythonfmu's part as a
 * uint64_t, then pythonfmu's part. */
static fmi2Status python_state_size(Guard *g, const char *function, const GuardState *copy, size_t *size)
{
    if (python_ready(g, function) != fmi2OK) return fmi2Error;
    if (!copy->python) return fmu_error(g->core, function, "the state holds no Python slave state");
    return python_answer(g, python.fmi2SerializedFMUstateSize(g->python, copy->python, size));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    Guard *g = (Guard *)c;
    GuardState *copy = (GuardState *)state;
    size_t python_bytes = 0;
    fmi2Status status = native_fmi2SerializedFMUstateSize(CORE(c), copy ? copy->core : NULL, size);
    if (status > fmi2Warning) return status;
    status = worse(status, python_state_size(g, "fmi2SerializedFMUstateSize", copy, &python_bytes));
    if (status <= fmi2Warning) *size = g->core_state_bytes + sizeof(uint64_t) + python_bytes;
    return fmu_escalate(g->core, status);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Guard *g = (Guard *)c;
    GuardState *copy = (GuardState *)state;
    const char *fn = "fmi2SerializeFMUstate";
    size_t python_bytes = 0, head;
    uint64_t length;
    fmi2Status status;
    if (!c || !copy || !bytes) return native_fmi2SerializeFMUstate(CORE(c), copy ? copy->core : NULL, bytes, size);
    head = g->core_state_bytes + sizeof(uint64_t);
    status = fmu_check_phase(g->core, PHASES_FMU_STATE, fn);
    if (status == fmi2OK) status = python_state_size(g, fn, copy, &python_bytes);
    if (status <= fmi2Warning && size < head + python_bytes)
        status = fmu_error(g->core, fn, "buffer of %zu bytes is too small (%zu needed)", size, head + python_bytes);
    if (status <= fmi2Warning)
        status = worse(status, native_fmi2SerializeFMUstate(g->core, copy->core, bytes, g->core_state_bytes));
    if (status > fmi2Warning) return fmu_escalate(g->core, status);
    length = python_bytes;
    memcpy(bytes + g->core_state_bytes, &length, sizeof length);
    g->errors = 0;
    status = worse(status, python_answer(g, python.fmi2SerializeFMUstate(g->python, copy->python, bytes + head,
                                                                          python_bytes)));
    return fmu_escalate(g->core, status);
}

/* fmi2Error unless `bytes` has this FMU's layout; *python_bytes is the length of pythonfmu's part. */
static fmi2Status check_layout(Guard *g, const char *function, const fmi2Byte bytes[], size_t size,
                               size_t *python_bytes)
{
    size_t head = g->core_state_bytes + sizeof(uint64_t);
    uint64_t length;
    if (size < head)
        return fmu_error(g->core, function, "serialized state has %zu bytes, fewer than the %zu of its header", size,
                         head);
    memcpy(&length, bytes + g->core_state_bytes, sizeof length);
    if (length != size - head)
        return fmu_error(g->core, function, "serialized state has %zu bytes, its header announces %zu", size,
                         (size_t)(head + length));
    *python_bytes = (size_t)length;
    return fmi2OK;
}

/* Both parts of a serialized state into `copy`. */
static fmi2Status deserialize(Guard *g, const char *function, const fmi2Byte bytes[], size_t python_bytes,
                              GuardState *copy)
{
    fmi2Status status = native_fmi2DeSerializeFMUstate(g->core, bytes, g->core_state_bytes, &copy->core);
    if (status > fmi2Warning) return status;
    if (python_ready(g, function) != fmi2OK) return fmi2Error;
    status = worse(status, free_python_state(g, copy));
    g->errors = 0;
    return worse(status, python_answer(g, python.fmi2DeSerializeFMUstate(
                                              g->python, bytes + g->core_state_bytes + sizeof(uint64_t),
                                              python_bytes, &copy->python)));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    Guard *g = (Guard *)c;
    const char *fn = "fmi2DeSerializeFMUstate";
    GuardState *copy;
    void *none = NULL;
    size_t python_bytes = 0;
    fmi2Status status;
    if (!c || !bytes || !state) return native_fmi2DeSerializeFMUstate(CORE(c), bytes, size, state ? &none : NULL);
    status = fmu_check_phase(g->core, PHASES_FMU_STATE, fn);
    if (status == fmi2OK) status = check_layout(g, fn, bytes, size, &python_bytes);
    if (status != fmi2OK) return fmu_escalate(g->core, status);
    copy = *state ? (GuardState *)*state : (GuardState *)calloc(1, sizeof(GuardState));
    if (!copy) return fmu_escalate(g->core, fmu_error(g->core, fn, "out of memory"));
    status = deserialize(g, fn, bytes, python_bytes, copy);
    if (status > fmi2Warning && !*state) { /* a new copy that did not come about */
        free_python_state(g, copy);
        fmu_free_state(&copy->core);
        free(copy);
    } else {
        *state = copy;
    }
    return fmu_escalate(g->core, status);
}

/* ---------------------------------------------------------------- what the runtime answers alone */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    return native_fmi2GetDirectionalDerivative(CORE(c), vUnknown, nUnknown, vKnown, nKnown, dvKnown, dvUnknown);
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    return native_fmi2SetRealInputDerivatives(CORE(c), vr, nvr, order, value);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    return native_fmi2GetRealOutputDerivatives(CORE(c), vr, nvr, order, value);
}

/* ---------------------------------------------------------------- co-simulation */

/* pythonfmu is called by model_do_step, inside the runtime's own fmi2DoStep. */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    if (c) ((Guard *)c)->no_set_prior = noSetFMUStatePriorToCurrentPoint;
    return native_fmi2DoStep(CORE(c), currentCommunicationPoint, communicationStepSize,
                             noSetFMUStatePriorToCurrentPoint);
}

fmi2Status fmi2CancelStep(fmi2Component c) { return native_fmi2CancelStep(CORE(c)); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    return native_fmi2GetStatus(CORE(c), s, value);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    return native_fmi2GetRealStatus(CORE(c), s, value);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    return native_fmi2GetIntegerStatus(CORE(c), s, value);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    return native_fmi2GetBooleanStatus(CORE(c), s, value);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    return native_fmi2GetStringStatus(CORE(c), s, value);
}
