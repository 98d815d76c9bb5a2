"""The paper's adaptive laws, eqs. (8)-(12) and (14)-(22), for a robot of any number of joints.

The control and adaptation laws are those of :mod:`blocks.master_controller` and
:mod:`blocks.slave_controller` (same equations, same parameter names); what changes is where the
regressor comes from, the parameter ``robot``:

* ``paper2dof``: the Section 5 arm of :mod:`blocks.robot`, 3 parameters
  ``theta = [alpha1, alpha2, alpha3]`` (kg m^2), its ``Y_mr`` of the Appendix (``coriolis``
  "derived" or "printed"). With it these blocks are the 2-DOF paper blocks, operation for
  operation (the same results, bit for bit: tests/blocks/test_adaptive_ndof.py);
* a URDF file (beside the scenario, else under the shipped ``scenarios/``, as
  ``urdf_robot``'s ``urdf``): ``n`` joints, ``p = 10 n``
  parameters (:mod:`blocks.urdf.regressor`: per body ``m, m c, I`` about the body frame's
  origin), the Slotine-Li regressor ``Y(q, qd, qd_r, qdd_r)`` with Christoffel's ``C`` (``form``)
  and gravity (``gravity``, so ``Y_s = Y_s1 + Y_s2`` of eq. 7 holds gravity's part too).

Master (eqs. 8, 11, 12)::

    qd_mr  = qd_s - Lambda_m (q_m - q_s),  qdd_mr = qdd_s - Lambda_m (qd_m - qd_s)       (8)
    s_m    = qd_m - qd_mr                                                               (8)
    tau_m  = -K_m s_m + Y_mr theta_hat_m + C2 (tau_h - tau_e) - tau_h                  (11)
    d/dt theta_hat_m = -Gamma_m Y_mr^T s_m                                             (12)

Slave (eqs. 14-22; ``Lambda_ts = [A, I]``, ``Lambda_s = [0, A]``, ``A = diag(Lambda)`` unless
``Lambda_ts``/``Lambda_s`` are given)::

    s_s = Lambda_ts dx_s,  E_s = qdd_m - Lambda_s dx_s,  s_eps = s_s - eps sat(s_s/eps)   (14-17)
    v   = -K_s s_s + phi_hat E_s + Y_s theta_hat_s - K_s* sat(s_s / eps)               (20)
    tau_ff = tau_e + C3 (tau_h - tau_e)                                                 (19)
    d/dt theta_hat_s = -Gamma_s Y_s^T s_eps,  d/dt phi_hat = -eta E_s^T s_eps          (21), (22)

with ``Y_s theta = Y(q_s, qd_s, qd_s, 0) theta = C(q_s, qd_s) qd_s + g(q_s)``; the per-joint
dead-zone and its compensation are the ``deadzone`` block (``n`` joints) on ``v``, as in Fig. 2.
Gains are diagonals (a number is broadcast to ``n`` or ``p``). ``theta_hat0`` /
``theta_s_star_hat0`` default to half the nominal parameters (Section 5: ``theta_hat(0) =
alpha / 2``; the URDF's own inertias for a URDF), ``theta_hat_s(0) = theta_hat_s*(0) / m_hat0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

from blocks.master_controller import ADAPTATION_REGRESSORS, THETA_HAT0, master_signals
from blocks.robot import ALPHA_PAPER, CORIOLIS_PARAM, Y_mr
from blocks.robot import regressor_times as paper_times
from blocks.robot import regressor_transpose_times as paper_transpose_times
from blocks.slave_controller import (
    E_S_TERMS,
    THETA_S0_MODES,
    check_lambda_pair,
    lambda_s_for,
    s_eps_of,
    sat,
    slave_signals,
)
from blocks.urdf import regressor as urdf_regressor
from cosim.engine.block import SUBSTEPS, ContinuousBlock, Param, Params, Port, State
from cosim.engine.registry import register

PAPER = "paper2dof"


class PaperRegressor:
    """The Section 5 arm's ``Y_mr`` (:mod:`blocks.robot`): ``n = 2``, ``p = 3``."""

    n, p = 2, 3
    sha256 = ""

    def __init__(self, coriolis: str):
        self.coriolis = coriolis
        self.nominal = list(ALPHA_PAPER)
        self.theta_hat0 = list(THETA_HAT0)  # Section 5: alpha / 2

    def times(self, q, qd, qd_r, qdd_r, theta) -> list[Any]:
        """``Y_mr(q, qd, qd_r, qdd_r) theta`` (N m)."""
        return paper_times(Y_mr(q, qd, qd_r, qdd_r, self.coriolis), theta)

    def transpose_times(self, q, qd, qd_r, qdd_r, s) -> list[Any]:
        """``Y_mr(q, qd, qd_r, qdd_r)^T s``."""
        return paper_transpose_times(Y_mr(q, qd, qd_r, qdd_r, self.coriolis), s)


class UrdfRegressor:
    """A URDF robot's Slotine-Li regressor (:mod:`blocks.urdf.regressor`): ``p = 10 n``."""

    def __init__(self, path: str, gravity: Sequence[float], form: str):
        from blocks.urdf.model import load_model

        self.model = load_model(path)
        self.n = self.model.n
        self.p = urdf_regressor.PER_BODY * self.n
        self.sha256 = self.model.sha256
        self.gravity = tuple(gravity)
        self.form = form
        self.nominal = urdf_regressor.model_parameters(self.model)
        self.theta_hat0 = [0.5 * th for th in self.nominal]  # Section 5's choice, alpha / 2

    def times(self, q, qd, qd_r, qdd_r, theta) -> list[Any]:
        return urdf_regressor.regressor_times(
            self.model, q, qd, qd_r, qdd_r, theta, self.gravity, self.form
        )

    def transpose_times(self, q, qd, qd_r, qdd_r, s) -> list[Any]:
        return urdf_regressor.regressor_transpose_times(
            self.model, q, qd, qd_r, qdd_r, s, self.gravity, self.form
        )


def robot_params() -> tuple[Param, ...]:
    return (
        Param(
            "robot",
            PAPER,
            "'paper2dof' (the Section 5 arm, 3 parameters) or a URDF file (relative to the "
            "scenario's folder; 10 parameters per body)",
            "str",
        ),
        Param(
            "gravity", [0.0, 0.0, -9.81], "gravity in the URDF root frame (m/s^2)", "vector", size=3
        ),
        Param(
            "form",
            "christoffel",
            "URDF regressor's C: 'christoffel' (Christoffel symbols) or 'niemeyer_slotine'",
            "choice",
            choices=urdf_regressor.FORMS,
        ),
        CORIOLIS_PARAM,
    )


def load_regressor(p: Params, base_dir: str) -> tuple[Any, list[str]]:
    """The regressor the ``robot`` parameter names, or the problems with it."""
    from blocks.urdf.parse import UrdfError
    from blocks.urdf_robot import resolve_urdf

    if p.robot == PAPER:
        if p.form != "christoffel":
            return None, ["parameter 'form' applies to a URDF robot; 'paper2dof' uses 'coriolis'"]
        return PaperRegressor(p.coriolis), []
    if p.coriolis != "derived":
        return None, [
            "parameter 'coriolis' applies to robot 'paper2dof'; a URDF robot's C is set by 'form'"
        ]
    if not p.robot.endswith(".urdf"):
        return None, [f"parameter 'robot': expected 'paper2dof' or a .urdf file, got {p.robot!r}"]
    try:
        return UrdfRegressor(resolve_urdf(p.robot, base_dir), p.gravity, p.form), []
    except UrdfError as e:
        return None, [f"parameter 'robot': {e}"]


def broadcast(v: Sequence[Any], n: int) -> Sequence[Any]:
    """A diagonal given as one number (broadcast) or ``n`` numbers."""
    return tuple(v) * n if len(v) == 1 else v


def size_problems(p: Params, sizes: dict[str, int]) -> list[str]:
    return [
        f"parameter '{name}': expected 1 or {n} numbers, got {len(getattr(p, name))}"
        for name, n in sizes.items()
        if len(getattr(p, name)) not in (1, n)
    ]


def ports(spec: Sequence[tuple], n: int, p: int) -> tuple[Port, ...]:
    """Ports of sizes ``'n'``/``'p'`` with the numbers of this robot."""
    out = []
    for name, size, *rest in spec:
        kw = rest[1] if len(rest) > 1 else {}
        out.append(Port(name, {"n": n, "p": p}.get(size, size), rest[0], **kw))
    return tuple(out)


class _NdofController(ContinuousBlock):
    """Shared: the regressor from ``robot``, the ports sized from it, the model's hash in the
    key of the generated program (a URDF edited between two runs gives a new program)."""

    derivative_of_inputs_only = True  # the adaptation laws depend on the inputs alone
    _inputs: tuple = ()
    _outputs: tuple = ()
    _states: tuple = ()
    _sizes: ClassVar[dict[str, str]] = {}

    def configure(self, name, p, base_dir):
        reg, problems = load_regressor(p, base_dir)
        if problems:
            return problems
        problems = size_problems(
            p, {k: (reg.n if v == "n" else reg.p) for k, v in self._sizes.items()}
        )
        if problems:
            return problems
        self.reg = reg
        if isinstance(reg, UrdfRegressor):
            self.info = reg.model  # info.path: hashed into a sweep's run key
        self.inputs = ports(self._inputs, reg.n, reg.p)
        self.outputs = ports(self._outputs, reg.n, reg.p)
        self.states = tuple(
            State(s, {"n": reg.n, "p": reg.p}.get(k, k), 0.0, doc) for s, k, doc in self._states
        )
        return self.more_checks(p, reg)

    def more_checks(self, p: Params, reg: Any) -> list[str]:
        return []

    def key_params(self, p: Params) -> dict[str, Any]:
        return {**p.as_dict(), "_robot_sha256": self.reg.sha256}


_M = {"feedthrough": ("q_m", "qd_m", "q_s", "qd_s")}


@register("adaptive_master_ndof")
class AdaptiveMasterNdof(_NdofController):
    """Adaptive master control law (11), adaptation law (12), for the robot ``robot``; state
    ``theta_hat_m`` (p). Ports as ``adaptive_master_controller``'s, of size ``n``."""

    params = (
        *robot_params(),
        Param("K_m", 0.01, "feedback gain diag(K_m) (N m s/rad), 1 or n numbers", "vector"),
        Param("Gamma_m", 0.1, "adaptation gain diag(Gamma_m), 1 or p numbers", "vector"),
        Param("Lambda_m", 1.0, "diag(Lambda_m) (1/s), 1 or n numbers", "vector"),
        Param("C2", 1.0, "force-tracking channel C2 (dimensionless)"),
        Param(
            "adaptation_regressor",
            "Y_mr",
            "regressor in (12): 'Y_mr' (what the proof needs) or 'Y_m' (as printed)",
            "choice",
            choices=ADAPTATION_REGRESSORS,
        ),
        Param("theta_hat0", [], "theta_hat_m(0) (p numbers; empty: half the nominal)", "vector"),
        SUBSTEPS,
    )
    _sizes: ClassVar[dict[str, str]] = {"K_m": "n", "Lambda_m": "n", "Gamma_m": "p"}
    _inputs = (
        ("q_m", "n", "master positions (rad)"),
        ("qd_m", "n", "master velocities (rad/s)"),
        ("q_s", "n", "slave positions (rad)"),
        ("qd_s", "n", "slave velocities (rad/s)"),
        ("qdd_s", "n", "slave accelerations (rad/s^2), for qdd_mr"),
        ("tau_h", "n", "operator torque (N m)", {"default": 0.0}),
        ("tau_e", "n", "environment torque (N m)", {"default": 0.0}),
        ("qdd_m", "n", "master accelerations (rad/s^2); only for Y_m", {"default": 0.0}),
    )
    _outputs = (
        ("tau_m", "n", "master control torque (N m), eq. (11)",
         {"feedthrough": ("q_m", "qd_m", "q_s", "qd_s", "qdd_s", "tau_h", "tau_e")}),
        ("s_m", "n", "virtual velocity error s_m (rad/s), eq. (8)", _M),
        ("theta_hat_m", "p", "parameter estimate", {"feedthrough": ()}),
        ("tau_pos", "n", "-K_m s_m + Y_mr theta_hat_m (N m)",
         {"feedthrough": ("q_m", "qd_m", "q_s", "qd_s", "qdd_s")}),
    )  # fmt: skip
    _states = (("theta_hat_m", "p", "estimate of the robot's parameters theta_m"),)

    def more_checks(self, p, reg):
        if p.theta_hat0 and len(p.theta_hat0) != reg.p:
            return [f"parameter 'theta_hat0': expected {reg.p} numbers, got {len(p.theta_hat0)}"]
        if p.adaptation_regressor == "Y_m":  # the master's acceleration must then be wired
            self.inputs = (*self.inputs[:7], Port("qdd_m", reg.n, "master accelerations (rad/s^2)"))
        return []

    def default_initial(self, s, p):
        return list(p.theta_hat0) if p.theta_hat0 else self.reg.theta_hat0

    def output(self, t, x, u, p):
        n = self.reg.n
        q_m, qd_m, q_s, qd_s, qdd_s, tau_h, tau_e, _ = u
        s_m, qd_mr, qdd_mr = master_signals(q_m, qd_m, q_s, qd_s, qdd_s, broadcast(p.Lambda_m, n))
        Ymr_th = self.reg.times(q_m, qd_m, qd_mr, qdd_mr, x)  # Y_mr theta_hat_m
        C2 = p.C2
        tau_pos = [-K * s + yt for K, s, yt in zip(broadcast(p.K_m, n), s_m, Ymr_th)]  # (11)
        tau_m = [tp + C2 * (h - e) - h for tp, h, e in zip(tau_pos, tau_h, tau_e)]  # (11)
        return (tau_m, s_m, x[0 : self.reg.p], tau_pos)

    def derivative(self, t, x, u, p):
        n = self.reg.n
        q_m, qd_m, q_s, qd_s, qdd_s, _, _, qdd_m = u
        s_m, qd_mr, qdd_mr = master_signals(q_m, qd_m, q_s, qd_s, qdd_s, broadcast(p.Lambda_m, n))
        if p.adaptation_regressor == "Y_mr":
            Yts = self.reg.transpose_times(q_m, qd_m, qd_mr, qdd_mr, s_m)  # what (29) needs
        else:
            Yts = self.reg.transpose_times(q_m, qd_m, qd_m, qdd_m, s_m)  # Y_m(q_m, qd_m, qdd_m)
        return [-G * v for G, v in zip(broadcast(p.Gamma_m, self.reg.p), Yts)]  # (12)


_S = ("q_s", "qd_s", "q_m", "qd_m")


@register("adaptive_slave_ndof")
class AdaptiveSlaveNdof(_NdofController):
    """Adaptive slave control law (19)-(20), adaptation laws (21)-(22), for the robot
    ``robot``; states ``theta_hat_s`` (p, estimate of theta_s = theta_s*/m) and ``phi_hat``
    (of 1/m). Ports as ``adaptive_slave_controller``'s, of size ``n``."""

    params = (
        *robot_params(),
        Param("K_s", 10.0, "feedback gain diag(K_s), 1 or n numbers", "vector"),
        Param("K_s_star", 10.0, "robust gain diag(K_s*) (N m), 1 or n numbers", "vector"),
        Param("Gamma_s", 10.0, "adaptation gain diag(Gamma_s), 1 or p numbers", "vector"),
        Param("C3", 1.0, "force-tracking channel C3 (dimensionless)"),
        Param("eta", 5.0, "dead-zone adaptation gain eta", minimum=0.0),
        Param("eps", 0.1, "boundary-layer width epsilon (units of s_s)", minimum=1e-12),
        Param("Lambda", 1.0, "A = diag(Lambda) (1/s) of Lambda_ts = [A, I]", "vector"),
        Param("Lambda_ts", [], "Lambda_ts (n x 2n) of (14); empty: [diag(Lambda), I]", "matrix"),
        Param("Lambda_s", [], "Lambda_s (n x 2n) of (15); empty: [0, A]", "matrix"),
        Param("check_lambda", True, "reject a Lambda_ts, Lambda_s pair violating (15)", "bool"),
        Param(
            "theta_s_star_hat0",
            [],
            "theta_hat_s*(0) (p numbers; empty: half the nominal)",
            "vector",
        ),
        Param(
            "m_hat0", 0.5, "initial dead-zone slope estimate; phi_hat(0) = 1/m_hat0", minimum=1e-12
        ),
        Param(
            "theta_s0_mode",
            "divide_by_m_hat",
            "theta_hat_s(0): 'divide_by_m_hat' or 'as_printed' (theta_hat_s*(0))",
            "choice",
            choices=THETA_S0_MODES,
        ),
        Param(
            "E_s_term",
            "printed",
            "'printed': phi_hat E_s + Y_s theta_hat_s (20); 'regressor': Y(q_s, qd_s, qd_s, E_s) "
            "theta_hat_s",
            "choice",
            choices=E_S_TERMS,
        ),
        SUBSTEPS,
    )
    _sizes: ClassVar[dict[str, str]] = {"K_s": "n", "K_s_star": "n", "Lambda": "n", "Gamma_s": "p"}
    _inputs = (
        ("q_s", "n", "slave positions (rad)"),
        ("qd_s", "n", "slave velocities (rad/s)"),
        ("q_m", "n", "master positions (rad)"),
        ("qd_m", "n", "master velocities (rad/s)"),
        ("qdd_m", "n", "master accelerations (rad/s^2), for E_s"),
        ("tau_h", "n", "operator torque (N m)", {"default": 0.0}),
        ("tau_e", "n", "environment torque (N m)", {"default": 0.0}),
    )
    _outputs = (
        ("v", "n", "dead-zone input v (N m), eq. (20)", {"feedthrough": (*_S, "qdd_m")}),
        ("tau_ff", "n", "tau_e + C3 (tau_h - tau_e) (N m), eq. (19)",
         {"feedthrough": ("tau_h", "tau_e")}),
        ("s_s", "n", "sliding variable s_s, eq. (14)", {"feedthrough": _S}),
        ("s_eps", "n", "s_eps, eq. (16)", {"feedthrough": _S}),
        ("E_s", "n", "E_s = qdd_m - Lambda_s dx_s (rad/s^2)", {"feedthrough": (*_S, "qdd_m")}),
        ("theta_hat_s", "p", "estimate of theta_s = theta_s*/m", {"feedthrough": ()}),
        ("phi_hat", 1, "estimate of phi = 1/m", {"feedthrough": ()}),
    )  # fmt: skip
    _states = (
        ("theta_hat_s", "p", "estimate of theta_s = theta_s*/m"),
        ("phi_hat", 1, "estimate of phi = 1/m (dimensionless); default 1/m_hat0"),
    )

    def more_checks(self, p, reg):
        if p.theta_s_star_hat0 and len(p.theta_s_star_hat0) != reg.p:
            return [
                f"parameter 'theta_s_star_hat0': expected {reg.p} numbers, got "
                f"{len(p.theta_s_star_hat0)}"
            ]
        given = bool(p.Lambda_ts) or bool(p.Lambda_s)
        if given and not (p.Lambda_ts and p.Lambda_s):
            return ["parameters 'Lambda_ts', 'Lambda_s': give both, or neither (then Lambda)"]
        if given:
            return check_lambda_pair(p.Lambda_ts, p.Lambda_s, n=reg.n, consistency=p.check_lambda)
        return []

    def _lambdas(self, p):
        if p.Lambda_ts:
            return p.Lambda_ts, p.Lambda_s
        n = self.reg.n
        lam = broadcast(p.Lambda, n)
        L_ts = tuple(
            tuple(lam[i] if j == i else (1.0 if j == n + i else 0.0) for j in range(2 * n))
            for i in range(n)
        )  # [diag(Lambda), I]
        return L_ts, lambda_s_for(L_ts)  # [0, diag(Lambda)]

    def default_initial(self, s, p):
        if s.name == "phi_hat":
            return 1.0 / p.m_hat0  # phi_hat(0) = 1 / m_hat(0)
        star = list(p.theta_s_star_hat0) if p.theta_s_star_hat0 else self.reg.theta_hat0
        if p.theta_s0_mode == "divide_by_m_hat":
            return [th / p.m_hat0 for th in star]  # theta_s = theta_s*/m
        return star

    def _signals(self, u, p):
        q_s, qd_s, q_m, qd_m, qdd_m, _, _ = u
        L_ts, L_s = self._lambdas(p)
        _, s_s, E_s = slave_signals(q_s, qd_s, q_m, qd_m, qdd_m, L_ts, L_s)
        zero = (0.0,) * self.reg.n
        qdd_r = zero if p.E_s_term == "printed" else E_s  # Y_s: C qd_s + g; or + M E_s
        return q_s, qd_s, qdd_r, s_s, E_s

    def output(self, t, x, u, p):
        n, P = self.reg.n, self.reg.p
        tau_h, tau_e = u[5], u[6]
        q_s, qd_s, qdd_r, s_s, E_s = self._signals(u, p)
        eps = p.eps
        phi = x[P] if p.E_s_term == "printed" else 0.0  # 'regressor': E_s is inside Y
        Yth = self.reg.times(q_s, qd_s, qd_s, qdd_r, x[0:P])  # Y_s theta_hat_s
        v = [
            -K * s + phi * E + yt - Ks * sat(s, eps)  # (20)
            for K, Ks, s, E, yt in zip(broadcast(p.K_s, n), broadcast(p.K_s_star, n), s_s, E_s, Yth)
        ]
        C3 = p.C3
        tau_ff = [e + C3 * (h - e) for h, e in zip(tau_h, tau_e)]  # (19)
        s_eps = [s_eps_of(s, eps) for s in s_s]  # (16)
        return (v, tau_ff, s_s, s_eps, E_s, x[0:P], x[P : P + 1])

    def derivative(self, t, x, u, p):
        q_s, qd_s, qdd_r, s_s, E_s = self._signals(u, p)
        s_eps = [s_eps_of(s, p.eps) for s in s_s]  # (16)
        Yts = self.reg.transpose_times(q_s, qd_s, qd_s, qdd_r, s_eps)
        dtheta = [-G * v for G, v in zip(broadcast(p.Gamma_s, self.reg.p), Yts)]  # (21)
        if p.E_s_term == "printed":
            Es = E_s[0] * s_eps[0]  # E_s^T s_eps, added left to right
            for E, se in zip(E_s[1:], s_eps[1:]):
                Es = Es + E * se
            dphi = -p.eta * Es  # (22)
        else:
            dphi = 0.0  # 'regressor': phi is absorbed in theta_s
        return [*dtheta, dphi]
