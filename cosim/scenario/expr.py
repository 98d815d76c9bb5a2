"""Source expressions such as ``sin(0.1*t)``, parsed into an allowed set, never ``eval``-ed.

The expression is parsed with :mod:`ast`, every node checked against a whitelist, and the tree
turned into nested closures. Allowed: numbers, the variable ``t`` (s), the constants ``pi`` and
``e``, ``+ - * / ** %``, unary minus, comparisons (giving 1.0 or 0.0), ``a if c else b``, and
the functions in :data:`FUNCTIONS`.

Values are real: a power whose result would be complex (a negative base to a non-integer
power, ``(-8)**0.5``) raises :class:`NoRealValueError`, never returns a complex number.

Numbers are doubles: a literal beyond a double's range (``1e999``, an integer of 400 digits)
is refused when the expression is compiled, and every operation is on doubles, so no
expression computes a huge integer (``10**10**10`` is ``10.0**1e10``, refused as an exponent
beyond 1000). A power that overflows is an evaluation error that names it.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable

from cosim.engine import symbolic
from cosim.errors import CosimError

MAX_EXPR_LENGTH = 2000

FUNCTIONS: dict[str, Callable[..., float]] = {
    "sin": symbolic.sin,
    "cos": symbolic.cos,
    "tan": symbolic.tan,
    "exp": symbolic.exp,
    "log": symbolic.log,
    "sqrt": symbolic.sqrt,
    "abs": abs,
    "tanh": symbolic.tanh,
    "atan": symbolic.atan,
    "atan2": math.atan2,
    "asin": symbolic.asin,
    "acos": symbolic.acos,
    "sinh": symbolic.sinh,
    "cosh": symbolic.cosh,
    "floor": lambda v: float(math.floor(v)),
    "ceil": lambda v: float(math.ceil(v)),
    "min": min,
    "max": max,
    "sign": lambda v: math.copysign(1.0, v) if v != 0 else 0.0,
    "step": lambda v: 1.0 if v >= 0 else 0.0,
}
CONSTANTS = {"pi": math.pi, "e": math.e}
# number of arguments: (least, most); every other function takes exactly one
ARITY = {"atan2": (2, 2), "min": (2, 16), "max": (2, 16)}

_BINOPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
    ast.Mod: operator.mod,
}
_CMPOPS = {
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
}


# what cannot raise at evaluation: an expression of only these can be traced (cosim.compiled)
# without losing the ExpressionError that names it
_SAFE_FUNCTIONS = ("sin", "cos", "tanh", "atan", "abs")
_SAFE_NODES = (ast.Expression, ast.Constant, ast.Name, ast.BinOp, ast.UnaryOp, ast.Call)
_SAFE_OPS = (ast.Add, ast.Sub, ast.Mult, ast.USub, ast.UAdd)


def _nonzero_number(node: ast.AST) -> bool:
    """Whether ``node`` is a finite, non-zero number, or a sign applied to one."""
    while isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        node = node.operand
    v = node.value if isinstance(node, ast.Constant) else None
    if not isinstance(v, int | float) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v)) and v != 0
    except OverflowError:  # an integer beyond a float's range
        return False


def cannot_fail(text: str) -> bool:
    """Whether the (valid) expression ``text`` can raise at no ``t``: numbers, names, ``+ - *``,
    a division by a non-zero number (``(sin(t) + 1)/2``: float division overflows to inf, it
    does not raise), unary signs and the functions sin, cos, tanh, atan, abs."""
    for node in ast.walk(ast.parse(text.strip(), mode="eval")):
        if (
            isinstance(node, ast.BinOp)
            and isinstance(node.op, ast.Div)
            and _nonzero_number(node.right)
        ):
            continue
        if isinstance(node, ast.BinOp | ast.UnaryOp) and not isinstance(node.op, _SAFE_OPS):
            return False
        if isinstance(node, ast.Call) and not (
            isinstance(node.func, ast.Name) and node.func.id in _SAFE_FUNCTIONS
        ):
            return False
        if not isinstance(node, (*_SAFE_NODES, ast.operator, ast.unaryop, ast.expr_context)):
            return False
    return True


class ExpressionError(CosimError):
    """An expression outside the allowed set, or one that failed; the message says what is
    allowed or what failed."""


class NoRealValueError(ExpressionError, ArithmeticError):
    """A power with no real value (a negative base to a non-integer power). It is also an
    :class:`ArithmeticError`, as the other evaluation errors (``log(-1)``) are, so that
    :func:`checked` and the expression block name the expression and the time."""


def depends_on_t(text: str) -> bool:
    """Whether the (valid) expression ``text`` uses the variable ``t``; one that does not is a
    constant, evaluated once at validation."""
    return any(
        isinstance(n, ast.Name) and n.id == "t"
        for n in ast.walk(ast.parse(text.strip(), mode="eval"))
    )


def compile_expr(text: str) -> Callable[[float], float]:
    """Compile ``text`` into a function of time ``t`` (s). Arithmetic errors at evaluation
    (``log(-1)``) raise :class:`ArithmeticError`/:class:`ValueError`; wrap with :func:`checked`
    for an :class:`ExpressionError`."""
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression string, got {text!r}")
    if len(text) > MAX_EXPR_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_EXPR_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError) as e:
        why = e.msg if isinstance(e, SyntaxError) else str(e)
        raise ExpressionError(f"cannot parse expression {text!r}: {why}") from None
    try:
        fn = _build(tree.body, text)
    except RecursionError:
        raise ExpressionError(f"expression {text!r} is nested too deeply") from None
    return fn


def checked(fn: Callable[[float], float], text: str) -> Callable[[float], float]:
    """``fn`` with its arithmetic errors turned into :class:`ExpressionError`."""

    def call(t: float) -> float:
        try:
            return float(fn(t))
        except (ArithmeticError, ValueError, TypeError) as e:
            raise ExpressionError(f"expression {text!r} failed at t={t:.6g}: {e}") from None

    return call


def _number(node: ast.Constant, text: str) -> float:
    """The literal ``node`` of ``text`` as a double; an :class:`ExpressionError` if no double
    holds it (``1e999`` would be inf, ``float()`` of a 400-digit integer raises)."""
    try:
        v = float(node.value)
    except OverflowError:
        v = math.inf
    if math.isfinite(v):
        return v
    literal = ast.get_source_segment(text.strip(), node) or repr(node.value)
    shown = (
        literal
        if len(literal) <= 24
        else f"{literal[:12]}...{literal[-6:]} ({len(literal)} characters)"
    )
    raise ExpressionError(
        f"the number {shown} in expression "
        f"{text if len(text) <= 60 else text[:57] + '...'!r} is beyond a double's range "
        "(about 1.8e308): write a smaller number"
    )


def _build(node: ast.AST, text: str) -> Callable[[float], float]:
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, int | float)
        and not isinstance(node.value, bool)
    ):
        v = _number(node, text)
        return lambda t: v
    if isinstance(node, ast.Name):
        if node.id == "t":
            return lambda t: t
        if node.id in CONSTANTS:
            c = CONSTANTS[node.id]
            return lambda t: c
        raise ExpressionError(
            f"unknown name '{node.id}' in {text!r}; allowed: t, "
            + ", ".join(CONSTANTS)
            + ", and the functions "
            + ", ".join(FUNCTIONS)
        )
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        op, a, b = _BINOPS[type(node.op)], _build(node.left, text), _build(node.right, text)
        if op is operator.pow:
            shown = ast.unparse(node)

            def power(t: float) -> float:
                base, ex = a(t), b(t)
                if abs(ex) > 1e3:
                    raise ValueError("exponent too large")
                try:
                    r = base**ex
                except OverflowError:
                    raise OverflowError(
                        f"'{shown}' is ({base!r})**{ex!r}, beyond a double's range"
                    ) from None
                if r.__class__ is complex:
                    raise NoRealValueError(
                        f"'{shown}' is ({base!r})**{ex!r}: a negative base to a non-integer "
                        "power has no real value; keep the base non-negative (abs(), max(0, ...)) "
                        "or the exponent an integer"
                    )
                return r

            return power
        if isinstance(node.left, ast.Constant):
            c = a(0.0)
            return lambda t: op(c, b(t))
        if isinstance(node.right, ast.Constant):
            c = b(0.0)
            return lambda t: op(a(t), c)
        return lambda t: op(a(t), b(t))
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        a = _build(node.operand, text)
        return (lambda t: -a(t)) if isinstance(node.op, ast.USub) else a
    if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _CMPOPS:
        op = _CMPOPS[type(node.ops[0])]
        a, b = _build(node.left, text), _build(node.comparators[0], text)
        return lambda t: 1.0 if op(a(t), b(t)) else 0.0
    if isinstance(node, ast.IfExp):
        c, a, b = _build(node.test, text), _build(node.body, text), _build(node.orelse, text)
        return lambda t: a(t) if c(t) else b(t)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        if node.func.id not in FUNCTIONS:
            raise ExpressionError(
                f"unknown function '{node.func.id}' in {text!r}; allowed: " + ", ".join(FUNCTIONS)
            )
        f = FUNCTIONS[node.func.id]
        lo, hi = ARITY.get(node.func.id, (1, 1))
        if not lo <= len(node.args) <= hi:
            want = str(lo) if lo == hi else f"{lo} to {hi}"
            raise ExpressionError(
                f"{node.func.id}() takes {want} argument(s), got {len(node.args)} in {text!r}"
            )
        args = [_build(a, text) for a in node.args]
        if len(args) == 1 and isinstance(node.args[0], ast.Name) and node.args[0].id == "t":
            return f  # sin(t): the function itself
        if len(args) == 1:
            a0 = args[0]
            return lambda t: f(a0(t))
        return lambda t: f(*[a(t) for a in args])
    raise ExpressionError(
        f"'{ast.unparse(node) if hasattr(ast, 'unparse') else node}' is not allowed in an "
        f"expression ({text!r}); use numbers, t, + - * / ** %, comparisons and "
        + ", ".join(FUNCTIONS)
    )
