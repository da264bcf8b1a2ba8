/* The FMI 3.0 co-simulation interface over a Spinal artefact (fmu_core.h has the unit itself:
 * its value references, modes, guards and states).
 *
 * Written for Spinal from the FMI 3.0 standard's function list; compiled by `spinal export-fmu`
 * together with the circuit's code (NAME.o, or NAME.c from the FMU's sources/), its header and
 * spinal_math.c into the FMU's shared library. */
#include "fmu_core.h"

/* An importer that links several source FMUs into one program defines FMI3_FUNCTION_PREFIX
 * (for example `NAME_`) and gets prefixed names, as the standard's headers do. */
#ifdef FMI3_FUNCTION_PREFIX
#define FMI3_NAME(name) FMU_PASTE(FMI3_FUNCTION_PREFIX, name)
#else
#define FMI3_NAME(name) name
#endif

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

typedef struct {
    fmu core;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} instance;

static void host_log(const fmu *c, int status, const char *msg) {
    const instance *i = (const instance *)c;
    if (i->log) {
        i->log(i->env, status, status >= FMU_ERROR ? "logStatusError" : "logEvents", msg);
    }
}

FMU_EXPORT const char *FMI3_NAME(fmi3GetVersion)(void) { return "3.0"; }

FMU_EXPORT fmi3Status FMI3_NAME(fmi3SetDebugLogging)(fmi3Instance i, fmi3Boolean on, size_t n,
                                          const fmi3String categories[]) {
    (void)n;
    (void)categories;
    if (i == NULL) {
        return FMU_ERROR;
    }
    ((fmu *)i)->logging = on;
    return FMU_OK;
}

FMU_EXPORT fmi3Instance FMI3_NAME(fmi3InstantiateCoSimulation)(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, void *intermediateUpdate) {
    instance *c;
    (void)resources;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)required;
    (void)nRequired;
    (void)intermediateUpdate;
    if (token == NULL || strcmp(token, FMU_TOKEN) != 0) {
        if (log) {
            log(env, FMU_ERROR, "logStatusError",
                "instantiation token does not match modelDescription.xml");
        }
        return NULL;
    }
    if (eventModeUsed) {
        if (log) {
            log(env, FMU_ERROR, "logStatusError",
                "this FMU has no event mode (hasEventMode=\"false\")");
        }
        return NULL;
    }
    c = (instance *)fmu_new(sizeof *c, name, logging, host_log);
    if (c != NULL) {
        c->env = env;
        c->log = log;
    }
    return c;
}

FMU_EXPORT void FMI3_NAME(fmi3FreeInstance)(fmi3Instance i) { free(i); }

FMU_EXPORT fmi3Status FMI3_NAME(fmi3EnterInitializationMode)(fmi3Instance i, fmi3Boolean toleranceDefined,
                                                  fmi3Float64 tolerance, fmi3Float64 startTime,
                                                  fmi3Boolean stopTimeDefined,
                                                  fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    return fmu_enter_initialization(i, startTime);
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3ExitInitializationMode)(fmi3Instance i) {
    return fmu_exit_initialization(i);
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3EnterStepMode)(fmi3Instance i) {
    return i != NULL && ((fmu *)i)->x.mode == STEP ? FMU_OK : FMU_ERROR;
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3Terminate)(fmi3Instance i) {
    if (i == NULL) {
        return FMU_ERROR;
    }
    ((fmu *)i)->x.mode = TERMINATED;
    return FMU_OK;
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3Reset)(fmi3Instance i) {
    if (i == NULL) {
        return FMU_ERROR;
    }
    fmu_start(&((fmu *)i)->x);
    return FMU_OK;
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3GetFloat64)(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                     fmi3Float64 values[], size_t nValues) {
    if (nValues < nvr) {
        return FMU_ERROR;
    }
    return fmu_get(i, vr, nvr, values);
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3SetFloat64)(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                     const fmi3Float64 values[], size_t nValues) {
    if (nValues < nvr) {
        return FMU_ERROR;
    }
    return fmu_set(i, vr, nvr, values);
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3DoStep)(fmi3Instance i, fmi3Float64 t, fmi3Float64 h,
                                 fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                 fmi3Boolean *eventHandlingNeeded,
                                 fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                                 fmi3Float64 *lastSuccessfulTime) {
    fmu *c = i;
    int status;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = false;
    *terminateSimulation = false;
    *earlyReturn = false;
    status = fmu_do_step(c, t, h);
    if (c != NULL) {
        *lastSuccessfulTime = c->x.time;
    }
    return status;
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3GetFMUState)(fmi3Instance i, fmi3FMUState *state) {
    return fmu_get_state_into(i, state);
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3SetFMUState)(fmi3Instance i, fmi3FMUState state) {
    return fmu_set_state(i, state);
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3FreeFMUState)(fmi3Instance i, fmi3FMUState *state) {
    (void)i;
    fmu_free_state(state);
    return FMU_OK;
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3SerializedFMUStateSize)(fmi3Instance i, fmi3FMUState state, size_t *size) {
    (void)i;
    (void)state;
    return fmu_serialized_size(size);
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3SerializeFMUState)(fmi3Instance i, fmi3FMUState state, fmi3Byte bytes[],
                                            size_t size) {
    (void)i;
    return fmu_serialize(state, bytes, size);
}

FMU_EXPORT fmi3Status FMI3_NAME(fmi3DeserializeFMUState)(fmi3Instance i, const fmi3Byte bytes[],
                                              size_t size, fmi3FMUState *state) {
    return fmu_deserialize_into(i, bytes, size, state);
}

/* Interfaces and variable types this FMU does not have. Each fails with fmi3Error (or returns
 * NULL); extra arguments are ignored, which the C calling conventions allow. */
#define UNSUPPORTED(name)                                                                     \
    FMU_EXPORT fmi3Status FMI3_NAME(name)(fmi3Instance i) {                                              \
        if (i) {                                                                              \
            fmu_say((const fmu *)i, FMU_ERROR,                                                \
                    #name ": not supported by a Spinal co-simulation FMU");                   \
        }                                                                                     \
        return FMU_ERROR;                                                                     \
    }

FMU_EXPORT fmi3Instance FMI3_NAME(fmi3InstantiateModelExchange)(void) { return NULL; }
FMU_EXPORT fmi3Instance FMI3_NAME(fmi3InstantiateScheduledExecution)(void) { return NULL; }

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
