/*
 * robot2dof -- 2-DOF planar rehabilitation robot (plant equations only).
 *
 *   x = [q1, q2, qd1, qd2]
 *   s = sin(q1 - q2), c = cos(q1 - q2), g = alpha2 / 2
 *   M = [[alpha1, -g s], [-g s, alpha3]]
 *   C = [[0, g c qd2], [-g c qd1, 0]]     (coriolis = 0, "derived" Christoffel form)
 *   C = [[0, g s qd2], [ g s qd1, 0]]     (coriolis = 1, "printed" form of the paper)
 *   M qdd = tau + ext_sign tau_ext - C qd - diag(b1, b2) qd
 *
 * Variables (names, value references, start values) are in plant.toml; the slot
 * enums F_* / I_* come from the generated model_config.h.
 */
#include <math.h>

#include "model.h"

static const char *const state_names[4] = {"q[1]", "q[2]", "qd[1]", "qd[2]"};

ModelStatus model_derivatives(ModelInstance *m, const double x[MODEL_N_STATES],
                              double dx[MODEL_N_STATES]) {
    const double *p = m->f;
    const double alpha1 = p[F_alpha1], alpha2 = p[F_alpha2], alpha3 = p[F_alpha3];
    const double q1 = x[0], q2 = x[1], qd1 = x[2], qd2 = x[3];
    double g, s, c, m12, det, c12, c21, rhs1, rhs2, qdd1, qdd2;
    int k;

    for (k = 0; k < 4; k++) {
        if (!isfinite(x[k])) {
            mi_log(m, MS_ERROR, "robot2dof: state %s is not finite (%g) at t = %g",
                   state_names[k], x[k], m->time);
            return MS_ERROR;
        }
    }

    g = 0.5 * alpha2;
    s = sin(q1 - q2);
    c = cos(q1 - q2);
    m12 = -g * s;
    det = alpha1 * alpha3 - (g * s) * (g * s);
    if (!(det > 0.0)) {
        mi_log(m, MS_ERROR,
               "robot2dof: singular mass matrix, det(M) = %g <= 0 at q[1] = %g, q[2] = %g "
               "(alpha1 = %g, alpha2 = %g, alpha3 = %g)",
               det, q1, q2, alpha1, alpha2, alpha3);
        return MS_ERROR;
    }

    if (m->i[I_coriolis] == 0) {
        c12 = g * c * qd2;
        c21 = -g * c * qd1;
    } else {
        c12 = g * s * qd2;
        c21 = g * s * qd1;
    }

    /* rhs = tau + ext_sign tau_ext - C qd - B qd  (C11 = C22 = 0) */
    rhs1 = (p[F_tau_1] + p[F_ext_sign] * p[F_tau_ext_1]) - c12 * qd2 - p[F_b1] * qd1;
    rhs2 = (p[F_tau_2] + p[F_ext_sign] * p[F_tau_ext_2]) - c21 * qd1 - p[F_b2] * qd2;

    qdd1 = (alpha3 * rhs1 - m12 * rhs2) / det;
    qdd2 = (-m12 * rhs1 + alpha1 * rhs2) / det;

    if (!isfinite(qdd1) || !isfinite(qdd2)) {
        const int bad = isfinite(qdd1) ? 2 : 1;
        mi_log(m, MS_ERROR,
               "robot2dof: qdd[%d] is not finite (%g) at t = %g (tau[%d] = %g, tau_ext[%d] = %g, "
               "qd[1] = %g, qd[2] = %g)",
               bad, bad == 1 ? qdd1 : qdd2, m->time, bad, bad == 1 ? p[F_tau_1] : p[F_tau_2],
               bad, bad == 1 ? p[F_tau_ext_1] : p[F_tau_ext_2], qd1, qd2);
        return MS_ERROR;
    }

    dx[0] = qd1;
    dx[1] = qd2;
    dx[2] = qdd1;
    dx[3] = qdd2;
    return MS_OK;
}

ModelStatus model_outputs(ModelInstance *m) {
    double x[MODEL_N_STATES], dx[MODEL_N_STATES];
    ModelStatus status;
    int k;

    for (k = 0; k < MODEL_N_STATES; k++) x[k] = m->f[model_state_slots[k]];
    status = model_derivatives(m, x, dx);
    if (status > MS_WARNING) {
        m->f[F_qdd_1] = NAN;
        m->f[F_qdd_2] = NAN;
        return status;
    }
    m->f[F_qdd_1] = dx[2];
    m->f[F_qdd_2] = dx[3];
    return status;
}

ModelStatus model_check_parameters(ModelInstance *m) {
    const double alpha1 = m->f[F_alpha1], alpha2 = m->f[F_alpha2], alpha3 = m->f[F_alpha3];
    const double g = 0.5 * alpha2;

    if (!(alpha1 > 0.0) || !(alpha3 > 0.0) || !(alpha1 * alpha3 > g * g)) {
        mi_log(m, MS_ERROR,
               "robot2dof: mass matrix not positive definite for all q: need alpha1 > 0, "
               "alpha3 > 0 and alpha1*alpha3 > (alpha2/2)^2 (alpha1 = %g, alpha2 = %g, "
               "alpha3 = %g)",
               alpha1, alpha2, alpha3);
        return MS_ERROR;
    }
    if (m->i[I_coriolis] != 0 && m->i[I_coriolis] != 1) {
        mi_log(m, MS_ERROR, "robot2dof: coriolis must be 0 (derived) or 1 (printed), got %d",
               (int)m->i[I_coriolis]);
        return MS_ERROR;
    }
    if (m->i[I_substeps] < 1) {
        mi_log(m, MS_ERROR, "robot2dof: substeps must be >= 1, got %d", (int)m->i[I_substeps]);
        return MS_ERROR;
    }
    return MS_OK;
}

int model_substeps(const ModelInstance *m) { return (int)m->i[I_substeps]; }
