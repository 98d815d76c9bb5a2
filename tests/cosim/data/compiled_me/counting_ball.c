/* The bouncing ball of ../model_exchange/ball.c with its Model Exchange calls counted, for
 * tests/cosim/test_compiled_model_exchange.py: from t = 1 s (after a bounce and the time
 * event) fmi2GetDerivatives fails and logs how many times each call was made, so that the
 * FMU log in the error shows whether two engines made the same calls (the same skips). */
#include <stdio.h>
#include "fmi2Functions.h"

#define COUNTED(X) X(SetTime) X(SetContinuousStates) X(SetReal) X(GetReal) \
    X(GetDerivatives) X(CompletedIntegratorStep) X(GetEventIndicators) X(NewDiscreteStates)

/* the original functions under other names */
#undef fmi2Instantiate
#define fmi2Instantiate ball_Instantiate
#undef fmi2SetTime
#define fmi2SetTime ball_SetTime
#undef fmi2SetContinuousStates
#define fmi2SetContinuousStates ball_SetContinuousStates
#undef fmi2SetReal
#define fmi2SetReal ball_SetReal
#undef fmi2GetReal
#define fmi2GetReal ball_GetReal
#undef fmi2GetDerivatives
#define fmi2GetDerivatives ball_GetDerivatives
#undef fmi2CompletedIntegratorStep
#define fmi2CompletedIntegratorStep ball_CompletedIntegratorStep
#undef fmi2GetEventIndicators
#define fmi2GetEventIndicators ball_GetEventIndicators
#undef fmi2NewDiscreteStates
#define fmi2NewDiscreteStates ball_NewDiscreteStates
#include "../model_exchange/ball.c"
#undef fmi2Instantiate
#undef fmi2SetTime
#undef fmi2SetContinuousStates
#undef fmi2SetReal
#undef fmi2GetReal
#undef fmi2GetDerivatives
#undef fmi2CompletedIntegratorStep
#undef fmi2GetEventIndicators
#undef fmi2NewDiscreteStates

static long n_SetTime, n_SetContinuousStates, n_SetReal, n_GetReal, n_GetDerivatives,
    n_CompletedIntegratorStep, n_GetEventIndicators, n_NewDiscreteStates;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis,
                              fmi2Boolean log) {
#define RESET(f) n_##f = 0;
    COUNTED(RESET)
    return ball_Instantiate(name, type, guid, res, cb, vis, log);
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    n_SetTime++;
    return ball_SetTime(c, t);
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    n_SetContinuousStates++;
    return ball_SetContinuousStates(c, x, nx);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    n_SetReal++;
    return ball_SetReal(c, vr, n, v);
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    n_GetReal++;
    return ball_GetReal(c, vr, n, v);
}
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter,
                                       fmi2Boolean *term) {
    n_CompletedIntegratorStep++;
    return ball_CompletedIntegratorStep(c, noSet, enter, term);
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    n_GetEventIndicators++;
    return ball_GetEventIndicators(c, z, nz);
}
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    n_NewDiscreteStates++;
    return ball_NewDiscreteStates(c, info);
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Inst *m = (Inst *)c;
    n_GetDerivatives++;
    if (m->t >= 1.0) {
        char msg[512];
        snprintf(msg, sizeof msg,
                 "calls: SetTime %ld, SetContinuousStates %ld, SetReal %ld, GetReal %ld, "
                 "GetDerivatives %ld, CompletedIntegratorStep %ld, GetEventIndicators %ld, "
                 "NewDiscreteStates %ld",
                 n_SetTime, n_SetContinuousStates, n_SetReal, n_GetReal, n_GetDerivatives,
                 n_CompletedIntegratorStep, n_GetEventIndicators, n_NewDiscreteStates);
        log_error(m, msg);
        return fmi2Error;
    }
    return ball_GetDerivatives(c, dx, nx);
}
