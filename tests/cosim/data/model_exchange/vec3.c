/* A scalar integrator with FMI 3 array ports sized by a structural parameter (FMI 3.0 Model
 * Exchange), written for fmu_model_exchange's Configuration Mode and array ports:
 *
 *   der(s) = k (u[1] + ... + u[n]),   y[i] = i s   (i = 1 ... n)
 *
 * Event indicators z[i] = s - (i + 0.25): at each crossing the event iteration updates the
 * output level, the number of i with s >= i + 0.25.
 *
 * n (UInt64, 1..4, default 2) sizes the input u[n], the output y[n] and the event indicators
 * z[n] (fmi3GetEventIndicators refuses nEventIndicators != n); fmi3SetUInt64 takes
 * it in Configuration Mode only (fmi3Error elsewhere), and the Float64 setters refuse every
 * variable there. nValues of every getter and setter is checked against n. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi3Functions.h"

#define NMAX 4
enum { TIME, N, U, Y, S, DER_S, K, Z, LEVEL };
enum { INSTANTIATED, CONFIGURATION, INITIALIZATION, EVENT, CONTINUOUS };

typedef struct {
    uint64_t n;
    double t, u[NMAX], y[NMAX], s, k, level;
    int mode;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Inst;

static fmi3Status fail(Inst *m, const char *fn, fmi3ValueReference vr, const char *why) {
    char msg[160];
    snprintf(msg, sizeof msg, "%s: value reference %u: %s", fn, (unsigned)vr, why);
    if (m->log) m->log(m->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}

static double der_s(Inst *m) {
    double acc = 0.0;
    for (uint64_t i = 0; i < m->n; i++) acc += m->u[i];
    return m->k * acc;
}

static void outputs(Inst *m) {
    for (uint64_t i = 0; i < m->n; i++) m->y[i] = (double)(i + 1) * m->s;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    size_t j = 0;
    outputs(m);
    for (size_t k = 0; k < nvr; k++) {
        size_t len = (vr[k] == U || vr[k] == Y) ? m->n : 1;
        if (j + len > nv) return fail(m, "fmi3GetFloat64", vr[k], "nValues too small");
        for (size_t i = 0; i < len; i++) {
            switch (vr[k]) {
            case TIME: v[j] = m->t; break;
            case U: v[j] = m->u[i]; break;
            case Y: v[j] = m->y[i]; break;
            case S: v[j] = m->s; break;
            case DER_S: v[j] = der_s(m); break;
            case K: v[j] = m->k; break;
            case LEVEL: v[j] = m->level; break;
            default: return fail(m, "fmi3GetFloat64", vr[k], "not a Float64");
            }
            j++;
        }
    }
    return j == nv ? fmi3OK : fail(m, "fmi3GetFloat64", 0, "nValues too large");
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    size_t j = 0;
    if (m->mode == CONFIGURATION)
        return fail(m, "fmi3SetFloat64", vr[0], "only n can be set in Configuration Mode");
    for (size_t k = 0; k < nvr; k++) {
        size_t len = vr[k] == U ? m->n : 1;
        if (j + len > nv) return fail(m, "fmi3SetFloat64", vr[k], "nValues too small");
        if (vr[k] == U) {
            for (size_t i = 0; i < len; i++) m->u[i] = v[j + i];
        } else if ((vr[k] == S || vr[k] == K) && m->mode <= INITIALIZATION) {
            *(vr[k] == S ? &m->s : &m->k) = v[j];
        } else {
            return fail(m, "fmi3SetFloat64", vr[k], "cannot be set now");
        }
        j += len;
    }
    return j == nv ? fmi3OK : fail(m, "fmi3SetFloat64", 0, "nValues too large");
}
fmi3Status fmi3GetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nvr != nv) return fail(m, "fmi3GetUInt64", 0, "nValues != nvr");
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != N) return fail(m, "fmi3GetUInt64", vr[k], "not a UInt64");
        v[k] = m->n;
    }
    return fmi3OK;
}
fmi3Status fmi3SetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nvr != nv) return fail(m, "fmi3SetUInt64", 0, "nValues != nvr");
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != N) return fail(m, "fmi3SetUInt64", vr[k], "not a UInt64");
        if (m->mode != CONFIGURATION)
            return fail(m, "fmi3SetUInt64", vr[k], "n is structural: Configuration Mode only");
        if (v[k] < 1 || v[k] > NMAX) return fail(m, "fmi3SetUInt64", vr[k], "n not in 1..4");
        m->n = v[k];
    }
    return fmi3OK;
}

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    return fmi3OK;
}
fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
                                          fmi3Boolean vis, fmi3Boolean logOn,
                                          fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback log) {
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    if (!m) return NULL;
    m->n = 2;
    m->k = 1.0;
    m->env = env;
    m->log = log;
    return m;
}
fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String res, fmi3Boolean vis, fmi3Boolean log,
    fmi3Boolean eventMode, fmi3Boolean early, const fmi3ValueReference req[], size_t nreq,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback logm, fmi3IntermediateUpdateCallback iu) {
    return NULL;
}
fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String n, fmi3String t, fmi3String r, fmi3Boolean v, fmi3Boolean l,
    fmi3InstanceEnvironment e, fmi3LogMessageCallback lm, fmi3ClockUpdateCallback cu,
    fmi3LockPreemptionCallback lp, fmi3UnlockPreemptionCallback up) { return NULL; }
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
    ((Inst *)c)->mode = CONFIGURATION;
    return fmi3OK;
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    ((Inst *)c)->mode = INSTANTIATED;
    return fmi3OK;
}
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 t1) {
    ((Inst *)c)->t = t0;
    ((Inst *)c)->mode = INITIALIZATION;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { ((Inst *)c)->mode = EVENT; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3EnterEventMode(fmi3Instance c) { ((Inst *)c)->mode = EVENT; return fmi3OK; }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *more, fmi3Boolean *term,
                                    fmi3Boolean *nominals, fmi3Boolean *values,
                                    fmi3Boolean *timed, fmi3Float64 *next) {
    Inst *m = (Inst *)c;
    *more = *term = *nominals = *values = *timed = fmi3False;
    *next = 0.0;
    m->level = 0.0;
    for (uint64_t i = 0; i < m->n; i++) m->level += m->s >= (double)(i + 1) + 0.25;
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    ((Inst *)c)->mode = CONTINUOUS;
    return fmi3OK;
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet, fmi3Boolean *enter,
                                       fmi3Boolean *term) {
    *enter = *term = fmi3False;
    return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Inst *)c)->t = t; return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    if (nx != 1) return fmi3Error;
    ((Inst *)c)->s = x[0];
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    if (nx != 1) return fmi3Error;
    dx[0] = der_s((Inst *)c);
    return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    Inst *m = (Inst *)c;
    if (nz != m->n) return fail(m, "fmi3GetEventIndicators", 0, "nEventIndicators != n");
    for (uint64_t i = 0; i < m->n; i++) z[i] = m->s - ((double)(i + 1) + 0.25);
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    if (nx != 1) return fmi3Error;
    x[0] = ((Inst *)c)->s;
    return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    *n = ((Inst *)c)->n;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { *n = 1; return fmi3OK; }

#define NO return fmi3Error;
#define NOTYPE(NAME, CT)                                                                      \
    fmi3Status fmi3Get##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n, CT v[], \
                             size_t nv) { NO }                                                \
    fmi3Status fmi3Set##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n,         \
                             const CT v[], size_t nv) { NO }
NOTYPE(Float32, fmi3Float32)
NOTYPE(Int8, fmi3Int8)
NOTYPE(UInt8, fmi3UInt8)
NOTYPE(Int16, fmi3Int16)
NOTYPE(UInt16, fmi3UInt16)
NOTYPE(Int32, fmi3Int32)
NOTYPE(UInt32, fmi3UInt32)
NOTYPE(Int64, fmi3Int64)
NOTYPE(Boolean, fmi3Boolean)
NOTYPE(String, fmi3String)
fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n, size_t sizes[],
                         fmi3Binary v[], size_t nv) { NO }
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         const size_t sizes[], const fmi3Binary v[], size_t nv) { NO }
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet,
                      fmi3Boolean *event, fmi3Boolean *term, fmi3Boolean *early,
                      fmi3Float64 *last) { NO }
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
fmi3Status fmi3EnterStepMode(fmi3Instance c) { NO }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 o[], fmi3Float64 v[], size_t nv) { NO }
fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference r, fmi3Float64 t) { NO }
