"""Adaptive controller of the master robot, eqs. (8), (11), (12).

::

    dq_m    = q_m - q_s                                        (8)
    qd_mr   = qd_s - Lambda_m dq_m                             (8)
    qdd_mr  = qdd_s - Lambda_m (qd_m - qd_s)                   (d/dt of qd_mr)
    s_m     = qd_m - qd_mr = dqd_m + Lambda_m dq_m             (8)
    tau_m   = -K_m s_m + Y_mr theta_hat_m + C2 (tau_h - tau_e) - tau_h     (11)
    d/dt theta_hat_m = -Gamma_m Y_reg^T s_m                    (12)

with ``Y_mr = Y_mr(q_m, qd_m, qd_mr, qdd_mr)`` of the Appendix. Eq. (12) is printed without the
dot and with ``Y_m``; the Lyapunov proof (eq. 29: ``Gamma_m^-1 dtheta_dot + Y_mr^T s_m``) needs
``Y_reg = Y_mr``, the default. ``adaptation_regressor: Y_m`` uses ``Y_m(q_m, qd_m, qdd_m)``
as printed (needs the master's own acceleration on input ``qdd_m``). See docs/paper-notes.md.

Gains are diagonal and given as their diagonals (a number is broadcast). Table 2: K_m = 0.01 I,
Gamma_m = 0.1 I, Lambda_m = I, C2 = 1; Section 5: theta_hat_m(0) = [0.03128, 0.001445, 0.02097].
"""

from __future__ import annotations

from blocks.robot import CORIOLIS_PARAM, Y, Y_mr, regressor_times, regressor_transpose_times
from cosim.engine.block import SUBSTEPS, ContinuousBlock, Param, Port, State
from cosim.engine.registry import register

THETA_HAT0 = (0.03128, 0.001445, 0.02097)  # Section 5: theta_hat_m(0) = theta_hat_s*(0)
ADAPTATION_REGRESSORS = ("Y_mr", "Y_m")


def master_signals(q_m, qd_m, q_s, qd_s, qdd_s, Lambda_m):
    """``(s_m, qd_mr, qdd_mr)`` of eq. (8) and its derivative (rad/s, rad/s, rad/s^2)."""
    qd_mr = [b - L * (a - c) for a, b, c, L in zip(q_m, qd_s, q_s, Lambda_m)]  # (8)
    qdd_mr = [a - L * (b - c) for a, b, c, L in zip(qdd_s, qd_m, qd_s, Lambda_m)]  # d/dt (8)
    s_m = [a - b for a, b in zip(qd_m, qd_mr)]  # (8): s_m = qd_m - qd_mr
    return s_m, qd_mr, qdd_mr


@register("adaptive_master_controller")
class AdaptiveMasterController(ContinuousBlock):
    """Adaptive master control law (11) with adaptation law (12); state ``theta_hat_m``.

    ``tau_m`` (N m) has feedthrough from every input but ``qdd_m`` (which only drives the
    adaptation when ``adaptation_regressor`` is "Y_m"); ``s_m`` (rad/s) from the positions and
    velocities; ``theta_hat_m`` (kg m^2) is the state.
    """

    derivative_of_inputs_only = True  # the adaptation law depends on the inputs alone

    params = (
        Param("K_m", 0.01, "feedback gain diag(K_m) (N m s/rad)", "vector", size=2),
        Param("Gamma_m", 0.1, "adaptation gain diag(Gamma_m)", "vector", size=3),
        Param("Lambda_m", 1.0, "diag(Lambda_m) (1/s)", "vector", size=2),
        Param("C2", 1.0, "force-tracking channel C2 (dimensionless)"),
        Param(
            "adaptation_regressor",
            "Y_mr",
            "regressor in (12): 'Y_mr' (what the proof needs) or 'Y_m' (as printed)",
            "choice",
            choices=ADAPTATION_REGRESSORS,
        ),
        CORIOLIS_PARAM,
        SUBSTEPS,
    )
    inputs = (
        Port("q_m", 2, "master positions (rad)"),
        Port("qd_m", 2, "master velocities (rad/s)"),
        Port("q_s", 2, "slave positions (rad)"),
        Port("qd_s", 2, "slave velocities (rad/s)"),
        Port("qdd_s", 2, "slave accelerations (rad/s^2), for qdd_mr"),
        Port("tau_h", 2, "operator torque (N m)", default=0.0),
        Port("tau_e", 2, "environment torque (N m)", default=0.0),
        Port(
            "qdd_m",
            2,
            "master accelerations (rad/s^2); only for adaptation_regressor Y_m",
            default=0.0,
        ),
    )
    outputs = (
        Port(
            "tau_m",
            2,
            "master control torque (N m)",
            feedthrough=("q_m", "qd_m", "q_s", "qd_s", "qdd_s", "tau_h", "tau_e"),
        ),
        Port(
            "s_m",
            2,
            "virtual velocity error s_m (rad/s)",
            feedthrough=("q_m", "qd_m", "q_s", "qd_s"),
        ),
        Port("theta_hat_m", 3, "parameter estimate (kg m^2)", feedthrough=()),
        Port(
            "tau_pos",
            2,
            "adaptive position control part of (11), -K_m s_m + Y_mr "
            "theta_hat_m (N m): wire it with force channel C2 and local feedback C6 to build "
            "tau_m in the diagram (Fig. 2)",
            feedthrough=("q_m", "qd_m", "q_s", "qd_s", "qdd_s"),
        ),
    )
    states = (State("theta_hat_m", 3, THETA_HAT0, "estimate of [alpha1, alpha2, alpha3] (kg m^2)"),)

    def configure(self, name, p, base_dir):
        if p.adaptation_regressor == "Y_m":  # then the master's acceleration must be wired
            self.inputs = (
                *type(self).inputs[:7],
                Port("qdd_m", 2, "master accelerations (rad/s^2), for Y_m in (12)"),
            )
        return []

    def output(self, t, x, u, p):
        q_m, qd_m, q_s, qd_s, qdd_s, tau_h, tau_e, _ = u
        s_m, qd_mr, qdd_mr = master_signals(q_m, qd_m, q_s, qd_s, qdd_s, p.Lambda_m)
        Ymr_th = regressor_times(Y_mr(q_m, qd_m, qd_mr, qdd_mr, p.coriolis), x)  # Y_mr theta_hat
        C2 = p.C2
        tau_pos = [-K * s + yt for K, s, yt in zip(p.K_m, s_m, Ymr_th)]  # (11), first two terms
        tau_m = [tp + C2 * (h - e) - h for tp, h, e in zip(tau_pos, tau_h, tau_e)]  # (11)
        return (tau_m, s_m, x[0:3], tau_pos)

    def derivative(self, t, x, u, p):
        q_m, qd_m, q_s, qd_s, qdd_s, _, _, qdd_m = u
        s_m, qd_mr, qdd_mr = master_signals(q_m, qd_m, q_s, qd_s, qdd_s, p.Lambda_m)
        if p.adaptation_regressor == "Y_mr":
            Yreg = Y_mr(q_m, qd_m, qd_mr, qdd_mr, p.coriolis)  # what (29) needs
        else:
            Yreg = Y(q_m, qd_m, qdd_m, p.coriolis)  # (12) as printed: Y_m(q_m, qd_m, qdd_m)
        Yts = regressor_transpose_times(Yreg, s_m)
        return [-G * v for G, v in zip(p.Gamma_m, Yts)]  # (12): d/dt theta_hat_m
