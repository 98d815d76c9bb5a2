/* A 2-DOF robot FMU (FMI 2.0 co-simulation) written apart from teleop-cosim's fmus/ build,
 * with other variable names (torque1, ext1, pos1, vel1, acc1, ...), to test that an FMU from
 * "another tool" drops into the wiring through a port map. Same equations as robot2dof with
 * the derived Coriolis matrix and fixed-step RK4 (substeps = 1). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

typedef struct {
    double x[4];   /* pos1 pos2 vel1 vel2 */
    double u[4];   /* torque1 torque2 ext1 ext2 */
    double a[3];   /* inertia_a1 inertia_a2 inertia_a3 */
    double sign;   /* ext_gain */
    double t;
    fmi2CallbackFunctions cb;
    fmi2String name;
} Inst;

static void deriv(const Inst *m, const double *x, double *dx) {
    double s = sin(x[0] - x[1]), c = cos(x[0] - x[1]), g = 0.5 * m->a[1];
    double m12 = -g * s;
    double r1 = m->u[0] + m->sign * m->u[2] - g * c * x[3] * x[3];
    double r2 = m->u[1] + m->sign * m->u[3] + g * c * x[2] * x[2];
    double det = m->a[0] * m->a[2] - m12 * m12;
    dx[0] = x[2];
    dx[1] = x[3];
    dx[2] = (m->a[2] * r1 - m12 * r2) / det;
    dx[3] = (-m12 * r1 + m->a[0] * r2) / det;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    return fmi2OK;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    Inst *m = (Inst *)calloc(1, sizeof(Inst));
    m->a[0] = 0.06256; m->a[1] = 0.00289; m->a[2] = 0.04194; m->sign = 1.0;
    m->cb = *cb;
    m->name = name;
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1) { ((Inst *)c)->t = t0; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

static double *slot(Inst *m, fmi2ValueReference vr) {
    if (vr < 4) return &m->u[vr];
    if (vr < 8) return &m->x[vr - 4];
    if (vr >= 10 && vr < 13) return &m->a[vr - 10];
    if (vr == 13) return &m->sign;
    return NULL;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *m = (Inst *)c;
    double dx[4];
    deriv(m, m->x, dx);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 8 || vr[i] == 9) { v[i] = dx[2 + vr[i] - 8]; continue; }
        double *p = slot(m, vr[i]);
        if (!p) return fmi2Error;
        v[i] = *p;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    Inst *m = (Inst *)c;
    for (size_t i = 0; i < n; i++) {
        double *p = slot(m, vr[i]);
        if (!p) return fmi2Error;
        *p = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    Inst *m = (Inst *)c;
    double k1[4], k2[4], k3[4], k4[4], y[4];
    int i;
    deriv(m, m->x, k1);
    for (i = 0; i < 4; i++) y[i] = m->x[i] + 0.5 * h * k1[i];
    deriv(m, y, k2);
    for (i = 0; i < 4; i++) y[i] = m->x[i] + 0.5 * h * k2[i];
    deriv(m, y, k3);
    for (i = 0; i < 4; i++) y[i] = m->x[i] + h * k3[i];
    deriv(m, y, k4);
    for (i = 0; i < 4; i++) m->x[i] = m->x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    m->t = t + h;
    return fmi2OK;
}
#define UNSUPPORTED return fmi2Error;
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { UNSUPPORTED }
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
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { UNSUPPORTED }
fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { UNSUPPORTED }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) { UNSUPPORTED }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { UNSUPPORTED }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { UNSUPPORTED }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { UNSUPPORTED }
