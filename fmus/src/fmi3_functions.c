/*
 * fmi3_functions.c -- FMI 3.0 API (Model Exchange and Co-Simulation) on top of
 * the generic runtime in model_runtime.c.
 *
 * State checks: a function called in a state where the standard does not allow
 * it returns fmi3Error and logs "<function>: illegal call in state ...".
 * A computational failure (singular mass matrix, non-finite state, parameter
 * check at fmi3ExitInitializationMode) puts the instance into the Error state:
 * afterwards fmi3Get*, fmi3SetFMUState, fmi3Reset, fmi3Terminate and
 * fmi3FreeInstance are accepted.
 * Scheduled Execution, clocks, event mode in co-simulation, directional and
 * adjoint derivatives are not supported (declared so in modelDescription.xml).
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model.h"

#define ANY_STATE                                                                          \
    (ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP | ST_EVENT | ST_CONTINUOUS |           \
     ST_TERMINATED | ST_ERROR)
#define GET_STATES (ST_INITIALIZATION | ST_STEP | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR)
#define SET_STATES (ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP | ST_EVENT | ST_CONTINUOUS)

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
} Fmi3Env;

static void fmi3_log(ModelInstance *m, ModelStatus status, const char *category,
                     const char *message) {
    const Fmi3Env *env = (const Fmi3Env *)m->env;
    if (!env || !env->log_message) return;
    env->log_message(env->environment, (fmi3Status)status, category, message);
}

#define BEGIN(fn, allowed)                                                                 \
    ModelInstance *m = (ModelInstance *)instance;                                          \
    const char *const fn_name = fn;                                                        \
    if (!m) return fmi3Error;                                                              \
    if (mi_invalid_state(m, fn_name, (allowed))) return fmi3Error

static fmi3Status fail(ModelInstance *m, ModelStatus status) {
    if (status >= MS_ERROR) m->state = ST_ERROR;
    return (fmi3Status)status;
}

static int require_interface(ModelInstance *m, const char *fn, InterfaceType type) {
    if (m->interface_type == type) return 0;
    mi_log(m, MS_ERROR, "%s: only available for %s", fn,
           type == IF_MODEL_EXCHANGE ? "Model Exchange" : "Co-Simulation");
    return 1;
}

static int check_nvalues(ModelInstance *m, const char *fn, size_t nvr, size_t nValues) {
    if (nvr == nValues) return 0;
    mi_log(m, MS_ERROR, "%s: nValues (%u) must equal nValueReferences (%u): all variables are "
                        "scalars", fn, (unsigned)nValues, (unsigned)nvr);
    return 1;
}

static fmi3Status unsupported(ModelInstance *m, const char *fn, const char *why) {
    mi_log(m, MS_ERROR, "%s: not supported (%s)", fn, why);
    return fmi3Error;
}

/* ---- inquiry, logging ------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    size_t k;
    int events = 0;
    BEGIN("fmi3SetDebugLogging", ANY_STATE);
    for (k = 0; k < nCategories; k++) {
        const char *cat = categories ? categories[k] : NULL;
        if (!cat) {
            mi_log(m, MS_ERROR, "%s: NULL log category", fn_name);
            return fmi3Error;
        }
        if (strcmp(cat, "logEvents") == 0) {
            events = 1;
        } else if (strcmp(cat, "logStatusError") != 0 && strcmp(cat, "logStatusWarning") != 0) {
            mi_log(m, MS_ERROR,
                   "%s: unknown log category \"%s\" (known: logEvents, logStatusWarning, "
                   "logStatusError)",
                   fn_name, cat);
            return fmi3Error;
        }
    }
    /* warnings and errors are always reported; loggingOn controls "logEvents" */
    m->logging_on = loggingOn ? 1 : 0;
    m->log_events = m->logging_on && (nCategories == 0 || events);
    return fmi3OK;
}

/* ---- creation and destruction ---------------------------------------------- */

static ModelInstance *instantiate(const char *fn, InterfaceType type, fmi3String instanceName,
                                  fmi3String instantiationToken, fmi3Boolean loggingOn,
                                  fmi3InstanceEnvironment instanceEnvironment,
                                  fmi3LogMessageCallback logMessage) {
    ModelInstance *m;
    Fmi3Env *env = (Fmi3Env *)calloc(1, sizeof(Fmi3Env));
    if (!env) return NULL;
    env->environment = instanceEnvironment;
    env->log_message = logMessage;
    m = mi_create(instanceName, 3, type, loggingOn, fmi3_log, env, NULL, NULL);
    if (!m) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", "out of memory");
        free(env);
        return NULL;
    }
    if (!instanceName || !*instanceName) {
        mi_log(m, MS_ERROR, "%s: missing instance name", fn);
        goto fail;
    }
    if (!instantiationToken || strcmp(instantiationToken, MODEL_INSTANTIATION_TOKEN) != 0) {
        mi_log(m, MS_ERROR, "%s: instantiation token \"%s\" does not match this FMU (\"%s\")",
               fn, instantiationToken ? instantiationToken : "(null)",
               MODEL_INSTANTIATION_TOKEN);
        goto fail;
    }
    mi_log(m, MS_OK, "%s: %s", fn, MODEL_IDENTIFIER);
    return m;
fail:
    free(env);
    mi_free(m);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return instantiate("fmi3InstantiateModelExchange", IF_MODEL_EXCHANGE, instanceName,
                       instantiationToken, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    ModelInstance *m;
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed; /* never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    m = instantiate("fmi3InstantiateCoSimulation", IF_CO_SIMULATION, instanceName,
                    instantiationToken, loggingOn, instanceEnvironment, logMessage);
    if (!m) return NULL;
    if (eventModeUsed || nRequiredIntermediateVariables > 0) {
        mi_log(m, MS_ERROR, "fmi3InstantiateCoSimulation: %s is not supported by this FMU",
               eventModeUsed ? "event mode (hasEventMode=\"false\")"
                             : "intermediate update (providesIntermediateUpdate=\"false\")");
        free(m->env);
        mi_free(m);
        return NULL;
    }
    return m;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: Scheduled Execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    ModelInstance *m = (ModelInstance *)instance;
    if (!m) return;
    free(m->env);
    mi_free(m);
}

/* ---- initialization, termination, reset ------------------------------------ */

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    BEGIN("fmi3EnterInitializationMode", ST_INSTANTIATED);
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    m->time = startTime;
    m->state = ST_INITIALIZATION;
    m->outputs_valid = 0;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ModelStatus status;
    BEGIN("fmi3ExitInitializationMode", ST_INITIALIZATION);
    status = mi_exit_initialization(m);
    if (status >= MS_ERROR) return fail(m, status);
    m->state = m->interface_type == IF_MODEL_EXCHANGE ? ST_EVENT : ST_STEP;
    mi_log(m, MS_OK, "fmi3ExitInitializationMode: initialized at t = %g, now in %s", m->time,
           mi_state_name(m));
    return (fmi3Status)status;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    BEGIN("fmi3EnterEventMode", ST_CONTINUOUS);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    m->state = ST_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    BEGIN("fmi3Terminate", ST_STEP | ST_EVENT | ST_CONTINUOUS | ST_ERROR);
    m->state = ST_TERMINATED;
    mi_log(m, MS_OK, "fmi3Terminate: terminated at t = %g", m->time);
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    BEGIN("fmi3Reset", ANY_STATE);
    mi_reset(m);
    return fmi3OK;
}

/* ---- getting and setting variables ----------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    BEGIN("fmi3GetFloat64", GET_STATES);
    if (check_nvalues(m, fn_name, nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)mi_get_float64(m, fn_name, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    BEGIN("fmi3SetFloat64", SET_STATES);
    if (check_nvalues(m, fn_name, nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)mi_set_float64(m, fn_name, valueReferences, nValueReferences, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    BEGIN("fmi3GetInt32", GET_STATES);
    if (check_nvalues(m, fn_name, nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)mi_get_int32(m, fn_name, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    BEGIN("fmi3SetInt32", SET_STATES);
    if (check_nvalues(m, fn_name, nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)mi_set_int32(m, fn_name, valueReferences, nValueReferences, values);
}

/* value types this model has no variables of */
#define NO_VARIABLES_GET(NAME, TYPE)                                                       \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[],     \
                    size_t nValueReferences, TYPE values[], size_t nValues) {              \
        BEGIN(#NAME, GET_STATES);                                                          \
        (void)values;                                                                      \
        (void)nValues;                                                                     \
        return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences); \
    }
#define NO_VARIABLES_SET(NAME, TYPE)                                                       \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[],     \
                    size_t nValueReferences, const TYPE values[], size_t nValues) {        \
        BEGIN(#NAME, SET_STATES);                                                          \
        (void)values;                                                                      \
        (void)nValues;                                                                     \
        return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences); \
    }

NO_VARIABLES_GET(fmi3GetFloat32, fmi3Float32)
NO_VARIABLES_GET(fmi3GetInt8, fmi3Int8)
NO_VARIABLES_GET(fmi3GetUInt8, fmi3UInt8)
NO_VARIABLES_GET(fmi3GetInt16, fmi3Int16)
NO_VARIABLES_GET(fmi3GetUInt16, fmi3UInt16)
NO_VARIABLES_GET(fmi3GetUInt32, fmi3UInt32)
NO_VARIABLES_GET(fmi3GetInt64, fmi3Int64)
NO_VARIABLES_GET(fmi3GetUInt64, fmi3UInt64)
NO_VARIABLES_GET(fmi3GetBoolean, fmi3Boolean)
NO_VARIABLES_GET(fmi3GetString, fmi3String)
NO_VARIABLES_SET(fmi3SetFloat32, fmi3Float32)
NO_VARIABLES_SET(fmi3SetInt8, fmi3Int8)
NO_VARIABLES_SET(fmi3SetUInt8, fmi3UInt8)
NO_VARIABLES_SET(fmi3SetInt16, fmi3Int16)
NO_VARIABLES_SET(fmi3SetUInt16, fmi3UInt16)
NO_VARIABLES_SET(fmi3SetUInt32, fmi3UInt32)
NO_VARIABLES_SET(fmi3SetInt64, fmi3Int64)
NO_VARIABLES_SET(fmi3SetUInt64, fmi3UInt64)
NO_VARIABLES_SET(fmi3SetBoolean, fmi3Boolean)
NO_VARIABLES_SET(fmi3SetString, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    BEGIN("fmi3GetBinary", GET_STATES);
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    BEGIN("fmi3SetBinary", SET_STATES);
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    BEGIN("fmi3GetClock", GET_STATES);
    (void)values;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    BEGIN("fmi3SetClock", SET_STATES);
    (void)values;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

/* ---- variable dependencies --------------------------------------------------- */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    BEGIN("fmi3GetNumberOfVariableDependencies", ANY_STATE);
    (void)valueReference;
    (void)nDependencies;
    return unsupported(m, fn_name, "see ModelStructure in modelDescription.xml");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    BEGIN("fmi3GetVariableDependencies", ANY_STATE);
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported(m, fn_name, "see ModelStructure in modelDescription.xml");
}

/* ---- FMU state ------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    void *s;
    BEGIN("fmi3GetFMUState", ANY_STATE);
    if (!FMUState) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn_name);
        return fmi3Error;
    }
    s = mi_snapshot_get(m, *FMUState);
    if (!s) return fmi3Error;
    *FMUState = s;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    BEGIN("fmi3SetFMUState", ANY_STATE);
    return (fmi3Status)mi_snapshot_set(m, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN("fmi3FreeFMUState", ANY_STATE);
    if (!FMUState) return fmi3OK;
    mi_snapshot_free(m, *FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    BEGIN("fmi3SerializedFMUStateSize", ANY_STATE);
    (void)FMUState;
    if (!size) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn_name);
        return fmi3Error;
    }
    *size = mi_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    BEGIN("fmi3SerializeFMUState", ANY_STATE);
    return (fmi3Status)mi_serialize(m, FMUState, (unsigned char *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    BEGIN("fmi3DeserializeFMUState", ANY_STATE);
    return (fmi3Status)mi_deserialize(m, (const unsigned char *)serializedState, size,
                                      (void **)FMUState);
}

/* ---- partial derivatives ----------------------------------------------------- */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    BEGIN("fmi3GetDirectionalDerivative", ANY_STATE);
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(m, fn_name, "providesDirectionalDerivatives=\"false\"");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    BEGIN("fmi3GetAdjointDerivative", ANY_STATE);
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(m, fn_name, "providesAdjointDerivatives=\"false\"");
}

/* ---- configuration, clocks ----------------------------------------------------- */

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    BEGIN("fmi3EnterConfigurationMode", ANY_STATE);
    return unsupported(m, fn_name, "the model has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    BEGIN("fmi3ExitConfigurationMode", ANY_STATE);
    return unsupported(m, fn_name, "the model has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    BEGIN("fmi3GetIntervalDecimal", ANY_STATE);
    (void)intervals;
    (void)qualifiers;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    BEGIN("fmi3GetIntervalFraction", ANY_STATE);
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    BEGIN("fmi3GetShiftDecimal", ANY_STATE);
    (void)shifts;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    BEGIN("fmi3GetShiftFraction", ANY_STATE);
    (void)counters;
    (void)resolutions;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    BEGIN("fmi3SetIntervalDecimal", ANY_STATE);
    (void)intervals;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    BEGIN("fmi3SetIntervalFraction", ANY_STATE);
    (void)counters;
    (void)resolutions;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    BEGIN("fmi3SetShiftDecimal", ANY_STATE);
    (void)shifts;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    BEGIN("fmi3SetShiftFraction", ANY_STATE);
    (void)counters;
    (void)resolutions;
    return (fmi3Status)mi_no_such_type(m, fn_name, valueReferences, nValueReferences);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    BEGIN("fmi3EvaluateDiscreteStates", ANY_STATE);
    return unsupported(m, fn_name, "providesEvaluateDiscreteStates=\"false\"");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    BEGIN("fmi3UpdateDiscreteStates", ST_EVENT);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = fmi3False;
    if (nextEventTimeDefined) *nextEventTimeDefined = fmi3False;
    if (nextEventTime) *nextEventTime = 0.0;
    return fmi3OK;
}

/* ---- Model Exchange --------------------------------------------------------- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    BEGIN("fmi3EnterContinuousTimeMode", ST_EVENT);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    m->state = ST_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    BEGIN("fmi3CompletedIntegratorStep", ST_CONTINUOUS);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    if (enterEventMode) *enterEventMode = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    BEGIN("fmi3SetTime", ST_EVENT | ST_CONTINUOUS);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    m->time = time;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    BEGIN("fmi3SetContinuousStates", ST_CONTINUOUS);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    return (fmi3Status)mi_set_states(m, fn_name, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    BEGIN("fmi3GetContinuousStateDerivatives",
          ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    return fail(m, mi_get_derivatives(m, fn_name, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    BEGIN("fmi3GetEventIndicators",
          ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR);
    (void)eventIndicators;
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    if (nEventIndicators != 0) {
        mi_log(m, MS_ERROR, "%s: this model has no event indicators, got %u", fn_name,
               (unsigned)nEventIndicators);
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    BEGIN("fmi3GetContinuousStates",
          ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    return (fmi3Status)mi_get_states(m, fn_name, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    BEGIN("fmi3GetNominalsOfContinuousStates", ANY_STATE);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi3Error;
    return (fmi3Status)mi_get_nominals(m, fn_name, nominals, nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    BEGIN("fmi3GetNumberOfEventIndicators", ANY_STATE);
    if (!nEventIndicators) return fmi3Error;
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    BEGIN("fmi3GetNumberOfContinuousStates", ANY_STATE);
    if (!nContinuousStates) return fmi3Error;
    *nContinuousStates = MODEL_N_STATES;
    return fmi3OK;
}

/* ---- Co-Simulation ---------------------------------------------------------- */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    BEGIN("fmi3EnterStepMode", ST_EVENT);
    return unsupported(m, fn_name, "hasEventMode=\"false\"");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    BEGIN("fmi3GetOutputDerivatives", ST_STEP | ST_TERMINATED | ST_ERROR);
    (void)valueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    if (nValueReferences == 0) return fmi3OK;
    return unsupported(m, fn_name, "maxOutputDerivativeOrder=\"0\"");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    ModelStatus status;
    BEGIN("fmi3DoStep", ST_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (require_interface(m, fn_name, IF_CO_SIMULATION)) return fmi3Error;
    if (mi_invalid_step(m, fn_name, communicationStepSize)) return fmi3Error;
    status = mi_do_step(m, fn_name, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = status >= MS_ERROR ? currentCommunicationPoint
                                                                     : m->time;
    return fail(m, status);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    BEGIN("fmi3ActivateModelPartition", ANY_STATE);
    (void)clockReference;
    (void)activationTime;
    return unsupported(m, fn_name, "Scheduled Execution");
}
