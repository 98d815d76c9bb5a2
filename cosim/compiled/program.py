"""Generated code as a program of statements, and the tracer that writes it.

:class:`Program` is the :class:`~cosim.engine.symbolic.Tracer` of the compiled engine: every
operation a block performs on :class:`~cosim.engine.symbolic.Sym` values becomes a statement
(:class:`Stmt`), with the names it defines, whether it can raise and which block and phase it
belongs to. The program then removes what is computed twice or never used and writes values
used once into their use (:meth:`Program.optimize`), and renders Python source
(:meth:`Program.render`) with a map from each line to its block and phase.
"""

from __future__ import annotations

import keyword
import math
import re
from collections import Counter
from typing import Any

from cosim.engine.symbolic import Sym, Tracer, TracingError

NAME_RE = re.compile(r"\bv\d+\b")


IDENT_RE = re.compile(r"\b[A-Za-z_][A-Za-z0-9_]*\b")


MAX_NEST = 40  # parenthesis depth up to which single-use values are written into their use


def _substitute_once(text: str, name: str, value: str) -> str:
    """``text`` with its first use of the value name ``name`` (``v12``) replaced by ``value``
    (no regular expression built per name: the optimizer does this thousands of times)."""
    for m in NAME_RE.finditer(text):
        if m.group() == name:
            return text[: m.start()] + value + text[m.end() :]
    return text


class Stmt:
    """``targets = text``: one generated statement."""

    __slots__ = ("depth", "fallible", "multi", "owner", "pure", "region", "targets", "text")

    def __init__(self, targets, text, pure, owner, region, fallible=False, multi=False):
        self.targets = targets
        self.text = text
        self.pure = pure
        self.owner = owner
        self.region = region
        self.depth = 0
        # an operation that can raise (division by a variable, sin, a helper): kept where it
        # is, alone in its statement, so that the same error comes first as in the interpreter
        self.fallible = fallible
        self.multi = multi  # a call returning a sequence: ``a, b, = f(...)``


_CANNOT_RAISE = (abs, math.tanh, math.atan)


TEMPLATE_NAMES = (
    "isfinite",
    "_LOOPS",
    "_solve_inverse",
    "_loop_fail",
    "_loop_singular",
    "_nonfinite",
    "_check_states",
    "max",
    "len",
    "list",
    "zip",
    "sum",
    "all",
    "map",
)  # for every float argument


def _is_one(v: Any) -> bool:
    return v.__class__ in (float, int) and v == 1


class Program(Tracer):
    """The statements and template lines of the generated function, and the tracer."""

    def __init__(self):
        self.items: list[tuple[int, Any]] = []  # (indent, Stmt | str)
        self.indent = 1
        self.cse: dict[str, Any] = {}
        self.glb: dict[str, Any] = {"_inf": math.inf, "_nan": math.nan, "abs": abs}
        for name in TEMPLATE_NAMES:  # taken by the generated code's own helpers
            self.glb.setdefault(name, None)
        self.counter = 0
        self.owner: tuple[str, str] | None = None
        self.region = 0
        self.capture: list[Stmt] | None = None
        self.undo: list[str] = []
        self.negated: dict[str, Sym] = {}  # name of -x -> x

    # -- text of values -----------------------------------------------------------------
    def fmt(self, v: Any) -> str:
        cls = v.__class__
        if cls is Sym:
            return v.text
        if cls is not float and isinstance(v, float):  # a float subclass (a marked constant)
            v, cls = float(v), float
        if cls is float:
            if v != v:
                return "_nan"
            if v in (math.inf, -math.inf):
                return "_inf" if v > 0 else "(-_inf)"
            r = repr(v)
            return f"({r})" if r[0] == "-" else r
        if cls is int:
            return repr(v) if v >= 0 else f"({v!r})"
        if cls is tuple and all(e.__class__ in (float, int, Sym) for e in v):
            return "(" + "".join(self.fmt(e) + ", " for e in v) + ")"
        raise TracingError(f"cannot trace a value of type {cls.__name__}")

    def global_name(self, base: str, obj: Any) -> str:
        if not base.isidentifier() or keyword.iskeyword(base):  # "<lambda>"
            base = "f_" + re.sub(r"\W", "_", base)
        name = base
        k = 0
        while name in self.glb and self.glb[name] is not obj:
            k += 1
            name = f"{base}_{k}"
        self.glb[name] = obj
        return name

    # -- statements -----------------------------------------------------------------------
    def _add(self, st: Stmt) -> None:
        if self.capture is not None:
            self.capture.append(st)
        else:
            self.items.append((self.indent, st))

    def let(self, text: str, region: int, fallible: bool = False) -> Sym:
        hit = self.cse.get(text)
        if hit is not None:
            return hit
        name = f"v{self.counter}"
        self.counter += 1
        self._add(Stmt([name], text, True, self.owner, region, fallible))
        s = Sym(name, self, region)
        self.cse[text] = s
        self.undo.append(text)
        return s

    def effect(self, text: str) -> Sym:
        """A statement with effects (a method call): never shared, moved or dropped."""
        name = f"v{self.counter}"
        self.counter += 1
        region = self.region
        self._add(Stmt([name], text, False, self.owner, region))
        return Sym(name, self, region)

    def line(self, text: str, indent: int | None = None) -> None:
        self.items.append((self.indent if indent is None else indent, text))

    def mark(self) -> tuple[int, int, int]:
        target = self.capture if self.capture is not None else self.items
        return (len(target), len(self.undo), self.counter)

    def rollback(self, mark: tuple[int, int, int]) -> None:
        target = self.capture if self.capture is not None else self.items
        del target[mark[0] :]
        for text in self.undo[mark[1] :]:
            self.cse.pop(text, None)
        del self.undo[mark[1] :]

    # -- the tracer -----------------------------------------------------------------------
    @staticmethod
    def _region(*vals: Any) -> int:
        return max((v.region for v in vals if v.__class__ is Sym), default=0)

    def binop(self, op: str, a: Any, b: Any) -> Any:
        # exact identities only (IEEE 754: x - y is x + (-y), negation flips the sign bit):
        # the generated code must give the interpreter's bits
        neg = self.negated
        if op == "*":
            if b.__class__ is Sym and a.__class__ in (float, int) and abs(a) == 1:
                return b if a > 0 else self.unary("-", b)
            if a.__class__ is Sym and b.__class__ in (float, int) and abs(b) == 1:
                return a if b > 0 else self.unary("-", a)
        elif op == "/" and _is_one(b):
            return a
        elif op == "-":
            if b.__class__ in (float, int) and b == 0 and math.copysign(1, b) > 0:
                return a
            if b.__class__ is Sym and b.text in neg:
                return self.binop("+", a, neg[b.text])  # a - (-x) = a + x
        elif op == "+":
            if b.__class__ is Sym and b.text in neg:
                return self.binop("-", a, neg[b.text])  # a + (-x) = a - x
            if a.__class__ is Sym and a.text in neg:
                return self.binop("-", b, neg[a.text])  # (-x) + b = b - x
        fallible = op in ("**", "%") or (
            op == "/" and not (b.__class__ in (float, int) and b != 0 and math.isfinite(b))
        )
        return self.let(f"{self.fmt(a)} {op} {self.fmt(b)}", self._region(a, b), fallible)

    def unary(self, op: str, a: Sym) -> Sym:
        if a.text in self.negated:
            return self.negated[a.text]  # -(-x) = x
        s = self.let(f"{op}{a.text}", a.region)
        self.negated[s.text] = a
        return s

    def call(self, name: str, fn, args: tuple, n: int | None = None):
        g = self.global_name(name, fn)
        text = f"{g}({', '.join(self.fmt(a) for a in args)})"
        region = self._region(*args)
        fallible = fn not in _CANNOT_RAISE
        if n is None:
            return self.let(text, region, fallible)
        hit = self.cse.get(text)
        if hit is not None:
            return hit
        names = [f"v{self.counter + i}" for i in range(n)]
        self.counter += n
        self._add(Stmt(names, text, True, self.owner, region, fallible, multi=True))
        out = [Sym(nm, self, region) for nm in names]
        self.cse[text] = out
        self.undo.append(text)
        return out

    def select(self, c: Sym, a: Any, b: Any) -> Any:
        return self.let(f"{self.fmt(a)} if {c.text} else {self.fmt(b)}", self._region(c, a, b))

    # -- clean-up and rendering -----------------------------------------------------------
    def _texts(self):
        for _, it in self.items:
            yield it.text if it.__class__ is Stmt else it

    def optimize(self) -> None:
        """Drop unused pure statements; write single-use values into their use."""
        uses: Counter = Counter()
        for text in self._texts():
            uses.update(NAME_RE.findall(text))
        items = self.items
        alive = [True] * len(items)
        defs = {}
        for k, (_, it) in enumerate(items):
            if it.__class__ is Stmt:
                for nm in it.targets:
                    defs[nm] = k
        work = list(range(len(items)))
        while work:
            k = work.pop()
            it = items[k][1]
            if not alive[k] or it.__class__ is not Stmt or not it.pure or it.fallible:
                continue
            if any(uses[nm] for nm in it.targets):
                continue
            alive[k] = False
            for nm in NAME_RE.findall(it.text):
                uses[nm] -= 1
                if uses[nm] == 0 and nm in defs:
                    work.append(defs[nm])
        self.items = items = [x for x, a in zip(items, alive) if a]
        # forward substitution within runs of statements at one indentation
        user: dict[str, int] = {}
        for k, (_, it) in enumerate(items):
            text = it.text if it.__class__ is Stmt else it
            for nm in set(NAME_RE.findall(text)):
                user[nm] = k if nm not in user else -1
        drop = set()
        for k, (ind, it) in enumerate(items):
            if it.__class__ is not Stmt or not it.pure or it.multi or it.fallible:
                continue
            nm = it.targets[0]
            j = user.get(nm, -1)
            if j <= k or uses[nm] != 1:
                continue
            ok = all(items[m][1].__class__ is Stmt and items[m][0] == ind for m in range(k, j + 1))
            tgt = items[j][1]
            if not ok or tgt.owner != it.owner or it.depth >= MAX_NEST:
                continue
            tgt.text = _substitute_once(tgt.text, nm, f"({it.text})")
            tgt.depth = max(tgt.depth, it.depth + 1)
            drop.add(k)
        self.items = [x for k, x in enumerate(items) if k not in drop]

    def render(self, header: str) -> tuple[str, dict[int, tuple[str, str]]]:
        lines = [header]
        owners: dict[int, tuple[str, str]] = {}
        for ind, it in self.items:
            pad = "    " * ind
            if it.__class__ is Stmt:
                lhs = ", ".join(it.targets) + ("," if it.multi else "")
                lines.append(f"{pad}{lhs} = {it.text}")
                if it.owner is not None:
                    owners[len(lines)] = it.owner
            else:
                lines.append(pad + it)
        return "\n".join(lines) + "\n", owners
