"""Symbolic tracing of block maths, for the compiled engine (:mod:`cosim.compiled.generator`).

A block's ``output``/``step`` are written for plain floats. Called with :class:`Sym` values
instead, the same code records every arithmetic operation, in the order Python evaluates it,
as a statement of generated code; the compiled engine then runs that code, which gives the
same floats bit for bit (the same operations on the same operands in the same order).

What cannot be traced raises :class:`TracingError` (a branch on a value, ``float(sym)``,
``math.sin(sym)``); the compiled engine then calls the block's method instead. Block code
that should trace uses the dispatching functions here where it needs them:

* :func:`sin`, :func:`cos`, ...: ``math`` for floats, a traced call for symbols;
* :func:`select`: ``a if c else b`` on a traced comparison;
* :func:`apply`: any pure Python function, called for floats, traced as a call for symbols.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol


class TracingError(Exception):
    """The block's code cannot be traced (it branches on a value, converts to float, ...)."""


class Sym:
    """A traced float: the name (or literal text) of a value in generated code.

    ``region`` is the innermost algebraic-loop region the value depends on (0: none); the
    generator hoists statements that do not depend on the loop it is inside of.
    """

    __slots__ = ("region", "text", "tracer")

    def __init__(self, text: str, tracer: Tracer, region: int = 0):
        self.text = text
        self.tracer = tracer
        self.region = region

    def __repr__(self) -> str:
        return f"Sym({self.text})"

    # arithmetic, in both operand orders
    def __add__(self, o):
        return self.tracer.binop("+", self, o)

    def __radd__(self, o):
        return self.tracer.binop("+", o, self)

    def __sub__(self, o):
        return self.tracer.binop("-", self, o)

    def __rsub__(self, o):
        return self.tracer.binop("-", o, self)

    def __mul__(self, o):
        return self.tracer.binop("*", self, o)

    def __rmul__(self, o):
        return self.tracer.binop("*", o, self)

    def __truediv__(self, o):
        return self.tracer.binop("/", self, o)

    def __rtruediv__(self, o):
        return self.tracer.binop("/", o, self)

    def __pow__(self, o):
        return self.tracer.binop("**", self, o)

    def __rpow__(self, o):
        return self.tracer.binop("**", o, self)

    def __mod__(self, o):
        return self.tracer.binop("%", self, o)

    def __rmod__(self, o):
        return self.tracer.binop("%", o, self)

    def __neg__(self):
        return self.tracer.unary("-", self)

    def __pos__(self):
        return self

    def __abs__(self):
        return self.tracer.call("abs", abs, (self,))

    # comparisons give traced truth values, usable only through select()
    def __lt__(self, o):
        return self.tracer.binop("<", self, o)

    def __le__(self, o):
        return self.tracer.binop("<=", self, o)

    def __gt__(self, o):
        return self.tracer.binop(">", self, o)

    def __ge__(self, o):
        return self.tracer.binop(">=", self, o)

    __hash__ = object.__hash__

    def __bool__(self):
        raise TracingError("a branch on a traced value")

    def _untraceable(self, *_):
        raise TracingError("a conversion of a traced value")

    __float__ = __int__ = __index__ = __round__ = __trunc__ = __floor__ = __ceil__ = _untraceable
    __eq__ = __ne__ = _untraceable  # type: ignore[assignment]


class Tracer(Protocol):
    """Where traced operations go; :class:`cosim.compiled.program.Program` implements it."""

    def binop(self, op: str, a: Any, b: Any) -> Sym: ...

    def unary(self, op: str, a: Sym) -> Sym: ...

    def call(self, name: str, fn: Callable, args: tuple, n: int | None = None) -> Any: ...

    def select(self, c: Sym, a: Any, b: Any) -> Sym: ...


def _first_sym(args: tuple) -> Sym | None:
    for a in args:
        if a.__class__ is Sym:
            return a
    return None


def apply(fn: Callable, *args: Any, n: int | None = None) -> Any:
    """``fn(*args)``; traced as one call of ``fn`` if an argument is a :class:`Sym`.

    ``fn`` must be pure (a function of its arguments only). ``n``: the number of values it
    returns (a sequence of ``n`` floats), or ``None`` for one float.
    """
    s = _first_sym(args)
    if s is None:
        return fn(*args)
    return s.tracer.call(getattr(fn, "__name__", "fn"), fn, args, n)


def select(c: Any, a: Any, b: Any) -> Any:
    """``a if c else b`` where ``c`` is a traced comparison (floats: plain Python)."""
    if c.__class__ is Sym:
        return c.tracer.select(c, a, b)
    return a if c else b


def total(xs) -> Any:
    """``0.0 + x0 + x1 + ...``, added left to right.

    What ``sum`` does for floats up to Python 3.11; from 3.12 ``sum`` compensates rounding,
    which would make results depend on the Python version (and differ from traced code).
    """
    acc = 0.0
    for x in xs:
        acc = acc + x
    return acc


def dot(a, b) -> Any:
    """``0.0 + a0 b0 + a1 b1 + ...``, added left to right (see :func:`total`)."""
    acc = 0.0
    for x, y in zip(a, b):
        acc = acc + x * y
    return acc


def _dispatch(name: str, f: Callable[[float], float]) -> Callable[[Any], Any]:
    def g(x):
        if x.__class__ is Sym:
            return x.tracer.call(name, f, (x,))
        return f(x)

    g.__name__ = name
    g.__doc__ = f"``math.{name}`` for floats, a traced call for :class:`Sym` values."
    return g


sin = _dispatch("sin", math.sin)
cos = _dispatch("cos", math.cos)
tan = _dispatch("tan", math.tan)
exp = _dispatch("exp", math.exp)
log = _dispatch("log", math.log)
sqrt = _dispatch("sqrt", math.sqrt)
tanh = _dispatch("tanh", math.tanh)
atan = _dispatch("atan", math.atan)
asin = _dispatch("asin", math.asin)
acos = _dispatch("acos", math.acos)
sinh = _dispatch("sinh", math.sinh)
cosh = _dispatch("cosh", math.cosh)
