/* A small FMI 2.0 co-simulation FMU with one input and one output of every FMI 2 type, to
 * test the fmu block's typed ports and start values (tests/cosim/test_fmi_types.py).
 *   y_real = u_real * k + offset           (k Integer, offset Real parameters)
 *   y_int  = u_int + 1, or u_int - 1 when the String parameter mode is "sub"
 *   y_bool = invert ? !u_bool : u_bool     (invert Boolean parameter)
 *   y_enum = (u_enum + level - 1) % 3 + 1  (Enumeration Mode {a=1, b=2, c=3}; level Mode)
 *   steps  = number of fmi2DoStep calls    (Integer output)
 *   label  = mode                          (String output, not a port)
 * Every getter and setter refuses (fmi2Error) a value reference of another type, so a call
 * with the wrong typed function shows. */
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

enum { R, I, B, E, S };
#define NV 15
static const int TYPE[NV] = {R, I, B, E, R, I, B, E, I, S, I, R, B, E, S};
enum { U_REAL, U_INT, U_BOOL, U_ENUM, Y_REAL, Y_INT, Y_BOOL, Y_ENUM, STEPS, LABEL, K, OFFSET,
       INVERT, LEVEL, MODE };

typedef struct {
    double r[NV];
    int i[NV]; /* Integer, Boolean, Enumeration */
    char mode[64];
} Inst;

static void compute(Inst *m) {
    m->r[Y_REAL] = m->r[U_REAL] * m->i[K] + m->r[OFFSET];
    m->i[Y_INT] = strcmp(m->mode, "sub") == 0 ? m->i[U_INT] - 1 : m->i[U_INT] + 1;
    m->i[Y_BOOL] = m->i[INVERT] ? !m->i[U_BOOL] : (m->i[U_BOOL] != 0);
    m->i[Y_ENUM] = (m->i[U_ENUM] + m->i[LEVEL] - 1) % 3 + 1;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    return fmi2OK;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    m->i[U_ENUM] = 1; m->i[K] = 2; m->i[INVERT] = 1; m->i[LEVEL] = 1;
    strcpy(m->mode, "add");
    compute(m);
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1) { return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { compute((Inst *)c); return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

static int bad(const fmi2ValueReference vr[], size_t n, int t1, int t2) {
    for (size_t k = 0; k < n; k++)
        if (vr[k] >= NV || (TYPE[vr[k]] != t1 && TYPE[vr[k]] != t2)) return 1;
    return 0;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *m = (Inst *)c;
    if (bad(vr, n, R, R)) return fmi2Error;
    compute(m);
    for (size_t k = 0; k < n; k++) v[k] = m->r[vr[k]];
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Inst *m = (Inst *)c;
    if (bad(vr, n, I, E)) return fmi2Error;
    compute(m);
    for (size_t k = 0; k < n; k++) v[k] = m->i[vr[k]];
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Inst *m = (Inst *)c;
    if (bad(vr, n, B, B)) return fmi2Error;
    compute(m);
    for (size_t k = 0; k < n; k++) v[k] = m->i[vr[k]];
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    Inst *m = (Inst *)c;
    if (bad(vr, n, S, S)) return fmi2Error;
    for (size_t k = 0; k < n; k++) v[k] = m->mode;
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Inst *m = (Inst *)c;
    if (bad(vr, n, R, R)) return fmi2Error;
    for (size_t k = 0; k < n; k++) m->r[vr[k]] = v[k];
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Inst *m = (Inst *)c;
    if (bad(vr, n, I, E)) return fmi2Error;
    for (size_t k = 0; k < n; k++) m->i[vr[k]] = v[k];
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    Inst *m = (Inst *)c;
    if (bad(vr, n, B, B)) return fmi2Error;
    for (size_t k = 0; k < n; k++) m->i[vr[k]] = v[k];
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    Inst *m = (Inst *)c;
    if (bad(vr, n, S, S)) return fmi2Error;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != MODE || strlen(v[k]) >= sizeof m->mode) return fmi2Error;
        strcpy(m->mode, v[k]);
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    ((Inst *)c)->i[STEPS] += 1;
    return fmi2OK;
}
#define UNSUPPORTED return fmi2Error;
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { UNSUPPORTED }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { UNSUPPORTED }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { UNSUPPORTED }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { UNSUPPORTED }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { UNSUPPORTED }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { UNSUPPORTED }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) { UNSUPPORTED }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { UNSUPPORTED }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { UNSUPPORTED }
fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { UNSUPPORTED }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) { UNSUPPORTED }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { UNSUPPORTED }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { UNSUPPORTED }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { UNSUPPORTED }
