"""The compiled engine's C backend: the generated run function translated to C.

:mod:`cosim.compiled.generator` generates the run loop as Python source. Where every statement
of it is arithmetic on floats that C computes identically, this module translates that same
source, via its syntax tree, into one C function; :mod:`cosim.compiled.c_runner` compiles it to
a shared library (cached by a hash of the source and the compiler) and runs it through
:mod:`ctypes`, in chunks of rows between which Python records, streams, reports progress and
sees Ctrl-C.

Identical results, bit for bit, rest on: IEEE 754 doubles on both sides; the operations in the
same order (the translation keeps every parenthesis; ``-ffp-contract=off`` forbids fused
multiply-adds); the same libm for sin, cos, log and sqrt (Python's ``math`` calls the C
library; the compiler is told not to evaluate them itself); and Python's errors kept: a
division by zero, ``sin(inf)`` or a failing helper stops the C code, and Python repeats that
one operation to raise its own exception, named with the block and phase of the statement.

An FMU block of Real / Float64 scalars becomes calls of its own FMI functions
(:mod:`cosim.compiled.fmu_code`). What is not arithmetic (a block called as a method, an FMU
with other ports, an unknown helper) keeps the Python backend: :class:`NotTranslatable`.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from typing import Any

from blocks.channel import packet_normal, packet_uniform, packets_in_flight
from blocks.discrete import noise_values, sample_index
from cosim.compiled import fmu_code, me_code
from cosim.compiled.c_header import HEADER
from cosim.engine.block import only_instant
from cosim.engine.realtime import C_SOURCE as PACING_C

# -O0 compiles the paper's run in 0.15 s (-O2: 1 s) and runs it in 0.03 s (-O2: 0.02 s): for
# runs of a few million steps or more, -O2 pays (see optimization_flag)
E_SIZE = 8192  # doubles for the values of a failure (states and outputs)
LONG_NAMES = ("col", "it", "nh", "nev", "njac", "hasJ", "prev")
# error kinds returned in EI[0]
ERR_OP, ERR_NONFINITE, ERR_STATES, ERR_LOOP_FAIL, ERR_LOOP_SINGULAR = 1, 2, 3, 4, 5
#: integer literals from here up (the noise seeds' 64-bit hashes) are run-time constants;
#: below, an integer is structure (a size, a step count, an index) and stays in the source
BIG_INT = 2**31


class NotTranslatable(Exception):
    """The generated code uses something C does not compute identically.

    ``owner``: the (block, phase) of the statement at fault, where one is (the generator
    then names the block in ``run.json``'s ``engine_note``); ``method``: that statement
    calls the block's method (the block was not traced)."""

    def __init__(self, message: str, owner: tuple[str, str] | None = None, method: bool = False):
        super().__init__(message)
        self.owner = owner
        self.method = method


# Python functions C computes identically (the same libm), by identity: a user's own "tanh"
# is not mistaken for math.tanh
_C_FALLIBLE = {id(math.sin): "sin", id(math.cos): "cos", id(math.tan): "tan"}
_C_SAFE = {id(math.tanh): "tanh", id(math.atan): "atan", id(abs): "fabs"}


def _divide(a: float, b: float) -> float:
    return a / b


def _power(a: float, b: float) -> float:
    return a**b


_FALLIBLE = (
    "py_div(",
    "py_pow(",
    "py_sin(",
    "py_cos(",
    "py_tan(",
    "c_sample_index(",
    "c_only_instant(",
    "c_packet_uniform(",
    "c_packet_normal(",
    "c_in_flight(",
)


def repeat_draw(k: float) -> int:
    """What a packet's draw does with its counter ``k`` that can raise: ``int(k)``."""
    return int(k)


#: the channel's helpers in C: (C function, the Python that repeats a failure, its arguments)
_C_HELPERS = {
    id(packet_uniform): ("c_packet_uniform", repeat_draw, 1),
    id(packet_normal): ("c_packet_normal", repeat_draw, 1),
    id(packets_in_flight): ("c_in_flight", packets_in_flight, 3),
}


def _is_long(name: str) -> bool:
    if name in ("k", "_sub") or (name[:2] == "_u" and name[2:].isdigit()):
        return True
    head, _, tail = name.partition("_")
    return head[:1] == "L" and head[1:].isdigit() and tail in LONG_NAMES


@dataclass
class Translation:
    source: str
    doubles: list[str]
    longs: list[str]
    ncol: int
    # error id (Python line) -> (python callable, arg count) for repeating a failed op
    ops: dict[int, tuple[Any, int]] = field(default_factory=dict)
    # shapes of the tuples handed to the failure helpers, by error kind
    shapes: dict[int, Any] = field(default_factory=dict)
    # the values of the source's run-time constants KD[i] (floats) and KU[i] (64-bit
    # integers): not in the source, so one structure builds once whatever its numbers
    kd: list[float] = field(default_factory=list)
    ku: list[int] = field(default_factory=list)
    # the FMU blocks the C code calls (cosim.compiled.fmu_code), by their place in FX
    fmus: list[Any] = field(default_factory=list)


class _Translator:
    def __init__(self, tree: ast.FunctionDef, glb: dict, owners: dict, ncol: int):
        self.glb = glb
        self.owners = owners
        self.ncol = ncol
        self.names: set[str] = set()
        self.lines: list[str] = []
        self.ops: dict[int, tuple[Any, int]] = {}
        self.shapes: dict[int, Any] = {}
        self.arrays: dict[str, int] = {}  # array name -> length
        self.tmp = 0
        self.loop_sizes: dict[str, int] = {}
        self.tree = tree
        self.kd: list[float] = []  # run-time constants, by index (Translation.kd)
        self.ku: list[int] = []
        self.fmus: list[Any] = []  # fmu_code.FMUCall, by index in FX
        self.handles: set[str] = set()  # their handles' names: Python's, never in C

    # -- expressions ------------------------------------------------------------------------
    def expr(self, node: ast.AST, owned: int | None) -> str:
        e = self.expr
        if isinstance(node, ast.Constant):
            v = node.value
            if isinstance(v, bool):
                return "1" if v else "0"
            if isinstance(v, int):
                if v >= BIG_INT:  # a seed's hash: a run-time constant
                    return f"KU[{self._constant(self.ku, v)}]"
                return f"{v}L" if v >= 0 else f"({v}L)"
            if isinstance(v, float):
                if not math.isfinite(v):
                    raise NotTranslatable("a non-finite literal")
                # every float a run-time constant: a parameter's value, an initial state, the
                # step, a tolerance; KD[i] holds the literal's double (its sign bit too)
                return f"KD[{self._constant(self.kd, v)}]"
            raise NotTranslatable(f"the constant {v!r}")
        if isinstance(node, ast.Name):
            if node.id == "_inf":
                return "INFINITY"
            if node.id == "_nan":
                return "NAN"
            if node.id in self.glb and node.id not in self.names:
                raise NotTranslatable(f"the Python global {node.id}")
            self.names.add(node.id)
            return node.id
        if isinstance(node, ast.BinOp):
            a, b = e(node.left, owned), e(node.right, owned)
            if isinstance(node.op, ast.Add):
                return f"({a} + {b})"
            if isinstance(node.op, ast.Sub):
                return f"({a} - {b})"
            if isinstance(node.op, ast.Mult):
                return f"({a} * {b})"
            if isinstance(node.op, ast.Div):
                if owned is None:
                    return f"({a} / {b})"
                return f"py_div({a}, {b}, {self.op_id(owned, _divide, 2)}L)"
            if isinstance(node.op, ast.Pow):
                if owned is None:
                    raise NotTranslatable("a power outside a block's code")
                return f"py_pow({a}, {b}, {self.op_id(owned, _power, 2)}L)"
            if isinstance(node.op, ast.Mod) and self._is_int_expr(node):
                return f"({a} % {b})"
            raise NotTranslatable(f"the operator {type(node.op).__name__}")
        if isinstance(node, ast.UnaryOp):
            a = e(node.operand, owned)
            if isinstance(node.op, ast.USub):
                return f"(-{a})"
            if isinstance(node.op, ast.Not):
                return f"(!{a})"
            raise NotTranslatable("a unary operator")
        if isinstance(node, ast.BoolOp):
            op = " && " if isinstance(node.op, ast.And) else " || "
            return "(" + op.join(e(v, owned) for v in node.values) + ")"
        if isinstance(node, ast.Compare) and len(node.ops) == 1:
            ops = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==",
                   ast.NotEq: "!="}  # fmt: skip
            op = ops.get(type(node.ops[0]))
            if op is None:
                raise NotTranslatable("a chained comparison")
            return f"({e(node.left, owned)} {op} {e(node.comparators[0], owned)})"
        if isinstance(node, ast.IfExp):
            return f"({e(node.test, owned)} ? {e(node.body, owned)} : {e(node.orelse, owned)})"
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
            if node.value.id not in self.arrays:
                raise NotTranslatable("a subscript")
            return f"{node.value.id}[{e(node.slice, owned)}]"
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            return self.call(node, owned)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            raise NotTranslatable(f"a call of the Python method {node.func.attr}()", method=True)
        raise NotTranslatable(f"a Python {type(node).__name__.lower()} expression")

    @staticmethod
    def _constant(values: list, v) -> int:
        """The index of a new run-time constant ``v`` in ``values``: one per occurrence, not
        per distinct value, so that which numbers happen to be equal changes nothing."""
        values.append(v)
        return len(values) - 1

    def op_id(self, line: int, fn, nargs: int) -> int:
        """An id for one operation that can raise: (the Python function that repeats it, its
        number of arguments, its line in the generated Python)."""
        self.ops[len(self.ops) + 1] = (fn, nargs, line)
        return len(self.ops)

    def _is_int_expr(self, node) -> bool:
        return all(
            (isinstance(n, ast.Name) and _is_long(n.id)) or isinstance(n, ast.Constant | ast.BinOp)
            for n in (node.left, node.right)
        )

    def call(self, node: ast.Call, owned: int | None) -> str:
        name = node.func.id
        fn = self.glb.get(name)
        args = node.args
        if name == "isfinite":
            return f"isfinite({self.expr(args[0], owned)})"
        if fn is abs:
            return f"fabs({self.expr(args[0], owned)})"
        if name == "max" and fn is None and len(args) == 2:  # the template's max(1.0, |x|)
            return f"py_max2({self.expr(args[0], owned)}, {self.expr(args[1], owned)})"
        base = _C_FALLIBLE.get(id(fn)) if fn is not None else None
        if base is not None and len(args) == 1:
            x = self.expr(args[0], owned)
            if owned is None:
                return f"{base}({x})"
            return f"py_{base}({x}, {self.op_id(owned, fn, 1)}L)"
        base = _C_SAFE.get(id(fn)) if fn is not None else None
        if base is not None and len(args) == 1:
            return f"{base}({self.expr(args[0], owned)})"
        if fn is sample_index and owned is not None:
            a = ", ".join(self.expr(x, owned) for x in args)
            return f"c_sample_index({a}, {self.op_id(owned, sample_index, 3)}L)"
        helper = _C_HELPERS.get(id(fn)) if fn is not None else None
        if helper is not None and owned is not None:
            cname, again, nargs = helper
            a = ", ".join(self.expr(x, owned) for x in args)
            return f"{cname}({a}, {self.op_id(owned, again, nargs)}L)"
        if fn is only_instant and owned is not None:
            a = ", ".join(self.expr(x, owned) for x in args)
            return f"c_only_instant({a}, {self.op_id(owned, only_instant, 3)}L)"
        raise NotTranslatable(f"a call of the Python function {name}()")

    # -- statements ---------------------------------------------------------------------------
    def emit(self, text: str, depth: int) -> None:
        self.lines.append("    " * depth + text)

    def owned(self, node) -> int | None:
        return node.lineno if node.lineno in self.owners else None

    def block(self, body: list, depth: int) -> None:
        for st in body:
            self.stmt(st, depth)

    def _tuple_parts(self, node) -> list:
        return list(node.elts) if isinstance(node, ast.Tuple | ast.List) else [node]

    def _flat(self, node) -> tuple[list, Any]:
        """Leaves of a nested tuple (None leaves dropped) and its shape."""
        if isinstance(node, ast.Tuple):
            leaves, shape = [], []
            for el in node.elts:
                lv, sh = self._flat(el)
                leaves += lv
                shape.append(sh)
            return leaves, tuple(shape)
        if isinstance(node, ast.Constant) and node.value is None:
            return [], None
        return [node], 1

    def fail(self, kind: int, args: list, depth: int) -> None:
        if len(args) >= E_SIZE - 1:
            raise NotTranslatable("too many values to report on a failure")
        for i, a in enumerate(args):
            self.emit(f"E[{i + 1}] = {self.expr(a, None)};", depth)
        self.emit(f"EI[0] = {kind}; EI[1] = {len(args)};", depth)
        self.emit("goto fail;", depth)

    def stmt(self, st: ast.stmt, depth: int) -> None:
        try:
            self._stmt(st, depth)
        except NotTranslatable as e:
            if e.owner is None:  # the innermost statement that a block owns names it
                e.owner = self.owners.get(getattr(st, "lineno", -1))
            raise

    def _stmt(self, st: ast.stmt, depth: int) -> None:
        E = self.emit
        own = self.owned(st)
        if isinstance(st, ast.Assign) and len(st.targets) == 1:
            tgt, val = st.targets[0], st.value
            if fmu_code.translate_call(self, tgt, val, depth):  # an FMU's FMI calls
                return
            # special forms of the template
            if isinstance(tgt, ast.Name) and tgt.id == "_row":
                for j, el in enumerate(val.elts):
                    E(f"row[{j}] = {self.expr(el, own)};", depth)
                return
            if isinstance(val, ast.Call) and isinstance(val.func, ast.Name):
                if val.func.id == "_solve_inverse":
                    lp = tgt.id[: tgt.id.index("_") + 1]
                    n = self.loop_sizes[lp]
                    E(f"{lp}sing = c_inverse({n}, &{lp}cols[0][0], &{lp}Jarr[0][0]);", depth)
                    self.names.add(f"{lp}sing")
                    return
                if self.glb.get(val.func.id) is noise_values:
                    outs = [t.id for t in tgt.elts]
                    seed, kk, mean, sigma = val.args
                    m = ", ".join(self.expr(x, own) for x in mean.elts)
                    s = ", ".join(self.expr(x, own) for x in sigma.elts)
                    self.tmp += 1
                    buf = f"_nv{self.tmp}"
                    oid = self.op_id(st.lineno, noise_values, 4)
                    E(f"{{ double {buf}[{len(outs)}];", depth)
                    E(
                        f"c_noise_values({self.expr(seed, own)}, {self.expr(kk, own)}, "
                        f"(const double[]){{{m}}}, (const double[]){{{s}}}, {len(outs)}, "
                        f"{buf}, {oid}L);",
                        depth + 1,
                    )
                    for i, o in enumerate(outs):
                        self.names.add(o)
                        E(f"{o} = {buf}[{i}];", depth + 1)
                    E("}", depth)
                    E("if (err_kind) goto fail;", depth)
                    return
            if isinstance(val, ast.List):  # L0_zl = [...]
                name = tgt.id
                self.arrays[name] = len(val.elts)
                for i, el in enumerate(val.elts):
                    E(f"{name}[{i}] = {self.expr(el, own)};", depth)
                return
            if isinstance(tgt, ast.Name) and tgt.id.endswith("_cols"):
                return  # L0_cols = []: the columns are written by index
            if isinstance(tgt, ast.Tuple) and isinstance(val, ast.Name) and val.id.endswith("_Ji"):
                lp = val.id[: val.id.index("_") + 1]
                for i, row in enumerate(tgt.elts):
                    for j, el in enumerate(row.elts):
                        self.names.add(el.id)
                        E(f"{el.id} = {lp}Jarr[{i}][{j}];", depth)
                return
            if isinstance(tgt, ast.Tuple) and isinstance(val, ast.Name) and val.id in self.arrays:
                for i, el in enumerate(tgt.elts):
                    self.names.add(el.id)
                    E(f"{el.id} = {val.id}[{i}];", depth)
                return
            if isinstance(tgt, ast.Tuple):
                vals = self._tuple_parts(val)
                if len(vals) != len(tgt.elts):
                    raise NotTranslatable("a tuple assignment")
                temps = []
                for v in vals:
                    self.tmp += 1
                    temps.append(f"_t{self.tmp}")
                    E(f"double {temps[-1]} = {self.expr(v, own)};", depth)
                for t_, v in zip(tgt.elts, temps):
                    self.names.add(t_.id)
                    E(f"{t_.id} = {v};", depth)
                if own is not None:
                    E("if (err_kind) goto fail;", depth)
                return
            if isinstance(tgt, ast.Name):
                self.names.add(tgt.id)
                E(f"{tgt.id} = {self.expr(val, own)};", depth)
                if own is not None and any(f in self.lines[-1] for f in _FALLIBLE):
                    E("if (err_kind) goto fail;", depth)
                return
            raise NotTranslatable("an assignment")
        if isinstance(st, ast.Assign):  # a = b = c = 0.0
            v = self.expr(st.value, own)
            for tg in st.targets:
                self.names.add(tg.id)
                E(f"{tg.id} = {v};", depth)
            return
        if isinstance(st, ast.AugAssign):
            op = {ast.Add: "+=", ast.Sub: "-="}[type(st.op)]
            if isinstance(st.target, ast.Name):
                self.names.add(st.target.id)
                E(f"{st.target.id} {op} {self.expr(st.value, own)};", depth)
            else:
                E(f"{self.expr(st.target, own)} {op} {self.expr(st.value, own)};", depth)
            return
        if isinstance(st, ast.Expr) and isinstance(st.value, ast.Call):
            c = st.value
            name = c.func.id if isinstance(c.func, ast.Name) else ""
            if isinstance(c.func, ast.Attribute) and c.func.attr == "append":
                lp = c.func.value.id[: c.func.value.id.index("_") + 1]
                for i, el in enumerate(c.args[0].elts):
                    E(f"{lp}cols[{lp}col][{i}] = {self.expr(el, own)};", depth)
                return
            if name == "_append":
                E("(*nrows)++;", depth)
                E("row += NCOL;", depth)
                return
            if name in ("_nonfinite", "_check_states"):
                leaves0, _ = self._flat(c.args[0])
                leaves1, shape1 = self._flat(c.args[1])
                rest, shape2 = self._flat(c.args[2]) if len(c.args) > 2 else ([], None)
                kind = ERR_NONFINITE if name == "_nonfinite" else ERR_STATES
                self.shapes[kind] = (shape1, shape2)
                if kind == ERR_STATES:  # the interpreter's per-block test, then the failure
                    for blk in c.args[1].elts:
                        if isinstance(blk, ast.Tuple) and blk.elts:  # a block without states
                            xs = [self.expr(x, None) for x in blk.elts]
                            E(
                                f"if (!isfinite({' + '.join(['0.0', *xs])}) && !("
                                + " && ".join(f"isfinite({x})" for x in xs)
                                + ")) {",
                                depth,
                            )
                            self.fail(kind, [*leaves0, *leaves1], depth + 1)
                            E("}", depth)
                    return
                self.fail(kind, [*leaves0, *leaves1, *rest], depth)
                return
            if name == "_loop_fail":
                self.fail(ERR_LOOP_FAIL, list(c.args), depth)
                return
            if name == "_loop_singular":
                self.fail(ERR_LOOP_SINGULAR, list(c.args), depth)
                return
            raise NotTranslatable(f"a call of {name}()")
        if isinstance(st, ast.If):
            test = st.test
            text = ast.unparse(test)
            if "_pace" in text:  # solver.real_time: sleep to the deadline (engine.realtime)
                E("if (rt_) cosim_pace(k);", depth)
                return
            if "_progress" in text or "_chunks" in text:
                return  # Python's part: between chunks
            if "sum(_row)" in text:  # the row's finiteness test
                E("{ double s_ = 0.0; int bad_ = 0;", depth)
                E(f"for (int j_ = 0; j_ < {self.ncol}; j_++) s_ = s_ + row[j_];", depth + 1)
                E(f"if (!isfinite(s_)) for (int j_ = 0; j_ < {self.ncol}; j_++) "
                  "bad_ |= !isfinite(row[j_]);", depth + 1)  # fmt: skip
                E("if (bad_) {", depth + 1)
                self.block(st.body, depth + 2)
                E("} }", depth + 1)
                return
            if isinstance(test, ast.Compare) and isinstance(test.ops[0], ast.Is):
                lp = test.left.id[: test.left.id.index("_") + 1]
                E(f"if ({lp}sing) {{", depth)
            else:
                E(f"if ({self.expr(test, None)}) {{", depth)
            self.block(st.body, depth + 1)
            if st.orelse:
                E("} else {", depth)
                self.block(st.orelse, depth + 1)
            E("}", depth)
            return
        if isinstance(st, ast.While):
            E("while (1) {", depth)
            self.block(st.body, depth + 1)
            E("}", depth)
            return
        if isinstance(st, ast.For) and st.target.id != "k":  # the monolithic substeps
            a, b = (self.expr(x, None) for x in st.iter.args)
            self.names.add(st.target.id)
            E(f"for ({st.target.id} = {a}; {st.target.id} < {b}; {st.target.id}++) {{", depth)
            self.block(st.body, depth + 1)
            E("}", depth)
            return
        if isinstance(st, ast.For):
            n = self.expr(st.iter.args[0], None)
            E(f"for (; k < {n}; k++) {{", depth)
            E("if (*nrows >= cap) { SAVE; return 1; }", depth + 1)
            self.block(st.body, depth + 1)
            E("}", depth)
            return
        if isinstance(st, ast.Break):
            E("break;", depth)
            return
        if isinstance(st, ast.Continue):
            E("continue;", depth)
            return
        raise NotTranslatable(f"a Python {type(st).__name__} statement")


def translate(source: str, glb: dict, owners: dict, ncol: int, loop_sizes: dict) -> tuple:
    """(Translation, init statements, final statements) of the generated Python source."""
    mod = ast.parse(source)
    fn = mod.body[0]
    if not isinstance(fn, ast.FunctionDef):
        raise NotTranslatable("not a function")
    idx = next(i for i, st in enumerate(fn.body) if isinstance(st, ast.Try))
    try_ = fn.body[idx]
    head = fn.body[:idx]  # X and loop state from Python objects, then k = 0, t = t0
    init = [st for st in head if not (isinstance(st, ast.Assign) and _is_kt(st))]
    kt = [st for st in head if isinstance(st, ast.Assign) and _is_kt(st)]
    tr = _Translator(fn, glb, owners, ncol)
    tr.loop_sizes = loop_sizes
    for lp, n in loop_sizes.items():
        tr.arrays[f"{lp}zl"] = n
    for_i = next(i for i, st in enumerate(try_.body) if isinstance(st, ast.For))
    prologue, loop, after = try_.body[:for_i], try_.body[for_i], try_.body[for_i + 1 :]
    # the names the Python init assigns (their values come in through S)
    init_names: set[str] = set()
    for st in init:
        for node in ast.walk(st):
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                init_names.add(node.id)
    tr.names |= init_names
    tr.block(kt, 2)
    tr.block(prologue, 2)
    pro = tr.lines
    tr.lines = []
    tr.stmt(loop, 1)
    for st in after:
        tr.stmt(st, 1)
    body = tr.lines
    names = sorted(tr.names - set(tr.arrays) - {"row"} - tr.handles)
    longs = [n for n in names if _is_long(n)]
    doubles = [n for n in names if not _is_long(n) and not n.endswith("sing")]
    sings = [n for n in names if n.endswith("sing")]
    out = [HEADER, PACING_C, *([me_code.FMU_HEADERS] if tr.fmus else []), f"#define NCOL {ncol}"]
    save = [f"S[{i}] = {n};" for i, n in enumerate(doubles)]
    save += [f"SI[{i + 2}] = {n};" for i, n in enumerate(longs)]
    load = [f"{n} = S[{i}];" for i, n in enumerate(doubles)]
    load += [f"{n} = SI[{i + 2}];" for i, n in enumerate(longs)]
    out.append("#define SAVE do { " + " ".join(save) + " } while (0)")
    out.append(
        "int run_chunk(double *S, long *SI, double *R, long cap, long *nrows, double *E, "
        "long *EI, const double *KD, const uint64_t *KU, void **FX) {"
    )
    out.append("    (void)KD; (void)KU; (void)FX;")
    if doubles:
        out.append("    double " + ", ".join(doubles) + ";")
    if longs:
        out.append("    long " + ", ".join(longs) + ";")
    for s in sings:
        out.append(f"    int {s} = 0;")
    for lp, n in loop_sizes.items():
        out.append(f"    double {lp}zl[{n}], {lp}cols[{n}][{n}], {lp}Jarr[{n}][{n}];")
        out.append(f"    (void){lp}zl; (void){lp}cols; (void){lp}Jarr;")
    out.append("    double *row = R;")
    out.append("    err_kind = 0;")
    out += ["    " + ln for ln in load]
    out.append("    if (SI[0] == 0) {")
    out += ["    " + ln for ln in pro]
    out.append("        SI[0] = 1;")
    out.append("    }")
    out += body
    out.append("    SAVE; return 0;")
    out.append("fail:")
    out.append("    if (err_kind) {")
    out.append("        EI[0] = 1; EI[2] = err_id;")
    out.append("        E[0] = err_args[0]; E[1] = err_args[1]; E[2] = err_args[2];")
    out.append("    }")
    out.append("    SAVE; return 2;")
    out.append("}")
    t = Translation(
        "\n".join(out) + "\n", doubles, longs, ncol, tr.ops, tr.shapes, tr.kd, tr.ku, tr.fmus
    )
    return t, init, [*try_.finalbody]


def _is_kt(st: ast.Assign) -> bool:
    return all(isinstance(t, ast.Name) and t.id in ("k", "t") for t in st.targets)
