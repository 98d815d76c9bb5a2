/* An FMI 2.0 co-simulation test FMU for tests/cosim/test_fmu_terminate.py and
 * test_fmu_nan_blame.py: an integrator with a feedthrough gain,
 *   x' = u   (output x, stepped exactly for u held over the step; no feedthrough)
 *   y  = g u (output y, feedthrough from u)
 * whose fmi2DoStep asks the importer to stop (fmi2Discard, fmi2Terminated true, a log
 * message) once the step would pass the parameter t_stop: after taking the step
 * (fmi2LastSuccessfulTime = t + h), or without it where refuse is not 0 (= t). Its output x
 * is NaN from the parameter t_nan on. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

enum { U, X, Y, G, T_STOP, REFUSE, T_NAN };

typedef struct {
    double u, x, y, g, t_stop, refuse, t_nan, t, last;
    int terminated;
    fmi2CallbackFunctions cb;
    fmi2String name;
} Inst;

static double *var(Inst *m, fmi2ValueReference vr) {
    switch (vr) {
    case U: return &m->u;
    case X: return &m->x;
    case Y: return &m->y;
    case G: return &m->g;
    case T_STOP: return &m->t_stop;
    case REFUSE: return &m->refuse;
    case T_NAN: return &m->t_nan;
    default: return NULL;
    }
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *m = (Inst *)c;
    m->y = m->g * m->u;
    for (size_t k = 0; k < n; k++) {
        double *p = var(m, vr[k]);
        if (!p) return fmi2Error;
        v[k] = (vr[k] == X && m->t >= m->t_nan - 1e-9) ? NAN : *p;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    Inst *m = (Inst *)c;
    if (m->terminated) return fmi2Error; /* only getters after a request to stop */
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == X || vr[k] == Y || !var(m, vr[k])) return fmi2Error;
        *var(m, vr[k]) = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    Inst *m = (Inst *)c;
    if (m->terminated) return fmi2Error;
    if (t + h > m->t_stop + 1e-9) {
        if (m->refuse == 0.0) {
            m->x += m->u * h;
            m->t = t + h;
        }
        m->last = m->t;
        m->terminated = 1;
        if (m->cb.logger)
            m->cb.logger(m->cb.componentEnvironment, m->name, fmi2OK, "logEvents",
                         "stop2: t_stop reached, terminating");
        return fmi2Discard;
    }
    m->x += m->u * h;
    m->t = t + h;
    m->last = m->t;
    return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return fmi2Discard;
    *v = ((Inst *)c)->terminated ? fmi2True : fmi2False;
    return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Inst *)c)->last;
    return fmi2OK;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String k[]) {
    return fmi2OK;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    m->cb = *cb;
    m->name = name;
    m->g = 1.0;
    m->t_stop = 0.3;
    m->t_nan = 1e300;
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1) {
    ((Inst *)c)->t = t0;
    ((Inst *)c)->last = t0;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

/* the rest of the FMI 2 API, which this FMU does not offer */
#define NO { return fmi2Error; }
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) NO
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) NO
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) NO
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) NO
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) NO
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                   fmi2FMUstate *s) NO
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[]) NO
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer o[], const fmi2Real v[]) NO
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer o[], fmi2Real v[]) NO
fmi2Status fmi2CancelStep(fmi2Component c) NO
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) NO
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) NO
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) NO
