/* A scalar FMI 3.0 co-simulation FMU for tests/cosim/test_fmu_rules.py: an integrator
 *   x' = g u   (input u, output x; y = u is a feedthrough output)
 * that counts its fmi3SetFloat64 calls (output nset: does an importer set an input again?),
 * has a local g with initial="approx", which FMI lets an importer set in the Instantiated
 * state only (the FMU refuses it in Initialization Mode, with a log message), and, compiled
 * with -DONCE_PER_PROCESS (once3.xml: canBeInstantiatedOnlyOncePerProcess), keeps x in a
 * global variable, so two instances loaded from one library share it; with
 * -DMISSING_SYMBOL it lacks fmi3GetOutputDerivatives, so that loading it fails. */
#include <stdlib.h>
#include "fmi3Functions.h"

#ifdef ONCE_PER_PROCESS
static double g_x; /* one state per loaded library */
#define X_OF(m) (g_x)
#else
#define X_OF(m) ((m)->x)
#endif

enum { TIME, U, X, T_STOP, WARN, NSET, Y, G };

typedef struct {
    double u, x, t_stop, warn, nset, y, g; int mode;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Inst;

static double *var(Inst *m, fmi3ValueReference vr) {
    switch (vr) {
    case U: return &m->u;
    case X: return &X_OF(m);
    case T_STOP: return &m->t_stop;
    case WARN: return &m->warn;
    case NSET: return &m->nset;
    case Y: return &m->y;
    case G: return &m->g;
    default: return NULL;
    }
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nv != n) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == Y) m->y = m->u;
        double *p = var(m, vr[k]);
        if (!p) return fmi3Error;
        v[k] = *p;
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (nv != n) return fmi3Error;
    if (n) m->nset += 1;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == X || vr[k] == NSET || vr[k] == Y || !var(m, vr[k])) return fmi3Error;
        if (vr[k] == G && m->mode == 1) { /* initial="approx": settable in Instantiated only */
            if (m->log) m->log(m->env, fmi3Error, "logStatusError", "rules3: g (initial=approx) cannot be set in Initialization Mode");
            return fmi3Error;
        }
        *var(m, vr[k]) = v[k];
    }
    return fmi3OK;
}
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet,
                      fmi3Boolean *event, fmi3Boolean *term, fmi3Boolean *early,
                      fmi3Float64 *last) {
    Inst *m = (Inst *)c;
    *event = fmi3False;
    *early = fmi3False;
    *last = t + h;
    if (t + h > m->t_stop + 1e-9) {
        if (m->log) m->log(m->env, fmi3OK, "logEvents", "rules3: t_stop reached, terminating");
        *term = fmi3True;
        return fmi3OK;
    }
    *term = fmi3False;
    X_OF(m) += m->g * m->u * h;
    if (m->warn != 0.0) {
        if (m->log) m->log(m->env, fmi3Warning, "logStatusWarning", "rules3: a warning step");
        return fmi3Warning;
    }
    return fmi3OK;
}

#define NOTYPE(NAME, CT)                                                                     \
    fmi3Status fmi3Get##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n, CT v[], \
                             size_t nv) { return n ? fmi3Error : fmi3OK; }                   \
    fmi3Status fmi3Set##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n,        \
                             const CT v[], size_t nv) { return n ? fmi3Error : fmi3OK; }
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
fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n, size_t s[],
                         fmi3Binary v[], size_t nv) { return fmi3Error; }
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         const size_t s[], const fmi3Binary v[], size_t nv) { return fmi3Error; }

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String k[]) {
    return fmi3OK;
}
fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String res, fmi3Boolean vis, fmi3Boolean log,
    fmi3Boolean eventMode, fmi3Boolean early, const fmi3ValueReference req[], size_t nreq,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback logm, fmi3IntermediateUpdateCallback iu) {
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    m->env = env;
    m->log = logm;
    m->t_stop = 1e9;
    m->g = 1.0;
    return m;
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 t1) {
    ((Inst *)c)->mode = 1;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { ((Inst *)c)->mode = 2; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { return fmi3OK; }

/* the rest of the FMI 3 API, which this FMU does not offer */
#define NO { return fmi3Error; }
fmi3Instance fmi3InstantiateModelExchange(fmi3String n, fmi3String t, fmi3String r, fmi3Boolean v,
                                          fmi3Boolean l, fmi3InstanceEnvironment e,
                                          fmi3LogMessageCallback lm) { return NULL; }
fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String n, fmi3String t, fmi3String r, fmi3Boolean v, fmi3Boolean l,
    fmi3InstanceEnvironment e, fmi3LogMessageCallback lm, fmi3ClockUpdateCallback cu,
    fmi3LockPreemptionCallback lp, fmi3UnlockPreemptionCallback up) { return NULL; }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) NO
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) NO
fmi3Status fmi3EnterEventMode(fmi3Instance c) NO
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Clock v[]) NO
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                        const fmi3Clock v[]) NO
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr,
                                               size_t *n) NO
fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference d, size_t e[],
                                       fmi3ValueReference i[], size_t ei[],
                                       fmi3DependencyKind k[], size_t n) NO
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s) NO
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) NO
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s) NO
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t *n) NO
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t n) NO
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t n,
                                   fmi3FMUState *s) NO
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu,
                                        const fmi3ValueReference k[], size_t nk,
                                        const fmi3Float64 s[], size_t ns, fmi3Float64 r[],
                                        size_t nr) NO
fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu,
                                    const fmi3ValueReference k[], size_t nk,
                                    const fmi3Float64 s[], size_t ns, fmi3Float64 r[],
                                    size_t nr) NO
#ifndef MISSING_SYMBOL /* -DMISSING_SYMBOL: a library that fails to load as an FMU */
fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 o[], fmi3Float64 v[], size_t nv) NO
#endif
fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                  fmi3Float64 i[], fmi3IntervalQualifier q[]) NO
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                   fmi3UInt64 a[], fmi3UInt64 b[],
                                   fmi3IntervalQualifier q[]) NO
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                               fmi3Float64 s[]) NO
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                fmi3UInt64 a[], fmi3UInt64 b[]) NO
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                  const fmi3Float64 i[]) NO
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 a[], const fmi3UInt64 b[]) NO
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                               const fmi3Float64 s[]) NO
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 a[], const fmi3UInt64 b[]) NO
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) NO
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *a, fmi3Boolean *b,
                                    fmi3Boolean *d, fmi3Boolean *e, fmi3Boolean *f,
                                    fmi3Float64 *g) NO
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) NO
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean a, fmi3Boolean *b,
                                       fmi3Boolean *d) NO
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) NO
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) NO
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 d[], size_t n) NO
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 e[], size_t n) NO
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) NO
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) NO
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) NO
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) NO
fmi3Status fmi3EnterStepMode(fmi3Instance c) NO
fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference r, fmi3Float64 t) NO
