"""Linear building blocks: gain, signed sum, integrator, first-order filter, PD controller,
and a mass-spring-damper plant."""

from __future__ import annotations

from cosim.engine.block import SUBSTEPS, ContinuousBlock, Param, Params, Port, State, StaticBlock
from cosim.engine.registry import register
from cosim.engine.symbolic import total


@register("gain")
class Gain(StaticBlock):
    """``y = k * u`` elementwise (``k`` a number or a vector of size ``n``)."""

    params = (
        Param("n", 1, "size of u and y", "int", minimum=1),
        Param("k", 1.0, "gain (a number is broadcast)", "vector", size="n"),
    )
    inputs = (Port("u", "n"),)
    outputs = (Port("y", "n", feedthrough=("u",)),)

    def output(self, t, x, u, p):
        return ([k * v for k, v in zip(p.k, u[0])],)


@register("sum")
class Sum(StaticBlock):
    """Signed sum ``y = sum_j signs[j] * u<j>`` of ``len(signs)`` inputs ``u0, u1, ...``.

    ``signs`` is a string of ``+`` and ``-`` (``"+-"``: ``y = u0 - u1``).
    """

    params = (
        Param("n", 1, "size of every input and of y", "int", minimum=1),
        Param("signs", "++", "one + or - per input", "str"),
    )
    outputs = (Port("y", "n"),)

    def check_params(self, p: Params) -> list[str]:
        if not p.signs or set(p.signs) - {"+", "-"} or len(p.signs) > 16:
            return [f"parameter 'signs': expected 1 to 16 of '+' or '-', got {p.signs!r}"]
        return []

    def configure(self, name, p, base_dir):
        self.inputs = tuple(Port(f"u{j}", "n") for j in range(len(p.signs)))
        return []

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        return p.replace(w=tuple(1.0 if c == "+" else -1.0 for c in p.signs)), problems

    def output(self, t, x, u, p):
        w = p.w
        if len(u) == 2:
            a, b = u
            w0, w1 = w
            return ([w0 * ai + w1 * bi for ai, bi in zip(a, b)],)
        if len(u) == 3:
            a, b, c = u
            w0, w1, w2 = w
            return ([w0 * ai + w1 * bi + w2 * ci for ai, bi, ci in zip(a, b, c)],)
        return ([total(wj * uj[i] for wj, uj in zip(w, u)) for i in range(p.n)],)


@register("integrator")
class Integrator(ContinuousBlock):
    """``dx/dt = u``, ``y = x`` (no feedthrough)."""

    params = (Param("n", 1, "size", "int", minimum=1), SUBSTEPS)
    inputs = (Port("u", "n"),)
    outputs = (Port("y", "n", feedthrough=()),)
    states = (State("x", "n", 0.0, "integral"),)

    def output(self, t, x, u, p):
        return (x,)

    def derivative(self, t, x, u, p):
        return list(u[0])

    def step(self, t, h, x, u, p):
        return [xi + h * ui for xi, ui in zip(x, u[0])]  # exact with u held over the step


@register("first_order")
class FirstOrder(ContinuousBlock):
    """First-order filter, elementwise, time constant ``T`` (s).

    ``mode: lowpass``: ``T dx/dt = u - x``, ``y = x`` (no feedthrough).
    ``mode: derivative`` (dirty derivative ``s / (T s + 1)``): ``y = (u - x) / T``, which
    has feedthrough from ``u``.
    """

    params = (
        Param("n", 1, "size", "int", minimum=1),
        Param("T", 0.01, "time constant (s)", minimum=1e-12),
        Param(
            "mode", "lowpass", "lowpass or derivative", "choice", choices=("lowpass", "derivative")
        ),
        SUBSTEPS,
    )
    inputs = (Port("u", "n"),)
    outputs = (Port("y", "n"),)
    states = (State("x", "n", 0.0, "filter state"),)

    def configure(self, name, p, base_dir):
        ft = () if p.mode == "lowpass" else ("u",)
        self.outputs = (Port("y", "n", feedthrough=ft),)
        return []

    def output(self, t, x, u, p):
        if p.mode == "lowpass":
            return (x,)
        iT = 1.0 / p.T
        return ([(ui - xi) * iT for ui, xi in zip(u[0], x)],)

    def derivative(self, t, x, u, p):
        iT = 1.0 / p.T
        return [(ui - xi) * iT for ui, xi in zip(u[0], x)]


@register("mass_spring_damper")
class MassSpringDamper(ContinuousBlock):
    """``m q'' + b q' + k q = f`` (SI units). Outputs ``q`` (m), ``qd`` (m/s): no feedthrough;
    ``qdd`` (m/s^2): feedthrough from ``f``."""

    params = (
        Param("m", 1.0, "mass (kg)", minimum=1e-12),
        Param("b", 0.0, "damping (N s/m)"),
        Param("k", 0.0, "stiffness (N/m)"),
        SUBSTEPS,
    )
    inputs = (Port("f", 1, "force (N)"),)
    outputs = (
        Port("q", 1, "position (m)", feedthrough=()),
        Port("qd", 1, "velocity (m/s)", feedthrough=()),
        Port("qdd", 1, "acceleration (m/s^2)", feedthrough=("f",)),
    )
    states = (State("q", 1, 0.0, "position (m)"), State("qd", 1, 0.0, "velocity (m/s)"))

    def output(self, t, x, u, p):
        q, qd = x
        return ((q,), (qd,), ((u[0][0] - p.b * qd - p.k * q) / p.m,))

    def derivative(self, t, x, u, p):
        q, qd = x
        return [qd, (u[0][0] - p.b * qd - p.k * q) / p.m]


@register("pd_controller")
class PDController(ContinuousBlock):
    """``f = Kp (r - q) + Kd * D(r - q)`` with the derivative filtered, ``D = s / (Tf s + 1)``.

    State ``z`` is the filter state of the error ``e = r - q``: ``Tf dz/dt = e - z`` and
    ``D(e) = (e - z) / Tf``. ``f`` has feedthrough from ``r`` and ``q``.
    """

    params = (
        Param("Kp", 1.0, "proportional gain (N/m)"),
        Param("Kd", 0.0, "derivative gain (N s/m)"),
        Param("Tf", 0.01, "derivative filter time constant (s)", minimum=1e-12),
        SUBSTEPS,
    )
    inputs = (Port("r", 1, "reference (m)", default=0.0), Port("q", 1, "measured position (m)"))
    outputs = (Port("f", 1, "force (N)"),)
    states = (State("z", 1, 0.0, "derivative filter state (m)"),)

    def output(self, t, x, u, p):
        e = u[0][0] - u[1][0]
        return ((p.Kp * e + p.Kd * (e - x[0]) / p.Tf,),)

    def derivative(self, t, x, u, p):
        e = u[0][0] - u[1][0]
        return [(e - x[0]) / p.Tf]
