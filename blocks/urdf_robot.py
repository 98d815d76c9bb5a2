"""A robot arm from a URDF file: n rigid bodies on revolute, continuous and prismatic joints.

Dynamics (fixed base; :mod:`blocks.urdf.dynamics`, Featherstone's articulated-body algorithm
in the traceable maths, so the compiled engine generates C for it)::

    M(q) qdd + C(q, qd) qd + g(q) = tau + ext_sign tau_ext - b o qd - F o tanh(qd / w)
                                    + tau_limit(q, qd)

* ``q`` (rad or m), ``qd``, ``qdd``: one entry per moving joint, in depth-first order from
  the root link (a link's child joints in the order the file gives them);
  ``fixed`` joints merge their child link into its parent (inertia moved and added);
* ``g(q)`` from ``gravity`` (m/s^2, in the root link's frame; default ``[0, 0, -9.81]``,
  ``[0, 0, 0]`` to turn it off);
* ``b`` (N m s/rad, N s/m) and ``F`` (N m, N): the URDF's ``<dynamics damping friction>``;
  the Coulomb friction ``F sign(qd)`` is smoothed as ``F tanh(qd / w)`` with
  ``w = friction_width`` (rad/s or m/s: at ``|qd| = w`` it is 76 % of ``F``; docs/paper-notes);
* ``tau_limit``: zero unless ``joint_limits: true``; then, beyond a joint's ``<limit lower
  upper>``, a spring-damper pushes it back: ``-k (q - upper) - d qd`` above ``upper``,
  ``-k (q - lower) - d qd`` below ``lower`` (``k = limit_stiffness``, ``d = limit_damping``),
  a penalty contact, not a hard stop: with the defaults a joint pushed by 10 N m overshoots
  its limit by about 1 mrad;
* ``tau_ext`` exists only with ``external_torque: true`` (an operator's or environment's
  torque; ``ext_sign`` +1 adds it, -1 subtracts it, as the paper's eqs. 1 and 2).

``urdf`` is a path relative to the scenario file's folder; a name not found there is looked up
in the shipped ``scenarios/`` (``urdf: robots/arm_7dof.urdf`` works from anywhere), as
``extends`` does. A sweep's run key includes the file's sha256 (``cosim.sweep.run_inputs``).
Outputs ``q``, ``qd`` depend on the state only; ``qdd`` has feedthrough from the torques.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from blocks.urdf.dynamics import aba, gravity_torque
from blocks.urdf.model import RobotModel, load_model
from blocks.urdf.parse import UrdfError
from blocks.urdf.spatial import add, mul, sub
from cosim.engine.block import SUBSTEPS, ContinuousBlock, Param, Params, Port, State, StaticBlock
from cosim.engine.registry import register
from cosim.engine.symbolic import select, tanh

SHIPPED_SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def resolve_urdf(name: str, base_dir: str) -> Path:
    """The file ``name`` names: beside the scenario (``base_dir``), else in the shipped
    ``scenarios/``; the first of them when neither exists (its error names it)."""
    here = (Path(base_dir) / name).resolve()
    if here.is_file() or Path(name).is_absolute():
        return here
    shipped = (SHIPPED_SCENARIOS / name).resolve()
    return shipped if shipped.is_file() else here


@register("urdf_robot")
class UrdfRobot(ContinuousBlock):
    """A fixed-base robot from a URDF file (articulated-body forward dynamics, runs in C).

    ``M(q) qdd + C(q, qd) qd + g(q) = tau + ext_sign tau_ext - b qd - F tanh(qd / w)
    + tau_limit``; ports ``tau`` (N m or N per joint), ``tau_ext`` with
    ``external_torque: true``; outputs ``q``, ``qd`` (state) and ``qdd`` (feedthrough).
    Sizes are the URDF's number of moving joints.
    """

    params = (
        Param("urdf", "robots/paper_2dof.urdf", "URDF file, relative to the scenario file", "str"),
        Param("gravity", (0.0, 0.0, -9.81), "gravity in the root link's frame (m/s^2)",
              "vector", size=3),
        Param("external_torque", False, "add the input tau_ext (external torque, N m)", "bool"),
        Param("ext_sign", 1.0, "sign of tau_ext: +1 master (eq. 1), -1 slave (eq. 2)"),
        Param("friction_width", 0.01, "velocity w of the Coulomb friction F tanh(qd / w) "
              "(rad/s or m/s)", minimum=1e-9),
        Param("joint_limits", False, "spring-dampers beyond the URDF's joint limits", "bool"),
        Param("limit_stiffness", 1.0e4, "k of the joint-limit spring (N m/rad, N/m)", minimum=0),
        Param("limit_damping", 100.0, "d of the joint-limit damper (N m s/rad, N s/m)",
              minimum=0),
        SUBSTEPS,
    )  # fmt: skip
    #: the branches of the traced maths: which ports exist, whether limits act
    structural_params = ("external_torque", "joint_limits")
    inputs = (Port("tau", "n", "joint torques or forces (N m, N)"),)
    outputs = (
        Port("q", "n", "joint positions (rad, m)", feedthrough=()),
        Port("qd", "n", "joint velocities (rad/s, m/s)", feedthrough=()),
        Port("qdd", "n", "joint accelerations (rad/s^2, m/s^2)", feedthrough=("tau",)),
    )
    states = (
        State("q", "n", 0.0, "joint positions (rad, m)"),
        State("qd", "n", 0.0, "joint velocities (rad/s, m/s)"),
    )

    def configure(self, name: str, p: Params, base_dir: str) -> list[str]:
        try:
            model = load_model(resolve_urdf(p.urdf, base_dir))
        except UrdfError as e:
            return [f"parameter 'urdf': {e}"]
        if model.n == 0:
            return [f"parameter 'urdf': {model.path}: the robot has no moving joint"]
        if p.joint_limits:
            bad = [
                f"joint '{b.joint}' ({b.where}) has no <limit lower < upper>"
                for b in model.bodies
                if not b.continuous and (b.lower is None or b.upper is None or b.lower >= b.upper)
            ]
            if bad:
                return [f"joint_limits: true, but {'; '.join(bad)}: give the limits, or "
                        "leave joint_limits false"]  # fmt: skip
        self.info = self.model = model  # info.path: hashed into a sweep's run key
        n = model.n
        self.inputs = (Port("tau", n, "joint torques or forces (N m, N)"),)
        if p.external_torque:
            self.inputs += (Port("tau_ext", n, "external torque (N m, N)", default=0.0),)
        self.outputs = (
            Port("q", n, "joint positions (rad, m)", feedthrough=()),
            Port("qd", n, "joint velocities (rad/s, m/s)", feedthrough=()),
            Port("qdd", n, "joint accelerations", feedthrough=tuple(i.name for i in self.inputs)),
        )
        self.states = (
            State("q", n, 0.0, "joint positions (rad, m)"),
            State("qd", n, 0.0, "joint velocities (rad/s, m/s)"),
        )
        return []

    def key_params(self, p: Params) -> dict[str, Any]:
        """The parameters and the URDF's content (the generated code holds its numbers)."""
        return {**p.as_dict(), "urdf_sha256": self.model.sha256}

    def joint_torque(
        self, q: Sequence[Any], qd: Sequence[Any], u: Sequence[Sequence[Any]], p: Params
    ) -> list[Any]:
        """The right side: ``tau + ext_sign tau_ext - b qd - F tanh(qd / w) + tau_limit``."""
        out = []
        tau = u[0]
        ext = u[1] if p.external_torque else None
        for i, b in enumerate(self.model.bodies):
            t = tau[i]
            if ext is not None:
                t = t + p.ext_sign * ext[i]
            if b.damping:
                t = t - b.damping * qd[i]  # viscous, <dynamics damping>
            if b.friction:
                t = t - b.friction * tanh(qd[i] / p.friction_width)  # smoothed Coulomb
            if p.joint_limits and not b.continuous:
                k, d = p.limit_stiffness, p.limit_damping
                up = sub(mul(-k, sub(q[i], b.upper)), mul(d, qd[i]))  # beyond upper
                lo = sub(mul(-k, sub(q[i], b.lower)), mul(d, qd[i]))  # beyond lower
                t = add(t, select(q[i] > b.upper, up, 0.0))
                t = add(t, select(q[i] < b.lower, lo, 0.0))
            out.append(t)
        return out

    def _qdd(self, x: Sequence[Any], u: Sequence[Sequence[Any]], p: Params) -> list[Any]:
        n = self.model.n
        q, qd = x[:n], x[n:]
        return aba(self.model, q, qd, self.joint_torque(q, qd, u, p), p.gravity)

    def output(self, t, x, u, p):
        n = self.model.n
        return (x[:n], x[n:], self._qdd(x, u, p))

    def derivative(self, t, x, u, p):
        n = self.model.n
        return [*x[n:], *self._qdd(x, u, p)]


@register("urdf_gravity")
class UrdfGravity(StaticBlock):
    """Gravity torque ``tau = g(q)`` of a URDF robot (N m or N per joint): the torque that
    holds it still, for gravity compensation (``g(q) = RNEA(q, 0, 0)``,
    :func:`blocks.urdf.dynamics.gravity_torque`). ``urdf`` and ``gravity`` as in
    ``urdf_robot``; ``tau`` has feedthrough from ``q``."""

    params = (
        Param("urdf", "robots/paper_2dof.urdf", "URDF file, relative to the scenario file", "str"),
        Param("gravity", (0.0, 0.0, -9.81), "gravity in the root link's frame (m/s^2)",
              "vector", size=3),
    )  # fmt: skip
    inputs = (Port("q", "n", "joint positions (rad, m)"),)
    outputs = (Port("tau", "n", "gravity torques g(q) (N m, N)"),)

    def configure(self, name: str, p: Params, base_dir: str) -> list[str]:
        try:
            model = load_model(resolve_urdf(p.urdf, base_dir))
        except UrdfError as e:
            return [f"parameter 'urdf': {e}"]
        self.info = self.model = model
        self.inputs = (Port("q", model.n, "joint positions (rad, m)"),)
        self.outputs = (Port("tau", model.n, "gravity torques g(q) (N m, N)"),)
        return []

    def key_params(self, p: Params) -> dict[str, Any]:
        return {**p.as_dict(), "urdf_sha256": self.model.sha256}

    def output(self, t, x, u, p):
        return (gravity_torque(self.model, u[0], p.gravity),)


def model_of(block: UrdfRobot | UrdfGravity) -> RobotModel:
    """The configured block's robot (for tests and the controllers of part 2)."""
    return block.model
