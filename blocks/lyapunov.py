"""The Lyapunov function candidate of Theorem 1, eq. (27), as a function and a static block.

::

    V = 1/2 C3/C2 [ s_m^T M_m(q_m) s_m + dtheta_m^T Gamma_m^-1 dtheta_m ]
      + 1/2 [ 1/m s_eps^T M_s(q_s) s_eps + dtheta_s^T Gamma_s^-1 dtheta_s + 1/eta dphi^2 ]  (27)

with ``dtheta_m = theta_hat_m - theta_m``, ``dtheta_s = theta_hat_s - theta_s``,
``theta_s = theta_s* / m``, ``dphi = phi_hat - 1/m``. The true values (robot inertia
parameters, dead-zone slope ``m``) are parameters: V is an analysis signal, not something a
controller could compute. ``V_m`` and ``V_s`` are the two brackets (with their factors).
"""

from __future__ import annotations

from collections.abc import Sequence

from blocks.robot import ALPHA_PAPER, mass_matrix
from cosim.engine.block import Param, Port, StaticBlock
from cosim.engine.registry import register
from cosim.engine.symbolic import total


def _quad(M, s) -> float:
    return total(M[i][j] * s[i] * s[j] for i in range(2) for j in range(2))  # s^T M s


def lyapunov_terms(
    *,
    s_m: Sequence[float],
    q_m: Sequence[float],
    theta_hat_m: Sequence[float],
    s_eps: Sequence[float],
    q_s: Sequence[float],
    theta_hat_s: Sequence[float],
    phi_hat: float,
    theta_m: Sequence[float] = ALPHA_PAPER,
    theta_s_star: Sequence[float] = ALPHA_PAPER,
    m: float = 1.0,
    Gamma_m: Sequence[float] = (0.1, 0.1, 0.1),
    Gamma_s: Sequence[float] = (10.0, 10.0, 10.0),
    eta: float = 5.0,
    C2: float = 1.0,
    C3: float = 1.0,
) -> tuple[float, float]:
    """``(V_m, V_s)`` of eq. (27), ``V = V_m + V_s``; Gammas are diagonals."""
    dth_m = [a - b for a, b in zip(theta_hat_m, theta_m)]  # dtheta_m = theta_hat_m - theta_m
    dth_s = [a - b / m for a, b in zip(theta_hat_s, theta_s_star)]  # theta_s = theta_s*/m
    dphi = phi_hat - 1.0 / m  # dphi = phi_hat - phi, phi = 1/m
    V_m = (
        0.5
        * C3
        / C2
        * (_quad(mass_matrix(q_m, theta_m), s_m) + total(d * d / g for d, g in zip(dth_m, Gamma_m)))
    )  # (27), master
    V_s = 0.5 * (
        _quad(mass_matrix(q_s, theta_s_star), s_eps) / m
        + total(d * d / g for d, g in zip(dth_s, Gamma_s))
        + dphi * dphi / eta
    )  # (27), slave
    return V_m, V_s


@register("lyapunov")
class Lyapunov(StaticBlock):
    """``V`` of eq. (27) from the controllers' signals and states (analysis only)."""

    params = (
        Param(
            "theta_m",
            list(ALPHA_PAPER),
            "true master [alpha1, alpha2, alpha3] (kg m^2)",
            "vector",
            size=3,
        ),
        Param("theta_s_star", list(ALPHA_PAPER), "true slave theta_s* (kg m^2)", "vector", size=3),
        Param("m", 1.0, "true dead-zone slope m", minimum=1e-12),
        Param("Gamma_m", 0.1, "diag(Gamma_m) of the master controller", "vector", size=3),
        Param("Gamma_s", 10.0, "diag(Gamma_s) of the slave controller", "vector", size=3),
        Param("eta", 5.0, "eta of the slave controller", minimum=1e-12),
        Param("C2", 1.0, "C2", minimum=1e-12),
        Param("C3", 1.0, "C3"),
    )
    inputs = (
        Port("s_m", 2, "master controller's s_m (rad/s)"),
        Port("q_m", 2, "master positions (rad)"),
        Port("theta_hat_m", 3, "master estimate (kg m^2)"),
        Port("s_eps", 2, "slave controller's s_eps"),
        Port("q_s", 2, "slave positions (rad)"),
        Port("theta_hat_s", 3, "slave estimate of theta_s (kg m^2)"),
        Port("phi_hat", 1, "slave estimate of phi"),
    )
    outputs = (
        Port("V", 1, "V of eq. (27) (J)"),
        Port("V_m", 1, "master part of V (J)"),
        Port("V_s", 1, "slave part of V (J)"),
    )

    def output(self, t, x, u, p):
        s_m, q_m, th_m, s_eps, q_s, th_s, phi = u
        V_m, V_s = lyapunov_terms(
            s_m=s_m,
            q_m=q_m,
            theta_hat_m=th_m,
            s_eps=s_eps,
            q_s=q_s,
            theta_hat_s=th_s,
            phi_hat=phi[0],
            theta_m=p.theta_m,
            theta_s_star=p.theta_s_star,
            m=p.m,
            Gamma_m=p.Gamma_m,
            Gamma_s=p.Gamma_s,
            eta=p.eta,
            C2=p.C2,
            C3=p.C3,
        )
        return ((V_m + V_s,), (V_m,), (V_s,))
