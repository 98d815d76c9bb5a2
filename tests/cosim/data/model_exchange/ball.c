/* A bouncing ball (FMI 2.0 Model Exchange), written for the fmu_model_exchange tests.
 *
 *   der(h) = v,  der(v) = f - g      (f: an input force per unit mass, m/s2)
 *
 * State event: the event indicator z = h crosses 0 downwards; the event sets v := -e v and
 * h := DBL_MIN (just above the floor). Time event: at t_switch the gravity g changes from g1
 * to g2 (nextEventTime = t_switch until then). Outputs: h, v (the states), g_now (the
 * gravity now) and bounces (bounces so far). Step event: the first completed integrator step
 * at or after step_event_at (default -1: none) asks for an event (enterEventMode), which
 * counts step_events. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

enum { H, DER_H, V, DER_V, G1, G2, T_SWITCH, E, F, G_NOW, BOUNCES, STEP_AT, STEP_EVENTS, NVARS };

typedef struct {
    double r[NVARS];
    double t;
    int switched;
    int step_due; /* a step event was asked for and not handled yet */
    int mode; /* 0 instantiated, 1 initialization, 2 event, 3 continuous */
    fmi2CallbackFunctions cb;
    fmi2String name;
} Inst;

static void log_error(Inst *m, const char *msg) {
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, fmi2Error, "error", msg);
}

static void derivatives(Inst *m) {
    m->r[DER_H] = m->r[V];
    m->r[DER_V] = m->r[F] - m->r[G_NOW];
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    return fmi2OK;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    if (type != fmi2ModelExchange) return NULL;
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    m->r[H] = 1.0; m->r[V] = 0.0; m->r[G1] = 9.81; m->r[G2] = 6.0; m->r[T_SWITCH] = 0.55;
    m->r[E] = 0.8; m->r[F] = 0.0; m->r[STEP_AT] = -1.0;
    m->cb = *cb;
    m->name = name;
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1) { ((Inst *)c)->t = t0; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { ((Inst *)c)->mode = 1; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Inst *m = (Inst *)c;
    if (m->r[E] < 0.0 || m->r[E] > 1.0) { log_error(m, "e must be in [0, 1]"); return fmi2Error; }
    m->switched = m->t >= m->r[T_SWITCH];
    m->r[G_NOW] = m->switched ? m->r[G2] : m->r[G1];
    m->r[BOUNCES] = 0.0;
    m->r[STEP_EVENTS] = 0.0;
    derivatives(m);
    m->mode = 2;
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *m = (Inst *)c;
    derivatives(m);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= NVARS) return fmi2Error;
        v[i] = m->r[vr[i]];
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    Inst *m = (Inst *)c;
    for (size_t i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r == DER_H || r == DER_V || r == G_NOW || r == BOUNCES || r == STEP_EVENTS ||
            r >= NVARS) {
            log_error(m, "variable cannot be set");
            return fmi2Error;
        }
        if (r != F && m->mode > 1) { log_error(m, "only f can be set after initialization"); return fmi2Error; }
        m->r[r] = v[i];
    }
    return fmi2OK;
}

/* Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { ((Inst *)c)->mode = 2; return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Inst *m = (Inst *)c;
    if (m->mode != 2) { log_error(m, "newDiscreteStates outside Event Mode"); return fmi2Error; }
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    if (!m->switched && m->t >= m->r[T_SWITCH]) {
        m->switched = 1;
        m->r[G_NOW] = m->r[G2];
    }
    if (m->step_due) {
        m->step_due = 0;
        m->r[STEP_EVENTS] += 1.0;
    }
    if (m->r[H] <= 0.0 && m->r[V] < 0.0) {
        m->r[H] = DBL_MIN;
        m->r[V] = -m->r[E] * m->r[V];
        m->r[BOUNCES] += 1.0;
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
    info->nextEventTimeDefined = m->switched ? fmi2False : fmi2True;
    info->nextEventTime = m->switched ? 0.0 : m->r[T_SWITCH];
    derivatives(m);
    return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { ((Inst *)c)->mode = 3; return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter,
                                       fmi2Boolean *term) {
    Inst *m = (Inst *)c;
    if (m->r[STEP_AT] >= 0.0 && m->t >= m->r[STEP_AT] && m->r[STEP_EVENTS] == 0.0)
        m->step_due = 1;
    *enter = m->step_due ? fmi2True : fmi2False;
    *term = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Inst *)c)->t = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Inst *m = (Inst *)c;
    if (nx != 2) return fmi2Error;
    m->r[H] = x[0];
    m->r[V] = x[1];
    return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Inst *m = (Inst *)c;
    if (nx != 2) return fmi2Error;
    derivatives(m);
    dx[0] = m->r[DER_H];
    dx[1] = m->r[DER_V];
    return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    if (nz != 1) return fmi2Error;
    z[0] = ((Inst *)c)->r[H];
    return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Inst *m = (Inst *)c;
    if (nx != 2) return fmi2Error;
    x[0] = m->r[H];
    x[1] = m->r[V];
    return fmi2OK;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi2OK;
}

#define UNSUPPORTED return fmi2Error;
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { UNSUPPORTED }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { UNSUPPORTED }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { UNSUPPORTED }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { UNSUPPORTED }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { UNSUPPORTED }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { UNSUPPORTED }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { UNSUPPORTED }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { UNSUPPORTED }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { UNSUPPORTED }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { UNSUPPORTED }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { UNSUPPORTED }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { UNSUPPORTED }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) { UNSUPPORTED }
