/* The FMI 3.0 co-simulation interface over a Spinal ahead-of-time artefact.
 *
 * Written for Spinal from the FMI 3.0 standard's function list; compiled by `spinal export-fmu`
 * together with the circuit's object (NAME.o), its header and spinal_math.c into the FMU's
 * shared library. `fmu_config.h` names the artefact:
 *     #define P(x)  NAME_##x        the artefact's symbols and types
 *     #define UP(x) NAME_UPPER_##x  its sizes
 *     #define FMU_TOKEN "..."       the instantiation token of modelDescription.xml
 *
 * Value references: 0 time, then the parameters (1 .. N_PARAMS, parameter 0 is dt), then the
 * inputs, then the outputs, each in the header's order.
 *
 * A parameter set to a value different from its current one is pinned (the header's
 * NAME_set_param); parameters never set follow their defaults, which may depend on other
 * parameters. `dt` is fixed: settable until initialization ends. A node with its own step
 * runs k = dt / node dt inner steps, k fixed when the circuit compiled: parameter values that
 * change k are refused (FMU_RATES). One fmi3SetFloat64 call applies all its values or none.
 * The circuit's own time starts at 0, so the FMU starts at startTime = 0. doStep continues from
 * the unit's own time (a communication point elsewhere is an error), takes any positive
 * multiple of dt and runs that many circuit steps; outputs are clamped to their ports' limits
 * as `spinal drive` and `spinal sim` clamp commands; it fails with fmi3Error if an output is
 * not finite, and the instance then only accepts reset and free. A serialised state carries a
 * hash of the instantiation token and is checked (sizes, mode, dt, tick, delay heads, finite
 * values) before it is used. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_config.h"

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef void *fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef double fmi3Float64;
typedef bool fmi3Boolean;
typedef const char *fmi3String;
typedef uint8_t fmi3Byte;
typedef int fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment env, fmi3Status status,
                                       fmi3String category, fmi3String message);

enum { fmi3OK = 0, fmi3Warning = 1, fmi3Discard = 2, fmi3Error = 3, fmi3Fatal = 4 };

#define EXPORT __attribute__((visibility("default")))

#define N_PARAMS UP(N_PARAMS)
#define N_INPUTS UP(N_INPUTS)
#define N_OUTPUTS UP(N_OUTPUTS)
#define VR_PARAMS 1u
#define VR_INPUTS (VR_PARAMS + N_PARAMS)
#define VR_OUTPUTS (VR_INPUTS + N_INPUTS)
#define VR_END (VR_OUTPUTS + N_OUTPUTS)

enum mode { INSTANTIATED, INITIALIZATION, STEP, TERMINATED };

/* Everything an FMU state snapshot copies; `magic` marks a serialized one as this model's:
 * "SPINALFU" mixed with the hash of the instantiation token. */
#define SNAPSHOT_MAGIC (0x5350494e414c4655ull ^ FMU_TOKEN_HASH)
typedef struct {
    unsigned long long magic;
    P(params) p;
    P(state) s;
    double in[N_INPUTS + 1];
    double out[N_OUTPUTS + 1];
    double time;
    long long steps;
    enum mode mode;
} snapshot;

typedef struct {
    snapshot x;
    bool logging;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    char name[128];
} instance;

static void say_to(fmi3LogMessageCallback log, fmi3InstanceEnvironment env, bool logging,
                   fmi3Status status, const char *msg) {
    if (log && (logging || status >= fmi3Error)) {
        log(env, status, status >= fmi3Error ? "logStatusError" : "logEvents", msg);
    }
}

static void say(instance *c, fmi3Status status, const char *msg) {
    say_to(c->log, c->env, c->logging, status, msg);
}

/* Whether parameter values `p` keep every sub-stepped node's step count; else says which. */
static bool rates_hold(instance *c, const P(params) *p) {
    double root = p->value[0];
    for (int k = 0; k < FMU_N_RATES; k++) {
        double node = p->value[FMU_RATES[k].param];
        double want = FMU_RATES[k].k;
        if (!(node > 0.0) || !(fabs(root - want * node) <= 1e-9 * root)) {
            char msg[320];
            snprintf(msg, sizeof msg,
                     "dt = %.17g s and %s.dt = %.17g s do not give node %s its %.0f inner steps "
                     "per step (k = dt / node dt is fixed when the circuit compiles): keep "
                     "dt / %s.dt = %.0f",
                     root, FMU_RATES[k].path, node, FMU_RATES[k].path, want,
                     FMU_RATES[k].path, want);
            say(c, fmi3Error, msg);
            return false;
        }
    }
    return true;
}

/* Clamps the outputs to their ports' limits; the index of the first output that is not finite,
 * or -1. */
static int guard(instance *c) { return P(guard_outputs)(c->x.out); }

static void start(snapshot *x) {
    x->magic = SNAPSHOT_MAGIC;
    P(defaults)(&x->p);
    for (int k = 0; k < N_INPUTS; k++) {
        x->in[k] = P(input_ports)[k].default_value;
    }
    memset(x->out, 0, sizeof x->out);
    x->time = 0.0;
    x->steps = 0;
    x->mode = INSTANTIATED;
}

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance i, fmi3Boolean on, size_t n,
                                      const fmi3String categories[]) {
    (void)n;
    (void)categories;
    if (i == NULL) {
        return fmi3Error;
    }
    ((instance *)i)->logging = on;
    return fmi3OK;
}

EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, void *intermediateUpdate) {
    (void)resources;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)required;
    (void)nRequired;
    (void)intermediateUpdate;
    if (token == NULL || strcmp(token, FMU_TOKEN) != 0) {
        say_to(log, env, logging, fmi3Error,
               "instantiation token does not match modelDescription.xml");
        return NULL;
    }
    if (eventModeUsed) {
        say_to(log, env, logging, fmi3Error,
               "this FMU has no event mode (hasEventMode=\"false\")");
        return NULL;
    }
    instance *c = calloc(1, sizeof *c);
    if (c == NULL) {
        return NULL;
    }
    c->log = log;
    c->env = env;
    c->logging = logging;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    start(&c->x);
    return c;
}

EXPORT void fmi3FreeInstance(fmi3Instance i) { free(i); }

EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean toleranceDefined,
                                              fmi3Float64 tolerance, fmi3Float64 startTime,
                                              fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    instance *c = i;
    if (c->x.mode != INSTANTIATED) {
        say(c, fmi3Error, "fmi3EnterInitializationMode: not in the instantiated state");
        return fmi3Error;
    }
    if (startTime != 0.0) {
        say(c, fmi3Error, "the circuit's time starts at 0: use startTime = 0");
        return fmi3Error;
    }
    c->x.time = startTime;
    c->x.mode = INITIALIZATION;
    return fmi3OK;
}

EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance i) {
    instance *c = i;
    if (c->x.mode != INITIALIZATION) {
        say(c, fmi3Error, "fmi3ExitInitializationMode: not in initialization mode");
        return fmi3Error;
    }
    if (!rates_hold(c, &c->x.p)) {
        return fmi3Error;
    }
    P(init)(&c->x.s, &c->x.p);
    P(outputs)(&c->x.s, c->x.in, c->x.out, &c->x.p);
    (void)guard(c);
    c->x.mode = STEP;
    return fmi3OK;
}

EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance i) {
    instance *c = i;
    return c->x.mode == STEP ? fmi3OK : fmi3Error;
}

EXPORT fmi3Status fmi3Terminate(fmi3Instance i) {
    ((instance *)i)->x.mode = TERMINATED;
    return fmi3OK;
}

EXPORT fmi3Status fmi3Reset(fmi3Instance i) {
    start(&((instance *)i)->x);
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                 fmi3Float64 values[], size_t nValues) {
    instance *c = i;
    if (nValues < nvr) {
        return fmi3Error;
    }
    for (size_t k = 0; k < nvr; k++) {
        fmi3ValueReference r = vr[k];
        if (r == 0) {
            values[k] = c->x.time;
        } else if (r < VR_INPUTS) {
            values[k] = c->x.p.value[r - VR_PARAMS];
        } else if (r < VR_OUTPUTS) {
            values[k] = c->x.in[r - VR_INPUTS];
        } else if (r < VR_END) {
            if (c->x.mode == INITIALIZATION) {
                /* Outputs are calculated from the parameters and inputs set so far. */
                P(init)(&c->x.s, &c->x.p);
                P(outputs)(&c->x.s, c->x.in, c->x.out, &c->x.p);
                (void)guard(c);
            }
            values[k] = c->x.out[r - VR_OUTPUTS];
        } else {
            say(c, fmi3Error, "fmi3GetFloat64: unknown value reference");
            return fmi3Error;
        }
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                 const fmi3Float64 values[], size_t nValues) {
    instance *c = i;
    if (nValues < nvr) {
        return fmi3Error;
    }
    /* Checked whole before any value is applied: a call applies all of its values or none. */
    bool params_changed = false;
    for (size_t k = 0; k < nvr; k++) {
        fmi3ValueReference r = vr[k];
        double v = values[k];
        if (r >= VR_PARAMS && r < VR_INPUTS) {
            size_t index = r - VR_PARAMS;
            if (index == 0 && c->x.mode != INSTANTIATED && c->x.mode != INITIALIZATION) {
                say(c, fmi3Error, "dt is fixed: set it before initialization ends");
                return fmi3Error;
            }
            if (index == 0 && !(v > 0.0 && v < INFINITY)) {
                say(c, fmi3Error, "dt must be a positive number of seconds");
                return fmi3Error;
            }
            params_changed |= memcmp(&v, &c->x.p.value[index], sizeof v) != 0;
        } else if (!(r >= VR_INPUTS && r < VR_OUTPUTS)) {
            say(c, fmi3Error, "fmi3SetFloat64: only parameters and inputs can be set");
            return fmi3Error;
        }
    }
    if (params_changed) {
        P(params) *p = malloc(sizeof *p);
        if (p == NULL) {
            return fmi3Error;
        }
        *p = c->x.p;
        for (size_t k = 0; k < nvr; k++) {
            fmi3ValueReference r = vr[k];
            double v = values[k];
            if (r >= VR_PARAMS && r < VR_INPUTS && memcmp(&v, &p->value[r - VR_PARAMS], sizeof v)) {
                P(set_param)(p, r - VR_PARAMS, v);
            }
        }
        /* Node steps are only checked once dt is final (initialization ends) or from then on. */
        if (c->x.mode != INSTANTIATED && c->x.mode != INITIALIZATION && !rates_hold(c, p)) {
            free(p);
            return fmi3Error;
        }
        c->x.p = *p;
        free(p);
    }
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= VR_INPUTS && vr[k] < VR_OUTPUTS) {
            c->x.in[vr[k] - VR_INPUTS] = values[k];
        }
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3DoStep(fmi3Instance i, fmi3Float64 t, fmi3Float64 h,
                             fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                             fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                             fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    instance *c = i;
    *eventHandlingNeeded = false;
    *terminateSimulation = false;
    *earlyReturn = false;
    *lastSuccessfulTime = c->x.time;
    if (c->x.mode != STEP) {
        say(c, fmi3Error, "fmi3DoStep: not in step mode");
        return fmi3Error;
    }
    double dt = c->x.p.value[0];
    double n = nearbyint(h / dt);
    /* A millionth of a step, plus the rounding of a master's t(k+1) - t(k). */
    double tolerance = 1e-6 * dt + 8.0 * 2.220446049250313e-16 * fabs(t + h);
    if (!(fabs(t - c->x.time) <= tolerance)) {
        char msg[200];
        snprintf(msg, sizeof msg,
                 "communication point %.17g s is not the unit's time %.17g s (a co-simulation "
                 "unit continues from where its last step ended; set an FMU state to go back)",
                 t, c->x.time);
        say(c, fmi3Error, msg);
        return fmi3Error;
    }
    if (!isfinite(h) || !(n >= 1.0 && n <= 9007199254740992.0) || fabs(n * dt - h) > tolerance) {
        char msg[160];
        snprintf(msg, sizeof msg,
                 "communication step %.17g s is not a positive multiple of the circuit's dt "
                 "%.17g s", h, dt);
        say(c, fmi3Error, msg);
        return fmi3Error;
    }
    for (long long k = 0; k < (long long)n; k++) {
        P(step)(&c->x.s, c->x.in, c->x.out, &c->x.p);
        c->x.steps++;
        int j = guard(c);
        if (j >= 0) {
            char msg[200];
            snprintf(msg, sizeof msg, "output %s is %g at step %lld (t = %.17g s)",
                     P(output_ports)[j].name, c->x.out[j], c->x.steps,
                     t + (double)(k + 1) * dt);
            say(c, fmi3Error, msg);
            c->x.mode = TERMINATED;
            return fmi3Error;
        }
    }
    c->x.time = t + h;
    *lastSuccessfulTime = c->x.time;
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetFMUState(fmi3Instance i, fmi3FMUState *state) {
    instance *c = i;
    snapshot *x = *state ? *state : malloc(sizeof *x);
    if (x == NULL) {
        return fmi3Error;
    }
    *x = c->x;
    *state = x;
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetFMUState(fmi3Instance i, fmi3FMUState state) {
    if (state == NULL || ((snapshot *)state)->magic != SNAPSHOT_MAGIC) {
        return fmi3Error;
    }
    ((instance *)i)->x = *(snapshot *)state;
    return fmi3OK;
}

EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance i, fmi3FMUState *state) {
    (void)i;
    if (state == NULL) {
        return fmi3OK;
    }
    free(*state);
    *state = NULL;
    return fmi3OK;
}

EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance i, fmi3FMUState state, size_t *size) {
    (void)i;
    (void)state;
    if (size == NULL) {
        return fmi3Error;
    }
    *size = sizeof(snapshot);
    return fmi3OK;
}

EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance i, fmi3FMUState state, fmi3Byte bytes[],
                                        size_t size) {
    (void)i;
    if (state == NULL || bytes == NULL || size < sizeof(snapshot)) {
        return fmi3Error;
    }
    memcpy(bytes, state, sizeof(snapshot));
    return fmi3OK;
}

/* Why serialised state `x` cannot be this model's, or NULL. */
static const char *snapshot_error(const snapshot *x) {
    if (x->magic != SNAPSHOT_MAGIC) {
        return "not a state of this model (another model, or another build of it)";
    }
    if (x->mode < INSTANTIATED || x->mode > TERMINATED) {
        return "the mode is not one of this unit's";
    }
    double dt = x->p.value[0];
    if (!(dt > 0.0 && dt < INFINITY)) {
        return "dt is not a positive number of seconds";
    }
    for (int k = 0; k < N_PARAMS; k++) {
        if (!isfinite(x->p.value[k]) || x->p.pinned[k] > 1) {
            return "a parameter is not finite";
        }
    }
    if (!(isfinite(x->time) && x->time >= 0.0) || x->steps < 0) {
        return "the time is not a finite number of seconds from 0";
    }
    double tick = x->s.slot[0];
    if (!(tick >= 0.0 && tick <= 9007199254740992.0 && tick == floor(tick))) {
        return "the step counter is not a whole number";
    }
    for (int k = 0; k < FMU_N_DELAYS; k++) {
        double head = x->s.slot[FMU_DELAYS[k].head];
        if (!(head >= 0.0 && head < (double)FMU_DELAYS[k].len && head == floor(head))) {
            return "a delay line's position lies outside the line";
        }
    }
    if (x->mode != TERMINATED) {
        for (int k = 0; k < UP(N_STATE); k++) {
            if (!isfinite(x->s.slot[k])) {
                return "a state is not finite";
            }
        }
    }
    return NULL;
}

EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance i, const fmi3Byte bytes[], size_t size,
                                          fmi3FMUState *state) {
    (void)i;
    if (size != sizeof(snapshot)) {
        return fmi3Error;
    }
    snapshot *x = malloc(sizeof *x);
    if (x == NULL) {
        return fmi3Error;
    }
    memcpy(x, bytes, sizeof *x);
    const char *why = snapshot_error(x);
    if (why != NULL) {
        free(x);
        char msg[200];
        snprintf(msg, sizeof msg, "fmi3DeserializeFMUState: %s", why);
        say(i, fmi3Error, msg);
        return fmi3Error;
    }
    *state = x;
    return fmi3OK;
}

/* Interfaces and variable types this FMU does not have. Each fails with fmi3Error (or returns
 * NULL); extra arguments are ignored, which the C calling conventions allow. */
#define UNSUPPORTED(name)                                                                     \
    EXPORT fmi3Status name(fmi3Instance i) {                                                  \
        if (i) {                                                                              \
            say(i, fmi3Error, #name ": not supported by a Spinal co-simulation FMU");        \
        }                                                                                     \
        return fmi3Error;                                                                     \
    }

EXPORT fmi3Instance fmi3InstantiateModelExchange(void) { return NULL; }
EXPORT fmi3Instance fmi3InstantiateScheduledExecution(void) { return NULL; }

UNSUPPORTED(fmi3EnterEventMode)
UNSUPPORTED(fmi3GetFloat32)
UNSUPPORTED(fmi3GetInt8)
UNSUPPORTED(fmi3GetUInt8)
UNSUPPORTED(fmi3GetInt16)
UNSUPPORTED(fmi3GetUInt16)
UNSUPPORTED(fmi3GetInt32)
UNSUPPORTED(fmi3GetUInt32)
UNSUPPORTED(fmi3GetInt64)
UNSUPPORTED(fmi3GetUInt64)
UNSUPPORTED(fmi3GetBoolean)
UNSUPPORTED(fmi3GetString)
UNSUPPORTED(fmi3GetBinary)
UNSUPPORTED(fmi3GetClock)
UNSUPPORTED(fmi3SetFloat32)
UNSUPPORTED(fmi3SetInt8)
UNSUPPORTED(fmi3SetUInt8)
UNSUPPORTED(fmi3SetInt16)
UNSUPPORTED(fmi3SetUInt16)
UNSUPPORTED(fmi3SetInt32)
UNSUPPORTED(fmi3SetUInt32)
UNSUPPORTED(fmi3SetInt64)
UNSUPPORTED(fmi3SetUInt64)
UNSUPPORTED(fmi3SetBoolean)
UNSUPPORTED(fmi3SetString)
UNSUPPORTED(fmi3SetBinary)
UNSUPPORTED(fmi3SetClock)
UNSUPPORTED(fmi3GetNumberOfVariableDependencies)
UNSUPPORTED(fmi3GetVariableDependencies)
UNSUPPORTED(fmi3GetDirectionalDerivative)
UNSUPPORTED(fmi3GetAdjointDerivative)
UNSUPPORTED(fmi3EnterConfigurationMode)
UNSUPPORTED(fmi3ExitConfigurationMode)
UNSUPPORTED(fmi3GetIntervalDecimal)
UNSUPPORTED(fmi3GetIntervalFraction)
UNSUPPORTED(fmi3GetShiftDecimal)
UNSUPPORTED(fmi3GetShiftFraction)
UNSUPPORTED(fmi3SetIntervalDecimal)
UNSUPPORTED(fmi3SetIntervalFraction)
UNSUPPORTED(fmi3SetShiftDecimal)
UNSUPPORTED(fmi3SetShiftFraction)
UNSUPPORTED(fmi3EvaluateDiscreteStates)
UNSUPPORTED(fmi3UpdateDiscreteStates)
UNSUPPORTED(fmi3EnterContinuousTimeMode)
UNSUPPORTED(fmi3CompletedIntegratorStep)
UNSUPPORTED(fmi3SetTime)
UNSUPPORTED(fmi3SetContinuousStates)
UNSUPPORTED(fmi3GetContinuousStateDerivatives)
UNSUPPORTED(fmi3GetEventIndicators)
UNSUPPORTED(fmi3GetContinuousStates)
UNSUPPORTED(fmi3GetNominalsOfContinuousStates)
UNSUPPORTED(fmi3GetNumberOfEventIndicators)
UNSUPPORTED(fmi3GetNumberOfContinuousStates)
UNSUPPORTED(fmi3GetOutputDerivatives)
UNSUPPORTED(fmi3ActivateModelPartition)
