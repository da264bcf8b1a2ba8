/* The co-simulation unit both FMI interfaces share (fmi2_wrapper.c, fmi3_wrapper.c): one
 * instance of a Spinal artefact, its modes, its values and its saved states.
 *
 * Written for Spinal from the FMI 2.0 and 3.0 standards; included by exactly one interface file
 * per build, together with the circuit's code (NAME.o or NAME.c), its header and spinal_math.c.
 * `fmu_config.h` names the artefact:
 *     #define P(x)  NAME_##x        the artefact's symbols and types
 *     #define UP(x) NAME_UPPER_##x  its sizes
 *     #define FMU_TOKEN "..."       the instantiation token (FMI 3.0) or GUID (FMI 2.0)
 *
 * Value references: 0 time, then the parameters (1 .. N_PARAMS, parameter 0 is dt), then the
 * inputs, then the outputs, each in the header's order.
 *
 * A parameter set to a value different from its current one is pinned (the header's
 * NAME_set_param); parameters never set follow their defaults, which may depend on other
 * parameters. `dt` is fixed: settable until initialization ends. A node with its own step
 * runs k = dt / node dt inner steps, k fixed when the circuit compiled: parameter values that
 * change k are refused (FMU_RATES). One set call applies all its values or none. The
 * circuit's own time starts at 0, so the unit starts at startTime = 0. A step continues from
 * the unit's own time (a communication point elsewhere is an error), takes any positive
 * multiple of dt and runs that many circuit steps; outputs are clamped to their ports' limits
 * as `spinal drive` and `spinal sim` clamp commands; a step fails with an error if an output
 * is not finite, and the instance then only accepts reset and free. A serialised state carries
 * a hash of the instantiation token and is checked (sizes, mode, dt, tick, delay heads, finite
 * values) before it is used. */
#ifndef SPINAL_FMU_CORE_H
#define SPINAL_FMU_CORE_H

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_config.h"

#if defined(_WIN32)
#define FMU_EXPORT __declspec(dllexport)
#else
#define FMU_EXPORT __attribute__((visibility("default")))
#endif

#define FMU_PASTE2(a, b) a##b
#define FMU_PASTE(a, b) FMU_PASTE2(a, b)

/* The status codes, equal in FMI 2.0 and 3.0. */
enum { FMU_OK = 0, FMU_WARNING = 1, FMU_DISCARD = 2, FMU_ERROR = 3, FMU_FATAL = 4 };

#define N_PARAMS UP(N_PARAMS)
#define N_INPUTS UP(N_INPUTS)
#define N_OUTPUTS UP(N_OUTPUTS)
#define VR_PARAMS 1u
#define VR_INPUTS (VR_PARAMS + N_PARAMS)
#define VR_OUTPUTS (VR_INPUTS + N_INPUTS)
#define VR_END (VR_OUTPUTS + N_OUTPUTS)

enum fmu_mode { INSTANTIATED, INITIALIZATION, STEP, TERMINATED };

/* Everything an FMU state copies; `magic` marks a serialised one as this model's:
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
    enum fmu_mode mode;
} fmu_snapshot;

struct fmu;
/* The interface's logger: passes `msg` to the host's callback. */
typedef void (*fmu_log_fn)(const struct fmu *c, int status, const char *msg);

/* The shared part of an instance; each interface's instance starts with it. */
typedef struct fmu {
    fmu_snapshot x;
    bool logging;
    fmu_log_fn log;
    char name[128];
} fmu;

static void fmu_say(const fmu *c, int status, const char *msg) {
    if (c->log && (c->logging || status >= FMU_ERROR)) {
        c->log(c, status, msg);
    }
}

/* Whether parameter values `p` keep every sub-stepped node's step count and every delay line
 * declared as a duration its length; else says which. */
static bool fmu_rates_hold(const fmu *c, const P(params) *p) {
    double root = p->value[0];
    int k;
    for (k = 0; k < FMU_N_RATES; k++) {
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
            fmu_say(c, FMU_ERROR, msg);
            return false;
        }
    }
    for (k = 0; k < FMU_N_TIMED; k++) {
        double dt = p->value[FMU_TIMED[k].param];
        double len = FMU_TIMED[k].len;
        if (!(fabs(FMU_TIMED[k].seconds / dt - len) <= 1e-9 * len)) {
            char msg[320];
            snprintf(msg, sizeof msg,
                     "a step of %.17g s would make delay line %s (%.17g s) %.17g steps long, but "
                     "it holds %.0f (a delay written as a duration is sized in steps when the "
                     "circuit compiles): keep the step at %.17g s",
                     dt, FMU_TIMED[k].path, FMU_TIMED[k].seconds, FMU_TIMED[k].seconds / dt, len,
                     FMU_TIMED[k].seconds / len);
            fmu_say(c, FMU_ERROR, msg);
            return false;
        }
    }
    return true;
}

/* Clamps the outputs to their ports' limits; the index of the first output that is not finite,
 * or -1. */
static int fmu_guard(fmu *c) { return P(guard_outputs)(c->x.out); }

static void fmu_start(fmu_snapshot *x) {
    int k;
    x->magic = SNAPSHOT_MAGIC;
    P(defaults)(&x->p);
    for (k = 0; k < N_INPUTS; k++) {
        x->in[k] = P(input_ports)[k].default_value;
    }
    memset(x->out, 0, sizeof x->out);
    x->time = 0.0;
    x->steps = 0;
    x->mode = INSTANTIATED;
}

/* A new instance (calloc'd, `size` bytes: the interface's instance type), or NULL. */
static fmu *fmu_new(size_t size, const char *name, bool logging, fmu_log_fn log) {
    fmu *c = calloc(1, size);
    if (c == NULL) {
        return NULL;
    }
    c->log = log;
    c->logging = logging;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    fmu_start(&c->x);
    return c;
}

static int fmu_enter_initialization(fmu *c, double start_time) {
    if (c == NULL) {
        return FMU_ERROR;
    }
    if (c->x.mode != INSTANTIATED) {
        fmu_say(c, FMU_ERROR, "entering initialization mode: not in the instantiated state");
        return FMU_ERROR;
    }
    if (start_time != 0.0) {
        fmu_say(c, FMU_ERROR, "the circuit's time starts at 0: use startTime = 0");
        return FMU_ERROR;
    }
    c->x.time = start_time;
    c->x.mode = INITIALIZATION;
    return FMU_OK;
}

static int fmu_exit_initialization(fmu *c) {
    if (c == NULL) {
        return FMU_ERROR;
    }
    if (c->x.mode != INITIALIZATION) {
        fmu_say(c, FMU_ERROR, "exiting initialization mode: not in initialization mode");
        return FMU_ERROR;
    }
    if (!fmu_rates_hold(c, &c->x.p)) {
        return FMU_ERROR;
    }
    P(init)(&c->x.s, &c->x.p);
    P(outputs)(&c->x.s, c->x.in, c->x.out, &c->x.p);
    (void)fmu_guard(c);
    c->x.mode = STEP;
    return FMU_OK;
}

static int fmu_get(fmu *c, const uint32_t vr[], size_t nvr, double values[]) {
    size_t k;
    bool fresh = false;
    if (c == NULL || (nvr > 0 && (vr == NULL || values == NULL))) {
        return FMU_ERROR;
    }
    for (k = 0; k < nvr; k++) {
        uint32_t r = vr[k];
        if (r == 0) {
            values[k] = c->x.time;
        } else if (r < VR_INPUTS) {
            values[k] = c->x.p.value[r - VR_PARAMS];
        } else if (r < VR_OUTPUTS) {
            values[k] = c->x.in[r - VR_INPUTS];
        } else if (r < VR_END) {
            if (c->x.mode == INITIALIZATION && !fresh) {
                /* Outputs are calculated from the parameters and inputs set so far (once a
                 * call). */
                P(init)(&c->x.s, &c->x.p);
                P(outputs)(&c->x.s, c->x.in, c->x.out, &c->x.p);
                (void)fmu_guard(c);
                fresh = true;
            }
            values[k] = c->x.out[r - VR_OUTPUTS];
        } else {
            fmu_say(c, FMU_ERROR, "getting a value: unknown value reference");
            return FMU_ERROR;
        }
    }
    return FMU_OK;
}

static int fmu_set(fmu *c, const uint32_t vr[], size_t nvr, const double values[]) {
    /* Checked whole before any value is applied: a call applies all of its values or none. */
    bool params_changed = false;
    size_t k;
    if (c == NULL || (nvr > 0 && (vr == NULL || values == NULL))) {
        return FMU_ERROR;
    }
    for (k = 0; k < nvr; k++) {
        uint32_t r = vr[k];
        double v = values[k];
        if (r >= VR_PARAMS && r < VR_INPUTS) {
            size_t index = r - VR_PARAMS;
            if (index == 0 && c->x.mode != INSTANTIATED && c->x.mode != INITIALIZATION) {
                fmu_say(c, FMU_ERROR, "dt is fixed: set it before initialization ends");
                return FMU_ERROR;
            }
            if (index == 0 && !(v > 0.0 && v < INFINITY)) {
                fmu_say(c, FMU_ERROR, "dt must be a positive number of seconds");
                return FMU_ERROR;
            }
            params_changed |= memcmp(&v, &c->x.p.value[index], sizeof v) != 0;
        } else if (!(r >= VR_INPUTS && r < VR_OUTPUTS)) {
            fmu_say(c, FMU_ERROR, "setting a value: only parameters and inputs can be set");
            return FMU_ERROR;
        }
    }
    if (params_changed) {
        P(params) *p = malloc(sizeof *p);
        if (p == NULL) {
            return FMU_ERROR;
        }
        *p = c->x.p;
        for (k = 0; k < nvr; k++) {
            uint32_t r = vr[k];
            double v = values[k];
            if (r >= VR_PARAMS && r < VR_INPUTS && memcmp(&v, &p->value[r - VR_PARAMS], sizeof v)) {
                P(set_param)(p, r - VR_PARAMS, v);
            }
        }
        /* Node steps are only checked once dt is final (initialization ends) or from then on. */
        if (c->x.mode != INSTANTIATED && c->x.mode != INITIALIZATION && !fmu_rates_hold(c, p)) {
            free(p);
            return FMU_ERROR;
        }
        c->x.p = *p;
        free(p);
    }
    for (k = 0; k < nvr; k++) {
        if (vr[k] >= VR_INPUTS && vr[k] < VR_OUTPUTS) {
            c->x.in[vr[k] - VR_INPUTS] = values[k];
        }
    }
    return FMU_OK;
}

/* One communication step from `t` of `h` seconds: h / dt circuit steps. */
static int fmu_do_step(fmu *c, double t, double h) {
    double dt, n, tolerance;
    long long k;
    if (c == NULL) {
        return FMU_ERROR;
    }
    if (c->x.mode != STEP) {
        fmu_say(c, FMU_ERROR, "doing a step: not in step mode");
        return FMU_ERROR;
    }
    dt = c->x.p.value[0];
    n = nearbyint(h / dt);
    /* A millionth of a step, plus the rounding of a master's t(k+1) - t(k). */
    tolerance = 1e-6 * dt + 8.0 * 2.220446049250313e-16 * fabs(t + h);
    if (!(fabs(t - c->x.time) <= tolerance)) {
        char msg[200];
        snprintf(msg, sizeof msg,
                 "communication point %.17g s is not the unit's time %.17g s (a co-simulation "
                 "unit continues from where its last step ended; set an FMU state to go back)",
                 t, c->x.time);
        fmu_say(c, FMU_ERROR, msg);
        return FMU_ERROR;
    }
    if (!isfinite(h) || !(n >= 1.0 && n <= 9007199254740992.0) || fabs(n * dt - h) > tolerance) {
        char msg[160];
        snprintf(msg, sizeof msg,
                 "communication step %.17g s is not a positive multiple of the circuit's dt "
                 "%.17g s", h, dt);
        fmu_say(c, FMU_ERROR, msg);
        return FMU_ERROR;
    }
    for (k = 0; k < (long long)n; k++) {
        int j;
        P(step)(&c->x.s, c->x.in, c->x.out, &c->x.p);
        c->x.steps++;
        j = fmu_guard(c);
        if (j >= 0) {
            char msg[200];
            snprintf(msg, sizeof msg, "output %s is %g at step %lld (t = %.17g s)",
                     P(output_ports)[j].name, c->x.out[j], c->x.steps,
                     t + (double)(k + 1) * dt);
            fmu_say(c, FMU_ERROR, msg);
            c->x.mode = TERMINATED;
            return FMU_ERROR;
        }
    }
    c->x.time = t + h;
    return FMU_OK;
}

/* A copy of the instance's state (into `reuse` if not NULL), or NULL. */
static fmu_snapshot *fmu_get_state(const fmu *c, void *reuse) {
    fmu_snapshot *x;
    if (c == NULL) {
        return NULL;
    }
    x = reuse ? (fmu_snapshot *)reuse : malloc(sizeof *x);
    if (x != NULL) {
        *x = c->x;
    }
    return x;
}

/* `*state` becomes a copy of the instance's state (reusing `*state` if it is one). */
static int fmu_get_state_into(const fmu *c, void **state) {
    fmu_snapshot *x;
    if (state == NULL) {
        return FMU_ERROR;
    }
    x = fmu_get_state(c, *state);
    if (x == NULL) {
        return FMU_ERROR;
    }
    *state = x;
    return FMU_OK;
}

static int fmu_set_state(fmu *c, const void *state) {
    if (c == NULL) {
        return FMU_ERROR;
    }
    if (state == NULL || ((const fmu_snapshot *)state)->magic != SNAPSHOT_MAGIC) {
        fmu_say(c, FMU_ERROR, "setting an FMU state: not a state of this model");
        return FMU_ERROR;
    }
    c->x = *(const fmu_snapshot *)state;
    return FMU_OK;
}

static void fmu_free_state(void **state) {
    if (state != NULL) {
        free(*state);
        *state = NULL;
    }
}

static int fmu_serialized_size(size_t *size) {
    if (size == NULL) {
        return FMU_ERROR;
    }
    *size = sizeof(fmu_snapshot);
    return FMU_OK;
}

static int fmu_serialize(const void *state, void *bytes, size_t size) {
    if (state == NULL || bytes == NULL || size < sizeof(fmu_snapshot)) {
        return FMU_ERROR;
    }
    memcpy(bytes, state, sizeof(fmu_snapshot));
    return FMU_OK;
}

/* Why serialised state `x` cannot be this model's, or NULL. */
static const char *fmu_snapshot_error(const fmu_snapshot *x) {
    int k;
    double dt, tick;
    if (x->magic != SNAPSHOT_MAGIC) {
        return "not a state of this model (another model, or another build of it)";
    }
    if (x->mode < INSTANTIATED || x->mode > TERMINATED) {
        return "the mode is not one of this unit's";
    }
    dt = x->p.value[0];
    if (!(dt > 0.0 && dt < INFINITY)) {
        return "dt is not a positive number of seconds";
    }
    for (k = 0; k < N_PARAMS; k++) {
        if (!isfinite(x->p.value[k])) {
            return "a parameter is not finite";
        }
        if (x->p.pinned[k] > 1) {
            return "a parameter's pinned flag is neither 0 nor 1";
        }
    }
    if (!(isfinite(x->time) && x->time >= 0.0) || x->steps < 0) {
        return "the time is not a finite number of seconds from 0";
    }
    tick = x->s.slot[0];
    if (!(tick >= 0.0 && tick <= 9007199254740992.0 && tick == floor(tick))) {
        return "the step counter is not a whole number";
    }
    for (k = 0; k < FMU_N_DELAYS; k++) {
        double head = x->s.slot[FMU_DELAYS[k].head];
        if (!(head >= 0.0 && head < (double)FMU_DELAYS[k].len && head == floor(head))) {
            return "a delay line's position lies outside the line";
        }
    }
    if (x->mode != TERMINATED) {
        for (k = 0; k < UP(N_STATE); k++) {
            if (!isfinite(x->s.slot[k])) {
                return "a state is not finite";
            }
        }
    }
    return NULL;
}

/* A state from `size` serialised bytes, checked; NULL (and the reason logged) if it is not one
 * of this model's. */
static fmu_snapshot *fmu_deserialize(const fmu *c, const void *bytes, size_t size) {
    fmu_snapshot *x;
    const char *why;
    if (c == NULL) {
        return NULL;
    }
    if (size != sizeof(fmu_snapshot) || bytes == NULL) {
        fmu_say(c, FMU_ERROR, "deserializing an FMU state: not the size of this model's state");
        return NULL;
    }
    x = malloc(sizeof *x);
    if (x == NULL) {
        return NULL;
    }
    memcpy(x, bytes, sizeof *x);
    why = fmu_snapshot_error(x);
    if (why != NULL) {
        char msg[200];
        free(x);
        snprintf(msg, sizeof msg, "deserializing an FMU state: %s", why);
        fmu_say(c, FMU_ERROR, msg);
        return NULL;
    }
    return x;
}

/* `*state` becomes the checked state of `size` serialised bytes. */
static int fmu_deserialize_into(const fmu *c, const void *bytes, size_t size, void **state) {
    fmu_snapshot *x;
    if (state == NULL) {
        return FMU_ERROR;
    }
    x = fmu_deserialize(c, bytes, size);
    if (x == NULL) {
        return FMU_ERROR;
    }
    *state = x;
    return FMU_OK;
}

#endif /* SPINAL_FMU_CORE_H */
