"""Second-order LTI operator and environment models (Section 5, Table 1).

Per joint, with the impedance ``Z(s) = m s^2 + b s + k`` acting on ``q - x_rest``::

    operator:     tau_h = tau_h* - (m_h qdd_m + b_h qd_m + k_h (q_m - x_rest))
    environment:  tau_e = tau_e* + (m_e qdd_s + b_e qd_s + k_e (q_s - x_rest))

so that the master (eq. 1, ``+ tau_h``) is pushed back by the hand's impedance and the slave
(eq. 2, ``- tau_e``) is resisted by the environment's. Table 1 gives the values in linear units
(kg, N s/m, N/m); applied per joint they act as kg m^2, N m s/rad and N m/rad.

The block is static: ``q``, ``qd``, ``qdd`` come from the robot it touches. ``mass_term``
"acceleration" uses the ``qdd`` input (a feedthrough path: robot.qdd -> tau -> robot.qdd is an
algebraic loop the engine must solve or break); "none" drops the ``m qdd`` term, which is also
what a force sensor that does not see the hand's inertia would measure. :func:`impedance_tf`
gives ``Z(s)`` as a python-control transfer function for frequency-domain checks.
"""

from __future__ import annotations

from cosim.engine.block import Param, Params, Port, StaticBlock
from cosim.engine.registry import register

TABLE1_OPERATOR = {"m": 0.2, "b": 50.0, "k": 1000.0}  # m_h, b_h, k_h (Table 1)
TABLE1_ENVIRONMENT = {"m": 0.1, "b": 20.0, "k": 1000.0}  # m_e, b_e, k_e (Table 1)
ROLES = ("operator", "environment")
MASS_TERMS = ("acceleration", "none")


def impedance_tf(m: float, b: float, k: float):
    """``Z(s) = m s^2 + b s + k`` as a ``control.TransferFunction`` (improper: torque per
    position). python-control is imported here, not at module import, to keep the block
    library light."""
    import control

    return control.tf([m, b, k], [1.0])


def admittance_ss(m: float, b: float, k: float):
    """``1 / Z(s)`` (position per torque) as a ``control.StateSpace``; needs ``m > 0``."""
    import control

    return control.ss(control.tf([1.0], [m, b, k]))


class _ImpedanceBase(StaticBlock):
    """Shared maths; the registered types differ only in their defaults."""

    _defaults: dict = TABLE1_OPERATOR
    _role: str = "operator"

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        d, role = cls._defaults, cls._role
        cls.params = (
            Param("n", 2, "number of joints", "int", minimum=1),
            Param(
                "role",
                role,
                "'operator': tau = tau* - Z(q); 'environment': tau = tau* + Z(q)",
                "choice",
                choices=ROLES,
            ),
            Param("m", d["m"], "inertia per joint (kg m^2; Table 1 'kg')", "vector", size="n"),
            Param(
                "b", d["b"], "damping per joint (N m s/rad; Table 1 'N s/m')", "vector", size="n"
            ),
            Param("k", d["k"], "stiffness per joint (N m/rad; Table 1 'N/m')", "vector", size="n"),
            Param("x_rest", 0.0, "spring rest position per joint (rad)", "vector", size="n"),
            Param(
                "mass_term",
                "acceleration",
                "'acceleration': include m qdd (feedthrough from qdd); 'none': drop it",
                "choice",
                choices=MASS_TERMS,
            ),
        )

    inputs = (
        Port("q", "n", "joint positions of the robot touched (rad)"),
        Port("qd", "n", "joint velocities (rad/s)"),
        Port(
            "qdd",
            "n",
            "joint accelerations (rad/s^2); used if mass_term is 'acceleration'",
            default=0.0,
        ),
        Port("tau_star", "n", "exogenous torque tau_h* or tau_e* (N m)", default=0.0),
    )
    outputs = (Port("tau", "n", "interaction torque tau_h or tau_e (N m)"),)

    def check_params(self, p: Params) -> list[str]:
        bad = [
            f"{name}[{i}] = {v:g}"
            for name in ("m", "b", "k")
            for i, v in enumerate(getattr(p, name))
            if v < 0.0
        ]
        if bad:
            return [
                "parameters 'm', 'b', 'k' must be non-negative (a passive impedance), got "
                + ", ".join(bad)
            ]
        return []

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        sign = -1.0 if p.role == "operator" else 1.0  # tau = tau* -/+ Z(q)
        m_eff = p.m if p.mass_term == "acceleration" else (0.0,) * len(p.m)
        return p.replace(sign=sign, m_eff=m_eff), problems

    def configure(self, name, p, base_dir):
        ft = (
            ("q", "qd", "qdd", "tau_star")
            if p.mass_term == "acceleration"
            else ("q", "qd", "tau_star")
        )
        self.outputs = (
            Port("tau", "n", "interaction torque tau_h or tau_e (N m)", feedthrough=ft),
        )
        return []

    def output(self, t, x, u, p):
        q, qd, qdd, tau_star = u
        sg = p.sign
        return (
            [
                ts + sg * (m * a + b * v + k * (qi - xr))  # tau* -/+ (m qdd + b qd + k dq)
                for ts, m, b, k, xr, qi, v, a in zip(
                    tau_star, p.m_eff, p.b, p.k, p.x_rest, q, qd, qdd
                )
            ],
        )


@register("impedance")
class Impedance(_ImpedanceBase):
    """Operator or environment impedance ``tau = tau* -/+ (m qdd + b qd + k (q - x_rest))``.

    ``role`` chooses the sign; defaults are the operator's Table 1 values (m_h, b_h, k_h).
    """


@register("operator_impedance")
class OperatorImpedance(_ImpedanceBase):
    """Operator's hand, ``tau_h = tau_h* - Z_h(q_m)``; Table 1: m_h 0.2, b_h 50, k_h 1000."""


@register("environment_impedance")
class EnvironmentImpedance(_ImpedanceBase):
    """Environment, ``tau_e = tau_e* + Z_e(q_s)``; Table 1: m_e 0.1, b_e 20, k_e 1000."""

    _defaults = TABLE1_ENVIRONMENT
    _role = "environment"
