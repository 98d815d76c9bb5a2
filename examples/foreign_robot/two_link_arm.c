/*
 * TwoLinkArm -- a 2-DOF planar arm as FMI 2.0 co-simulation FMU, written by hand and apart
 * from teleop-cosim's fmus/ runtime: it stands for an FMU exported by another tool (the
 * variable names are those a Modelica export of two revolute joints would have).
 *
 * Dynamics (the same as teleop-cosim's robot2dof with the derived Coriolis form):
 *
 *   x = [phi1, phi2, w1, w2]
 *   s = sin(phi1 - phi2), c = cos(phi1 - phi2), g = J12 / 2
 *   M = [[J1, -g s], [-g s, J2]]
 *   C = [[0, g c w2], [-g c w1, 0]]
 *   M dw/dt = tau - C w - diag(d1, d2) w
 *
 * Inputs: the joint torques joint1.tau, joint2.tau (N.m) only, no external torque.
 * Outputs: the joint angles joint1.phi, joint2.phi (rad) and rates joint1.w, joint2.w (rad/s)
 * only, no acceleration; fmi2GetRealOutputDerivatives gives d(phi)/dt = w and
 * d(w)/dt = the acceleration at the current state and inputs (order 1).
 * doStep integrates with nSubSteps fixed-step RK4 steps of h / nSubSteps, inputs held.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{3f1b7c52-9a4e-4d0b-8e61-5b2c7a90d4e1}"

/* value references of the Real variables (modelDescription.xml) */
enum {
    VR_TAU1, VR_TAU2,       /* inputs, N.m */
    VR_PHI1, VR_PHI2,       /* outputs (states), rad */
    VR_W1, VR_W2,           /* outputs (states), rad/s */
    VR_J1, VR_J12, VR_J2,   /* inertia parameters, kg.m2 */
    VR_D1, VR_D2,           /* viscous damping, N.m.s/rad */
    N_REAL
};
enum { VR_NSUBSTEPS, N_INTEGER }; /* Integer value references */

typedef enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED, FAILED } Mode;

typedef struct {
    double r[N_REAL];
    int nsub;
    double time;
    Mode mode;
    fmi2CallbackFunctions cb;
    char name[128];
} Arm;

static const double REAL_START[N_REAL] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                          0.06256, 0.00289, 0.04194, 0.0, 0.0};
static const char *const REAL_NAME[N_REAL] = {
    "joint1.tau", "joint2.tau", "joint1.phi", "joint2.phi", "joint1.w", "joint2.w",
    "arm.J1", "arm.J12", "arm.J2", "joint1.d", "joint2.d"};

/* Log a message, formatted here: the logger gets it as its format string with every '%'
 * doubled (a logger that formats prints it as is; one that cannot, fmpy's, needs no args). */
static void say(Arm *a, fmi2Status st, const char *fmt, ...) {
    char msg[512], esc[1024];
    size_t i, j = 0;
    va_list ap;
    if (!a->cb.logger) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    for (i = 0; msg[i] && j + 2 < sizeof esc; i++) {
        if (msg[i] == '%') esc[j++] = '%';
        esc[j++] = msg[i];
    }
    esc[j] = '\0';
    a->cb.logger(a->cb.componentEnvironment, a->name, st,
                 st == fmi2OK ? "logStatusOK" : "logStatusError", esc);
}

static fmi2Status fail(Arm *a, const char *fmt, const char *fn, const char *what) {
    say(a, fmi2Error, fmt, fn, what);
    return fmi2Error;
}

/* dx = f(x) with the inputs held in a->r: returns 0, or 1 (logged) if it cannot. */
static int arm_rhs(Arm *a, const double x[4], double dx[4]) {
    const double J1 = a->r[VR_J1], J2 = a->r[VR_J2], g = 0.5 * a->r[VR_J12];
    const double phi1 = x[0], phi2 = x[1], w1 = x[2], w2 = x[3];
    const double s = sin(phi1 - phi2), c = cos(phi1 - phi2);
    const double m12 = -g * s;                  /* M[1,2] = M[2,1] */
    const double det = J1 * J2 - (g * s) * (g * s);
    const double c12 = g * c * w2, c21 = -g * c * w1;
    /* right-hand side tau - C w - D w (C[1,1] = C[2,2] = 0) */
    const double f1 = a->r[VR_TAU1] - c12 * w2 - a->r[VR_D1] * w1;
    const double f2 = a->r[VR_TAU2] - c21 * w1 - a->r[VR_D2] * w2;
    int k;

    for (k = 0; k < 4; k++) {
        if (!isfinite(x[k])) {
            say(a, fmi2Error, "TwoLinkArm: state %d is not finite (%g) at t = %g", k, x[k],
                a->time);
            return 1;
        }
    }
    if (!(det > 0.0)) {
        say(a, fmi2Error, "TwoLinkArm: singular inertia matrix, det = %g at t = %g", det,
            a->time);
        return 1;
    }
    dx[0] = w1;
    dx[1] = w2;
    dx[2] = (J2 * f1 - m12 * f2) / det;   /* M^-1 (tau - C w - D w), 2 x 2 inverse */
    dx[3] = (-m12 * f1 + J1 * f2) / det;
    return 0;
}

static void state_of(const Arm *a, double x[4]) {
    x[0] = a->r[VR_PHI1];
    x[1] = a->r[VR_PHI2];
    x[2] = a->r[VR_W1];
    x[3] = a->r[VR_W2];
}

/* ---- instance life cycle ------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    Arm *a;
    (void)resources; (void)visible; (void)logging;
    if (!cb || !cb->allocateMemory || !cb->freeMemory) return NULL;
    a = (Arm *)cb->allocateMemory(1, sizeof(Arm));
    if (!a) return NULL;
    a->cb = *cb;
    snprintf(a->name, sizeof a->name, "%s", name ? name : "TwoLinkArm");
    if (type != fmi2CoSimulation) {
        say(a, fmi2Error, "fmi2Instantiate: TwoLinkArm is a co-simulation FMU only");
        cb->freeMemory(a);
        return NULL;
    }
    if (!guid || strcmp(guid, GUID) != 0) {
        say(a, fmi2Error, "fmi2Instantiate: GUID %s does not match this binary's %s",
            guid ? guid : "(null)", GUID);
        cb->freeMemory(a);
        return NULL;
    }
    memcpy(a->r, REAL_START, sizeof a->r);
    a->nsub = 1;
    a->mode = INSTANTIATED;
    return a;
}

void fmi2FreeInstance(fmi2Component c) {
    Arm *a = (Arm *)c;
    if (a) a->cb.freeMemory(a);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real t0, fmi2Boolean stop_defined, fmi2Real t1) {
    Arm *a = (Arm *)c;
    (void)tol_defined; (void)tol; (void)stop_defined; (void)t1;
    if (a->mode != INSTANTIATED) return fail(a, "%s: %s", "fmi2SetupExperiment", "not after initialization");
    a->time = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Arm *a = (Arm *)c;
    if (a->mode != INSTANTIATED) return fail(a, "%s: %s", "fmi2EnterInitializationMode", "called twice");
    a->mode = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Arm *a = (Arm *)c;
    const double J1 = a->r[VR_J1], J2 = a->r[VR_J2], g = 0.5 * a->r[VR_J12];
    if (a->mode != INITIALIZATION)
        return fail(a, "%s: %s", "fmi2ExitInitializationMode", "not in initialization mode");
    if (!(J1 > 0.0) || !(J2 > 0.0) || !(J1 * J2 > g * g)) {
        say(a, fmi2Error,
            "fmi2ExitInitializationMode: inertia not positive definite: need arm.J1 > 0, "
            "arm.J2 > 0, arm.J1*arm.J2 > (arm.J12/2)^2 (J1 = %g, J12 = %g, J2 = %g)",
            J1, a->r[VR_J12], J2);
        a->mode = FAILED;
        return fmi2Error;
    }
    if (a->nsub < 1) {
        say(a, fmi2Error, "fmi2ExitInitializationMode: nSubSteps must be >= 1, got %d", a->nsub);
        a->mode = FAILED;
        return fmi2Error;
    }
    a->mode = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ((Arm *)c)->mode = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Arm *a = (Arm *)c;
    memcpy(a->r, REAL_START, sizeof a->r);
    a->nsub = 1;
    a->time = 0.0;
    a->mode = INSTANTIATED;
    return fmi2OK;
}

/* ---- variable access ------------------------------------------------------------------ */

/* may vr be set now? inputs always; states and parameters only before initialization ends */
static int settable(const Arm *a, fmi2ValueReference vr) {
    if (vr == VR_TAU1 || vr == VR_TAU2) return a->mode != TERMINATED && a->mode != FAILED;
    return a->mode == INSTANTIATED || a->mode == INITIALIZATION;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       fmi2Real v[]) {
    Arm *a = (Arm *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_REAL) return fail(a, "%s: %s", "fmi2GetReal", "unknown value reference");
        v[i] = a->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    Arm *a = (Arm *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_REAL) return fail(a, "%s: %s", "fmi2SetReal", "unknown value reference");
        if (!settable(a, vr[i]))
            return fail(a, "%s: %s cannot be set after initialization", "fmi2SetReal",
                        REAL_NAME[vr[i]]);
        a->r[vr[i]] = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer v[]) {
    Arm *a = (Arm *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != VR_NSUBSTEPS) return fail(a, "%s: %s", "fmi2GetInteger", "unknown value reference");
        v[i] = a->nsub;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer v[]) {
    Arm *a = (Arm *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != VR_NSUBSTEPS) return fail(a, "%s: %s", "fmi2SetInteger", "unknown value reference");
        if (!settable(a, vr[i]))
            return fail(a, "%s: %s cannot be set after initialization", "fmi2SetInteger",
                        "nSubSteps");
        a->nsub = v[i];
    }
    return fmi2OK;
}

/* ---- stepping ------------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Arm *a = (Arm *)c;
    double x[4], y[4], k1[4], k2[4], k3[4], k4[4], dt;
    int s, i;
    (void)no_prior;
    if (a->mode != STEPPING) return fail(a, "%s: %s", "fmi2DoStep", "not initialized");
    if (!(h > 0.0) || !isfinite(h)) return fail(a, "%s: %s", "fmi2DoStep", "step size must be > 0");
    dt = h / (double)a->nsub;
    state_of(a, x);
    for (s = 0; s < a->nsub; s++) { /* classical RK4, inputs held over the step */
        if (arm_rhs(a, x, k1)) goto failed;
        for (i = 0; i < 4; i++) y[i] = x[i] + 0.5 * dt * k1[i];
        if (arm_rhs(a, y, k2)) goto failed;
        for (i = 0; i < 4; i++) y[i] = x[i] + 0.5 * dt * k2[i];
        if (arm_rhs(a, y, k3)) goto failed;
        for (i = 0; i < 4; i++) y[i] = x[i] + dt * k3[i];
        if (arm_rhs(a, y, k4)) goto failed;
        for (i = 0; i < 4; i++) x[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    a->r[VR_PHI1] = x[0];
    a->r[VR_PHI2] = x[1];
    a->r[VR_W1] = x[2];
    a->r[VR_W2] = x[3];
    a->time = t + h;
    return fmi2OK;
failed:
    a->mode = FAILED;
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real v[]) {
    Arm *a = (Arm *)c;
    double x[4], dx[4];
    size_t i;
    state_of(a, x);
    if (arm_rhs(a, x, dx)) return fmi2Error;
    for (i = 0; i < n; i++) {
        if (order[i] != 1)
            return fail(a, "%s: %s", "fmi2GetRealOutputDerivatives", "only order 1 is provided");
        if (vr[i] < VR_PHI1 || vr[i] > VR_W2)
            return fail(a, "%s: %s", "fmi2GetRealOutputDerivatives", "not an output");
        v[i] = dx[vr[i] - VR_PHI1]; /* d phi/dt = w, d w/dt = acceleration */
    }
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)c; (void)s;
    *v = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    Arm *a = (Arm *)c;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = a->time;
    return fmi2OK;
}

/* ---- what this FMU does not offer (its model description says so) ---------------------- */

#define NOT_PROVIDED(fn) return fail((Arm *)c, "%s: %s", fn, "not provided by TwoLinkArm")

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean v[]) { (void)vr; (void)v; if (n == 0) return fmi2OK; NOT_PROVIDED("fmi2GetBoolean"); }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean v[]) { (void)vr; (void)v; if (n == 0) return fmi2OK; NOT_PROVIDED("fmi2SetBoolean"); }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         fmi2String v[]) { (void)vr; (void)v; if (n == 0) return fmi2OK; NOT_PROVIDED("fmi2GetString"); }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2String v[]) { (void)vr; (void)v; if (n == 0) return fmi2OK; NOT_PROVIDED("fmi2SetString"); }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; NOT_PROVIDED("fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; NOT_PROVIDED("fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; NOT_PROVIDED("fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n; NOT_PROVIDED("fmi2SerializedFMUstateSize"); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n; NOT_PROVIDED("fmi2SerializeFMUstate"); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                   fmi2FMUstate *s) { (void)b; (void)n; (void)s; NOT_PROVIDED("fmi2DeSerializeFMUstate"); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; NOT_PROVIDED("fmi2GetDirectionalDerivative"); }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer o[], const fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v; NOT_PROVIDED("fmi2SetRealInputDerivatives"); }
fmi2Status fmi2CancelStep(fmi2Component c) { NOT_PROVIDED("fmi2CancelStep"); }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)s; (void)v; NOT_PROVIDED("fmi2GetIntegerStatus"); }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    (void)s; (void)v; NOT_PROVIDED("fmi2GetBooleanStatus"); }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)s; (void)v; NOT_PROVIDED("fmi2GetStringStatus"); }
