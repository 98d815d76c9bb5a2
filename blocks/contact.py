"""A unilateral environment: a wall that pushes back and never pulls.

Per element ``i`` (a Cartesian axis in m, or a joint in rad), with the wall at ``x_wall`` and
``side`` +1 (the wall resists motion towards +q beyond ``x_wall``) or -1 (towards -q)::

    d     = side (q - x_wall)              penetration (m)
    d_dot = side qd                        penetration rate (m/s)

    F = 0                                  if d <= 0 (no contact)
    F = max(0, k d + b d_dot)              spring_damper, in contact
    F = max(0, k d^n + lambda d^n d_dot)   hunt_crossley, in contact

``F >= 0`` is the force along the wall's normal; the clamp at 0 is the choice made for "never
pulling": a wall left faster than ``k d / b`` (``k / lambda`` for Hunt-Crossley) lets go, it
does not hold the robot back. Hunt-Crossley's damping vanishes with ``d``, so its force is
continuous at first touch; the spring-damper's jumps by ``b d_dot``.

Two outputs carry the force, with opposite signs:

* ``f = -side F``: the force the environment exerts on the robot along q (N, or N m), for a plant
  whose input is the applied force (``mass_spring_damper.f``);
* ``tau = side F = -f``: the sign of ``environment_impedance.tau`` (tau_e, the force the robot
  exerts on the environment), for a plant that subtracts it (``robot2dof`` with
  ``ext_sign: -1``, eq. 2: ``... = tau_s - tau_e``). The block replaces an
  ``environment_impedance`` wired ``environment.tau -> slave.tau_ext`` as it is: inputs ``q``
  and ``qd`` and the output ``tau`` have the same names and meanings.

``in_contact`` is 1.0 while ``d > 0``, else 0.0. The block is static (no state): ``f``, ``tau``
have feedthrough from ``q`` and ``qd``, ``in_contact`` from ``q``.

``locate_contact: true`` (opt-in; false by default) declares where the force switches between
0 and the model as state events, one indicator per element (:mod:`cosim.engine.events`)::

    z = min(d, k d + b d_dot)              spring_damper
    z = min(d, k + lambda d_dot)           hunt_crossley (the sign of k d^n + lambda d^n d_dot)

``z > 0`` exactly where ``F > 0``: ``z`` crosses 0 at contact onset (``d``) and where the wall
lets go (``d``, or the push reaching 0 first when damped), so under ``coupling: monolithic``
the engine splits the step there instead of letting RK4 integrate across the kink (or, for
the spring-damper's ``b d_dot``, the jump). The event changes no state (the force is a
function of the state; the event only splits the step). The engine locates the indicators of
the blocks it joins to the monolithic RK4 only, so a locating wall is built as a continuous
block with no state (:class:`LocatingContact`, chosen in ``configure``): it steps, and a
diagram holding one runs interpreted (the code generator refuses located events). The
indicator reads the inputs of the last RK stage of a trial integration (exact in free flight
under a constant force, where RK4's last stage position equals its result). With it false
(the default) the block is the static one, bit for bit, and compiles as before.
"""

from __future__ import annotations

from cosim.engine.block import ContinuousBlock, Param, Params, Port, State, StaticBlock
from cosim.engine.registry import register
from cosim.engine.symbolic import select

MODELS = ("spring_damper", "hunt_crossley")


def wall_force(d, d_dot, k, b, lam, exponent, model):
    """The wall's normal force ``F >= 0`` for penetration ``d`` (m) and its rate ``d_dot``
    (m/s): 0 out of contact, the model's force clamped at 0 in contact."""
    apart = d <= 0.0  # no contact (a NaN is not apart: it reaches the output)
    if model == "hunt_crossley":
        dn = select(apart, 0.0, d) ** exponent  # d^n (the base kept >= 0)
        push = k * dn + lam * dn * d_dot  # k d^n + lambda d^n d_dot
    else:
        push = k * d + b * d_dot  # k d + b d_dot
    # never pulling; written so that a NaN (of q, or inf * 0) is passed on, not taken for 0
    return select(apart, 0.0, select(push < 0.0, 0.0, push))


@register("contact")
class Contact(StaticBlock):
    """Unilateral wall per element: ``d = side (q - x_wall)``; force ``F = 0`` for ``d <= 0``,
    else ``max(0, k d + b d_dot)`` (``model: spring_damper``) or ``max(0, k d^n + lambda d^n
    d_dot)`` (``model: hunt_crossley``), ``d_dot = side qd``. Outputs ``f = -side F`` (on the
    robot, N), ``tau = side F`` (environment_impedance's sign), ``in_contact`` (1 or 0).
    The Hunt-Crossley exponent ``n`` is the parameter ``exponent`` (the parameter ``n`` is the
    number of elements)."""

    params = (
        Param("n", 1, "number of elements (axes or joints)", "int", minimum=1),
        Param("x_wall", 0.0, "wall position (m, or rad)", "vector", size="n"),
        Param(
            "side",
            1.0,
            "+1: the wall resists q > x_wall; -1: it resists q < x_wall",
            "vector",
            size="n",
        ),
        Param(
            "model",
            "spring_damper",
            "'spring_damper': k d + b d_dot; 'hunt_crossley': k d^n + lambda d^n d_dot",
            "choice",
            choices=MODELS,
        ),
        Param("k", 1.0e4, "stiffness (N/m; hunt_crossley: N/m^n), >= 0", "vector", size="n"),
        Param("b", 0.0, "damping of spring_damper (N s/m), >= 0", "vector", size="n"),
        Param(
            "lam",
            0.0,
            "damping lambda of hunt_crossley (N s/m^(n+1)), >= 0",
            "vector",
            size="n",
        ),
        Param("exponent", 1.5, "exponent n of hunt_crossley (1.5: Hertz), >= 1", minimum=1.0),
        Param(
            "locate_contact",
            False,
            "true: contact onset and release are state events, located inside a monolithic "
            "step (the diagram then runs interpreted)",
            "bool",
        ),
    )
    inputs = (
        Port("q", "n", "position of the robot touching the wall (m, or rad)"),
        Port("qd", "n", "velocity (m/s, or rad/s)", default=0.0),
    )
    outputs = (
        Port("f", "n", "force on the robot along q, -side F (N, or N m)", feedthrough=("q", "qd")),
        Port(
            "tau",
            "n",
            "side F = -f, environment_impedance's sign (tau_e) (N, or N m)",
            feedthrough=("q", "qd"),
        ),
        Port("in_contact", "n", "1.0 while d > 0, else 0.0", feedthrough=("q",)),
    )

    def check_params(self, p: Params) -> list[str]:
        problems = []
        bad = [f"side[{i}] = {s:g}" for i, s in enumerate(p.side) if s not in (1.0, -1.0)]
        if bad:
            problems.append(f"parameter 'side': expected +1 or -1, got {', '.join(bad)}")
        for name in ("k", "b", "lam"):
            bad = [f"{name}[{i}] = {v:g}" for i, v in enumerate(getattr(p, name)) if v < 0.0]
            if bad:
                problems.append(
                    f"parameter '{name}': expected non-negative values (a passive wall), got "
                    + ", ".join(bad)
                )
        return problems

    def configure(self, name: str, p: Params, base_dir: str) -> list[str]:
        # the engine locates the events of the blocks joined to the monolithic RK4 only
        self.__class__ = LocatingContact if p.locate_contact else Contact
        return []

    def zero_crossing_count(self, p: Params) -> int:
        return p.n if getattr(p, "locate_contact", False) else 0

    def zero_crossings(self, t, x, u, p) -> list[float]:
        """Per element ``min(d, push)``: ``> 0`` exactly where the wall pushes (module doc)."""
        q, qd = u
        z = []
        for qi, vi, xw, s, k, b, lam in zip(q, qd, p.x_wall, p.side, p.k, p.b, p.lam):
            d = s * (qi - xw)
            if p.model == "hunt_crossley":
                push = k + lam * s * vi  # the sign of d^n (k + lambda d_dot) for d > 0
            else:
                push = k * d + b * s * vi
            z.append(min(d, push))
        return z

    def on_event(self, t, x, u, p, kind) -> list[float]:
        return x  # the force is a function of the state: the event only splits the step

    def output(self, t, x, u, p):
        q, qd = u
        f, tau, touching = [], [], []
        for qi, vi, xw, s, k, b, lam in zip(q, qd, p.x_wall, p.side, p.k, p.b, p.lam):
            d = s * (qi - xw)  # penetration
            F = wall_force(d, s * vi, k, b, lam, p.exponent, p.model)
            f.append(-s * F)  # on the robot
            tau.append(s * F)  # on the environment (tau_e)
            touching.append(select(d > 0.0, 1.0, 0.0))
        return (f, tau, touching)


class LocatingContact(Contact, ContinuousBlock):
    """A contact block with ``locate_contact: true``: a continuous block with no state, so that
    the engine joins it to the monolithic RK4 and locates its indicators (module doc)."""

    kind = "continuous"
    states = (State("none", 0, doc="no state: a continuous block only to have its events located"),)
    derivative_of_inputs_only = True  # the step is x + h f(u) = [] (no RK4 stages)

    def derivative(self, t, x, u, p):
        return []
