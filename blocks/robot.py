"""The 2-DOF planar rehabilitation robot of Section 5 and the Appendix, and its regressors.

Dynamics (eqs. 1-2 without gravity, plus optional viscous friction ``b``)::

    M(q) q'' + C(q, q') q' + b o q' = tau + ext_sign * tau_ext

with ``ext_sign = +1`` for the master (eq. 1: ``+ tau_h``) and ``-1`` for the slave
(eq. 2: ``- tau_e``). With ``s = sin(q1 - q2)``, ``c = cos(q1 - q2)`` and ``g = alpha2 / 2``::

    M = [[alpha1, -g s], [-g s, alpha3]]                        (Section 5, Appendix)
    C = [[0, g c qd2], [-g c qd1, 0]]      "derived" (Christoffel symbols of M)
    C = [[0, g s qd2], [ g s qd1, 0]]      "printed" (Section 5 / Appendix as printed)

Only the derived ``C`` makes ``Mdot - 2C`` skew-symmetric (Property 2); see
docs/paper-notes.md. The parameter vector is ``theta = [alpha1, alpha2, alpha3]`` (kg m^2) and
the regressors satisfy (Property 1, Appendix)::

    Y(q, qd, qdd) theta          = M(q) qdd + C(q, qd) qd
    Y_mr(q, qd, qd_r, qdd_r) theta = M(q) qdd_r + C(q, qd) qd_r      (eq. 10)
    Y_s(q, qd) theta             = C(q, qd) qd                        (Y_s1; Y_s2 = 0, no gravity)

Units: q in rad, qd in rad/s, qdd in rad/s^2, torques in N m, alpha in kg m^2.

The arithmetic of :class:`Robot2DOF` is fixed (the C FMU in fmus/ implements the same
expressions and must agree to 1e-9): do not reorder it casually.
"""

from __future__ import annotations

from collections.abc import Sequence

from cosim.engine.block import SUBSTEPS, ContinuousBlock, Param, Params, Port, State
from cosim.engine.registry import register
from cosim.engine.symbolic import cos, sin  # math's, and traceable (cosim.compiled.generator)

ALPHA_PAPER = (0.06256, 0.00289, 0.04194)  # Section 5: alpha1, alpha2, alpha3 (kg m^2)
CORIOLIS_VARIANTS = ("derived", "printed")

Matrix2 = tuple[tuple[float, float], tuple[float, float]]
Regressor = tuple[tuple[float, float, float], tuple[float, float, float]]


def mass_matrix(q: Sequence[float], alpha: Sequence[float]) -> Matrix2:
    """Inertia matrix M(q) (kg m^2) of Section 5; ``alpha = (alpha1, alpha2, alpha3)``."""
    a1, a2, a3 = alpha
    m12 = -0.5 * a2 * sin(q[0] - q[1])  # M12 = M21 = -alpha2/2 sin(q1 - q2)
    return ((a1, m12), (m12, a3))


def coriolis_matrix(
    q: Sequence[float], qd: Sequence[float], alpha: Sequence[float], variant: str = "derived"
) -> Matrix2:
    """Coriolis/centrifugal matrix C(q, qd) (kg m^2/s); ``variant`` "derived" or "printed"."""
    g = 0.5 * alpha[1]
    d = q[0] - q[1]
    if variant == "derived":
        c = cos(d)
        return ((0.0, g * c * qd[1]), (-g * c * qd[0], 0.0))  # Christoffel symbols of M
    if variant == "printed":
        s = sin(d)
        return ((0.0, g * s * qd[1]), (g * s * qd[0], 0.0))  # Section 5 / Appendix as printed
    raise ValueError(f"coriolis variant must be one of {CORIOLIS_VARIANTS}, got {variant!r}")


def Y_mr(
    q: Sequence[float],
    qd: Sequence[float],
    qd_r: Sequence[float],
    qdd_r: Sequence[float],
    variant: str = "derived",
) -> Regressor:
    """Regressor with ``Y_mr theta = M(q) qdd_r + C(q, qd) qd_r`` (eq. 10, Appendix).

    "printed" gives the Appendix's ``Y_mr``; "derived" the same with the derived ``C``.
    """
    d = q[0] - q[1]
    s = sin(d)
    if variant == "derived":
        c = cos(d)
        y12 = 0.5 * (c * qd[1] * qd_r[1] - s * qdd_r[1])  # alpha2 column, row 1
        y22 = -0.5 * (c * qd[0] * qd_r[0] + s * qdd_r[0])  # alpha2 column, row 2
    elif variant == "printed":
        y12 = 0.5 * s * (qd[1] * qd_r[1] - qdd_r[1])  # Appendix Y_mr, row 1
        y22 = 0.5 * s * (qd[0] * qd_r[0] - qdd_r[0])  # Appendix Y_mr, row 2
    else:
        raise ValueError(f"coriolis variant must be one of {CORIOLIS_VARIANTS}, got {variant!r}")
    return ((qdd_r[0], y12, 0.0), (0.0, y22, qdd_r[1]))


def Y(
    q: Sequence[float], qd: Sequence[float], qdd: Sequence[float], variant: str = "derived"
) -> Regressor:
    """Dynamic regressor with ``Y theta = M(q) qdd + C(q, qd) qd`` (Property 1, Appendix Y_m)."""
    return Y_mr(q, qd, qd, qdd, variant)  # Y(q, qd, qdd) = Y_mr(q, qd, qd, qdd)


def Y_s(q: Sequence[float], qd: Sequence[float], variant: str = "derived") -> Regressor:
    """Slave regressor with ``Y_s theta = C(q, qd) qd`` (eq. 7, Appendix Y_s = Y_s1)."""
    return Y_mr(q, qd, qd, (0.0, 0.0), variant)  # no inertial part; Y_s2 = 0 (no gravity)


def regressor_times(Yr: Regressor, theta: Sequence[float]) -> list[float]:
    """``Y theta`` (2-vector)."""
    return [r[0] * theta[0] + r[1] * theta[1] + r[2] * theta[2] for r in Yr]


def regressor_transpose_times(Yr: Regressor, s: Sequence[float]) -> list[float]:
    """``Y^T s`` (3-vector)."""
    r1, r2 = Yr
    return [r1[j] * s[0] + r2[j] * s[1] for j in range(3)]


def kinetic_energy(q: Sequence[float], qd: Sequence[float], alpha: Sequence[float]) -> float:
    """``1/2 qd^T M(q) qd`` (J)."""
    (m11, m12), (_, m22) = mass_matrix(q, alpha)
    return 0.5 * (m11 * qd[0] * qd[0] + 2.0 * m12 * qd[0] * qd[1] + m22 * qd[1] * qd[1])


def check_alpha(alpha1: float, alpha2: float, alpha3: float) -> list[str]:
    """Problems with inertia parameters: M(q) must be positive definite for every q."""
    if alpha1 <= 0.0 or alpha3 <= 0.0:
        return [f"parameters 'alpha1', 'alpha3' must be positive, got {alpha1!r}, {alpha3!r}"]
    if alpha1 * alpha3 <= (0.5 * alpha2) ** 2:
        return [
            f"inertia parameters make M(q) singular for some q: need alpha1*alpha3 > "
            f"(alpha2/2)^2, got {alpha1 * alpha3:.6g} <= {(0.5 * alpha2) ** 2:.6g}"
        ]
    return []


def alpha_params() -> tuple[Param, Param, Param]:
    return (
        Param("alpha1", ALPHA_PAPER[0], "inertia parameter alpha_1 (kg m^2)"),
        Param("alpha2", ALPHA_PAPER[1], "inertia parameter alpha_2 (kg m^2)"),
        Param("alpha3", ALPHA_PAPER[2], "inertia parameter alpha_3 (kg m^2)"),
    )


CORIOLIS_PARAM = Param(
    "coriolis",
    "derived",
    "Coriolis matrix: 'derived' (Christoffel symbols, Mdot - 2C skew) or 'printed' (paper)",
    "choice",
    choices=CORIOLIS_VARIANTS,
)


@register("robot2dof")
class Robot2DOF(ContinuousBlock):
    """2-DOF planar rehabilitation robot, eqs. (1)/(2) with M, C of Section 5 (no gravity).

    ``M(q) q'' + C(q, q') q' + b o q' = tau + ext_sign * tau_ext``; ``ext_sign`` +1 for the
    master (eq. 1, ``tau_ext = tau_h``), -1 for the slave (eq. 2, ``tau_ext = tau_e``).
    Outputs ``q`` (rad) and ``qd`` (rad/s) depend on the state only; ``qdd`` (rad/s^2) has
    feedthrough from ``tau`` and ``tau_ext``.
    """

    params = (
        *alpha_params(),
        Param("b", 0.0, "viscous friction per joint (N m s/rad)", "vector", size=2),
        Param("ext_sign", 1.0, "sign of tau_ext: +1 master (eq. 1), -1 slave (eq. 2)"),
        CORIOLIS_PARAM,
        SUBSTEPS,
    )
    inputs = (
        Port("tau", 2, "actuator torque tau_m or tau_s (N m)"),
        Port("tau_ext", 2, "external torque: tau_h (master) or tau_e (slave) (N m)", default=0.0),
    )
    outputs = (
        Port("q", 2, "joint positions (rad)", feedthrough=()),
        Port("qd", 2, "joint velocities (rad/s)", feedthrough=()),
        Port("qdd", 2, "joint accelerations (rad/s^2)", feedthrough=("tau", "tau_ext")),
    )
    states = (
        State("q", 2, 0.0, "joint positions (rad)"),
        State("qd", 2, 0.0, "joint velocities (rad/s)"),
    )

    def check_params(self, p: Params) -> list[str]:
        return check_alpha(p.alpha1, p.alpha2, p.alpha3)

    def _qdd(self, x: Sequence[float], u: Sequence[Sequence[float]], p: Params) -> list[float]:
        q1, q2, qd1, qd2 = x
        tau, tau_ext = u
        d = q1 - q2
        s = sin(d)
        c = cos(d)
        g = 0.5 * p.alpha2
        if p.coriolis == "derived":
            C12 = g * c * qd2  # derived C, entry (1,2)
            C21 = -g * c * qd1  # derived C, entry (2,1)
        else:
            C12 = g * s * qd2  # printed C, entry (1,2)
            C21 = g * s * qd1  # printed C, entry (2,1)
        es = p.ext_sign
        b = p.b
        rhs1 = tau[0] + es * tau_ext[0] - C12 * qd2 - b[0] * qd1  # tau + ext tau_ext - C qd - b qd
        rhs2 = tau[1] + es * tau_ext[1] - C21 * qd1 - b[1] * qd2
        m12 = -g * s  # M12 = M21
        det = p.alpha1 * p.alpha3 - (g * s) * (g * s)  # det M
        qdd1 = (p.alpha3 * rhs1 - m12 * rhs2) / det  # M^-1 rhs, row 1
        qdd2 = (-m12 * rhs1 + p.alpha1 * rhs2) / det  # M^-1 rhs, row 2
        return [qdd1, qdd2]

    def output(self, t, x, u, p):
        return (x[0:2], x[2:4], self._qdd(x, u, p))

    def derivative(self, t, x, u, p):
        qdd1, qdd2 = self._qdd(x, u, p)
        return [x[2], x[3], qdd1, qdd2]
