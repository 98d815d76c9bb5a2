"""The "conventional adaptive control" the paper compares against (Section 5, Figs. 3, 5, 7, 9).

The paper never defines it beyond "conventional adaptive control which merely deals with
dynamic uncertainties". Two readings, chosen by ``variant``:

``slotine_li`` (default): the slave counterpart of the master's adaptive law (8), (11), (12),
i.e. the standard Slotine-Li adaptive controller of this literature, with no dead-zone
compensation::

    dq_s   = q_s - q_m
    qd_sr  = qd_m - Lambda dq_s,   qdd_sr = qdd_m - Lambda (qd_s - qd_m)
    s      = qd_s - qd_sr = dqd_s + Lambda dq_s
    v      = -K s + Y_sr theta_hat_s*,   Y_sr = Y_mr(q_s, qd_s, qd_sr, qdd_sr)
    tau_ff = tau_e + C3 (tau_h - tau_e)
    d/dt theta_hat_s* = -Gamma Y_sr^T s

``proposed_frozen``: the proposed law (14)-(21) with ``phi_hat`` frozen at ``phi`` (1: no
dead-zone assumed) and no ``K_s*`` term::

    v = -K s_s + phi E_s + Y_s theta_hat_s,   d/dt theta_hat_s = -Gamma Y_s^T s_eps

In both, ``v`` and ``tau_ff`` are output separately exactly as by
``adaptive_slave_controller``, so the same wiring (``tau_s = DZ(v) + tau_ff``) serves both
schemes and the comparison changes only the law. Defaults reuse Table 2's slave gains
(K = K_s = 10 I, Gamma = Gamma_s = 10 I, C3 = 1), Lambda = Lambda_m = I, and
theta_hat(0) = theta_hat_s*(0) of Section 5.
"""

from __future__ import annotations

from blocks.master_controller import THETA_HAT0, master_signals
from blocks.robot import CORIOLIS_PARAM, Y_mr, Y_s, regressor_times, regressor_transpose_times
from blocks.slave_controller import (
    LAMBDA_S_PAPER,
    LAMBDA_TS_PAPER,
    SLAVE_CONTROLLER_INPUTS,
    check_lambda_pair,
    s_eps_of,
    slave_signals,
)
from cosim.engine.block import SUBSTEPS, ContinuousBlock, Param, Params, Port, State
from cosim.engine.registry import register

VARIANTS = ("slotine_li", "proposed_frozen")


@register("conventional_slave_controller")
class ConventionalSlaveController(ContinuousBlock):
    """Conventional adaptive slave controller (no dead-zone compensation); state
    ``theta_hat`` (kg m^2). See the module docstring for the two ``variant`` laws."""

    derivative_of_inputs_only = True  # the adaptation law depends on the inputs alone

    params = (
        Param(
            "variant", "slotine_li", "'slotine_li' or 'proposed_frozen'", "choice", choices=VARIANTS
        ),
        Param("K", 10.0, "feedback gain diag(K) (N m s/rad)", "vector", size=2),
        Param("Gamma", 10.0, "adaptation gain diag(Gamma)", "vector", size=3),
        Param("Lambda", 1.0, "diag(Lambda) (1/s); slotine_li only", "vector", size=2),
        Param("C3", 1.0, "force-tracking channel C3 (dimensionless)"),
        Param(
            "theta_hat0", list(THETA_HAT0), "initial parameter estimate (kg m^2)", "vector", size=3
        ),
        Param("phi", 1.0, "frozen phi_hat; proposed_frozen only"),
        Param("eps", 0.1, "boundary layer epsilon; proposed_frozen only", minimum=1e-12),
        Param(
            "Lambda_ts",
            [list(r) for r in LAMBDA_TS_PAPER],
            "Lambda_ts (2 x 4); proposed_frozen only",
            "matrix",
        ),
        Param(
            "Lambda_s",
            [list(r) for r in LAMBDA_S_PAPER],
            "Lambda_s (2 x 4); proposed_frozen only",
            "matrix",
        ),
        Param("check_lambda", True, "reject a Lambda_ts, Lambda_s pair violating (15)", "bool"),
        CORIOLIS_PARAM,
        SUBSTEPS,
    )
    inputs = SLAVE_CONTROLLER_INPUTS
    _MOTION = ("q_s", "qd_s", "q_m", "qd_m")
    outputs = (
        Port("v", 2, "command to the dead-zone (N m)", feedthrough=(*_MOTION, "qdd_m")),
        Port("tau_ff", 2, "tau_e + C3 (tau_h - tau_e) (N m)", feedthrough=("tau_h", "tau_e")),
        Port(
            "s", 2, "sliding variable: s (slotine_li) or s_s (proposed_frozen)", feedthrough=_MOTION
        ),
        Port("theta_hat", 3, "parameter estimate (kg m^2)", feedthrough=()),
    )
    states = (State("theta_hat", 3, THETA_HAT0, "parameter estimate (kg m^2)"),)

    def check_params(self, p: Params) -> list[str]:
        if p.variant != "proposed_frozen":
            return []
        return check_lambda_pair(p.Lambda_ts, p.Lambda_s, consistency=p.check_lambda)

    def default_initial(self, s, p):
        return p.theta_hat0

    def _law(self, x, u, p):
        """``(v, s, s_adapt, Yreg)``: command, sliding variable, the s driving the
        adaptation, and the adaptation regressor."""
        q_s, qd_s, q_m, qd_m, qdd_m, _, _ = u
        if p.variant == "slotine_li":
            # roles of (8) swapped: the slave tracks the master
            s, qd_sr, qdd_sr = master_signals(q_s, qd_s, q_m, qd_m, qdd_m, p.Lambda)
            Yreg = Y_mr(q_s, qd_s, qd_sr, qdd_sr, p.coriolis)  # Y_sr
            Yth = regressor_times(Yreg, x)
            v = [-K * si + yt for K, si, yt in zip(p.K, s, Yth)]  # -K s + Y_sr theta_hat
            return v, s, s, Yreg
        _, s_s, E_s = slave_signals(q_s, qd_s, q_m, qd_m, qdd_m, p.Lambda_ts, p.Lambda_s)
        Yreg = Y_s(q_s, qd_s, p.coriolis)
        Yth = regressor_times(Yreg, x)
        phi = p.phi
        v = [
            -K * si + phi * E + yt  # (20) with phi_hat = phi frozen, K_s* = 0
            for K, si, E, yt in zip(p.K, s_s, E_s, Yth)
        ]
        return v, s_s, [s_eps_of(si, p.eps) for si in s_s], Yreg

    def output(self, t, x, u, p):
        tau_h, tau_e = u[5], u[6]
        v, s, _, _ = self._law(x, u, p)
        C3 = p.C3
        tau_ff = [e + C3 * (h - e) for h, e in zip(tau_h, tau_e)]  # (19)
        return (v, tau_ff, s, x[0:3])

    def derivative(self, t, x, u, p):
        _, _, s_adapt, Yreg = self._law(x, u, p)
        Yts = regressor_transpose_times(Yreg, s_adapt)
        return [-G * v for G, v in zip(p.Gamma, Yts)]  # -Gamma Y^T s (cf. 12, 21)
