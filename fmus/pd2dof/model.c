/*
 * pd2dof -- 2-DOF PD joint controller on a first-order filtered reference (equations only).
 *
 *   x = [r1, r2]                      the filtered reference (states)
 *   rd_j  = (q_ref_j - r_j) / t_f     its derivative
 *   tau_j = kp_j (r_j - q_j) + kd_j (rd_j - qd_j)
 *
 * Variables (names, value references, start values) are in plant.toml; the slot enums F_*
 * come from the generated model_config.h.
 */
#include <math.h>

#include "model.h"

ModelStatus model_derivatives(ModelInstance *m, const double x[MODEL_N_STATES],
                              double dx[MODEL_N_STATES]) {
    const double *p = m->f;
    dx[0] = (p[F_q_ref_1] - x[0]) / p[F_t_f];
    dx[1] = (p[F_q_ref_2] - x[1]) / p[F_t_f];
    if (!isfinite(dx[0]) || !isfinite(dx[1])) {
        mi_log(m, MS_ERROR, "pd2dof: reference derivative not finite at t = %g (q_ref = %g, %g)",
               m->time, p[F_q_ref_1], p[F_q_ref_2]);
        return MS_ERROR;
    }
    return MS_OK;
}

ModelStatus model_outputs(ModelInstance *m) {
    double *p = m->f;
    const double x[2] = {p[F_r_1], p[F_r_2]};
    double dx[2];
    ModelStatus status = model_derivatives(m, x, dx);
    if (status > MS_WARNING) return status;
    p[F_rd_1] = dx[0];
    p[F_rd_2] = dx[1];
    p[F_tau_1] = p[F_kp1] * (x[0] - p[F_q_1]) + p[F_kd1] * (dx[0] - p[F_qd_1]);
    p[F_tau_2] = p[F_kp2] * (x[1] - p[F_q_2]) + p[F_kd2] * (dx[1] - p[F_qd_2]);
    return MS_OK;
}

ModelStatus model_check_parameters(ModelInstance *m) {
    const double *p = m->f;
    if (!(p[F_t_f] > 0.0) || !isfinite(p[F_t_f])) {
        mi_log(m, MS_ERROR, "pd2dof: t_f must be a finite time > 0 s, got %g", p[F_t_f]);
        return MS_ERROR;
    }
    if (!isfinite(p[F_kp1]) || !isfinite(p[F_kp2]) || !isfinite(p[F_kd1]) ||
        !isfinite(p[F_kd2])) {
        mi_log(m, MS_ERROR, "pd2dof: the gains kp1, kp2, kd1, kd2 must be finite");
        return MS_ERROR;
    }
    return MS_OK;
}

int model_substeps(const ModelInstance *m) {
    (void)m;
    return 1;
}
