"""Linear building blocks: gain, matrix gain, signed sum, integrator, first-order filter, PD
and PID controllers, and a mass-spring-damper plant."""

from __future__ import annotations

from cosim.engine.block import (
    SUBSTEPS,
    ContinuousBlock,
    Param,
    Params,
    ParamValueError,
    Port,
    State,
    StaticBlock,
    as_vector,
)
from cosim.engine.registry import register
from cosim.engine.symbolic import dot, select, total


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


@register("matrix_gain")
class MatrixGain(StaticBlock):
    """``y = K u`` with ``K`` a matrix (list of rows, p x m): ``y_i = sum_j K_ij u_j``.

    ``u`` has size m (the columns of ``K``), ``y`` size p (its rows); a row vector is
    ``[[1, 2, 3]]``. A number or a flat list is refused rather than read as a diagonal: an
    elementwise gain is the ``gain`` block. ``y`` has feedthrough from ``u``.
    """

    params = (Param("K", [[1.0]], "gain matrix K (p x m; units of y per unit of u)", "matrix"),)
    inputs = (Port("u", "n_u", "input (size m, the columns of K)"),)
    outputs = (Port("y", "n_y", "K u (size p, the rows of K)", feedthrough=("u",)),)

    def check_params(self, p: Params) -> list[str]:
        if not p.K or not p.K[0]:
            return [
                "parameter 'K': expected a matrix with at least one row and one column "
                f"(a list of rows, [[1, 2], [3, 4]]), got {len(p.K)} x {len(p.K[0]) if p.K else 0}"
            ]
        return []

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        K = p.K if not problems else ((1.0,),)
        return p.replace(n_y=len(K), n_u=len(K[0])), problems

    def output(self, t, x, u, p):
        return ([dot(Ki, u[0]) for Ki in p.K],)  # y = K u


def clamp(v, lo, hi):
    """``v`` limited to ``[lo, hi]``; ``None`` for no limit on that side."""
    if hi is not None:
        v = select(v > hi, hi, v)
    if lo is not None:
        v = select(v < lo, lo, v)
    return v


@register("pid")
class PID(ContinuousBlock):
    """PID controller with a filtered derivative, output limits and back-calculation
    anti-windup, elementwise over ``n`` channels::

        e       = r - y
        v       = Kp e + Ki x_i + Kd D(e),   D(e) = (e - x_d) / Tf   (= s / (Tf s + 1) e)
        u       = min(max(v, u_min), u_max)                     (saturation)
        dx_i/dt = e + Kaw (u - v)                               (integral with anti-windup)
        dx_d/dt = (e - x_d) / Tf                                (derivative filter)

    States ``xi`` (integral of e, units of e times s) and ``xd`` (filtered e, units of e).
    ``u_min``/``u_max`` omitted (or null): no limit on that side. ``Kaw`` (in units of e s
    per unit of u per s) bleeds the integral while the output saturates: with ``Ki > 0`` it
    must be ``>= 0``; 0 (the default) is a plain clamp of the output. The derivative acts on
    the error (a step of ``r`` kicks it). ``u`` has feedthrough from ``r`` and ``y``;
    ``integral`` (= ``xi``) from neither.
    """

    params = (
        Param("n", 1, "number of channels", "int", minimum=1),
        Param("Kp", 1.0, "proportional gain (units of u per unit of e)", "vector", size="n"),
        Param("Ki", 0.0, "integral gain (units of u per unit of e, per s)", "vector", size="n"),
        Param("Kd", 0.0, "derivative gain (units of u per unit of e, times s)", "vector", size="n"),
        Param("Tf", 0.01, "derivative filter time constant (s), > 0", "vector", size="n"),
        Param("u_min", None, "lower output limit (units of u); null: none", "any"),
        Param("u_max", None, "upper output limit (units of u); null: none", "any"),
        Param("Kaw", 0.0, "back-calculation anti-windup gain (>= 0)", "vector", size="n"),
        SUBSTEPS,
    )
    inputs = (
        Port("r", "n", "reference", default=0.0),
        Port("y", "n", "measurement"),
    )
    outputs = (
        Port("u", "n", "command, saturated to [u_min, u_max]", feedthrough=("r", "y")),
        Port("integral", "n", "integral of the error, the state xi", feedthrough=()),
    )
    states = (
        State("xi", "n", 0.0, "integral of e (units of e times s)"),
        State("xd", "n", 0.0, "derivative filter state (units of e)"),
    )

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        limits = {}
        for name in ("u_min", "u_max"):
            v = getattr(p, name)
            try:
                limits[name] = None if v is None else as_vector(v, p.n, f"parameter '{name}'")
            except ParamValueError as e:
                problems.append(f"{e} (omit it, or null, for no limit)")
                limits[name] = None
        p = p.replace(**limits)
        if not problems:
            problems.extend(self._check(p))
        n = p.n
        lo, hi = p.u_min or (None,) * n, p.u_max or (None,) * n
        return p.replace(lo=lo, hi=hi, limited=bool(p.u_min or p.u_max)), problems

    def _check(self, p: Params) -> list[str]:
        problems = []
        for name, floor, what in (("Tf", 0.0, "positive"), ("Kaw", None, "non-negative")):
            bad = [
                f"{name}[{i}] = {v:g}"
                for i, v in enumerate(getattr(p, name))
                if (v <= 0.0 if floor is not None else v < 0.0)
            ]
            if bad:
                problems.append(f"parameter '{name}': expected {what} values, got {', '.join(bad)}")
        if p.u_min and p.u_max:
            bad = [
                f"u_min[{i}] = {a:g} >= u_max[{i}] = {b:g}"
                for i, (a, b) in enumerate(zip(p.u_min, p.u_max))
                if a >= b
            ]
            if bad:
                problems.append(
                    "parameters 'u_min', 'u_max': expected u_min < u_max, got " + ", ".join(bad)
                )
        return problems

    def _law(self, x, u, p):
        """Per channel ``(e, v, u_sat)``: the error, the unsaturated and the saturated
        command."""
        n = p.n
        xi, xd = x[:n], x[n:]
        out = []
        for r, y, Kp, Ki, Kd, Tf, lo, hi, i, d in zip(
            u[0], u[1], p.Kp, p.Ki, p.Kd, p.Tf, p.lo, p.hi, xi, xd
        ):
            e = r - y  # e = r - y
            v = Kp * e + Ki * i + Kd * ((e - d) / Tf)  # Kp e + Ki x_i + Kd D(e)
            out.append((e, v, clamp(v, lo, hi)))  # saturation
        return out

    def output(self, t, x, u, p):
        return ([us for _, _, us in self._law(x, u, p)], x[: p.n])

    def derivative(self, t, x, u, p):
        law = self._law(x, u, p)
        if p.limited:
            dxi = [e + Kaw * (us - v) for (e, v, us), Kaw in zip(law, p.Kaw)]  # e + Kaw (u - v)
        else:
            dxi = [e for e, _, _ in law]  # no limit: u = v
        dxd = [(e - d) / Tf for (e, _, _), d, Tf in zip(law, x[p.n :], p.Tf)]  # (e - x_d) / Tf
        return dxi + dxd
