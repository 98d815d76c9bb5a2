"""Adaptive controller of the slave robot with dead-zone compensation, eqs. (14)-(22).

::

    dx_s   = x_s - x_m = [q_s - q_m; qd_s - qd_m]                       (14)
    s_s    = Lambda_ts dx_s                                             (14)
    E_s    = qdd_m - Lambda_s dx_s                                      (defs. after 18)
    s_eps  = s_s - eps sat(s_s / eps)                                   (16), (17)
    v      = -K_s s_s + phi_hat E_s + Y_s theta_hat_s - K_s* sat(s_s / eps)   (20)
    tau_ff = tau_e + C3 (tau_h - tau_e)                                 (19)
    d/dt theta_hat_s = -Gamma_s Y_s^T s_eps                             (21)
    d/dt phi_hat     = -eta E_s^T s_eps                                 (22)

The plant gets ``tau_s = m v + dz(v) + tau_ff = DZ(v) + tau_ff`` (eq. 19): the block outputs
``v`` (to the dead-zone) and ``tau_ff`` separately, and the wiring decides whether ``tau_ff``
passes through the dead-zone (docs/paper-notes.md).

``E_s_term: regressor`` replaces ``phi_hat E_s + Y_s theta_hat_s`` by
``Y(q_s, qd_s, E_s) theta_hat_s`` (``= phi_hat (M_s E_s + C_s qd_s)`` for the true values), the
term the proof's ``-phi M_s E_s`` actually calls for; ``theta_hat_s`` then adapts with that
regressor and ``phi_hat`` stays constant.

Section 5 / Table 2: Lambda_ts = [[1,1,1,0],[1,1,0,1]], Lambda_s = [[0,0,1,1],[0,0,1,1]],
K_s = 10 I, K_s* = "101" (read as 10 I; 101 I is the alternative), Gamma_s = 10 I, C3 = 1,
eta = 5, eps = 0.1; theta_hat_s*(0) = [0.03128, 0.001445, 0.02097], m_hat(0) = 0.5, and
``theta_s = theta_s* / m``, ``phi = 1 / m``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from blocks.master_controller import THETA_HAT0
from blocks.robot import CORIOLIS_PARAM, Y, Y_s, regressor_times, regressor_transpose_times
from cosim.engine.block import SUBSTEPS, ContinuousBlock, Param, Params, Port, State
from cosim.engine.registry import register
from cosim.engine.symbolic import dot, select

LAMBDA_TS_PAPER = ((1.0, 1.0, 1.0, 0.0), (1.0, 1.0, 0.0, 1.0))  # Section 5
LAMBDA_S_PAPER = ((0.0, 0.0, 1.0, 1.0), (0.0, 0.0, 1.0, 1.0))  # Section 5
THETA_S0_MODES = ("divide_by_m_hat", "as_printed")
E_S_TERMS = ("printed", "regressor")


def sat(s: float, eps: float) -> float:
    """``sat(s / eps)`` of eq. (17) (``eps > 0``)."""
    return select(
        s > eps,
        1.0,  # (17), s > eps
        select(
            s < -eps,
            -1.0,  # (17), s < -eps
            s / eps,  # (17), |s| <= eps
        ),
    )


def s_eps_of(s: float, eps: float) -> float:
    """``s - eps sat(s / eps)`` of eq. (16), exactly 0 inside the boundary layer."""
    return select(
        s > eps,
        s - eps,  # (16), s > eps
        select(
            s < -eps,
            s + eps,  # (16), s < -eps
            0.0,  # (16), |s| <= eps
        ),
    )


def matvec(A: Sequence[Sequence[float]], v: Sequence[float]) -> list[float]:
    return [dot(row, v) for row in A]


def slave_signals(q_s, qd_s, q_m, qd_m, qdd_m, Lambda_ts, Lambda_s):
    """``(dx_s, s_s, E_s)`` of eq. (14) and the definition of ``E_s``."""
    dx_s = [a - b for a, b in zip(q_s, q_m)] + [a - b for a, b in zip(qd_s, qd_m)]  # (14)
    s_s = matvec(Lambda_ts, dx_s)  # (14): s_s = Lambda_ts dx_s
    E_s = [a - b for a, b in zip(qdd_m, matvec(Lambda_s, dx_s))]  # E_s = qdd_m - Lambda_s dx_s
    return dx_s, s_s, E_s


def lambda_s_for(Lambda_ts: Sequence[Sequence[float]]) -> tuple[tuple[float, ...], ...]:
    """The ``Lambda_s`` that makes (15) hold for ``Lambda_ts = [A, I]``: ``[0, A]``."""
    n = len(Lambda_ts)
    return tuple((0.0,) * n + tuple(row[:n]) for row in Lambda_ts)


def check_lambda_pair(Lambda_ts, Lambda_s, n: int = 2, consistency: bool = True) -> list[str]:
    """Problems with the shapes of Lambda_ts, Lambda_s and (if ``consistency``) with eq. (15).

    (15), ``Lambda_ts d/dt dx_s = Lambda_s dx_s + qdd_s - qdd_m`` for every trajectory, holds iff
    ``Lambda_ts = [A, I]`` and ``Lambda_s = [0, A]``.
    """
    problems = []
    for name, L in (("Lambda_ts", Lambda_ts), ("Lambda_s", Lambda_s)):
        if len(L) != n or any(len(r) != 2 * n for r in L):
            problems.append(
                f"parameter '{name}': expected a {n} x {2 * n} matrix, got "
                f"{len(L)} x {len(L[0]) if L else 0}"
            )
    if problems or not consistency:
        return problems
    right = [list(r[n:]) for r in Lambda_ts]
    eye = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    if right != eye:
        problems.append(
            "parameter 'Lambda_ts': its right half (the velocity part) must be the identity "
            f"for eq. (15) to hold, got {right}; or set check_lambda: false"
        )
    elif [list(r) for r in Lambda_s] != [list(r) for r in lambda_s_for(Lambda_ts)]:
        problems.append(
            f"parameter 'Lambda_s': eq. (15) needs Lambda_s = [0, A] = "
            f"{[list(r) for r in lambda_s_for(Lambda_ts)]} for this Lambda_ts = [A, I], got "
            f"{[list(r) for r in Lambda_s]}; or set check_lambda: false"
        )
    return problems


@dataclass(frozen=True)
class StabilityCheck:
    """``eig_min(K_s eps + K_s*) >= alpha/m + beta/(2m)`` (after eq. 20)."""

    lhs: float  # eig_min(K_s eps + K_s*)
    rhs: float  # alpha / m + beta / (2 m)

    @property
    def margin(self) -> float:
        return self.lhs - self.rhs

    @property
    def holds(self) -> bool:
        return self.lhs >= self.rhs


def stability_condition(
    K_s, K_s_star, eps: float, alpha: float, beta: float = 0.0, m: float = 1.0
) -> StabilityCheck:
    """Check the gain condition stated after eq. (20).

    ``K_s``, ``K_s_star``: a number, a diagonal (vector) or a matrix. ``alpha`` bounds
    ``|dz|`` (eq. 5; :func:`blocks.deadzone.dz_bound`), ``beta`` bounds ``||Mdot_s s_eps||``,
    ``m`` is the dead-zone slope. The minimum eigenvalue is that of the symmetric part.
    """
    import numpy as np

    def as_matrix(K):
        K = np.asarray(K, dtype=float)
        return np.diag(K) if K.ndim == 1 else (K * np.eye(2) if K.ndim == 0 else K)

    A = as_matrix(K_s) * eps + as_matrix(K_s_star)
    lhs = float(np.linalg.eigvalsh(0.5 * (A + A.T)).min())  # eig_min(K_s eps + K_s*)
    return StabilityCheck(lhs, alpha / m + beta / (2.0 * m))  # alpha/m + beta/2m


# The inputs of every slave controller (a conventional one is a drop-in replacement).
SLAVE_CONTROLLER_INPUTS = (
    Port("q_s", 2, "slave positions (rad)"),
    Port("qd_s", 2, "slave velocities (rad/s)"),
    Port("q_m", 2, "master positions (rad)"),
    Port("qd_m", 2, "master velocities (rad/s)"),
    Port("qdd_m", 2, "master accelerations (rad/s^2), for E_s"),
    Port("tau_h", 2, "operator torque (N m)", default=0.0),
    Port("tau_e", 2, "environment torque (N m)", default=0.0),
)


@register("adaptive_slave_controller")
class AdaptiveSlaveController(ContinuousBlock):
    """Adaptive slave control law (19)-(20), adaptation laws (21)-(22); states
    ``theta_hat_s`` (estimate of theta_s = theta_s*/m, kg m^2) and ``phi_hat`` (of 1/m).

    ``v`` (N m, to the dead-zone) has feedthrough from the positions, velocities and ``qdd_m``;
    ``tau_ff`` (N m) from ``tau_h``, ``tau_e``.
    """

    derivative_of_inputs_only = True  # the adaptation law depends on the inputs alone

    params = (
        Param("K_s", 10.0, "feedback gain diag(K_s) (N m per unit of s_s)", "vector", size=2),
        Param(
            "K_s_star",
            10.0,
            "robust gain diag(K_s*) (N m); Table 2 prints '101': 10 I assumed, 101 I the "
            "alternative",
            "vector",
            size=2,
        ),
        Param("Gamma_s", 10.0, "adaptation gain diag(Gamma_s)", "vector", size=3),
        Param("C3", 1.0, "force-tracking channel C3 (dimensionless)"),
        Param("eta", 5.0, "dead-zone adaptation gain eta", minimum=0.0),
        Param("eps", 0.1, "boundary-layer width epsilon (units of s_s)", minimum=1e-12),
        Param(
            "Lambda_ts", [list(r) for r in LAMBDA_TS_PAPER], "Lambda_ts (2 x 4) of (14)", "matrix"
        ),
        Param("Lambda_s", [list(r) for r in LAMBDA_S_PAPER], "Lambda_s (2 x 4) of (15)", "matrix"),
        Param("check_lambda", True, "reject a Lambda_ts, Lambda_s pair violating (15)", "bool"),
        Param("theta_s_star_hat0", list(THETA_HAT0), "theta_hat_s*(0) (kg m^2)", "vector", size=3),
        Param(
            "m_hat0",
            0.5,
            "initial dead-zone slope estimate m_hat(0); phi_hat(0) = 1/m_hat0",
            minimum=1e-12,
        ),
        Param(
            "theta_s0_mode",
            "divide_by_m_hat",
            "theta_hat_s(0): 'divide_by_m_hat' (theta_hat_s*(0)/m_hat0) or 'as_printed' "
            "(theta_hat_s*(0))",
            "choice",
            choices=THETA_S0_MODES,
        ),
        Param(
            "E_s_term",
            "printed",
            "'printed': phi_hat E_s + Y_s theta_hat_s (20); 'regressor': "
            "Y(q_s, qd_s, E_s) theta_hat_s",
            "choice",
            choices=E_S_TERMS,
        ),
        CORIOLIS_PARAM,
        SUBSTEPS,
    )
    inputs = SLAVE_CONTROLLER_INPUTS
    _MOTION = ("q_s", "qd_s", "q_m", "qd_m")
    outputs = (
        Port("v", 2, "dead-zone input v (N m), eq. (20)", feedthrough=(*_MOTION, "qdd_m")),
        Port(
            "tau_ff",
            2,
            "tau_e + C3 (tau_h - tau_e) (N m), eq. (19)",
            feedthrough=("tau_h", "tau_e"),
        ),
        Port("s_s", 2, "sliding variable s_s, eq. (14)", feedthrough=_MOTION),
        Port("s_eps", 2, "s_eps, eq. (16)", feedthrough=_MOTION),
        Port("E_s", 2, "E_s = qdd_m - Lambda_s dx_s (rad/s^2)", feedthrough=(*_MOTION, "qdd_m")),
        Port("theta_hat_s", 3, "estimate of theta_s = theta_s*/m (kg m^2)", feedthrough=()),
        Port("phi_hat", 1, "estimate of phi = 1/m", feedthrough=()),
    )
    states = (
        State(
            "theta_hat_s",
            3,
            tuple(th / 0.5 for th in THETA_HAT0),
            "estimate of theta_s = theta_s*/m (kg m^2); default from theta_s_star_hat0, "
            "m_hat0, theta_s0_mode",
        ),
        State("phi_hat", 1, 2.0, "estimate of phi = 1/m (dimensionless); default 1/m_hat0"),
    )

    def check_params(self, p: Params) -> list[str]:
        return check_lambda_pair(p.Lambda_ts, p.Lambda_s, consistency=p.check_lambda)

    def default_initial(self, s, p):
        if s.name == "phi_hat":
            return 1.0 / p.m_hat0  # phi_hat(0) = 1 / m_hat(0)
        if p.theta_s0_mode == "divide_by_m_hat":
            return [th / p.m_hat0 for th in p.theta_s_star_hat0]  # theta_s = theta_s*/m
        return p.theta_s_star_hat0

    def _signals(self, x, u, p):
        q_s, qd_s, q_m, qd_m, qdd_m, _, _ = u
        _, s_s, E_s = slave_signals(q_s, qd_s, q_m, qd_m, qdd_m, p.Lambda_ts, p.Lambda_s)
        if p.E_s_term == "printed":
            Yreg = Y_s(q_s, qd_s, p.coriolis)  # Y_s = Y_s1 (Appendix)
        else:
            Yreg = Y(q_s, qd_s, E_s, p.coriolis)  # Y theta = M_s E_s + C_s qd_s
        return s_s, E_s, Yreg

    def output(self, t, x, u, p):
        tau_h, tau_e = u[5], u[6]
        s_s, E_s, Yreg = self._signals(x, u, p)
        eps = p.eps
        phi = x[3] if p.E_s_term == "printed" else 0.0  # 'regressor': E_s is inside Yreg
        Yth = regressor_times(Yreg, x[0:3])  # Y_s theta_hat_s
        v = [
            -K * s + phi * E + yt - Ks * sat(s, eps)  # (20)
            for K, Ks, s, E, yt in zip(p.K_s, p.K_s_star, s_s, E_s, Yth)
        ]
        C3 = p.C3
        tau_ff = [e + C3 * (h - e) for h, e in zip(tau_h, tau_e)]  # (19): tau_e + C3 (h - e)
        s_eps = [s_eps_of(s, eps) for s in s_s]  # (16)
        return (v, tau_ff, s_s, s_eps, E_s, x[0:3], x[3:4])

    def derivative(self, t, x, u, p):
        s_s, E_s, Yreg = self._signals(x, u, p)
        s_eps = [s_eps_of(s, p.eps) for s in s_s]  # (16)
        Yts = regressor_transpose_times(Yreg, s_eps)
        dtheta = [-G * v for G, v in zip(p.Gamma_s, Yts)]  # (21)
        if p.E_s_term == "printed":
            dphi = -p.eta * (E_s[0] * s_eps[0] + E_s[1] * s_eps[1])  # (22)
        else:
            dphi = 0.0  # 'regressor': phi is absorbed in theta_s
        return [*dtheta, dphi]
