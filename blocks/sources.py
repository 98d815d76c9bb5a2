"""Signal sources: constant, expression of time, step, chirp. Outputs ``y`` of size ``n``."""

from __future__ import annotations

import math

from cosim.engine.block import Param, Params, Port, SourceBlock
from cosim.engine.registry import register
from cosim.engine.symbolic import select, sin
from cosim.scenario.expr import ExpressionError, cannot_fail, checked, compile_expr, depends_on_t


@register("constant")
class Constant(SourceBlock):
    """Constant vector ``y = value``."""

    params = (
        Param("n", 1, "size of the output", "int", minimum=1),
        Param("value", 0.0, "output value (a number is broadcast)", "vector", size="n"),
    )
    outputs = (Port("y", "n", "the constant"),)

    def output(self, t, x, u, p):
        return (p.value,)


@register("expression")
class Expression(SourceBlock):
    """``y[i] = expr[i](t)``, e.g. ``sin(0.1*t)``; :mod:`cosim.scenario.expr` says what is
    allowed.

    ``expr`` is one string or a list; the output size is the length of the list. An
    expression that does not depend on ``t`` is evaluated once at validation: one that fails
    (``(-8)**0.5``, ``log(-1)``) is refused there rather than at the first step.
    """

    params = (Param("expr", "0", "expression(s) in t (s)", "expr"),)
    outputs = (Port("y", "n", "expression values"),)
    block_name = ""  # set by configure: run-time errors name the block

    def check_params(self, p: Params) -> list[str]:
        """Each expression compiles; a constant one also evaluates, to a finite number."""
        problems = []
        for e in p.expr:
            try:
                fn = compile_expr(e)
            except ExpressionError as err:
                problems.append(f"parameter 'expr': {err}")
                continue
            if depends_on_t(e):
                continue
            try:
                v = checked(fn, e)(0.0)
            except ExpressionError as err:
                problems.append(
                    f"parameter 'expr': {err}; it does not depend on t, so every step would "
                    "fail: fix the expression"
                )
                continue
            if not math.isfinite(v):
                problems.append(
                    f"parameter 'expr': expression {e!r} is {v} at every t, and a run stops at a "
                    "non-finite value: fix the expression"
                )
        return problems

    def configure(self, name: str, p: Params, base_dir: str) -> list[str]:
        """Remember the block's name, for the errors of :meth:`output`."""
        self.block_name = name
        return []

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        fns = []
        safe = False
        if not problems:
            fns = [compile_expr(e) for e in p.expr]
            safe = all(cannot_fail(e) for e in p.expr)
        return p.replace(n=len(p.expr), fns=tuple(fns), cannot_fail=safe), problems

    def key_params(self, p: Params) -> dict:
        """``fns`` are compiled from ``expr``: the expressions name the structure."""
        return {k: v for k, v in p.as_dict().items() if k != "fns"}

    def traceable(self, p: Params) -> bool:
        """Only expressions that cannot fail are traced: in traced arithmetic an error would
        lose the ExpressionError that names the expression (the method is called instead)."""
        return p.cannot_fail

    def output(self, t, x, u, p):
        try:
            return ([f(t) for f in p.fns],)
        except (ArithmeticError, ValueError, TypeError) as e:
            who = f"block '{self.block_name}' (expression): " if self.block_name else ""
            raise ExpressionError(
                f"{who}expression(s) {list(p.expr)} failed at t={t:.6g} s: {e}"
            ) from None


@register("step")
class Step(SourceBlock):
    """``y = initial`` before ``time`` (s), ``final`` from then on."""

    params = (
        Param("n", 1, "size of the output", "int", minimum=1),
        Param("time", 1.0, "step time (s)"),
        Param("initial", 0.0, "value before the step", "vector", size="n"),
        Param("final", 1.0, "value from the step time on", "vector", size="n"),
    )
    outputs = (Port("y", "n"),)

    def output(self, t, x, u, p):
        on = t >= p.time
        return ([select(on, f, i) for f, i in zip(p.final, p.initial)],)  # final from t on


@register("chirp")
class Chirp(SourceBlock):
    """Linear chirp ``y = offset + amplitude * sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T)))``.

    Frequency sweeps from ``f0`` to ``f1`` (Hz) over ``duration`` T (s), then stays at ``f1``.
    """

    params = (
        Param("n", 1, "size of the output (all elements equal)", "int", minimum=1),
        Param("amplitude", 1.0, "amplitude"),
        Param("offset", 0.0, "offset"),
        Param("f0", 0.1, "start frequency (Hz)"),
        Param("f1", 10.0, "end frequency (Hz)"),
        Param("duration", 10.0, "sweep duration (s)", minimum=1e-12),
    )
    outputs = (Port("y", "n"),)

    def output(self, t, x, u, p):
        T = p.duration
        sweep = p.f0 * t + 0.5 * (p.f1 - p.f0) * t * t / T  # phase (cycles) for t <= T
        after = p.f0 * T + 0.5 * (p.f1 - p.f0) * T + p.f1 * (t - T)  # and after T
        phase = select(t <= T, sweep, after)
        v = p.offset + p.amplitude * sin(2.0 * math.pi * phase)
        return ((v,) * p.n,)
