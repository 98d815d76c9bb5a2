"""One block on its own, traced as the compiled engine traces it: its ``output`` and ``step`` as
generated code callable with floats (:func:`trace_block`; :func:`cosim.testing.traced_block`
is the front end for block authors, ``cosim blocks TYPE`` says whether a block inlines).
"""

from __future__ import annotations

import linecache
import math
from dataclasses import dataclass
from typing import Any

from cosim.compiled.program import Program
from cosim.engine.symbolic import Sym, TracingError

_counter = [0]


@dataclass
class TracedBlock:
    """A block's ``output`` and ``step`` as generated code, callable with floats.

    ``output``/``step`` are ``None`` where the block's method cannot be traced (the compiled
    engine then calls the method instead); ``source`` is the generated code.
    """

    output: Any
    step: Any
    source: str


def _function(P: Program, name: str, args: list[str], unpack: list[str], result: str):
    P.items[0:0] = [(1, line) for line in unpack]
    P.line(f"return {result}")
    P.optimize()
    src, _ = P.render(f"def {name}({', '.join(args)}):")
    _counter[0] += 1
    filename = f"<cosim-traced-{_counter[0]}>"
    linecache.cache[filename] = (len(src), None, src.splitlines(True), filename)
    ns: dict[str, Any] = {}
    glb = {k: v for k, v in P.glb.items() if v is not None}
    exec(compile(src, filename, "exec"), {**glb, "isfinite": math.isfinite}, ns)
    return ns[name], src


def trace_block(block, p, in_sizes: list[int], n_x: int, h: float) -> TracedBlock:
    """Trace ``block.output`` and ``block.step`` (step ``h``, s) for inputs of ``in_sizes``
    and ``n_x`` states."""
    sources = []
    fns = []
    for what in ("output", "step"):
        P = Program()
        t = Sym("t", P)
        x = [Sym(f"x{j}", P) for j in range(n_x)]
        u = [tuple(Sym(f"u{i}_{j}", P) for j in range(n)) for i, n in enumerate(in_sizes)]
        unpack = [f"{', '.join(s.text for s in x)}, = x"] if x else []
        unpack += [f"{', '.join(s.text for s in ui)}, = u[{i}]" for i, ui in enumerate(u) if ui]
        try:
            if not block.traceable(p):
                raise TracingError(f"{type(block).__name__} is not traced")
            if what == "output":
                vals = block.output(t, x, u, p)
                result = "(" + "".join(P.fmt(tuple(v)) + ", " for v in vals) + ")"
                fn, src = _function(P, "traced_output", ["t", "x", "u"], unpack, result)
            else:
                vals = block.traced_step(t, h, x, u, p)
                result = "[" + ", ".join(P.fmt(v) for v in vals) + "]"
                fn, src = _function(P, "traced_step", ["t", "h", "x", "u"], unpack, result)
        except Exception:
            fn, src = None, ""
        fns.append(fn)
        sources.append(src)
    return TracedBlock(fns[0], fns[1], "\n".join(sources))
