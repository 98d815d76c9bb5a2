/* A small FMI 3.0 co-simulation FMU with one input u_T, one output y_T and one parameter p_T
 * of every numeric FMI 3 type T, to test the fmu block's typed ports and start values
 * (tests/cosim/test_fmi_types.py):
 *   y_T = u_T + p_T, or u_T - p_T when the String parameter mode is "sub" (C arithmetic of
 *         the type; y_Int32 adds the length of the Binary parameter blob)
 *   y_Boolean = u_Boolean != p_Boolean
 *   y_Enumeration = (u + p - 1) % 3 + 1   (Enumeration Mode {a=1, b=2, c=3})
 * plus a String output label (= mode) and two arrays (output arr[2], parameter arr_p[2]).
 * Every getter and setter refuses (fmi3Error) a value reference of another type. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

enum { F64, F32, I8, U8, I16, U16, I32, U32, I64, U64, BOOL, ENUM, STR, BIN, ARR, NONE };
#define NV 70
#define U(t) (1 + (t))
#define Y(t) (21 + (t))
#define P(t) (41 + (t))
enum { MODE = 60, BLOB = 61, LABEL = 62, ARR_Y = 63, ARR_P = 64 };

typedef union {
    double f64; float f32; int8_t i8; uint8_t u8; int16_t i16; uint16_t u16;
    int32_t i32; uint32_t u32; int64_t i64; uint64_t u64; bool b;
} Val;

typedef struct {
    Val v[NV];
    int tag[NV];
    double arr[2], arr_p[2];
    char mode[64];
    unsigned char blob[64];
    size_t nblob;
} Inst;

static void compute(Inst *m) {
    int sub = strcmp(m->mode, "sub") == 0;
#define ARITH(T, F) m->v[Y(T)].F = sub ? m->v[U(T)].F - m->v[P(T)].F : m->v[U(T)].F + m->v[P(T)].F
    ARITH(F64, f64); ARITH(F32, f32); ARITH(I8, i8); ARITH(U8, u8); ARITH(I16, i16);
    ARITH(U16, u16); ARITH(I32, i32); ARITH(U32, u32); ARITH(I64, i64); ARITH(U64, u64);
    m->v[Y(I32)].i32 += (int32_t)m->nblob;
    m->v[Y(BOOL)].b = m->v[U(BOOL)].b != m->v[P(BOOL)].b;
    m->v[Y(ENUM)].i64 = (m->v[U(ENUM)].i64 + m->v[P(ENUM)].i64 - 1) % 3 + 1;
    m->arr[0] = m->arr_p[0]; m->arr[1] = m->arr_p[1];
}

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    return fmi3OK;
}
fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String res, fmi3Boolean vis, fmi3Boolean log,
    fmi3Boolean eventMode, fmi3Boolean early, const fmi3ValueReference req[], size_t nreq,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback logm, fmi3IntermediateUpdateCallback iu) {
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    for (int k = 0; k < NV; k++) m->tag[k] = NONE;
    for (int t = F64; t <= ENUM; t++) m->tag[U(t)] = m->tag[Y(t)] = m->tag[P(t)] = t;
    m->tag[MODE] = m->tag[LABEL] = STR; m->tag[BLOB] = BIN; m->tag[ARR_Y] = m->tag[ARR_P] = ARR;
    m->v[U(ENUM)].i64 = 1; m->v[P(ENUM)].i64 = 1;
    m->v[P(I8)].i8 = 1; m->v[P(U8)].u8 = 1; m->v[P(I16)].i16 = 1; m->v[P(U16)].u16 = 1;
    m->v[P(I32)].i32 = 1; m->v[P(U32)].u32 = 1; m->v[P(I64)].i64 = 1; m->v[P(U64)].u64 = 1;
    m->v[P(F64)].f64 = 0.5; m->v[P(F32)].f32 = 0.5f;
    m->arr_p[0] = 1; m->arr_p[1] = 2;
    strcpy(m->mode, "add");
    compute(m);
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
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 t1) {
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { compute((Inst *)c); return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { return fmi3OK; }

static int bad(Inst *m, const fmi3ValueReference vr[], size_t n, int t1, int t2) {
    for (size_t k = 0; k < n; k++)
        if (vr[k] >= NV || (m->tag[vr[k]] != t1 && m->tag[vr[k]] != t2)) return 1;
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    size_t j = 0;
    if (bad(m, vr, n, F64, ARR)) return fmi3Error;
    compute(m);
    for (size_t k = 0; k < n; k++) {
        if (m->tag[vr[k]] == ARR) {
            double *a = vr[k] == ARR_Y ? m->arr : m->arr_p;
            if (j + 2 > nv) return fmi3Error;
            v[j++] = a[0]; v[j++] = a[1];
        } else {
            if (j + 1 > nv) return fmi3Error;
            v[j++] = m->v[vr[k]].f64;
        }
    }
    return j == nv ? fmi3OK : fmi3Error;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 v[], size_t nv) {
    Inst *m = (Inst *)c;
    size_t j = 0;
    if (bad(m, vr, n, F64, ARR)) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        if (m->tag[vr[k]] == ARR) {
            if (vr[k] != ARR_P || j + 2 > nv) return fmi3Error;
            m->arr_p[0] = v[j++]; m->arr_p[1] = v[j++];
        } else {
            if (j + 1 > nv) return fmi3Error;
            m->v[vr[k]].f64 = v[j++];
        }
    }
    return j == nv ? fmi3OK : fmi3Error;
}

#define GETSET(NAME, CT, TAG, TAG2, F)                                                     \
    fmi3Status fmi3Get##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n,      \
                             CT v[], size_t nv) {                                          \
        Inst *m = (Inst *)c;                                                               \
        if (n != nv || bad(m, vr, n, TAG, TAG2)) return fmi3Error;                         \
        compute(m);                                                                        \
        for (size_t k = 0; k < n; k++) v[k] = m->v[vr[k]].F;                               \
        return fmi3OK;                                                                     \
    }                                                                                      \
    fmi3Status fmi3Set##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n,      \
                             const CT v[], size_t nv) {                                    \
        Inst *m = (Inst *)c;                                                               \
        if (n != nv || bad(m, vr, n, TAG, TAG2)) return fmi3Error;                         \
        for (size_t k = 0; k < n; k++) m->v[vr[k]].F = v[k];                               \
        return fmi3OK;                                                                     \
    }
GETSET(Float32, fmi3Float32, F32, F32, f32)
GETSET(Int8, fmi3Int8, I8, I8, i8)
GETSET(UInt8, fmi3UInt8, U8, U8, u8)
GETSET(Int16, fmi3Int16, I16, I16, i16)
GETSET(UInt16, fmi3UInt16, U16, U16, u16)
GETSET(Int32, fmi3Int32, I32, I32, i32)
GETSET(UInt32, fmi3UInt32, U32, U32, u32)
GETSET(Int64, fmi3Int64, I64, ENUM, i64)
GETSET(UInt64, fmi3UInt64, U64, U64, u64)
GETSET(Boolean, fmi3Boolean, BOOL, BOOL, b)

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3String v[],
                         size_t nv) {
    Inst *m = (Inst *)c;
    if (n != nv || bad(m, vr, n, STR, STR)) return fmi3Error;
    for (size_t k = 0; k < n; k++) v[k] = m->mode;
    return fmi3OK;
}
fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         const fmi3String v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (n != nv || bad(m, vr, n, STR, STR)) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != MODE || strlen(v[k]) >= sizeof m->mode) return fmi3Error;
        strcpy(m->mode, v[k]);
    }
    return fmi3OK;
}
fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n, size_t sizes[],
                         fmi3Binary v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (n != nv || bad(m, vr, n, BIN, BIN)) return fmi3Error;
    for (size_t k = 0; k < n; k++) { v[k] = m->blob; sizes[k] = m->nblob; }
    return fmi3OK;
}
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         const size_t sizes[], const fmi3Binary v[], size_t nv) {
    Inst *m = (Inst *)c;
    if (n != nv || bad(m, vr, n, BIN, BIN)) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        if (sizes[k] > sizeof m->blob) return fmi3Error;
        memcpy(m->blob, v[k], sizes[k]);
        m->nblob = sizes[k];
    }
    return fmi3OK;
}
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet,
                      fmi3Boolean *event, fmi3Boolean *term, fmi3Boolean *early,
                      fmi3Float64 *last) {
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
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { NO }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { NO }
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
