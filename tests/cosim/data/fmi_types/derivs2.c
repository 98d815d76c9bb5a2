/* A small FMI 2.0 co-simulation FMU that offers output derivatives (maxOutputDerivativeOrder
 * 2), to test the fmu block's output_derivatives option (tests/cosim/test_fmi_derivatives.py):
 * a damped mass  x' = v,  v' = tau - b v  (input tau, parameter b > 0), stepped exactly for
 * the input held over the step. fmi2GetRealOutputDerivatives at a communication point, from
 * the state and the input set there:
 *   dx/dt = v,  d2x/dt2 = dv/dt = tau - b v,  d2v/dt2 = -b (tau - b v)
 * steps (Integer output) counts the fmi2DoStep calls. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"

enum { TAU, X, V, B, STEPS };

typedef struct {
    double tau, x, v, b;
    int steps;
    fmi2CallbackFunctions cb;
} Inst;

static fmi2Status fail(Inst *m, const char *msg) {
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, "derivs2", fmi2Error,
                                   "logStatusError", msg);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    return fmi2OK;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    m->b = 2.0;
    m->cb = *cb;
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1) { return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Inst *m = (Inst *)c;
    return m->b > 0 ? fmi2OK : fail(m, "b must be > 0");
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

static double *real(Inst *m, fmi2ValueReference vr) {
    switch (vr) {
    case TAU: return &m->tau;
    case X: return &m->x;
    case V: return &m->v;
    case B: return &m->b;
    default: return NULL;
    }
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *m = (Inst *)c;
    for (size_t k = 0; k < n; k++) {
        double *p = real(m, vr[k]);
        if (!p) return fail(m, "fmi2GetReal: not a Real");
        v[k] = *p;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Inst *m = (Inst *)c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != TAU && vr[k] != B) return fail(m, "fmi2SetReal: not settable");
        *real(m, vr[k]) = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Inst *m = (Inst *)c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != STEPS) return fail(m, "fmi2GetInteger: not an Integer");
        v[k] = m->steps;
    }
    return fmi2OK;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    Inst *m = (Inst *)c;
    double a = m->tau - m->b * m->v; /* dv/dt */
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == X && order[k] == 1) value[k] = m->v;
        else if (vr[k] == X && order[k] == 2) value[k] = a;
        else if (vr[k] == V && order[k] == 1) value[k] = a;
        else if (vr[k] == V && order[k] == 2) value[k] = -m->b * a;
        else {
            char msg[120];
            snprintf(msg, sizeof msg, "fmi2GetRealOutputDerivatives: vr %u order %d not offered",
                     (unsigned)vr[k], (int)order[k]);
            return fail(m, msg);
        }
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    Inst *m = (Inst *)c;
    double e = exp(-m->b * h), vinf = m->tau / m->b;
    m->x += vinf * h + (m->v - vinf) * (1 - e) / m->b;
    m->v = vinf + (m->v - vinf) * e;
    m->steps++;
    return fmi2OK;
}

#define UNSUPPORTED return fmi2Error;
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
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { UNSUPPORTED }
fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { UNSUPPORTED }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) { UNSUPPORTED }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { UNSUPPORTED }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { UNSUPPORTED }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { UNSUPPORTED }
