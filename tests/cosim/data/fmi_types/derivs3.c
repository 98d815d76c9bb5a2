/* A small FMI 3.0 co-simulation FMU with array ports that offers first output derivatives
 * (maxOutputDerivativeOrder 1), to test the fmu block's output_derivatives option with
 * fmi3GetOutputDerivatives (tests/cosim/test_fmi_derivatives.py): two damped masses
 *   x' = v,  v' = tau - b .* v   (input tau[2], outputs x[2], v[2], parameter b[2] > 0),
 * stepped exactly for the input held over the step. At a communication point, from the
 * state and the input set there:  dx/dt = v,  dv/dt = tau - b .* v. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

enum { TIME, TAU, X, V, B };

typedef struct {
    double tau[2], x[2], v[2], b[2];
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Inst;

static fmi3Status fail(Inst *m, const char *msg) {
    if (m->log) m->log(m->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}
static double *arr(Inst *m, fmi3ValueReference vr) {
    switch (vr) {
    case TAU: return m->tau;
    case X: return m->x;
    case V: return m->v;
    case B: return m->b;
    default: return NULL;
    }
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nv != 2 * n) return fail(m, "fmi3GetFloat64: nValues must be 2 per array");
    for (size_t k = 0; k < n; k++) {
        double *p = arr(m, vr[k]);
        if (!p) return fail(m, "fmi3GetFloat64: not a Float64 array");
        v[2 * k] = p[0];
        v[2 * k + 1] = p[1];
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nv != 2 * n) return fail(m, "fmi3SetFloat64: nValues must be 2 per array");
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != TAU && vr[k] != B) return fail(m, "fmi3SetFloat64: not settable");
        arr(m, vr[k])[0] = v[2 * k];
        arr(m, vr[k])[1] = v[2 * k + 1];
    }
    return fmi3OK;
}
fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 order[], fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nv != 2 * n) return fail(m, "fmi3GetOutputDerivatives: nValues must be 2 per array");
    for (size_t k = 0; k < n; k++) {
        if (order[k] != 1 || (vr[k] != X && vr[k] != V)) {
            char msg[120];
            snprintf(msg, sizeof msg, "fmi3GetOutputDerivatives: vr %u order %d not offered",
                     (unsigned)vr[k], (int)order[k]);
            return fail(m, msg);
        }
        for (int i = 0; i < 2; i++)
            v[2 * k + i] = vr[k] == X ? m->v[i] : m->tau[i] - m->b[i] * m->v[i];
    }
    return fmi3OK;
}
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet,
                      fmi3Boolean *event, fmi3Boolean *term, fmi3Boolean *early,
                      fmi3Float64 *last) {
    Inst *m = (Inst *)c;
    for (int i = 0; i < 2; i++) {
        double e = exp(-m->b[i] * h), vinf = m->tau[i] / m->b[i];
        m->x[i] += vinf * h + (m->v[i] - vinf) * (1 - e) / m->b[i];
        m->v[i] = vinf + (m->v[i] - vinf) * e;
    }
    if (event) *event = fmi3False;
    if (term) *term = fmi3False;
    if (early) *early = fmi3False;
    if (last) *last = t + h;
    return fmi3OK;
}

#define NOTYPE(NAME, CT)                                                                     \
    fmi3Status fmi3Get##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n, CT v[], \
                             size_t nv) { return fmi3Error; }                                \
    fmi3Status fmi3Set##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n,        \
                             const CT v[], size_t nv) { return fmi3Error; }
NOTYPE(Float32, fmi3Float32)
NOTYPE(Int8, fmi3Int8)
NOTYPE(UInt8, fmi3UInt8)
NOTYPE(Int16, fmi3Int16)
NOTYPE(UInt16, fmi3UInt16)
NOTYPE(Int32, fmi3Int32)
NOTYPE(UInt32, fmi3UInt32)
NOTYPE(Int64, fmi3Int64)
NOTYPE(UInt64, fmi3UInt64)
NOTYPE(Boolean, fmi3Boolean)
NOTYPE(String, fmi3String)
fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n, size_t sizes[],
                         fmi3Binary v[], size_t nv) { return fmi3Error; }
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         const size_t sizes[], const fmi3Binary v[], size_t nv) { return fmi3Error; }

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    return fmi3OK;
}
fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String res, fmi3Boolean vis, fmi3Boolean log,
    fmi3Boolean eventMode, fmi3Boolean early, const fmi3ValueReference req[], size_t nreq,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback logm, fmi3IntermediateUpdateCallback iu) {
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    m->env = env;
    m->log = logm;
    m->b[0] = 2.0;
    m->b[1] = 0.5;
    return m;
}
fmi3Instance fmi3InstantiateModelExchange(fmi3String n, fmi3String t, fmi3String r, fmi3Boolean v,
                                          fmi3Boolean l, fmi3InstanceEnvironment e,
                                          fmi3LogMessageCallback lm) { return NULL; }
fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String n, fmi3String t, fmi3String r, fmi3Boolean v, fmi3Boolean l,
    fmi3InstanceEnvironment e, fmi3LogMessageCallback lm, fmi3ClockUpdateCallback cu,
    fmi3LockPreemptionCallback lp, fmi3UnlockPreemptionCallback up) { return NULL; }
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { return fmi3Error; }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { return fmi3Error; }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 t1) {
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Inst *m = (Inst *)c;
    return m->b[0] > 0 && m->b[1] > 0 ? fmi3OK : fail(m, "b must be > 0");
}
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { return fmi3OK; }

#define NO return fmi3Error;
fmi3Status fmi3EnterEventMode(fmi3Instance c) { NO }
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Clock v[]) { NO }
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Clock v[]) { NO }
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n) { NO }
fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference d, size_t e[], fmi3ValueReference i[], size_t ei[], fmi3DependencyKind k[], size_t n) { NO }
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s) { NO }
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) { NO }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s) { NO }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t *n) { NO }
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t n) { NO }
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t n, fmi3FMUState *s) { NO }
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns, fmi3Float64 r[], size_t nr) { NO }
fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns, fmi3Float64 r[], size_t nr) { NO }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 i[], fmi3IntervalQualifier q[]) { NO }
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3UInt64 a[], fmi3UInt64 b[], fmi3IntervalQualifier q[]) { NO }
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[]) { NO }
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3UInt64 a[], fmi3UInt64 b[]) { NO }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 i[]) { NO }
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 a[], const fmi3UInt64 b[]) { NO }
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 s[]) { NO }
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 a[], const fmi3UInt64 b[]) { NO }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) { NO }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *a, fmi3Boolean *b, fmi3Boolean *d, fmi3Boolean *e, fmi3Boolean *f, fmi3Float64 *g) { NO }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { NO }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean a, fmi3Boolean *b, fmi3Boolean *d) { NO }
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { NO }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) { NO }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 d[], size_t n) { NO }
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 e[], size_t n) { NO }
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) { NO }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) { NO }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { NO }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { NO }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { NO }
fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference r, fmi3Float64 t) { NO }
