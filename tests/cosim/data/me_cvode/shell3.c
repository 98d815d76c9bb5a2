/* The FMI 3.0 Model Exchange functions around one model header (-DMODEL=\"robertson.h\"),
 * as shell2.c; the Boolean structural parameter `dae` at value reference NVARS (settable in
 * Configuration Mode only; fmi3ExitInitializationMode fails where it is true: this model
 * has no DAE form). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

typedef struct Model Model;
#define LOG(m, msg) (m)->log((m)->env, fmi3OK, "logEvents", msg)
struct Model {
    double r[64];
    double z[8];
    int marked, mode, dae;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
};
#include MODEL
enum { INSTANTIATED, CONFIGURATION, INITIALIZATION, EVENT, CONTINUOUS };

static fmi3Status fail(Model *m, const char *msg) {
    if (m->log) m->log(m->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}
const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    return fmi3OK;
}
fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
                                          fmi3Boolean vis, fmi3Boolean logOn,
                                          fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback log) {
    Model *m = (Model *)calloc(1, sizeof(Model));
    if (!m) return NULL;
    m->env = env;
    m->log = log;
    m->mode = INSTANTIATED;
    model_init(m);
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
    Model *m = (Model *)c;
    if (m->mode != INSTANTIATED) return fail(m, "fmi3EnterConfigurationMode: not instantiated");
    m->mode = CONFIGURATION;
    return fmi3OK;
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    Model *m = (Model *)c;
    if (m->mode != CONFIGURATION) return fail(m, "fmi3ExitConfigurationMode: not configuring");
    m->mode = INSTANTIATED;
    return fmi3OK;
}
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 t1) {
    Model *m = (Model *)c;
    if (m->mode != INSTANTIATED) return fail(m, "fmi3EnterInitializationMode: wrong mode");
    m->r[TIME] = t0;
    m->mode = INITIALIZATION;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Model *m = (Model *)c;
    if (m->dae) return fail(m, "DAE mode is not implemented by this test model");
    model_compute(m);
    m->mode = EVENT;
    return fmi3OK;
}
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 v[], size_t nv) {
    Model *m = (Model *)c;
    model_compute(m);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= NVARS) return fail(m, "fmi3GetFloat64: unknown value reference");
        v[i] = m->r[vr[i]];
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 v[], size_t nv) {
    Model *m = (Model *)c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= NVARS || !settable((int)vr[i])) return fail(m, "fmi3SetFloat64: not settable");
        m->r[vr[i]] = v[i];
    }
    return fmi3OK;
}
fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          fmi3Boolean v[], size_t nv) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != NVARS) return fmi3Error;
        v[i] = ((Model *)c)->dae ? fmi3True : fmi3False;
    }
    return fmi3OK;
}
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          const fmi3Boolean v[], size_t nv) {
    Model *m = (Model *)c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != NVARS) return fail(m, "fmi3SetBoolean: unknown value reference");
        if (m->mode != CONFIGURATION) return fail(m, "dae: Configuration Mode only");
        m->dae = v[i] ? 1 : 0;
    }
    return fmi3OK;
}
fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    Model *m = (Model *)c;
    if (m->mode != CONTINUOUS) return fail(m, "fmi3EnterEventMode outside Continuous-Time Mode");
    m->mode = EVENT;
    return fmi3OK;
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate,
                                    fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *timeDefined,
                                    fmi3Float64 *nextTime) {
    Model *m = (Model *)c;
    int changed = 0, term = 0;
    double next = 0.0;
    if (m->mode != EVENT) return fail(m, "fmi3UpdateDiscreteStates outside Event Mode");
    model_compute(m);
    int timed = model_event(m, &changed, &term, &next);
    *needUpdate = fmi3False;
    *terminate = term ? fmi3True : fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = changed ? fmi3True : fmi3False;
    *timeDefined = timed ? fmi3True : fmi3False;
    *nextTime = next;
    model_compute(m);
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    Model *m = (Model *)c;
    if (m->mode != EVENT) return fail(m, "fmi3EnterContinuousTimeMode outside Event Mode");
    m->mode = CONTINUOUS;
    return fmi3OK;
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet, fmi3Boolean *enter,
                                       fmi3Boolean *term) {
    Model *m = (Model *)c;
    int t = 0;
    if (m->mode != CONTINUOUS) return fail(m, "fmi3CompletedIntegratorStep: wrong mode");
    *enter = model_step(m, &t) ? fmi3True : fmi3False;
    *term = t ? fmi3True : fmi3False;
    return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Model *)c)->r[TIME] = t; return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    if (nx != NX) return fail((Model *)c, "fmi3SetContinuousStates: wrong nx");
    for (size_t i = 0; i < nx; i++) ((Model *)c)->r[STATE_VR[i]] = x[i];
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    Model *m = (Model *)c;
    if (nx != NX) return fail(m, "fmi3GetContinuousStateDerivatives: wrong nx");
    model_compute(m);
    for (size_t i = 0; i < nx; i++) dx[i] = m->r[DER_VR[i]];
    return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    Model *m = (Model *)c;
    if (nz != NZ) return fail(m, "fmi3GetEventIndicators: wrong nz");
    model_compute(m);
    for (size_t i = 0; i < nz; i++) z[i] = m->z[i];
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    if (nx != NX) return fail((Model *)c, "fmi3GetContinuousStates: wrong nx");
    for (size_t i = 0; i < nx; i++) x[i] = ((Model *)c)->r[STATE_VR[i]];
    return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { *n = NZ; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { *n = NX; return fmi3OK; }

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
NOTYPE(UInt64, fmi3UInt64)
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
