/* The FMI 2.0 co-simulation interface over a Spinal artefact (fmu_core.h has the unit itself:
 * its value references, modes, guards and states).
 *
 * Written for Spinal from the FMI 2.0 standard's function list; compiled by
 * `spinal export-fmu --fmi 2` together with the circuit's code (NAME.o, or NAME.c from the
 * FMU's sources/), its header and spinal_math.c into the FMU's shared library. Every function
 * of the common and co-simulation interfaces is exported; the ones this unit has no use for
 * (integer, boolean and string variables, derivatives, asynchronous steps) fail with
 * fmi2Error. The GUID is the FMI 3.0 instantiation token. */
#include <limits.h>

#include "fmu_core.h"

/* An importer that links several source FMUs into one program defines FMI2_FUNCTION_PREFIX
 * (for example `NAME_`) and gets prefixed names, as the standard's headers do. */
#ifdef FMI2_FUNCTION_PREFIX
#define FMI2_NAME(name) FMU_PASTE(FMI2_FUNCTION_PREFIX, name)
#else
#define FMI2_NAME(name) name
#endif

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef int fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus,
    fmi2PendingStatus,
    fmi2LastSuccessfulTime,
    fmi2Terminated
} fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment env, fmi2String instanceName,
                                   fmi2Status status, fmi2String category, fmi2String message,
                                   ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t n, size_t size);
    void (*freeMemory)(void *p);
    void (*stepFinished)(fmi2ComponentEnvironment env, fmi2Status status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    fmu core;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    double start_time;
} instance;

static void host_log(const fmu *c, int status, const char *msg) {
    const instance *i = (const instance *)c;
    if (i->logger) {
        /* The message is a format for the logger: passed as an argument, never as the format. */
        i->logger(i->env, c->name, status, status >= FMU_ERROR ? "logStatusError" : "logEvents",
                  "%s", msg);
    }
}

FMU_EXPORT const char *FMI2_NAME(fmi2GetTypesPlatform)(void) { return "default"; }

FMU_EXPORT const char *FMI2_NAME(fmi2GetVersion)(void) { return "2.0"; }

FMU_EXPORT fmi2Status FMI2_NAME(fmi2SetDebugLogging)(fmi2Component c, fmi2Boolean on, size_t n,
                                          const fmi2String categories[]) {
    (void)n;
    (void)categories;
    if (c == NULL) {
        return FMU_ERROR;
    }
    ((fmu *)c)->logging = on != 0;
    return FMU_OK;
}

FMU_EXPORT fmi2Component FMI2_NAME(fmi2Instantiate)(fmi2String name, fmi2Type type, fmi2String guid,
                                         fmi2String resources,
                                         const fmi2CallbackFunctions *callbacks,
                                         fmi2Boolean visible, fmi2Boolean logging) {
    fmi2CallbackLogger logger = callbacks ? callbacks->logger : NULL;
    fmi2ComponentEnvironment env = callbacks ? callbacks->componentEnvironment : NULL;
    instance *c;
    (void)resources;
    (void)visible;
    if (type != fmi2CoSimulation) {
        if (logger) {
            logger(env, name, FMU_ERROR, "logStatusError", "%s",
                   "this FMU is for co-simulation only (no model exchange)");
        }
        return NULL;
    }
    if (guid == NULL || strcmp(guid, FMU_TOKEN) != 0) {
        if (logger) {
            logger(env, name, FMU_ERROR, "logStatusError", "%s",
                   "GUID does not match modelDescription.xml");
        }
        return NULL;
    }
    c = (instance *)fmu_new(sizeof *c, name, logging != 0, host_log);
    if (c != NULL) {
        c->logger = logger;
        c->env = env;
    }
    return c;
}

FMU_EXPORT void FMI2_NAME(fmi2FreeInstance)(fmi2Component c) { free(c); }

FMU_EXPORT fmi2Status FMI2_NAME(fmi2SetupExperiment)(fmi2Component c, fmi2Boolean toleranceDefined,
                                          fmi2Real tolerance, fmi2Real startTime,
                                          fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    instance *i = c;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (i == NULL) {
        return FMU_ERROR;
    }
    if (i->core.x.mode != INSTANTIATED) {
        fmu_say(c, FMU_ERROR, "fmi2SetupExperiment: not in the instantiated state");
        return FMU_ERROR;
    }
    if (startTime != 0.0) {
        fmu_say(c, FMU_ERROR, "the circuit's time starts at 0: use startTime = 0");
        return FMU_ERROR;
    }
    i->start_time = startTime;
    return FMU_OK;
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2EnterInitializationMode)(fmi2Component c) {
    return c == NULL ? FMU_ERROR : fmu_enter_initialization(c, ((instance *)c)->start_time);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2ExitInitializationMode)(fmi2Component c) {
    return fmu_exit_initialization(c);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2Terminate)(fmi2Component c) {
    if (c == NULL) {
        return FMU_ERROR;
    }
    ((fmu *)c)->x.mode = TERMINATED;
    return FMU_OK;
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2Reset)(fmi2Component c) {
    if (c == NULL) {
        return FMU_ERROR;
    }
    fmu_start(&((fmu *)c)->x);
    ((instance *)c)->start_time = 0.0;
    return FMU_OK;
}

/* fmi2ValueReference is `unsigned int`, the core's `uint32_t`: the same 32 bits here. */
#if UINT_MAX != 0xffffffffu
#error "fmi2_wrapper.c needs a 32-bit unsigned int (fmi2ValueReference)"
#endif

FMU_EXPORT fmi2Status FMI2_NAME(fmi2GetReal)(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                  fmi2Real values[]) {
    return fmu_get(c, (const uint32_t *)vr, nvr, values);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2SetReal)(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                  const fmi2Real values[]) {
    return fmu_set(c, (const uint32_t *)vr, nvr, values);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2DoStep)(fmi2Component c, fmi2Real t, fmi2Real h,
                                 fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    return fmu_do_step(c, t, h);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2CancelStep)(fmi2Component c) {
    fmu_say(c, FMU_ERROR, "fmi2CancelStep: steps are never asynchronous here");
    return FMU_ERROR;
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2GetRealStatus)(fmi2Component c, fmi2StatusKind kind, fmi2Real *value) {
    if (c == NULL || kind != fmi2LastSuccessfulTime || value == NULL) {
        return FMU_DISCARD;
    }
    *value = ((fmu *)c)->x.time;
    return FMU_OK;
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2GetBooleanStatus)(fmi2Component c, fmi2StatusKind kind,
                                           fmi2Boolean *value) {
    if (c == NULL || kind != fmi2Terminated || value == NULL) {
        return FMU_DISCARD;
    }
    *value = ((fmu *)c)->x.mode == TERMINATED;
    return FMU_OK;
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2GetFMUstate)(fmi2Component c, fmi2FMUstate *state) {
    return fmu_get_state_into(c, state);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2SetFMUstate)(fmi2Component c, fmi2FMUstate state) {
    return fmu_set_state(c, state);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2FreeFMUstate)(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    fmu_free_state(state);
    return FMU_OK;
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2SerializedFMUstateSize)(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)c;
    (void)state;
    return fmu_serialized_size(size);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2SerializeFMUstate)(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                            size_t size) {
    (void)c;
    return fmu_serialize(state, bytes, size);
}

FMU_EXPORT fmi2Status FMI2_NAME(fmi2DeSerializeFMUstate)(fmi2Component c, const fmi2Byte bytes[],
                                              size_t size, fmi2FMUstate *state) {
    return fmu_deserialize_into(c, bytes, size, state);
}

/* Functions this FMU has no use for. Each fails with fmi2Error; extra arguments are ignored,
 * which the C calling conventions allow. */
#define UNSUPPORTED(name)                                                                     \
    FMU_EXPORT fmi2Status FMI2_NAME(name)(fmi2Component c) {                                             \
        if (c) {                                                                              \
            fmu_say((const fmu *)c, FMU_ERROR,                                                \
                    #name ": not supported by a Spinal co-simulation FMU");                   \
        }                                                                                     \
        return FMU_ERROR;                                                                     \
    }

UNSUPPORTED(fmi2GetInteger)
UNSUPPORTED(fmi2GetBoolean)
UNSUPPORTED(fmi2GetString)
UNSUPPORTED(fmi2SetInteger)
UNSUPPORTED(fmi2SetBoolean)
UNSUPPORTED(fmi2SetString)
UNSUPPORTED(fmi2GetDirectionalDerivative)
UNSUPPORTED(fmi2SetRealInputDerivatives)
UNSUPPORTED(fmi2GetRealOutputDerivatives)
UNSUPPORTED(fmi2GetStatus)
UNSUPPORTED(fmi2GetIntegerStatus)
UNSUPPORTED(fmi2GetStringStatus)
