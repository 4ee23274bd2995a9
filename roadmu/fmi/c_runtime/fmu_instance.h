/* The FMI-version-neutral core of the C runtime: one FMU instance, its phase and the call rules
 * of each phase, its lifecycle, typed access to the generated VARIABLES table, FMU state copies
 * and the byte format of a serialised FMU state.
 *
 * fmi2_cosim.c maps the FMI 2.0 Co-Simulation API onto it and fmi3_cosim.c the FMI 3.0 one, so
 * both versions share the allowed-phase masks, the error state and every check on values. Status
 * values are fmi2Status, whose numbering (OK, Warning, Discard, Error, Fatal = 0..4) FMI 3's
 * fmi3Status shares; the FMI 3 layer casts.
 */
#ifndef FMU_INSTANCE_H
#define FMU_INSTANCE_H

#include <stddef.h>

#include "fmu_model.h"

/* The phases of the Co-Simulation state machine as bits, so that the set of phases a function is
 * allowed in is one mask: FMI 2.0.4 section 4.2.4 (instantiated, initializationMode,
 * stepComplete, terminated, error, fatal) and FMI 3.0's Co-Simulation state machine without
 * Event Mode (Instantiated, Initialization Mode, Step Mode, Terminated). PHASE_STEP_COMPLETE is FMI 2's
 * slaveInitialized with stepComplete and FMI 3's Step Mode: doStep never returns Pending or
 * earlyReturn, so stepInProgress and stepCanceled do not occur, and a failed step is an error. */
typedef enum {
    PHASE_INSTANTIATED = 1 << 0,
    PHASE_INITIALIZATION = 1 << 1,
    PHASE_STEP_COMPLETE = 1 << 2,
    PHASE_TERMINATED = 1 << 3,
    PHASE_ERROR = 1 << 4,
    PHASE_FATAL = 1 << 5
} Phase;

#define N_PHASES 6

/* The call rules both FMI versions share. In the error phase only the getters (for debugging),
 * the FMU-state functions, SetDebugLogging, Reset and FreeInstance are allowed; restoring an FMU
 * state taken before the error, or Reset, brings the instance back (FMI 2.0.4 section 2.1.3
 * on fmi2Error, and FMI 3.0 on fmi3Error). */
#define PHASES_ALIVE (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_TERMINATED | PHASE_ERROR)
#define PHASES_GET (PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_TERMINATED | PHASE_ERROR)
#define PHASES_SET (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE)
#define PHASES_FMU_STATE PHASES_ALIVE
#define PHASES_STEP PHASE_STEP_COMPLETE

typedef struct {
    ModelData model;
    double time; /* last successful communication point [s] */
    Phase phase;
} Snapshot;

typedef struct {
    Snapshot now;
    FmuLogger log;
    char *instance_name;
    int fmi_version; /* 2 or 3: the API the layer maps, for the names of the phases in messages */
} Instance;

/* The start of every API function that takes an instance: a NULL instance returns Error (there is
 * no logger to say so), a call outside the phases `mask` allows logs why and moves the instance to
 * the error phase. `T` is the layer's status type; `status` and `fn` are then in scope. */
#define FMU_BEGIN(T, handle, function, mask)                                                                         \
    Instance *inst = (Instance *)(handle);                                                                           \
    fmi2Status status = fmi2OK;                                                                                      \
    const char *fn = function;                                                                                       \
    if (!inst) return (T)fmi2Error;                                                                                  \
    if (fmu_check_phase(inst, (mask), fn) != fmi2OK) return (T)fmu_escalate(inst, fmi2Error)

/* The end of every such function: any Error leaves the instance in the error phase. */
#define FMU_END(T) return (T)fmu_escalate(inst, status)

/* A new instance of the FMI `fmi_version` (2 or 3) layer in PHASE_INSTANTIATED with the model at
 * its start values, or NULL after logging why through `log`: a `token` (FMI 2: GUID, FMI 3:
 * instantiationToken) that is not this build's MODEL_GUID, or out of memory. `log` is copied; its
 * instance_name becomes the instance's own copy of `instance_name`. */
Instance *fmu_instantiate(int fmi_version, const char *function, const char *instance_name, const char *token,
                          const FmuLogger *log);
void fmu_free_instance(Instance *inst);

/* Log "<function>: <message>" with status fmi2Error and return fmi2Error (printf-style). */
fmi2Status fmu_error(const Instance *inst, const char *function, const char *format, ...);

/* Move the instance to the error or fatal phase when `status` says so; return `status`. */
fmi2Status fmu_escalate(Instance *inst, fmi2Status status);

/* fmi2Error, with a message naming the phase, unless the instance is in one of `allowed`. */
fmi2Status fmu_check_phase(const Instance *inst, int allowed, const char *function);

/* The lifecycle: start time (finite), initialisation (model_initialize), one step (h > 0 and
 * finite; the time advances only on success), terminate, reset to the start values. */
fmi2Status fmu_set_start_time(Instance *inst, const char *function, double start_time);
fmi2Status fmu_enter_initialization(Instance *inst);
fmi2Status fmu_exit_initialization(Instance *inst);
fmi2Status fmu_do_step(Instance *inst, const char *function, double time, double step);
fmi2Status fmu_terminate(Instance *inst);
fmi2Status fmu_reset(Instance *inst);

/* Copy nvr values of type `kind` between the caller's array and the model's variables.
 * Values are double (VAR_REAL) or int (VAR_INTEGER, VAR_BOOLEAN, as fmi2Integer and fmi2Boolean).
 * Getting checks the value references; setting also checks causality, the phase parameters may be
 * set in, finiteness and the declared min/max of inputs (clipped with a warning). */
fmi2Status fmu_get_values(Instance *inst, const char *function, VariableKind kind, const unsigned int vr[],
                          size_t nvr, void *values);
fmi2Status fmu_set_values(Instance *inst, const char *function, VariableKind kind, const unsigned int vr[],
                          size_t nvr, const void *values);

/* FMU state copies (opaque to the importer: a Snapshot on the heap). get fills *state, reusing an
 * earlier copy there; set restores one; free releases *state and sets it to NULL. */
fmi2Status fmu_get_state(Instance *inst, const char *function, void **state);
fmi2Status fmu_set_state(Instance *inst, const char *function, const void *state);
void fmu_free_state(void **state);

/* Serialised FMU state: a header naming the build, then the Snapshot bytes. */
fmi2Status fmu_serialized_size(const Instance *inst, const char *function, const void *state, size_t *size);
fmi2Status fmu_serialize(const Instance *inst, const char *function, const void *state, char bytes[], size_t size);
fmi2Status fmu_deserialize(const Instance *inst, const char *function, const char bytes[], size_t size, void **state);

/* An API function that takes only the instance and hands it to one core function. */
#define FMU_INSTANCE_FUNCTION(T, Handle, Name, mask, core)                                                           \
    T Name(Handle handle)                                                                                            \
    {                                                                                                                \
        FMU_BEGIN(T, handle, #Name, mask);                                                                           \
        (void)fn;                                                                                                    \
        status = core(inst);                                                                                         \
        FMU_END(T);                                                                                                  \
    }

/* The six FMU-state functions of an FMI layer, defined once for both versions: only their names,
 * the status type `T`, the instance type `Handle` and the byte type `Byte` differ. */
#define FMU_STATE_FUNCTIONS(T, Handle, Byte, Get, Set, Free, Size, Serialize, Deserialize)                            \
    T Get(Handle handle, void **state)                                                                               \
    {                                                                                                                \
        FMU_BEGIN(T, handle, #Get, PHASES_FMU_STATE);                                                                \
        status = fmu_get_state(inst, fn, state);                                                                     \
        FMU_END(T);                                                                                                  \
    }                                                                                                                \
    T Set(Handle handle, void *state)                                                                                \
    {                                                                                                                \
        FMU_BEGIN(T, handle, #Set, PHASES_FMU_STATE);                                                                \
        status = fmu_set_state(inst, fn, state);                                                                     \
        FMU_END(T);                                                                                                  \
    }                                                                                                                \
    T Free(Handle handle, void **state)                                                                              \
    {                                                                                                                \
        FMU_BEGIN(T, handle, #Free, PHASES_FMU_STATE);                                                               \
        (void)fn;                                                                                                    \
        fmu_free_state(state);                                                                                       \
        FMU_END(T);                                                                                                  \
    }                                                                                                                \
    T Size(Handle handle, void *state, size_t *size)                                                                 \
    {                                                                                                                \
        FMU_BEGIN(T, handle, #Size, PHASES_FMU_STATE);                                                               \
        status = fmu_serialized_size(inst, fn, state, size);                                                         \
        FMU_END(T);                                                                                                  \
    }                                                                                                                \
    T Serialize(Handle handle, void *state, Byte bytes[], size_t size)                                               \
    {                                                                                                                \
        FMU_BEGIN(T, handle, #Serialize, PHASES_FMU_STATE);                                                          \
        status = fmu_serialize(inst, fn, state, (char *)bytes, size);                                                \
        FMU_END(T);                                                                                                  \
    }                                                                                                                \
    T Deserialize(Handle handle, const Byte bytes[], size_t size, void **state)                                      \
    {                                                                                                                \
        FMU_BEGIN(T, handle, #Deserialize, PHASES_FMU_STATE);                                                        \
        status = fmu_deserialize(inst, fn, (const char *)bytes, size, state);                                        \
        FMU_END(T);                                                                                                  \
    }

#endif /* FMU_INSTANCE_H */
