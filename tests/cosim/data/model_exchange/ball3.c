/* The bouncing ball of ball.c as an FMI 3.0 Model Exchange FMU, for the fmu_model_exchange
 * tests of the FMI 3 calls (tests/cosim/test_model_exchange_fmi3.py).
 *
 *   der(h) = v,  der(v) = f - g      (f: an input force per unit mass, m/s2)
 *
 * State event: the event indicator z = h - floor crosses 0 downwards; the event sets
 * v := -e v and h just above the floor. Time event: at t_switch the gravity g changes from
 * g1 to g2 (nextEventTime = t_switch until then, from fmi3UpdateDiscreteStates). Step
 * event: the first fmi3CompletedIntegratorStep at or after step_event_at (default -1: none)
 * asks for Event Mode, which counts step_events. Outputs: h, v (the states), g_now,
 * bounces, step_events.
 *
 * floor (m, default 0) is a structural parameter: fmi3SetFloat64 takes it in Configuration
 * Mode only (fmi3EnterConfigurationMode ... fmi3ExitConfigurationMode), and refuses it
 * elsewhere (fmi3Error, with a log message); in Configuration Mode it refuses every other
 * variable. The ordinary parameters can be set before fmi3ExitInitializationMode, f always.
 * With floor = 0 every value is computed as in ball.c, so both give the same numbers. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi3Functions.h"

enum { TIME, H, DER_H, V, DER_V, G1, G2, T_SWITCH, E, F, G_NOW, BOUNCES, STEP_AT, STEP_EVENTS,
       FLOOR, Z, NVARS };
enum { INSTANTIATED, CONFIGURATION, INITIALIZATION, EVENT, CONTINUOUS };

typedef struct {
    double r[NVARS];
    int switched;
    int step_due; /* a step event was asked for and not handled yet */
    int mode;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Inst;

static fmi3Status fail(Inst *m, const char *msg) {
    if (m->log) m->log(m->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}

static void compute(Inst *m) {
    m->r[DER_H] = m->r[V];
    m->r[DER_V] = m->r[F] - m->r[G_NOW];
    m->r[Z] = m->r[H] - m->r[FLOOR];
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
    m->r[H] = 1.0; m->r[V] = 0.0; m->r[G1] = 9.81; m->r[G2] = 6.0; m->r[T_SWITCH] = 0.55;
    m->r[E] = 0.8; m->r[F] = 0.0; m->r[STEP_AT] = -1.0; m->r[FLOOR] = 0.0;
    m->env = env;
    m->log = log;
    m->mode = INSTANTIATED;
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
    Inst *m = (Inst *)c;
    if (m->mode != INSTANTIATED) return fail(m, "fmi3EnterConfigurationMode: not instantiated");
    m->mode = CONFIGURATION;
    return fmi3OK;
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    Inst *m = (Inst *)c;
    if (m->mode != CONFIGURATION) return fail(m, "fmi3ExitConfigurationMode: not configuring");
    m->mode = INSTANTIATED;
    return fmi3OK;
}
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 t1) {
    Inst *m = (Inst *)c;
    if (m->mode != INSTANTIATED) return fail(m, "fmi3EnterInitializationMode: wrong mode");
    m->r[TIME] = t0;
    m->mode = INITIALIZATION;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Inst *m = (Inst *)c;
    if (m->r[E] < 0.0 || m->r[E] > 1.0) return fail(m, "e must be in [0, 1]");
    m->switched = m->r[TIME] >= m->r[T_SWITCH];
    m->r[G_NOW] = m->switched ? m->r[G2] : m->r[G1];
    m->r[BOUNCES] = 0.0;
    m->r[STEP_EVENTS] = 0.0;
    compute(m);
    m->mode = EVENT; /* FMI 3: Model Exchange leaves Initialization Mode into Event Mode */
    return fmi3OK;
}
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (n != nv) return fail(m, "fmi3GetFloat64: nValues != nValueReferences");
    compute(m);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= NVARS) return fail(m, "fmi3GetFloat64: unknown value reference");
        v[i] = m->r[vr[i]];
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    char msg[120];
    if (n != nv) return fail(m, "fmi3SetFloat64: nValues != nValueReferences");
    for (size_t i = 0; i < n; i++) {
        fmi3ValueReference r = vr[i];
        if (r == TIME || r == DER_H || r == DER_V || r == G_NOW || r == BOUNCES ||
            r == STEP_EVENTS || r == Z || r >= NVARS)
            return fail(m, "fmi3SetFloat64: variable cannot be set");
        if ((r == FLOOR) != (m->mode == CONFIGURATION)) {
            snprintf(msg, sizeof msg, "fmi3SetFloat64: value reference %u: %s", (unsigned)r,
                     r == FLOOR ? "floor is a structural parameter: Configuration Mode only"
                                : "only structural parameters in Configuration Mode");
            return fail(m, msg);
        }
        if (r != F && r != FLOOR && m->mode > INITIALIZATION)
            return fail(m, "fmi3SetFloat64: only f can be set after initialization");
        m->r[r] = v[i];
    }
    return fmi3OK;
}

/* Model Exchange */
fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    Inst *m = (Inst *)c;
    if (m->mode != CONTINUOUS) return fail(m, "fmi3EnterEventMode outside Continuous-Time Mode");
    m->mode = EVENT;
    return fmi3OK;
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate,
                                    fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *timeDefined,
                                    fmi3Float64 *nextTime) {
    Inst *m = (Inst *)c;
    if (m->mode != EVENT) return fail(m, "fmi3UpdateDiscreteStates outside Event Mode");
    *needUpdate = fmi3False;
    *terminate = fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = fmi3False;
    if (!m->switched && m->r[TIME] >= m->r[T_SWITCH]) {
        m->switched = 1;
        m->r[G_NOW] = m->r[G2];
    }
    if (m->step_due) {
        m->step_due = 0;
        m->r[STEP_EVENTS] += 1.0;
    }
    if (m->r[H] <= m->r[FLOOR] && m->r[V] < 0.0) {
        m->r[H] = fmax(nextafter(m->r[FLOOR], INFINITY), m->r[FLOOR] + DBL_MIN);
        m->r[V] = -m->r[E] * m->r[V];
        m->r[BOUNCES] += 1.0;
        *valuesChanged = fmi3True;
    }
    *timeDefined = m->switched ? fmi3False : fmi3True;
    *nextTime = m->switched ? 0.0 : m->r[T_SWITCH];
    compute(m);
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    Inst *m = (Inst *)c;
    if (m->mode != EVENT) return fail(m, "fmi3EnterContinuousTimeMode outside Event Mode");
    m->mode = CONTINUOUS;
    return fmi3OK;
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet, fmi3Boolean *enter,
                                       fmi3Boolean *term) {
    Inst *m = (Inst *)c;
    if (m->mode != CONTINUOUS) return fail(m, "fmi3CompletedIntegratorStep: wrong mode");
    if (m->r[STEP_AT] >= 0.0 && m->r[TIME] >= m->r[STEP_AT] && m->r[STEP_EVENTS] == 0.0)
        m->step_due = 1;
    *enter = m->step_due ? fmi3True : fmi3False;
    *term = fmi3False;
    return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Inst *)c)->r[TIME] = t; return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    Inst *m = (Inst *)c;
    if (nx != 2) return fail(m, "fmi3SetContinuousStates: nx != 2");
    m->r[H] = x[0];
    m->r[V] = x[1];
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    Inst *m = (Inst *)c;
    if (nx != 2) return fail(m, "fmi3GetContinuousStateDerivatives: nx != 2");
    compute(m);
    dx[0] = m->r[DER_H];
    dx[1] = m->r[DER_V];
    return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    Inst *m = (Inst *)c;
    if (nz != 1) return fail(m, "fmi3GetEventIndicators: nz != 1");
    compute(m);
    z[0] = m->r[Z];
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    Inst *m = (Inst *)c;
    if (nx != 2) return fail(m, "fmi3GetContinuousStates: nx != 2");
    x[0] = m->r[H];
    x[1] = m->r[V];
    return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = 1.0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { *n = 1; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { *n = 2; return fmi3OK; }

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
