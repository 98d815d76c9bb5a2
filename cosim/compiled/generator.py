"""The compiled engine: a diagram's whole run loop generated as one Python function.

:class:`cosim.engine.master.Master` interprets a compiled diagram: per step it calls every block's
methods and routes tuples between them. That costs far more than the blocks' arithmetic for
the small models of teleoperation (2-vectors). This module instead generates, once per run,
the source of one function that does exactly what the interpreter does, in the same order,
with every block's maths inlined as statements on local variables:

1. **Tracing.** Each block's own ``output``/``step`` is called with
   :class:`cosim.engine.symbolic.Sym` values; every operation it performs becomes a statement
   (:class:`Program`). The block's code is written once, for floats; the generated code
   performs the same operations on the same operands in the same order, so the results are
   the interpreter's bit for bit. A block that cannot be traced (it branches on a value, it is
   an FMU) is called instead, as a method; an FMU of Real scalars through
   :class:`cosim.compiled.fmu_code.FMUCall`, whose calls C makes too.
2. **Routing** is resolved at generation time: a block's input is the variable that holds its
   source's output at that point of the schedule (an environment of names), so a wire costs
   nothing at run time.
3. **Algebraic loops**: the interpreter's Newton/Broyden iteration (same start value, same
   finite-difference Jacobian, same update, same tests), unrolled for the loop's unknowns, with
   the loop's blocks inlined in the iteration. Statements that do not depend on the unknowns
   are hoisted out of the iteration (computed once per step).
4. **Clean-up**: common subexpressions are computed once, unused values not at all, and a value
   used once is written into its use.

Everything a run promises stays: recording, streaming to the sink, progress, non-finite stops
(same messages), loop statistics, and an error in a block named with its phase and time (from
the line of generated code that raised).
"""

from __future__ import annotations

import linecache
import math
from dataclasses import dataclass, field
from typing import Any

from cosim.compiled import fmu_code, me_code
from cosim.compiled.loop_code import emit_loop, emit_loop_state_load, emit_loop_state_store
from cosim.compiled.program import IDENT_RE, Program, Stmt
from cosim.compiled.reuse import keep, lookup, structure_key, symbolic_params
from cosim.compiled.rk4_code import emit_monolithic_step
from cosim.engine.block import ExternalStateBlock, python_only_note
from cosim.engine.linalg import solve_inverse
from cosim.engine.master import NotCompilable
from cosim.engine.schedule import Loop
from cosim.engine.symbolic import Sym, TracingError

CHUNK = 200  # terms per statement of a long sum in generated code
MAX_UNKNOWNS = 12  # loops with more torn scalars are left to the interpreter


# ---------------------------------------------------------------------------------------------


@dataclass
class CompiledRun:
    """The generated function and what is needed to interpret its failures."""

    fn: Any
    source: str
    filename: str
    owners: dict[int, tuple[str, str]]
    traced: list[str] = field(default_factory=list)  # "block.output" / "block.step" inlined
    called: list[str] = field(default_factory=list)  # ... called as methods
    c: Any = None  # the C backend's runner (cosim.compiled.c_translate), where the code translates
    c_note: str = ""  # why not
    make_fn: Any = None  # compiles ``fn`` (left None where C runs the code)
    glb: dict = field(default_factory=dict)  # the code's globals

    def locate(self, tb) -> tuple[tuple[str, str] | None, dict]:
        """(block, phase) of the generated line a traceback passes through, and that frame's
        locals."""
        found, loc = None, {}
        while tb is not None:
            if tb.tb_frame.f_code.co_filename == self.filename:
                found = self.owners.get(tb.tb_lineno)
                loc = tb.tb_frame.f_locals
            tb = tb.tb_next
        if self.c is not None and not loc:  # the C backend: where its last chunk got to
            loc = {"k": self.c.k, "t": self.c.t}
        return found, loc


_counter = [0]


class Generator:
    """Generates the run function of a :class:`cosim.engine.master.Master`."""

    def __init__(self, master):
        self.m = master
        c = master.c
        self.c = c
        self.P = Program()
        self.traced: set[str] = set()
        self.called: set[str] = set()
        self.untraced: dict[str, str] = {}  # "block.output" -> why it is not traced
        dg = master.dg
        bidx = {n: i for i, n in enumerate(c.names)}
        self.in_sizes = [[len(u) for u in c.U[b]] for b in range(len(c.names))]
        self.out_sizes = [[len(y) for y in c.Y[b]] for b in range(len(c.names))]
        self.external = [isinstance(blk, ExternalStateBlock) for blk in c.blocks]
        self.routes: dict[tuple[int, int], list[tuple[int, tuple]]] = {}
        self.delayed: list[tuple[tuple, tuple]] = []
        for w in dg.wires:
            s, d = bidx[w.src], bidx[w.dst]
            didx = w.dst_idx if w.dst_idx is not None else list(range(len(w.src_idx)))
            for ks, kd in zip(w.src_idx, didx):
                key = (d, w.dst_port, kd)
                if w.delayed:
                    self.delayed.append(((s, w.src_port, ks), key))
                else:
                    self.routes.setdefault((s, w.src_port), []).append((ks, key))
        # the environment: what holds each output, input and state element now
        self.Y: dict[tuple, Any] = {}
        self.U: dict[tuple, Any] = {}
        self.X: dict[tuple, Any] = {}
        for b in range(len(c.names)):
            for o, n in enumerate(self.out_sizes[b]):
                for k in range(n):
                    self.Y[(b, o, k)] = float(c.Y[b][o][k])
            for i, n in enumerate(self.in_sizes[b]):
                for j in range(n):
                    self.U[(b, i, j)] = c.U[b][i][j]
        self.regions = 0
        self.pass_phase = "output"  # "step" in the RK stages of coupling: monolithic
        # the blocks' numbers as symbols (cosim.compiled.reuse); a block whose trace needs
        # its values is traced with them (``concrete``)
        self.psym, self.slots = symbolic_params(c.blocks, c.params, self.P)
        self.concrete: set[int] = set()
        self._t1_from = 0  # P.undo's entries from here on may name the stage time t1
        self.t1_text = ""  # what t1 holds where the code is now (rk4_code)

    # -- small helpers ------------------------------------------------------------------------
    def sym(self, name: str, region: int = 0) -> Sym:
        return Sym(name, self.P, region)

    def state_names(self, b: int) -> list[str]:
        if self.external[b]:
            return [f"cx{b}_h"]
        return [f"cx{b}_{j}" for j in range(len(self.c.x0[b]))]

    def inputs_of(self, b: int) -> list[tuple]:
        return [tuple(self.U[(b, i, j)] for j in range(n)) for i, n in enumerate(self.in_sizes[b])]

    def state_of(self, b: int) -> Any:
        if self.external[b]:
            return self.X[(b, "h")]
        return [self.X[(b, j)] for j in range(len(self.c.x0[b]))]

    def _args_text(self, b: int, x: Any) -> tuple[str, str]:
        P = self.P
        xt = P.fmt(x) if x.__class__ is Sym else "[" + ", ".join(P.fmt(v) for v in x) + "]"
        ut = "[" + ", ".join(P.fmt(u) for u in self.inputs_of(b)) + "]"
        return xt, ut

    def route(self, b: int, o: int) -> None:
        for k, key in self.routes.get((b, o), ()):
            self.U[key] = self.Y[(b, o, k)]

    def _valid(self, vals: Any, sizes: list[int]) -> bool:
        if not isinstance(vals, list | tuple) or len(vals) != len(sizes):
            return False
        for v, n in zip(vals, sizes):
            if not isinstance(v, list | tuple) or len(v) != n:
                return False
            for e in v:
                if e.__class__ not in (Sym, float, int):
                    return False
                if e.__class__ is Sym and e.tracer is not self.P:
                    return False
        return True

    # -- one block's output and step ------------------------------------------------------------
    def _traced(self, name: str, what: str, fn, valid) -> Any:
        """``fn()`` (the block's method on symbols), or None where it cannot be traced (its
        statements are taken back; the method is then called instead)."""
        P = self.P
        mark = P.mark()
        try:
            vals = fn()
            if not valid(vals):
                raise TracingError(f"{what} of the wrong shape")
        except Exception as e:
            P.rollback(mark)
            self.untraced[f"{name}.{what}"] = str(e) or type(e).__name__
            return None
        self.traced.add(f"{name}.{what}")
        return vals

    def _traced_params(self, b: int, what: str, fn, valid) -> Any:
        """:meth:`_traced` of ``fn(p)`` with block ``b``'s numbers as symbols, else (its trace
        needs their values) with the values, the block then counted as ``concrete``."""
        ps = self.psym[b]
        if ps is not None and b not in self.concrete:
            vals = self._traced(self.c.names[b], what, lambda: fn(ps), valid)
            if vals is not None:
                return vals
            self.concrete.add(b)
        return self._traced(self.c.names[b], what, lambda: fn(self.c.params[b]), valid)

    def _method_call(self, b: int, what: str, t: Sym, x: Any, h: float | None = None) -> Sym:
        """The generated code calls ``block.<what>(...)``: the result, as one value."""
        c, P = self.c, self.P
        self.called.add(f"{c.names[b]}.{what}")
        xt, ut = self._args_text(b, x)
        bn = P.global_name(f"B{b}", c.blocks[b])
        pn = P.global_name(f"P{b}", c.params[b])
        th = t.text if h is None else f"{t.text}, {h!r}"
        return P.effect(f"{bn}.{what}({th}, {xt}, {ut}, {pn})")

    def emit_output(self, b: int, t: Sym, phase: str, outs: list[int] | None = None) -> None:
        c, P = self.c, self.P
        blk, p, name = c.blocks[b], c.params[b], c.names[b]
        P.owner = (name, phase)
        x = self.state_of(b)
        sizes = self.out_sizes[b]
        ys = None
        if not self.external[b] and blk.traceable(p):
            ys = self._traced_params(
                b,
                "output",
                lambda pp: blk.output(t, x, self.inputs_of(b), pp),
                lambda v: self._valid(v, sizes),
            )
        if ys is None and me_code.c_capable(blk):  # a Model Exchange FMU's calls, C too
            ys = me_code.emit_output(self, b, t, x)
        elif ys is None and self.external[b] and fmu_code.c_capable(blk):  # FMI calls, C too
            self.concrete.add(b)
            ys = fmu_code.emit_output(self, b, t, x)
        if ys is None:
            self.concrete.add(b)
            r = self._method_call(b, "output", t, x)
            ys = [
                [P.let(f"{r.text}[{o}][{k}]", r.region) for k in range(n)]
                for o, n in enumerate(sizes)
            ]
        P.owner = None
        for o in range(len(sizes)) if outs is None else outs:
            for k in range(sizes[o]):
                self.Y[(b, o, k)] = ys[o][k]
            self.route(b, o)

    def emit_step(self, b: int, t: Sym, h: float) -> None:
        c, P = self.c, self.P
        if self.external[b]:  # an FMU: its state is a handle the method returns
            P.owner = (c.names[b], "step")
            if fmu_code.c_capable(c.blocks[b]):  # FMI calls, C too; the handle stays
                fmu_code.emit_step(self, b, t, h, self.state_of(b))
            else:
                self.X[(b, "h")] = self._method_call(b, "step", t, self.state_of(b), h)
            P.owner = None
            return
        blk = c.blocks[b]
        xn = self._state_vector(b, "step", t, h, lambda x, u, pp: blk.traced_step(t, h, x, u, pp))
        for j, v in enumerate(xn):
            self.X[(b, j)] = v

    def emit_derivative(self, b: int, t: Any) -> list[Any]:
        """The joined block ``b``'s derivative at ``t`` with the environment's states and
        inputs (a stage of ``coupling: monolithic``)."""
        blk = self.c.blocks[b]
        return self._state_vector(
            b, "derivative", t, None, lambda x, u, pp: blk.derivative(t, x, u, pp)
        )

    def _state_vector(self, b: int, what: str, t: Any, h: float | None, traced) -> list[Any]:
        """Block ``b``'s ``what`` (``step`` or ``derivative``: one value per state) traced
        with the environment's states and inputs, or called as a method where it cannot be."""
        c, P = self.c, self.P
        blk, p, name = c.blocks[b], c.params[b], c.names[b]
        P.owner = (name, "step")
        x = self.state_of(b)
        n = len(x)
        vals = None
        if blk.traceable(p):
            vals = self._traced_params(
                b,
                what,
                lambda pp: traced(x, self.inputs_of(b), pp),
                lambda v: self._valid([v], [n]),
            )
        if vals is None and me_code.c_capable(blk):  # a Model Exchange FMU's calls, C too
            vals = me_code.emit_state(self, b, what, t, x, h)
        if vals is None:
            self.concrete.add(b)
            r = self._method_call(b, what, t, x, h)
            vals = [P.let(f"{r.text}[{j}]", r.region) for j in range(n)]
        P.owner = None
        return list(vals)

    def set_state(self, b: int, xb: Any) -> None:
        if self.external[b]:
            self.X[(b, "h")] = xb
        else:
            for j, v in enumerate(xb):
                self.X[(b, j)] = v

    def emit_monolithic(self, t: Sym, h: float) -> None:
        """One step of ``coupling: monolithic`` (:mod:`cosim.compiled.rk4_code`)."""
        emit_monolithic_step(self, t, h)

    # -- algebraic loops -----------------------------------------------------------------------
    def emit_loop(self, li: int, loop, t: Sym) -> None:
        """The loop's iteration, unrolled (:func:`cosim.compiled.loop_code.emit_loop`)."""
        emit_loop(self, li, loop, t)

    # -- a pass over the schedule -----------------------------------------------------------------
    def output_pass(self, t: Sym, schedule: list) -> None:
        for item in schedule:
            if isinstance(item, Loop):
                self.emit_loop(self.c.loops.index(item), item, t)
            else:
                self.emit_output(item, t, self.pass_phase)

    def emit_record(self, t: Sym) -> None:
        P = self.P
        vals = [P.fmt(self.Y[(b, o, k)]) for b, o, k in self.c.rec_get]
        P.line(f"_row = ({', '.join(['t', *vals])},)")
        P.line("if not isfinite(sum(_row)) and not all(map(isfinite, _row)):")
        P.line(f"_nonfinite(t, {self._all_states()}, {self._all_outputs()})", P.indent + 1)
        P.line("_append(_pack(*_row))")  # packed doubles: far cheaper than floats in a list
        P.line(f"if len(_chunks) >= {self.flush_rows}:")
        P.line("_flush()", P.indent + 1)

    def c_note(self, e) -> str:
        """Why the run is generated Python, not C, in one sentence naming the block (a
        :class:`cosim.compiled.c_translate.NotTranslatable` ``e``)."""
        if e.owner is None:
            return str(e)
        name, phase = e.owner
        b = self.c.names.index(name) if name in self.c.names else None
        kind = (
            ""
            if b is None
            else f" ({self.c.blocks[b].type_name or type(self.c.blocks[b]).__name__})"
        )
        if e.method:
            what = "output" if phase == "output" else "step"
            why = self.untraced.get(f"{name}.{what}") or self.untraced.get(f"{name}.derivative")
            why = why or "its code is not traced"
            return f"block '{name}'{kind}: its {what} runs as a Python method, not traced: {why}"
        return f"block '{name}'{kind}, {phase}: {e} has no C form"

    def _sum(self, terms: list[str], var: str) -> str:
        """``terms`` added left to right, as text; a long sum in chunks of CHUNK terms into
        ``var`` (a chain of thousands nests too deep for compile())."""
        if len(terms) <= CHUNK:
            return " + ".join(terms)
        L = self.P.line
        L(f"{var} = {' + '.join(terms[:CHUNK])}")
        for a in range(CHUNK, len(terms), CHUNK):
            L(f"{var} = {' + '.join([var, *terms[a : a + CHUNK]])}")
        return var

    def emit_state_check(self, h: float) -> None:
        """The interpreter's test of the states after a step (a block's sum not finite and an
        element not finite: an error), once over all blocks, the per-block test then made by
        ``_check_states``. A state the step only moved (a shift register's slot: its new
        value is a state's name) was tested when it was made, or is a start value: those are
        added only where a start value is not finite (``_x0fin``), so that the test costs the
        states a step computes, not all it holds; it finds the same failures."""
        c, P, L = self.c, self.P, self.P.line
        check = [b for b in c.stepping if not self.external[b]]
        names = {nm for b in check for nm in self.state_names(b)}
        xs = [P.fmt(self.X[(b, j)]) for b in check for j in range(len(c.x0[b]))]
        if not xs:
            return
        fresh = [x for x in xs if x not in names]
        fail = f"_check_states(t + {h!r}, {self._all_states()})"
        if fresh:
            L(f"if not isfinite({self._sum(['0.0', *fresh], '_xsum')}):")
            L(fail, P.indent + 1)
        if len(fresh) < len(xs):
            L("if not _x0fin:")
            P.indent += 1
            L(f"if not isfinite({self._sum(['0.0', *xs], '_xsum')}):")
            L(fail, P.indent + 1)
            P.indent -= 1

    def _all_states(self) -> str:
        c, P = self.c, self.P
        parts = []
        for b in range(len(c.names)):
            if self.external[b] or not c.blocks[b].has_state:
                parts.append("None")
            else:
                parts.append("(" + "".join(P.fmt(v) + ", " for v in self.state_of(b)) + ")")
        return "(" + "".join(p + ", " for p in parts) + ")"

    def _all_outputs(self) -> str:
        c, P = self.c, self.P
        return (
            "("
            + "".join(
                "("
                + "".join(
                    "(" + "".join(P.fmt(self.Y[(b, o, k)]) + ", " for k in range(n)) + "), "
                    for o, n in enumerate(self.out_sizes[b])
                )
                + "), "
                for b in range(len(c.names))
            )
            + ")"
        )

    # -- the whole function ---------------------------------------------------------------------
    def generate(self) -> CompiledRun:
        m, c, P = self.m, self.c, self.P
        for lp in c.loops:
            if sum(s for _, _, s in lp.torn) > MAX_UNKNOWNS:
                raise NotCompilable(f"an algebraic loop with more than {MAX_UNKNOWNS} unknowns")
        h, t0, n_steps = m.h, m.t0, m.n_steps
        ncol = 1 + len(c.rec_get)
        self.flush_rows = max(1, 2000 // ncol)  # the interpreter's flush size
        gs = m.algorithm == "gauss-seidel"
        L = P.line
        nb = len(c.names)
        stateful = [b for b in range(nb) if c.blocks[b].has_state]
        for b in stateful:
            names = self.state_names(b)
            if self.external[b]:
                self.X[(b, "h")] = self.sym(names[0])
                L(f"{names[0]} = X[{b}]")
            else:
                for j, nm in enumerate(names):
                    self.X[(b, j)] = self.sym(nm)
                if names:
                    L(f"{', '.join(names)}, = X[{b}]")
        checked = [nm for b in c.stepping if not self.external[b] for nm in self.state_names(b)]
        if checked:  # whether the start's states are finite (see emit_state_check)
            L(f"_x0fin = isfinite({self._sum(['0.0', *checked], '_x0sum')})")
        emit_loop_state_load(P, c.loops)
        for i in range(len(self.slots.floats)):  # the run's numbers (cosim.compiled.reuse)
            L(f"_p{i} = _RT[{i}]")
        for i in range(len(self.slots.ints)):
            L(f"_u{i} = _RTU[{i}]")
        L("k = 0")
        L("t = " + repr(t0))
        L("try:")
        P.indent = 2
        tsym, t1sym = self.sym("t"), self.sym("t1")
        # one iteration per communication point: output pass, record, then the step to the
        # next point (so that the step reuses what the pass computed). A source the sweep
        # re-evaluates at t + h is evaluated once before the first point, not in the pass.
        gs = gs and m.mono is None  # the algorithm orders only cosimulation's steps
        swept = {b for b, _, reeval, _ in c.gs_order if reeval} if gs else set()
        schedule = [
            it
            for it in c.schedule
            if not (isinstance(it, int) and it in swept and c.blocks[it].kind == "source")
        ]
        L(f"t = {t0!r} + 0 * {h!r}")
        for it in c.schedule:
            if isinstance(it, int) and it not in schedule:
                self.emit_output(it, tsym, "output")
        before = dict(self.Y), dict(self.U)
        Xenv = dict(self.X)

        def const(v: Any) -> str | None:
            return repr(v) if v.__class__ in (float, int) else None

        # an input or output that holds the same constant at the start and the end of the
        # body is that constant throughout: found by iterating the body's generation
        fixed = {("Y", k) for k, v in before[0].items() if const(v)}
        fixed |= {("U", k) for k, v in before[1].items() if const(v)}
        mark = (len(P.items), P.indent)
        while True:
            self.Y, self.U, self.X = dict(before[0]), dict(before[1]), dict(Xenv)
            carried: dict[str, tuple[str, tuple]] = {}
            for kind, env in (("Y", self.Y), ("U", self.U)):
                for key in env:
                    if (kind, key) not in fixed:
                        nm = ("cy" if kind == "Y" else "cu") + "_".join(map(str, key))
                        carried[nm] = (kind, key)
                        env[key] = self.sym(nm)
            P.cse.clear()
            self.t1_text = ""
            for_at = len(P.items)
            L(f"for k in range({n_steps + 1}):")
            P.indent = 3
            body_at = len(P.items)
            L(f"t = {t0!r} + k * {h!r}")
            L("if _pace is not None: _pace(k)")  # solver.real_time: t_k's deadline (realtime)
            self.output_pass(tsym, schedule)
            re_ = m.record_every
            if re_ == 1:
                self.emit_record(tsym)
            else:
                L(f"if k % {re_} == 0 or k == {n_steps}:")
                P.indent = 4
                self.emit_record(tsym)
                P.indent = 3
            L(f"if k == {n_steps}:")
            L("break", 4)
            L("if _progress_every and k % _progress_every == 0:")
            L("_progress(t)", 4)
            captured = [self.Y[src] for src, _ in self.delayed]
            if m.mono is not None:
                self.emit_monolithic(tsym, h)
            elif gs:
                L(f"t1 = {t0!r} + (k + 1) * {h!r}")
                for b, st, reeval, part in c.gs_order:
                    if st:
                        self.emit_step(b, tsym, h)
                    if reeval:
                        self.emit_output(b, t1sym, "step", None if part is None else part[0])
            else:
                for b in c.stepping:
                    self.emit_step(b, tsym, h)
            after = [b for b in c.stepping if hasattr(c.blocks[b], "after_step")]
            if after:  # the event hook of an accepted step, as the interpreter calls it
                L(f"_te = {t0!r} + (k + 1) * {h!r}")
            for b in after:
                P.owner = (c.names[b], "step")
                if me_code.c_capable(c.blocks[b]):  # a Model Exchange FMU's calls, C too
                    te, xb = self.sym("_te"), self.state_of(b)
                    self.set_state(b, me_code.emit_state(self, b, "after_step", te, xb))
                else:
                    r = self._method_call(b, "after_step", self.sym("_te"), self.state_of(b))
                    n = len(c.x0[b])
                    self.set_state(b, [P.let(f"{r.text}[{j}]", r.region) for j in range(n)])
                P.owner = None
            self.emit_state_check(h)
            for (_, dst), v in zip(self.delayed, captured):
                self.U[dst] = v
            changed = {
                (kind, key)
                for kind, key in fixed
                if const((self.Y if kind == "Y" else self.U)[key])
                != const((before[0] if kind == "Y" else before[1])[key])
            }
            if not changed:
                break
            fixed -= changed
            del P.items[mark[0] :]
            P.indent = mark[1]
        # carry: what the body reads of the previous iteration
        used: set[str] = set()
        for _, it in P.items[body_at:]:
            used.update(IDENT_RE.findall(it.text if it.__class__ is Stmt else it))
        need = {nm for nm in carried if nm in used}
        ends: dict[str, str] = {}
        while True:
            grew = False
            for nm in list(need):
                kind, key = carried[nm]
                v = (self.Y if kind == "Y" else self.U)[key]
                txt = P.fmt(v)
                ends[nm] = txt
                if v.__class__ is Sym and v.text in carried and v.text not in need:
                    need.add(v.text)
                    grew = True
            if not grew:
                break
        assign = [(nm, txt) for nm, txt in sorted(ends.items()) if txt != nm]
        for b in stateful:
            names = self.state_names(b)
            vals = (
                [P.fmt(self.X[(b, "h")])]
                if self.external[b]
                else [P.fmt(self.X[(b, j)]) for j in range(len(names))]
            )
            assign += [(nm, v) for nm, v in zip(names, vals) if nm != v]
        if assign:
            L(f"{', '.join(a for a, _ in assign)}, = {', '.join(v for _, v in assign)},")
        init = []
        for nm in sorted(need):
            kind, key = carried[nm]
            init.append((nm, P.fmt((before[0] if kind == "Y" else before[1])[key])))
        P.items[for_at:for_at] = [(2, f"{nm} = {v}") for nm, v in init]
        P.indent = 2
        L("if _progress is not None:")
        L("_progress(t)", 3)
        P.indent = 1
        L("finally:")
        L("pass", 2)
        for b in stateful:
            names = self.state_names(b)
            L(f"X[{b}] = {names[0]}" if self.external[b] else f"X[{b}] = [{', '.join(names)}]", 2)
        emit_loop_state_store(P, c.loops)
        P.optimize()
        header = "def _run(X, _append, _chunks, _pack, _flush, _progress, _progress_every):"
        src, owners = P.render(header)
        _counter[0] += 1
        filename = f"<cosim-generated-{_counter[0]}>"
        glb = {k: v for k, v in P.glb.items() if v is not None}  # not the placeholders
        glb.update(
            isfinite=math.isfinite,
            _LOOPS=c.loops,
            _solve_inverse=solve_inverse,
            _loop_fail=m._loop_fail,
            _loop_singular=m._loop_singular,
            _nonfinite=m._nonfinite_from,
            _check_states=m._check_states_from,
        )
        glb["_RT"], glb["_RTU"] = self.slots.values(c.params)
        linecache.cache[filename] = (len(src), None, src.splitlines(True), filename)

        def python_function():
            """The generated Python, compiled where it runs (not where C runs it)."""
            ns: dict[str, Any] = {}
            exec(compile(src, filename, "exec"), glb, ns)
            return ns["_run"]

        run = CompiledRun(None, src, filename, owners, sorted(self.traced), sorted(self.called))
        run.make_fn = python_function
        run.glb, run.c_note = glb, python_only_note(c.names, c.blocks, m.engine)
        if m.engine == "compiled" and not run.c_note:  # the same code in C, where it translates
            from cosim.compiled.c_runner import make_runner
            from cosim.compiled.c_translate import NotTranslatable
            from fmus.build import CompilerNotFoundError

            sizes = {f"L{li}_": sum(s for _, _, s in lp.torn) for li, lp in enumerate(c.loops)}
            try:
                run.c = make_runner(
                    src, glb, owners, ncol, sizes, max(self.flush_rows, 512), n_steps
                )
            except NotTranslatable as e:
                run.c_note = self.c_note(e)
            except CompilerNotFoundError as e:
                run.c_note = str(e)
        if run.c is None:
            run.fn = python_function()
        return run


def generate(master) -> CompiledRun:
    """The run function for ``master``: the program this process keeps for the diagram's
    structure with the run's numbers bound in, or a new one (:mod:`cosim.compiled.reuse`);
    raises :class:`NotCompilable` if it needs the interpreter."""
    ev = master.mono and sorted({*master.mono.crossing, *master.mono.timed})
    if ev:  # the interpreter splits a monolithic step at their events (cosim.engine.events)
        names = ", ".join(f"'{master.c.names[b]}'" for b in ev)
        raise NotCompilable(f"the events of {names} are located inside monolithic steps")
    key = structure_key(master)
    run = lookup(key, master)
    if run is not None:
        return run
    gen = Generator(master)
    run = gen.generate()
    if key is not None:
        keep(key, master, gen.concrete, run, gen.slots)
    return run


# -- one block on its own (cosim.testing.traced_block) -------------------------------------------
