"""FMU blocks in the compiled engine: the generated code calls the FMU's own FMI functions.

An ``fmu`` block (:class:`cosim.fmi.block.FMUBlock`) whose inputs and outputs are all
``Real`` (FMI 2) / ``Float64`` (FMI 3) scalars is emitted as one statement per call, an
:class:`FMUCall` on flat scalars::

    v10, v11, = F3.output(cx3_h, t, (v7, v8,))     # the block's output(t, x, u, p)
    v12 = F3.step(cx3_h, t, 0.001, (v7, v8,))       # the block's step(t, h, x, u, p)

The generated Python runs them as the block's own methods (so its semantics is the
interpreter's by construction); :mod:`cosim.compiled.c_translate` translates them into C
calls of the FMU's functions (:data:`C_HEADER`): ``fmi2SetReal``/``fmi3SetFloat64`` where an
input changed, ``fmi2GetReal``/``fmi3GetFloat64`` where something changed since the last
read, ``fmi2DoStep``/``fmi3DoStep``: the FMI calls :class:`cosim.fmi.handle.FMUHandle`
makes, in its order, every status checked as it does (OK and Warning pass). The C code holds
no FMU number: the instance, the functions' addresses (those of the library fmpy loaded for
the instance), the value references (the handle's typed groups) and the buffers of the last
inputs and the cached outputs come in at run time (:func:`bind`), eight pointers per FMU in
the array ``FX``. A failing call stops the C code (error kind ``ERR_FMU``) and
:func:`raise_error` raises the :class:`~cosim.errors.FMUError` the Python backend raises:
the same function, status and FMU log. The FMU's logger stays the Python one (a ctypes
callback, which takes the GIL when the FMU calls it).

FMUs with ports of other numeric types (integers, Boolean, Enumeration, Float32, FMI 3
arrays) or output derivative ports run in C too, through the handle's typed groups: the
conversions and the calls are :mod:`cosim.compiled.fmu_types_code`'s (``ct_set`` /
``ct_get``). Only an FMU with a port of no numeric type keeps the Python backend.
"""

from __future__ import annotations

import ast
import ctypes
from itertools import chain
from typing import Any

from cosim.compiled import fmu_types_code
from cosim.engine import heartbeat
from cosim.engine.symbolic import Sym
from cosim.errors import FMUError
from cosim.fmi.block import FMUBlock
from cosim.fmi.handle import _checked, fmu_error

#: ``EI[0]`` of a failed FMI call (after c_translate's ERR_* kinds)
ERR_FMU = 6
#: ``EI[0]`` of an FMU's request to end the run (no failure: the master ends it cleanly)
ERR_TERMINATED = 7
SLOTS = 16  # pointers per FMU in FX (see C_HEADER; a Model Exchange block uses 13)
_REAL = {2: "Real", 3: "Float64"}
# E[2], which call failed: (FMI call, what the block was doing)
SET_OUT, GET, SET_STEP, DO_STEP, TERMINATE = 0, 1, 2, 3, 4


def c_capable(blk: Any) -> bool:
    """Whether C can drive block ``blk``: an ``fmu`` block whose every port variable has a
    numeric FMI type (scalars and FMI 3 arrays; output derivative ports too)."""
    if type(blk) is not FMUBlock or blk.info is None:
        return False
    return fmu_types_code.typed_capable(blk.info)


def plain(blk: Any) -> bool:
    """Whether every input and output of ``blk`` is a scalar of the FMI version's 64-bit
    float type (Real / Float64) and it reads no output derivatives: ``cf_set`` / ``cf_get``
    then, one FMI call each way with no conversion."""
    info = blk.info
    real = _REAL.get(info.fmi_version)
    if getattr(info, "derivatives", None):  # read with their own FMI call
        return False
    shapes = getattr(info, "shapes", None) or {}
    for _, vs in [*info.inputs, *info.outputs]:
        for v in vs:
            if v.type != real or getattr(v, "dimensions", None) or v.name in shapes:
                return False
    return True


class FMUCall:
    """The generated code's handle on one FMU block: its ``output`` (flat scalars) and
    ``step`` (the generated Python calls the block's own methods through it)."""

    METHODS = ("output", "step")
    HANDLE = 1  # the first argument: the FMU's handle (a Python object, not a C value)

    def __init__(self, b: int, blk: FMUBlock, p: Any, in_sizes: list[int], out_sizes: list[int]):
        self.b, self.block, self.params = b, blk, p
        self.in_sizes, self.out_sizes = list(in_sizes), list(out_sizes)
        self.n_in, self.n_out = sum(in_sizes), sum(out_sizes)
        self.v3 = blk.info.fmi_version == 3
        self.typed = not plain(blk)  # through the typed groups (fmu_types_code)
        self.index = -1  # its place in FX (set by the C translation)

    def output(self, x: Any, t: float, *u: tuple) -> Any:
        """The block's ``output(t, x, u, p)`` (t in s, ``u`` a tuple per input port): an
        iterator over its outputs' elements."""
        return chain.from_iterable(self.block.output(t, x, u, self.params))

    def step(self, x: Any, t: float, h: float, *u: tuple) -> None:
        """The block's ``step(t, h, x, u, p)`` (t, h in s, ``u`` a tuple per input port)."""
        self.block.step(t, h, x, u, self.params)

    def c_lines(self, method: str, args: list[str], targets: list[str]) -> list[str]:
        """The C statements of one call (:func:`c_lines`)."""
        return c_lines(self, method, args, targets)


# -- generation (cosim.compiled.generator) ------------------------------------------------------
def _glue(gen, b: int) -> str:
    c = gen.c
    g = gen.P.glb.get(f"F{b}")
    if not isinstance(g, FMUCall):
        g = FMUCall(b, c.blocks[b], c.params[b], gen.in_sizes[b], gen.out_sizes[b])
    return gen.P.global_name(f"F{b}", g)


def _inputs_text(gen, b: int) -> str:
    P = gen.P
    return "".join(", " + P.fmt(port) for port in gen.inputs_of(b))


def emit_output(gen, b: int, t: Sym, x: Any) -> list[list[Sym]]:
    """Block ``b``'s output call at ``t``: one statement, its outputs as new values."""
    from cosim.compiled.program import Stmt

    P = gen.P
    gen.called.add(f"{gen.c.names[b]}.output")
    text = f"{_glue(gen, b)}.output({P.fmt(x)}, {t.text}{_inputs_text(gen, b)})"
    sizes = gen.out_sizes[b]
    n = sum(sizes)
    if n == 0:
        P.effect(text)
        return [[] for _ in sizes]
    names = [f"v{P.counter + i}" for i in range(n)]
    P.counter += n
    P._add(Stmt(names, text, False, P.owner, P.region, multi=True))
    flat = [Sym(nm, P, P.region) for nm in names]
    out, a = [], 0
    for k in sizes:
        out.append(flat[a : a + k])
        a += k
    return out


def emit_step(gen, b: int, t: Sym, h: float, x: Any) -> None:
    """Block ``b``'s step from ``t`` over ``h`` (s): one statement (the handle stays)."""
    P = gen.P
    gen.called.add(f"{gen.c.names[b]}.step")
    P.effect(f"{_glue(gen, b)}.step({P.fmt(x)}, {t.text}, {h!r}{_inputs_text(gen, b)})")


# -- C (cosim.compiled.c_translate) -------------------------------------------------------------
C_HEADER = (
    r"""
#include <stdbool.h>
#include <stddef.h>

/* the FMI functions, as fmi2Functions.h / fmi3Functions.h declare them (status: an enum) */
typedef int (*cf2_set_t)(void *, const unsigned int *, size_t, const double *);
typedef int (*cf2_get_t)(void *, const unsigned int *, size_t, double *);
typedef int (*cf2_step_t)(void *, double, double, int);
typedef int (*cf3_set_t)(void *, const uint32_t *, size_t, const double *, size_t);
typedef int (*cf3_get_t)(void *, const uint32_t *, size_t, double *, size_t);
typedef int (*cf3_step_t)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*cf2_bstatus_t)(void *, int, int *);
typedef int (*cf2_rstatus_t)(void *, int, double *);

/* The supervisor's heartbeat (cosim.engine.heartbeat, solver.isolation: process): FX slot
   [15] of every FMU points to its record (NULL: none), [14] is the block's code there; around
   each FMI call, the call count, the block, the function and the time. */
#define HB_IN(F, code, t)                                                                   \
    do {                                                                                     \
        volatile double *hb_ = (volatile double *)(F)[15];                                   \
        if (hb_) {                                                                           \
            hb_[0] += 1.0; hb_[1] = (double)(long)(F)[14]; hb_[2] = (code); hb_[3] = (t);    \
        }                                                                                    \
    } while (0)
#define HB_OUT(F)                                                                           \
    do {                                                                                     \
        volatile double *hb_ = (volatile double *)(F)[15];                                   \
        if (hb_) hb_[2] = 0.0;                                                               \
    } while (0)

/* One FMU's FX slots: [0] instance, [1] fmi2SetReal / fmi3SetFloat64, [2] fmi2GetReal /
   fmi3GetFloat64, [3] fmi2DoStep / fmi3DoStep, [4] input and [5] output value references,
   [6] the last inputs set (n_in doubles) then the outputs read (n_out), [7] flags (two longs:
   inputs set, outputs read since the last change), [11] fmi2GetBooleanStatus, [12]
   fmi2GetRealStatus, [13] the handle's stop_buf (a request to end the run: made, its time,
   messages logged, their count when the step began, which flag). As
   cosim.fmi.handle.FMUHandle: set_inputs, outputs, do_step. */
static int cf_fail(double *E, long *EI, long j, int what, int status, double t, double h) {
    E[1] = (double)j; E[2] = what; E[3] = status; E[4] = t; E[5] = h;
    EI[0] = ERR_FMU; EI[1] = 5;
    return 1;
}

/* the FMU asked to end the run (status code ERR_TERMINATED, not an error) */
static int cf_stop(double *E, long *EI, long j, double t, double h) {
    E[1] = (double)j; E[2] = 4; E[3] = 0; E[4] = t; E[5] = h;
    EI[0] = ERR_TERMINATED; EI[1] = 5;
    return 1;
}

static int cf_set(void **F, int v3, int n, const double *u, double t, int what, long j,
                  double *E, long *EI) {
    double *last = (double *)F[6];
    long *fl = (long *)F[7];
    if (((double *)F[13])[0] != 0.0) return 0; /* after a request to stop: getters only */
    if (fl[0]) { /* an unchanged input is not set again (the handle's u == _last_in) */
        int i = 0;
        while (i < n && u[i] == last[i]) i++;
        if (i == n) return 0;
    }
    if (n > 0) {
        HB_IN(F, v3 ? HBC_SET3 : HBC_SET2, t);
        int s = v3 ? ((cf3_set_t)F[1])(F[0], (const uint32_t *)F[4], (size_t)n, u, (size_t)n)
                   : ((cf2_set_t)F[1])(F[0], (const unsigned int *)F[4], (size_t)n, u);
        HB_OUT(F);
        if (s > 1) return cf_fail(E, EI, j, what, s, t, 0.0);
    }
    memcpy(last, u, (size_t)n * sizeof(double));
    fl[0] = 1;
    fl[1] = 0;
    return 0;
}

static int cf_get(void **F, int v3, int n_in, int n, double *y, double t, long j, double *E,
                  long *EI) {
    double *held = (double *)F[6] + n_in;
    long *fl = (long *)F[7];
    if (!fl[1]) {
        if (n > 0) {
            HB_IN(F, v3 ? HBC_GET3 : HBC_GET2, t);
            int s = v3 ? ((cf3_get_t)F[2])(F[0], (const uint32_t *)F[5], (size_t)n, held,
                                           (size_t)n)
                       : ((cf2_get_t)F[2])(F[0], (const unsigned int *)F[5], (size_t)n, held);
            HB_OUT(F);
            if (s > 1) return cf_fail(E, EI, j, 1, s, t, 0.0);
        }
        fl[1] = 1;
    }
    memcpy(y, held, (size_t)n * sizeof(double));
    return 0;
}

static int cf_step(void **F, int v3, double t, double h, long j, double *E, long *EI) {
    long *fl = (long *)F[7];
    double *st = (double *)F[13];
    if (st[0] != 0.0) return cf_stop(E, EI, j, t, h); /* the request kept from the last step */
    fl[1] = 0;
    st[3] = st[2];
    if (v3) {
        bool event = false, terminate = false, early = false;
        double last_t = 0.0;
        HB_IN(F, HBC_STEP3, t);
        int s = ((cf3_step_t)F[3])(F[0], t, h, true, &event, &terminate, &early, &last_t);
        HB_OUT(F);
        if (s > 1) return cf_fail(E, EI, j, 3, s, t, h);
        if (terminate) {
            st[0] = 1.0; st[1] = (early && last_t < t + h) ? last_t : t + h; st[4] = 2.0;
        }
    } else {
        HB_IN(F, HBC_STEP2, t);
        int s = ((cf2_step_t)F[3])(F[0], t, h, 1);
        HB_OUT(F);
        if (s == 2) { /* fmi2Discard: a request to stop where fmi2Terminated says so */
            int term = 0;
            double last_t = 0.0;
            if (((cf2_bstatus_t)F[11])(F[0], 3, &term) <= 1 && term) {
                if (((cf2_rstatus_t)F[12])(F[0], 2, &last_t) > 1) last_t = t + h;
                st[0] = 1.0; st[1] = last_t; st[4] = 1.0;
                s = 0;
            }
        }
        if (s > 1) return cf_fail(E, EI, j, 3, s, t, h);
    }
    if (st[0] != 0.0 && st[1] <= t) return cf_stop(E, EI, j, t, h); /* it did not get past t */
    return 0;
}
""".replace("ERR_FMU", str(ERR_FMU)).replace("ERR_TERMINATED", str(ERR_TERMINATED))
    + fmu_types_code.C_TYPED
)
for _name, _fname in (
    ("HBC_SET2", "fmi2SetReal"),
    ("HBC_SET3", "fmi3SetFloat64"),
    ("HBC_GET2", "fmi2GetReal"),
    ("HBC_GET3", "fmi3GetFloat64"),
    ("HBC_STEP2", "fmi2DoStep"),
    ("HBC_STEP3", "fmi3DoStep"),
    ("HBC_TSET2", "fmi2Set* (typed inputs)"),
    ("HBC_TSET3", "fmi3Set* (typed inputs)"),
    ("HBC_TGET2", "fmi2Get* (typed outputs)"),
    ("HBC_TGET3", "fmi3Get* (typed outputs)"),
    ("HBC_DER2", "fmi2GetRealOutputDerivatives"),
    ("HBC_DER3", "fmi3GetOutputDerivatives"),
):
    C_HEADER = C_HEADER.replace(_name, f"{heartbeat.function_code(_fname)}.0")


def bind_stop(FX: Any, a: int, x: Any) -> None:
    """FX slots ``a + 11`` to ``a + 13``: fmi2GetBooleanStatus and fmi2GetRealStatus (FMI 2)
    and the handle's ``stop_buf``, where the C code keeps a request to end the run."""
    if x.info.fmi_version == 2:
        fns = x.fmu._functions
        FX[a + 11] = _address(fns["fmi2GetBooleanStatus"])
        FX[a + 12] = _address(fns["fmi2GetRealStatus"])
    FX[a + 13] = ctypes.addressof(x.stop_buf)


def raise_terminated(fmus: list[FMUCall], X: list, E: Any) -> None:
    """Raise the :class:`~cosim.engine.culprits.RunTerminated` of the FMU whose request to
    end the run stopped the C code (``E[1]``: its index), as the Python backend does."""
    raise X[fmus[int(E[1])].b].terminated()


def bind_heartbeat(FX: Any, a: int, b: int) -> None:
    """FX slots ``a + 14``, ``a + 15`` of block ``b``: its code in the supervisor's
    heartbeat and the heartbeat's address (None: no supervisor; the C skips its stores)."""
    hb = heartbeat.ACTIVE
    if hb is not None:
        FX[a + 14] = int(hb.block_code(hb.blocks[b]))
        FX[a + 15] = hb.address


def translate_call(tr: Any, tgt: ast.expr, val: ast.expr, depth: int) -> bool:
    """``v1, v2, = F3.output(cx3_h, t, (u...))`` / ``v = F3.step(cx3_h, t, h, (u...))`` of
    the generated Python as C calls of the FMU's FMI functions, into the translator ``tr``
    (:class:`cosim.compiled.c_translate._Translator`); False for any other statement."""
    f = val.func if isinstance(val, ast.Call) else None
    if not (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name)):
        return False
    g = tr.glb.get(f.value.id)
    if not isinstance(g, FMUCall) or f.attr not in g.METHODS:
        return False
    if g not in tr.fmus:  # its place in FX
        g.index = len(tr.fmus)
        tr.fmus.append(g)
    if g.HANDLE and isinstance(val.args[0], ast.Name):
        tr.handles.add(val.args[0].id)  # a Python object: never a C variable
    args = []  # t, [h,] [the states,] the inputs' elements: not the handle
    for a in val.args[g.HANDLE :]:
        args += [tr.expr(e, None) for e in (a.elts if isinstance(a, ast.Tuple) else [a])]
    targets = [e.id for e in tgt.elts] if isinstance(tgt, ast.Tuple) else []
    tr.names.update(targets)
    for ln in g.c_lines(f.attr, args, targets):
        tr.emit(ln, depth)
    return True


def c_lines(g: FMUCall, method: str, args: list[str], targets: list[str]) -> list[str]:
    """The C statements of one call of ``g`` (``output`` or ``step``), its arguments as C
    expressions after the handle (``t``, [``h``,] inputs), its outputs into ``targets``."""
    F = f"FX + {SLOTS * g.index}"
    j, v3 = g.index, int(g.v3)
    t = args[0]
    us = args[2:] if method == "step" else args[1:]
    lines = ["{"]
    lines.append(f"    const double fu_[{max(1, g.n_in)}] = {{{', '.join(us) or '0.0'}}};")
    what = SET_STEP if method == "step" else SET_OUT
    cf = "ct" if g.typed else "cf"
    lines.append(
        f"    if ({cf}_set({F}, {v3}, {g.n_in}, fu_, {t}, {what}, {j}L, E, EI)) goto fail;"
    )
    if method == "step":
        lines.append(f"    if (cf_step({F}, {v3}, {t}, {args[1]}, {j}L, E, EI)) goto fail;")
    else:
        lines.append(f"    double fy_[{max(1, g.n_out)}];")
        lines.append(
            f"    if ({cf}_get({F}, {v3}, {g.n_in}, {g.n_out}, fy_, {t}, {j}L, E, EI)) goto fail;"
        )
        lines += [f"    {nm} = fy_[{i}];" for i, nm in enumerate(targets)]
    lines.append("}")
    return lines


# -- run time (cosim.compiled.c_runner) ---------------------------------------------------------
def _address(fn: Any) -> int:
    return ctypes.cast(fn, ctypes.c_void_p).value


def bind(fmus: list[FMUCall], X: list, t0: float) -> tuple[Any, list]:
    """The ``FX`` array of the FMUs' instances (initialized here at ``t0`` s where the
    first call would initialize them: the handle's ``pending``), and the buffers it points
    to (kept alive by the caller for the run)."""
    FX = (ctypes.c_void_p * max(1, SLOTS * len(fmus)))()
    keep: list = []
    for g in fmus:
        if hasattr(g, "bind"):  # a Model Exchange block (cosim.compiled.me_code.MECall)
            keep += g.bind(FX, X)
            bind_heartbeat(FX, SLOTS * g.index, g.b)
            continue
        x = X[g.b]
        if x.pending:
            x.initialize(t0)
        bind_heartbeat(FX, SLOTS * g.index, g.b)
        bind_stop(FX, SLOTS * g.index, x)
        if g.typed:
            keep += fmu_types_code.bind_typed(g, x, FX, SLOTS * g.index)
            continue
        f = x.fmu
        fns = f._functions
        v = 3 if g.v3 else 2
        names = (
            ("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep")
            if g.v3
            else ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep")
        )
        groups = []
        for typed, n, fname in ((x._in_typed, g.n_in, names[0]), (x._out_typed, g.n_out, names[1])):
            if n == 0 and not typed:
                groups.append(None)
                continue
            gr = typed[0] if len(typed) == 1 else None
            if gr is None or gr.n != getattr(gr, "n_vr", gr.n) or gr.n != n or gr.fname != fname:
                raise FMUError(
                    f"FMU block '{g.block.name}': the C engine expected {n} FMI {v} "
                    f"{_REAL[v]} values for its {'inputs' if fname == names[0] else 'outputs'}; "
                    "run it with solver.engine: python"
                )
            groups.append(typed[0].vr)
        buf = (ctypes.c_double * max(1, g.n_in + g.n_out))()
        flags = (ctypes.c_long * 2)()
        keep += [buf, flags, *(gr for gr in groups if gr is not None)]
        a = SLOTS * g.index
        FX[a] = f.component
        for i, fname in enumerate(names):
            FX[a + 1 + i] = _address(fns[fname])
        FX[a + 4] = ctypes.addressof(groups[0]) if groups[0] is not None else None
        FX[a + 5] = ctypes.addressof(groups[1]) if groups[1] is not None else None
        FX[a + 6] = ctypes.addressof(buf)
        FX[a + 7] = ctypes.addressof(flags)
    return FX, keep


def raise_error(fmus: list[FMUCall], X: list, E: Any) -> None:
    """Raise the :class:`FMUError` of the FMI call the C code stopped at (``E[1..5]``: the
    FMU's index, which call, its status, t and h in s), worded as the Python backend's."""
    g = fmus[int(E[1])]
    if hasattr(g, "raise_error"):  # a Model Exchange block
        g.raise_error(X, E)
    x = X[g.b]
    what, status, t = int(E[2]), int(E[3]), E[4]
    if g.typed and what != DO_STEP:
        inner = fmu_types_code.inner_error(g, x, E)
    else:
        if what in (SET_OUT, SET_STEP):
            fname = x._in_typed[0].fname
        elif what == GET:
            fname = x._out_typed[0].fname
        else:
            fname = "fmi3DoStep" if g.v3 else "fmi2DoStep"
        try:
            _checked(fname, lambda: status)()  # the handle's own check and wording
        except FMUError as e:
            inner = e
        else:  # pragma: no cover - the C code stops only on a failing status
            inner = FMUError(f"{fname} returned status {status}")
    phase = "doStep from" if what in (SET_STEP, DO_STEP) else "reading outputs at"
    raise fmu_error(x, f"{phase} t={t:.6g} s", inner) from None
