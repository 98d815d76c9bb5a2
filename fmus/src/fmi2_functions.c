/*
 * fmi2_functions.c -- FMI 2.0 API (Model Exchange and Co-Simulation) on top of
 * the generic runtime in model_runtime.c.
 *
 * State checks: a function called in a state where the standard does not allow
 * it returns fmi2Error and logs "<function>: illegal call in state ...".
 * A computational failure (singular mass matrix, non-finite state, parameter
 * check at fmi2ExitInitializationMode) puts the instance into the Error state:
 * afterwards fmi2Get*, fmi2SetFMUstate, fmi2Reset, fmi2Terminate and
 * fmi2FreeInstance are accepted.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

#define ANY_STATE                                                                          \
    (ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP | ST_EVENT | ST_CONTINUOUS |           \
     ST_TERMINATED | ST_ERROR)
#define GET_STATES (ST_INITIALIZATION | ST_STEP | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR)
#define SET_STATES (ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP | ST_EVENT | ST_CONTINUOUS)

typedef struct {
    fmi2CallbackFunctions cb;
} Fmi2Env;

static void fmi2_log(ModelInstance *m, ModelStatus status, const char *category,
                     const char *message) {
    const Fmi2Env *env = (const Fmi2Env *)m->env;
    char escaped[2048];
    size_t j = 0;
    const char *p;

    if (!env || !env->cb.logger) return;
    /* the FMI 2 logger treats the message as a printf format: escape '%' */
    for (p = message; *p && j + 2 < sizeof(escaped); p++) {
        if (*p == '%') escaped[j++] = '%';
        escaped[j++] = *p;
    }
    escaped[j] = '\0';
    env->cb.logger(env->cb.componentEnvironment, m->instance_name, (fmi2Status)status, category,
                   escaped);
}

#define BEGIN(fn, allowed)                                                                 \
    ModelInstance *m = (ModelInstance *)c;                                                 \
    const char *const fn_name = fn;                                                        \
    if (!m) return fmi2Error;                                                              \
    if (mi_invalid_state(m, fn_name, (allowed))) return fmi2Error

static fmi2Status fail(ModelInstance *m, ModelStatus status) {
    if (status >= MS_ERROR) m->state = ST_ERROR;
    return (fmi2Status)status;
}

static int require_interface(ModelInstance *m, const char *fn, InterfaceType type) {
    if (m->interface_type == type) return 0;
    mi_log(m, MS_ERROR, "%s: only available for %s", fn,
           type == IF_MODEL_EXCHANGE ? "Model Exchange" : "Co-Simulation");
    return 1;
}

/* ---- inquiry, logging ------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    size_t k;
    int events = 0;
    BEGIN("fmi2SetDebugLogging", ANY_STATE);

    for (k = 0; k < nCategories; k++) {
        const char *cat = categories ? categories[k] : NULL;
        if (!cat) {
            mi_log(m, MS_ERROR, "%s: NULL log category", fn_name);
            return fmi2Error;
        }
        if (strcmp(cat, "logEvents") == 0) {
            events = 1;
        } else if (strcmp(cat, "logStatusError") != 0 && strcmp(cat, "logStatusWarning") != 0) {
            mi_log(m, MS_ERROR,
                   "%s: unknown log category \"%s\" (known: logEvents, logStatusWarning, "
                   "logStatusError)",
                   fn_name, cat);
            return fmi2Error;
        }
    }
    /* warnings and errors are always reported; loggingOn controls "logEvents" */
    m->logging_on = loggingOn ? 1 : 0;
    m->log_events = m->logging_on && (nCategories == 0 || events);
    return fmi2OK;
}

/* ---- creation and destruction ---------------------------------------------- */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    ModelInstance *m;
    Fmi2Env *env;
    void *(*alloc)(size_t, size_t) = NULL;
    void (*dealloc)(void *) = NULL;

    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL; /* logger is mandatory in FMI 2 */
    if (functions->allocateMemory && functions->freeMemory) {
        alloc = functions->allocateMemory;
        dealloc = functions->freeMemory;
    }
    env = (Fmi2Env *)(alloc ? alloc(1, sizeof(Fmi2Env)) : calloc(1, sizeof(Fmi2Env)));
    if (!env) return NULL;
    env->cb = *functions;

    m = mi_create(instanceName, 2,
                  fmuType == fmi2ModelExchange ? IF_MODEL_EXCHANGE : IF_CO_SIMULATION,
                  loggingOn, fmi2_log, env, alloc, dealloc);
    if (!m) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                          "logStatusError", "fmi2Instantiate: out of memory");
        if (dealloc) dealloc(env); else free(env);
        return NULL;
    }
    if (!instanceName || !*instanceName) {
        mi_log(m, MS_ERROR, "fmi2Instantiate: missing instance name");
        goto fail;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        mi_log(m, MS_ERROR, "fmi2Instantiate: unknown fmuType %d", (int)fmuType);
        goto fail;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_INSTANTIATION_TOKEN) != 0) {
        mi_log(m, MS_ERROR, "fmi2Instantiate: GUID \"%s\" does not match this FMU (\"%s\")",
               fmuGUID ? fmuGUID : "(null)", MODEL_INSTANTIATION_TOKEN);
        goto fail;
    }
    mi_log(m, MS_OK, "fmi2Instantiate: %s (%s)", MODEL_IDENTIFIER,
           fmuType == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    return m;

fail:
    m->dealloc(env);
    mi_free(m);
    return NULL;
}

void fmi2FreeInstance(fmi2Component c) {
    ModelInstance *m = (ModelInstance *)c;
    void (*dealloc)(void *);
    if (!m) return;
    dealloc = m->dealloc;
    dealloc(m->env);
    mi_free(m);
}

/* ---- initialization, termination, reset ------------------------------------ */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    BEGIN("fmi2SetupExperiment", ST_INSTANTIATED);
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    m->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    BEGIN("fmi2EnterInitializationMode", ST_INSTANTIATED);
    m->state = ST_INITIALIZATION;
    m->outputs_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ModelStatus status;
    BEGIN("fmi2ExitInitializationMode", ST_INITIALIZATION);
    status = mi_exit_initialization(m);
    if (status >= MS_ERROR) return fail(m, status);
    m->state = m->interface_type == IF_MODEL_EXCHANGE ? ST_EVENT : ST_STEP;
    mi_log(m, MS_OK, "fmi2ExitInitializationMode: initialized at t = %g, now in %s", m->time,
           mi_state_name(m));
    return (fmi2Status)status;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    BEGIN("fmi2Terminate", ST_STEP | ST_EVENT | ST_CONTINUOUS | ST_ERROR);
    m->state = ST_TERMINATED;
    mi_log(m, MS_OK, "fmi2Terminate: terminated at t = %g", m->time);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    BEGIN("fmi2Reset", ANY_STATE);
    mi_reset(m);
    return fmi2OK;
}

/* ---- getting and setting variables ----------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    BEGIN("fmi2GetReal", GET_STATES);
    return (fmi2Status)mi_get_float64(m, fn_name, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    BEGIN("fmi2GetInteger", GET_STATES);
    return (fmi2Status)mi_get_int32(m, fn_name, vr, nvr, (int32_t *)value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    BEGIN("fmi2GetBoolean", GET_STATES);
    (void)value;
    return (fmi2Status)mi_no_such_type(m, fn_name, vr, nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    BEGIN("fmi2GetString", GET_STATES);
    (void)value;
    return (fmi2Status)mi_no_such_type(m, fn_name, vr, nvr);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    BEGIN("fmi2SetReal", SET_STATES);
    return (fmi2Status)mi_set_float64(m, fn_name, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    BEGIN("fmi2SetInteger", SET_STATES);
    return (fmi2Status)mi_set_int32(m, fn_name, vr, nvr, (const int32_t *)value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    BEGIN("fmi2SetBoolean", SET_STATES);
    (void)value;
    return (fmi2Status)mi_no_such_type(m, fn_name, vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    BEGIN("fmi2SetString", SET_STATES);
    (void)value;
    return (fmi2Status)mi_no_such_type(m, fn_name, vr, nvr);
}

/* ---- FMU state ------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    void *s;
    BEGIN("fmi2GetFMUstate", ANY_STATE);
    if (!FMUstate) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn_name);
        return fmi2Error;
    }
    s = mi_snapshot_get(m, *FMUstate);
    if (!s) return fmi2Error;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    BEGIN("fmi2SetFMUstate", ANY_STATE);
    return (fmi2Status)mi_snapshot_set(m, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2FreeFMUstate", ANY_STATE);
    if (!FMUstate) return fmi2OK;
    mi_snapshot_free(m, *FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    BEGIN("fmi2SerializedFMUstateSize", ANY_STATE);
    (void)FMUstate;
    if (!size) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn_name);
        return fmi2Error;
    }
    *size = mi_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    BEGIN("fmi2SerializeFMUstate", ANY_STATE);
    return (fmi2Status)mi_serialize(m, FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2DeSerializeFMUstate", ANY_STATE);
    return (fmi2Status)mi_deserialize(m, (const unsigned char *)serializedState, size,
                                      (void **)FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    BEGIN("fmi2GetDirectionalDerivative", ANY_STATE);
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    mi_log(m, MS_ERROR, "%s: not supported (providesDirectionalDerivative=\"false\")", fn_name);
    return fmi2Error;
}

/* ---- Model Exchange --------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    BEGIN("fmi2EnterEventMode", ST_EVENT | ST_CONTINUOUS);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    m->state = ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    BEGIN("fmi2NewDiscreteStates", ST_EVENT);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    if (!eventInfo) {
        mi_log(m, MS_ERROR, "%s: NULL argument", fn_name);
        return fmi2Error;
    }
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    BEGIN("fmi2EnterContinuousTimeMode", ST_EVENT);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    m->state = ST_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    BEGIN("fmi2CompletedIntegratorStep", ST_CONTINUOUS);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    BEGIN("fmi2SetTime", ST_EVENT | ST_CONTINUOUS);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    m->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    BEGIN("fmi2SetContinuousStates", ST_CONTINUOUS);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    return (fmi2Status)mi_set_states(m, fn_name, x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    BEGIN("fmi2GetDerivatives",
          ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    return fail(m, mi_get_derivatives(m, fn_name, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    BEGIN("fmi2GetEventIndicators",
          ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR);
    (void)eventIndicators;
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    if (ni != 0) {
        mi_log(m, MS_ERROR, "%s: this model has no event indicators, got ni = %u", fn_name,
               (unsigned)ni);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    BEGIN("fmi2GetContinuousStates",
          ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    return (fmi2Status)mi_get_states(m, fn_name, x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    BEGIN("fmi2GetNominalsOfContinuousStates", ANY_STATE);
    if (require_interface(m, fn_name, IF_MODEL_EXCHANGE)) return fmi2Error;
    return (fmi2Status)mi_get_nominals(m, fn_name, x_nominal, nx);
}

/* ---- Co-Simulation ---------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    BEGIN("fmi2SetRealInputDerivatives", ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP);
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    mi_log(m, MS_ERROR, "%s: not supported (canInterpolateInputs=\"false\")", fn_name);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    BEGIN("fmi2GetRealOutputDerivatives", ST_STEP | ST_TERMINATED | ST_ERROR);
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    mi_log(m, MS_ERROR, "%s: not supported (maxOutputDerivativeOrder=\"0\")", fn_name);
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    BEGIN("fmi2DoStep", ST_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (require_interface(m, fn_name, IF_CO_SIMULATION)) return fmi2Error;
    if (mi_invalid_step(m, fn_name, communicationStepSize)) return fmi2Error;
    return fail(m, mi_do_step(m, fn_name, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    BEGIN("fmi2CancelStep", ST_STEP);
    mi_log(m, MS_ERROR, "%s: no asynchronous step is pending (fmi2DoStep never returns "
                        "fmi2Pending)", fn_name);
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    BEGIN("fmi2GetStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    (void)value;
    mi_log(m, MS_DISCARD, "%s: status kind %d not available", fn_name, (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    BEGIN("fmi2GetRealStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    if (s == fmi2LastSuccessfulTime && value) {
        *value = m->time;
        return fmi2OK;
    }
    mi_log(m, MS_DISCARD, "%s: status kind %d not available", fn_name, (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    BEGIN("fmi2GetIntegerStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    (void)value;
    mi_log(m, MS_DISCARD, "%s: status kind %d not available", fn_name, (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    BEGIN("fmi2GetBooleanStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    if (s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    mi_log(m, MS_DISCARD, "%s: status kind %d not available", fn_name, (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    BEGIN("fmi2GetStringStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    (void)value;
    mi_log(m, MS_DISCARD, "%s: status kind %d not available", fn_name, (int)s);
    return fmi2Discard;
}
