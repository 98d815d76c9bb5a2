/* A small FMI 3.0 co-simulation FMU with array variables, to test the fmu block's array
 * ports, array start values and Configuration Mode (tests/cosim/test_fmi_arrays.py):
 *   B[2,3]  = A[2,3] .* scale[2,3]      (Float64; scale a parameter array, row-major)
 *   K2[3]   = 2 K[3]                    (Int32)
 *   G[2]    = F[2] + 0.5                (Float32)
 *   nfl[2]  = !fl[2]                    (Boolean)
 *   cx[n]   = cumulative sum of w[j] x[j], j <= i   (Float64; w a parameter array)
 *   S[n]    : S += h x at each doStep (the integral of the held input x)
 * n (UInt64, 1..8) is a structural parameter: the size of x, w, cx and S. It can be set in
 * Configuration Mode only (fmi3EnterConfigurationMode ... fmi3ExitConfigurationMode);
 * elsewhere fmi3SetUInt64 refuses it (fmi3Error). label is a String output.
 * Every getter and setter checks the types of the value references and nValues. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

#define NMAX 8
enum { T_NONE, T_F64, T_F32, T_I32, T_U64, T_BOOL, T_STR };
enum { OUT, SET, CONFIG };  /* who may set a variable: nobody, anyone, Configuration Mode */

typedef struct {
    int config;
    uint64_t n;
    double A[6], scale[6], B[6];
    int32_t K[3], K2[3];
    float F[2], G[2];
    bool fl[2], nfl[2];
    double x[NMAX], w[NMAX], cx[NMAX], S[NMAX];
    double time;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Inst;

typedef struct { int tag; void *p; size_t n; int who; } Var;

static Var var(Inst *m, fmi3ValueReference vr) {
    Var none = {T_NONE, NULL, 0, OUT};
    switch (vr) {
    case 0: return (Var){T_F64, &m->time, 1, OUT};
    case 1: return (Var){T_U64, &m->n, 1, CONFIG};
    case 2: return (Var){T_F64, m->A, 6, SET};
    case 3: return (Var){T_F64, m->scale, 6, SET};
    case 4: return (Var){T_F64, m->B, 6, OUT};
    case 5: return (Var){T_I32, m->K, 3, SET};
    case 6: return (Var){T_I32, m->K2, 3, OUT};
    case 7: return (Var){T_F32, m->F, 2, SET};
    case 8: return (Var){T_F32, m->G, 2, OUT};
    case 9: return (Var){T_BOOL, m->fl, 2, SET};
    case 10: return (Var){T_BOOL, m->nfl, 2, OUT};
    case 11: return (Var){T_F64, m->x, m->n, SET};
    case 12: return (Var){T_F64, m->w, m->n, SET};
    case 13: return (Var){T_F64, m->cx, m->n, OUT};
    case 14: return (Var){T_F64, m->S, m->n, OUT};
    case 15: return (Var){T_STR, NULL, 1, OUT};
    default: return none;
    }
}

static fmi3Status fail(Inst *m, const char *fn, fmi3ValueReference vr, const char *why) {
    char msg[160];
    snprintf(msg, sizeof msg, "%s: value reference %u: %s", fn, (unsigned)vr, why);
    if (m->log) m->log(m->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}

static void compute(Inst *m) {
    double acc = 0;
    for (int i = 0; i < 6; i++) m->B[i] = m->A[i] * m->scale[i];
    for (int i = 0; i < 3; i++) m->K2[i] = 2 * m->K[i];
    for (int i = 0; i < 2; i++) { m->G[i] = m->F[i] + 0.5f; m->nfl[i] = !m->fl[i]; }
    for (uint64_t i = 0; i < m->n; i++) { acc += m->w[i] * m->x[i]; m->cx[i] = acc; }
}

static void resize(Inst *m) {
    for (int i = 0; i < NMAX; i++) { m->x[i] = 0; m->S[i] = 0; m->w[i] = i + 1; }
}

#define GETSET(NAME, CT, TAG)                                                                \
    fmi3Status fmi3Get##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,       \
                             CT v[], size_t nv) {                                            \
        Inst *m = (Inst *)c;                                                                 \
        size_t j = 0;                                                                        \
        compute(m);                                                                          \
        for (size_t k = 0; k < nvr; k++) {                                                   \
            Var x = var(m, vr[k]);                                                           \
            if (x.tag != TAG) return fail(m, "fmi3Get" #NAME, vr[k], "not of this type");    \
            if (j + x.n > nv) return fail(m, "fmi3Get" #NAME, vr[k], "nValues too small");   \
            memcpy(v + j, x.p, x.n * sizeof(CT));                                            \
            j += x.n;                                                                        \
        }                                                                                    \
        return j == nv ? fmi3OK : fail(m, "fmi3Get" #NAME, 0, "nValues too large");          \
    }                                                                                        \
    fmi3Status fmi3Set##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,      \
                             const CT v[], size_t nv) {                                      \
        Inst *m = (Inst *)c;                                                                 \
        size_t j = 0;                                                                        \
        for (size_t k = 0; k < nvr; k++) {                                                   \
            Var x = var(m, vr[k]);                                                           \
            if (x.tag != TAG) return fail(m, "fmi3Set" #NAME, vr[k], "not of this type");    \
            if (x.who == OUT) return fail(m, "fmi3Set" #NAME, vr[k], "not settable");        \
            if (x.who == CONFIG && !m->config)                                               \
                return fail(m, "fmi3Set" #NAME, vr[k],                                       \
                            "a structural parameter: set it in Configuration Mode");         \
            if (j + x.n > nv) return fail(m, "fmi3Set" #NAME, vr[k], "nValues too small");   \
            memcpy(x.p, v + j, x.n * sizeof(CT));                                            \
            j += x.n;                                                                        \
        }                                                                                    \
        return j == nv ? fmi3OK : fail(m, "fmi3Set" #NAME, 0, "nValues too large");          \
    }
GETSET(Float64, fmi3Float64, T_F64)
GETSET(Float32, fmi3Float32, T_F32)
GETSET(Int32, fmi3Int32, T_I32)
GETSET(Boolean, fmi3Boolean, T_BOOL)

fmi3Status fmi3GetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nvr != nv) return fail(m, "fmi3GetUInt64", 0, "nValues != nvr");
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != 1) return fail(m, "fmi3GetUInt64", vr[k], "not of this type");
        v[k] = m->n;
    }
    return fmi3OK;
}
fmi3Status fmi3SetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nvr != nv) return fail(m, "fmi3SetUInt64", 0, "nValues != nvr");
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] != 1) return fail(m, "fmi3SetUInt64", vr[k], "not of this type");
        if (!m->config)
            return fail(m, "fmi3SetUInt64", vr[k],
                        "n is a structural parameter: set it in Configuration Mode");
        if (v[k] < 1 || v[k] > NMAX) return fail(m, "fmi3SetUInt64", vr[k], "n not in 1..8");
        m->n = v[k];
        resize(m);
    }
    return fmi3OK;
}

#define NOTYPE(NAME, CT)                                                                     \
    fmi3Status fmi3Get##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n, CT v[], \
                             size_t nv) { return fmi3Error; }                                \
    fmi3Status fmi3Set##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n,        \
                             const CT v[], size_t nv) { return fmi3Error; }
NOTYPE(Int8, fmi3Int8)
NOTYPE(UInt8, fmi3UInt8)
NOTYPE(Int16, fmi3Int16)
NOTYPE(UInt16, fmi3UInt16)
NOTYPE(UInt32, fmi3UInt32)
NOTYPE(Int64, fmi3Int64)

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3String v[],
                         size_t nv) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != 15 || n != nv) return fmi3Error;
        v[k] = "arrays";
    }
    return fmi3OK;
}
fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         const fmi3String v[], size_t nv) { return fmi3Error; }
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
    m->n = 3;
    for (int i = 0; i < 6; i++) m->scale[i] = i + 1;
    resize(m);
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
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { ((Inst *)c)->config = 1; return fmi3OK; }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { ((Inst *)c)->config = 0; return fmi3OK; }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 t1) {
    ((Inst *)c)->time = t0;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { compute((Inst *)c); return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet,
                      fmi3Boolean *event, fmi3Boolean *term, fmi3Boolean *early,
                      fmi3Float64 *last) {
    Inst *m = (Inst *)c;
    for (uint64_t i = 0; i < m->n; i++) m->S[i] += h * m->x[i];
    m->time = t + h;
    if (event) *event = fmi3False;
    if (term) *term = fmi3False;
    if (early) *early = fmi3False;
    if (last) *last = t + h;
    return fmi3OK;
}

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
fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 o[], fmi3Float64 v[], size_t nv) { NO }
fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference r, fmi3Float64 t) { NO }
