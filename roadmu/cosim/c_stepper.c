/* The communication steps of roadmu.cosim.CoSimulation in C: for each step, every FMU's connected
 * inputs set from the bus, every FMU's fmi2DoStep, every FMU's outputs read into the bus, the
 * external inputs of the next point copied in and the bus recorded. The same calls in the same order
 * as the Python loop in roadmu/cosim/master.py (which stays the reference and the fallback), the same
 * values: only copies of doubles, and Integer/Boolean values converted as numpy converts them.
 *
 * roadmu/cosim/c_stepper.py describes each call in a StepCall, compiles this file once per source and
 * flag set into the build cache and calls cosim_steps per run. The loop stops at the first call that
 * returns anything but fmi2OK and says where (step, call): the caller logs a warning or raises with
 * the FMU's log, exactly as the Python loop does, and resumes after a warning with the next call.
 */

#include <limits.h>
#include <stddef.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

/* What a StepCall does; the order in which the calls come is the caller's (sets, steps, gets). */
enum {
    SET_REAL,     /* gather ``size`` bus slots ``source`` into ``values`` (fmi2Real), fmi2SetReal */
    SET_INTEGER,  /* the same into fmi2Integer values, fmi2SetInteger */
    SET_BOOLEAN,  /* the same into fmi2Boolean values, fmi2SetBoolean */
    DO_STEP,      /* fmi2DoStep(times[k], step, fmi2True) */
    GET_REAL,     /* fmi2GetReal straight into bus[target ...] */
    GET_INTEGER,  /* fmi2GetInteger into ``values``, converted into bus[target ...] */
    GET_BOOLEAN   /* fmi2GetBoolean into ``values``, converted into bus[target ...] */
};

typedef struct {
    int kind;
    void *function; /* the FMU's FMI function of that kind */
    fmi2Component component;
    const fmi2ValueReference *vr;
    size_t size;
    const ptrdiff_t *source; /* sets: the bus slot of each value */
    void *values;            /* sets and Integer/Boolean gets: the FMU-side value buffer */
    ptrdiff_t target;        /* gets: the bus slot of the first value */
} StepCall;

typedef struct {
    const StepCall *calls;
    size_t n_calls;
    double *bus;
    size_t n_bus;
    const double *times;     /* the communication points [s] */
    double step;             /* communication step [s] */
    const double *external;  /* row k: the external inputs at times[k], n_external of them */
    size_t n_external;
    double *record;          /* row r: the bus at times[r * decimation], n_bus values */
    ptrdiff_t decimation;
} StepPlan;

typedef struct {
    ptrdiff_t step; /* k: the call ran for the step times[k] -> times[k + 1] */
    ptrdiff_t call; /* index into StepPlan.calls */
} StepPosition;

/* numpy's float64 -> int32 cast as the x86 conversion does it: truncation, and INT_MIN for NaN and
 * values out of range (where a plain C cast is undefined). */
static int to_int(double x)
{
    return (x > -2147483649.0 && x < 2147483648.0) ? (int)x : INT_MIN;
}

static void gather_ints(const StepCall *c, const double *bus)
{
    int *values = (int *)c->values;
    for (size_t i = 0; i < c->size; i++) values[i] = to_int(bus[c->source[i]]);
}

static void scatter_ints(const StepCall *c, double *bus)
{
    const int *values = (const int *)c->values;
    for (size_t i = 0; i < c->size; i++) bus[c->target + (ptrdiff_t)i] = (double)values[i];
}

static fmi2Status call_one(const StepCall *c, double *bus, double time, double step)
{
    fmi2Status status;
    switch (c->kind) {
    case SET_REAL: {
        fmi2Real *values = (fmi2Real *)c->values;
        for (size_t i = 0; i < c->size; i++) values[i] = bus[c->source[i]];
        return ((fmi2SetRealTYPE *)c->function)(c->component, c->vr, c->size, values);
    }
    case SET_INTEGER:
        gather_ints(c, bus);
        return ((fmi2SetIntegerTYPE *)c->function)(c->component, c->vr, c->size, (fmi2Integer *)c->values);
    case SET_BOOLEAN:
        gather_ints(c, bus);
        return ((fmi2SetBooleanTYPE *)c->function)(c->component, c->vr, c->size, (fmi2Boolean *)c->values);
    case DO_STEP:
        return ((fmi2DoStepTYPE *)c->function)(c->component, time, step, fmi2True);
    case GET_REAL:
        return ((fmi2GetRealTYPE *)c->function)(c->component, c->vr, c->size, bus + c->target);
    case GET_INTEGER:
        status = ((fmi2GetIntegerTYPE *)c->function)(c->component, c->vr, c->size, (fmi2Integer *)c->values);
        scatter_ints(c, bus);
        return status;
    case GET_BOOLEAN:
        status = ((fmi2GetBooleanTYPE *)c->function)(c->component, c->vr, c->size, (fmi2Boolean *)c->values);
        scatter_ints(c, bus);
        return status;
    default:
        return fmi2Fatal;
    }
}

/* Steps first_step .. end_step - 1, the first of them from call first_call on (0: the whole step;
 * n_calls: only its external inputs and recording). Returns fmi2OK after the last step, or the
 * status of the first call that returned another, with its step and call in *where. */
int cosim_steps(const StepPlan *plan, ptrdiff_t first_step, ptrdiff_t first_call, ptrdiff_t end_step,
                StepPosition *where)
{
    double *bus = plan->bus;
    for (ptrdiff_t k = first_step; k < end_step; k++) {
        double time = plan->times[k];
        for (size_t i = k == first_step ? (size_t)first_call : 0; i < plan->n_calls; i++) {
            fmi2Status status = call_one(&plan->calls[i], bus, time, plan->step);
            if (status != fmi2OK) {
                where->step = k;
                where->call = (ptrdiff_t)i;
                return (int)status;
            }
        }
        if (plan->n_external)
            memcpy(bus, plan->external + (size_t)(k + 1) * plan->n_external, plan->n_external * sizeof *bus);
        if ((k + 1) % plan->decimation == 0)
            memcpy(plan->record + (size_t)((k + 1) / plan->decimation) * plan->n_bus, bus,
                   plan->n_bus * sizeof *bus);
    }
    return (int)fmi2OK;
}
