"""Model Exchange FMU blocks in the compiled engine: C makes the FMU's own FMI calls.

A ``fmu_model_exchange`` block (:class:`cosim.fmi.model_exchange.ModelExchangeBlock`) whose
inputs and outputs are all ``Real`` (FMI 2) / ``Float64`` (FMI 3) scalars is emitted as one
statement per method call, an :class:`MECall` on flat scalars::

    v10, v11, = M3.derivative(t1, (cs3_0, cs3_1,), (v7, v8,))    # derivative(t, x, u, p)
    v12, v13, v14, = M3.output(t, (cx3_0, cx3_1,), (v7, v8,))     # output(t, x, u, p)
    v15, v16, = M3.after_step(_te, (cx3_0, cx3_1,), (v7, v8,))    # after_step(t, x, u, p)
    v17, v18, = M3.step(t, 0.001, (cx3_0, cx3_1,), (v7, v8,))     # step(t, h, x, u, p)

The generated Python calls the block's own methods (the interpreter's semantics by
construction). The C translation (:data:`C_HEADER`) makes the calls the block's
``_Instance`` makes, in its order and with its skips: ``fmi2SetTime`` / ``fmi3SetTime`` and
``fmi2SetContinuousStates`` / ``fmi3SetContinuousStates`` only where time or states differ
from those last set, the inputs' setter only where an input changed, ``fmi2GetDerivatives``
/ ``fmi3GetContinuousStateDerivatives``, the outputs' getter only where something changed
since the last read; every status checked (OK and Warning pass). ``after_step``: C calls
``fmi2CompletedIntegratorStep`` / ``fmi3CompletedIntegratorStep`` and
``fmi2GetEventIndicators`` / ``fmi3GetEventIndicators`` and tests the enterEventMode flag,
the indicators' sign change against their values after the last step and ``nextEventTime``
reached. ``step`` (``coupling: cosimulation``): RK4 with ``substeps`` in C, the operations
of :func:`cosim.engine.block.rk4` in its order, where no event can fall inside the step (no
event indicators, no time event before its end); else the block's Python step, which
locates them (:func:`cosim.fmi.me_events.block_step`).

What is rare stays Python, called back from C (a ctypes callback, the same mechanism as the
FMU's logger): the event iteration of an event C found, and a cosimulation step that an event
may split. The callback copies C's view of the instance (the time, states and inputs last
set, the cached outputs, the indicators, ``nextEventTime``: buffers :func:`bind` made) into
the Python ``_Instance``, runs its ``event`` / the block's ``step``, and copies the result
back; so both sides share one instance state and the run goes on in C. A failing FMI call
stops the C code (``ERR_FMU``) and :meth:`MECall.raise_error` raises the
:class:`~cosim.errors.FMUError` the Python backend raises, worded by the same functions; an
exception in a callback is raised as it was.
"""

from __future__ import annotations

import ctypes
from itertools import chain
from typing import Any

from cosim.compiled.fmu_code import _REAL, ERR_FMU, SLOTS, FMUCall, _address
from cosim.compiled.fmu_code import C_HEADER as C_HEADER_FMU
from cosim.engine.culprits import RunTerminated
from cosim.engine.symbolic import Sym
from cosim.errors import FMUError
from cosim.fmi.handle import _checked, fmu_error
from cosim.fmi.model_exchange import ModelExchangeBlock, event_indicator_count

# E[2], which call failed (see C_HEADER)
SET_TIME, SET_X, SET_U, GET_DX, GET_Y, COMPLETED, GET_Z, TERMINATE, PYTHON = range(9)
# E[5], what the block was doing (the Python backend's phases)
PHASES = ("derivatives at", "reading outputs at", "completing the step at")
EVENTS = {1: "a step event", 2: "a state event", 3: "a time event"}
STEP = 4  # the callback's kind for a step a time event splits
_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_long, ctypes.c_int, ctypes.c_double,
                             ctypes.c_double)  # fmt: skip


def c_capable(blk: Any) -> bool:
    """Whether C can drive block ``blk``: a ``fmu_model_exchange`` block whose every input
    and output is a scalar of the FMI version's 64-bit float type (Real / Float64)."""
    if type(blk) is not ModelExchangeBlock or getattr(blk, "info", None) is None:
        return False
    info = blk.info
    if not blk.state_vars:  # no continuous states: the generated Python calls the block
        return False
    real = _REAL.get(info.fmi_version)
    if getattr(info, "derivatives", None):  # output derivatives: their own FMI call
        return False
    shapes = getattr(info, "shapes", None) or {}
    for _, vs in [*info.inputs, *info.outputs]:
        for v in vs:
            if v.type != real or getattr(v, "dimensions", None) or v.name in shapes:
                return False
    return True


class MECall(FMUCall):
    """The generated code's handle on one Model Exchange block: its ``derivative``,
    ``output``, ``after_step`` and ``step`` on flat scalars (the generated Python calls the
    block's own methods through it)."""

    METHODS = ("derivative", "output", "after_step", "step")
    HANDLE = 0  # no FMU handle among the arguments: t, [h,] x, u...

    def __init__(self, b: int, blk: ModelExchangeBlock, p: Any, in_sizes, out_sizes, nx: int):
        super().__init__(b, blk, p, in_sizes, out_sizes)
        self.nx = nx
        self.n_fmu = sum(len(vs) for _, vs in blk.info.outputs)  # the FMU's own outputs
        self.der_idx = [i for idx in blk._der_ports for i in idx]  # der ports' elements
        self.nz = event_indicator_count(blk.info)  # resolved sizes (FMI 3 arrays)
        self.error: BaseException | None = None  # what a callback raised
        self.buffers: tuple | None = None  # (D, L): C's view of the instance (bind)

    # -- the generated Python: the block's own methods -------------------------------------
    def _u(self, u: tuple) -> list:
        return list(u)

    def derivative(self, t: float, x: tuple, *u: tuple) -> list[float]:
        """``derivative(t, x, u, p)``: dx/dt (state units per s) at ``t`` (s)."""
        return self.block.derivative(t, list(x), self._u(u), self.params)

    def output(self, t: float, x: tuple, *u: tuple) -> Any:
        """``output(t, x, u, p)``: an iterator over the outputs' elements."""
        return chain.from_iterable(self.block.output(t, list(x), self._u(u), self.params))

    def after_step(self, t: float, x: tuple, *u: tuple) -> list[float]:
        """``after_step(t, x, u, p)``: the states after the step's events at ``t`` (s)."""
        return self.block.after_step(t, list(x), self._u(u), self.params)

    def step(self, t: float, h: float, x: tuple, *u: tuple) -> list[float]:
        """``step(t, h, x, u, p)``: the states at ``t + h`` (s)."""
        return self.block.step(t, h, list(x), self._u(u), self.params)

    # -- C (cosim.compiled.c_translate) ------------------------------------------------------
    def c_lines(self, method: str, args: list[str], targets: list[str]) -> list[str]:
        """The C statements of one call of ``method``, its arguments as C expressions
        (``t``, [``h``,] the states, the inputs' elements), its results into ``targets``."""
        F = f"FX + {SLOTS * self.index}"
        nx, ni = self.nx, self.n_in
        t = args[0]
        rest = args[2:] if method == "step" else args[1:]
        xs, us = rest[:nx], rest[nx:]
        head = f"{F}, {int(self.v3)}, {nx}, {ni}"
        lines = [
            "{",
            f"    const double mx_[{max(1, nx)}] = {{{', '.join(xs) or '0.0'}}};",
            f"    const double mu_[{max(1, ni)}] = {{{', '.join(us) or '0.0'}}};",
            f"    double mr_[{max(1, nx)}];",
        ]
        j = f"{self.index}L"
        if method == "derivative":
            call = f"cm_deriv({head}, mx_, mu_, {t}, {j}, 0, mr_, E, EI)"
            outs = [f"mr_[{i}]" for i in range(nx)]
        elif method == "after_step":
            call = f"cm_after({head}, {self.n_fmu}, {self.nz}, mx_, mu_, {t}, {j}, mr_, E, EI)"
            outs = [f"mr_[{i}]" for i in range(nx)]
        elif method == "step":
            n = int(self.params.substeps)
            alone = int(self.block.steps_alone(self.params))  # integrator cvode: Python's
            sz = f"{self.n_fmu}, {self.nz}, {alone}"
            call = f"cm_step({head}, {sz}, mx_, mu_, {t}, {args[1]}, {n}L, {j}, mr_, E, EI)"
            outs = [f"mr_[{i}]" for i in range(nx)]
        else:
            lines.append(f"    double my_[{max(1, self.n_fmu)}];")
            call = f"cm_output({head}, {self.n_fmu}, mx_, mu_, {t}, {j}, my_, mr_, E, EI)"
            outs = [f"my_[{i}]" for i in range(self.n_fmu)]
            outs += [f"mr_[{i}]" for i in self.der_idx]
        lines.append(f"    if ({call}) goto fail;")
        lines += [f"    {nm} = {v};" for nm, v in zip(targets, outs)]
        lines.append("}")
        return lines

    # -- run time (cosim.compiled.c_runner) ----------------------------------------------------
    def _layout(self) -> tuple[int, int, int, int, int]:
        """Offsets in D of the states last set, the inputs last set, the cached outputs,
        the indicators and the states handed to / from a callback."""
        ax = 2
        last = ax + self.nx
        held = last + self.n_in
        z = held + self.n_fmu
        xio = z + self.nz
        return ax, last, held, z, xio

    def bind(self, FX: Any, X: list) -> list:
        """Fill this block's FX slots (the instance, its FMI functions' addresses, value
        references, C's view of the instance); returns what must stay alive for the run."""
        x = self.block._live()
        f = x.fmu
        if x.nz != self.nz:  # pragma: no cover - both from the model description
            raise FMUError(f"FMU block '{self.block.name}': {x.nz} event indicators, not {self.nz}")
        v = 3 if self.v3 else 2
        pre = f"fmi{v}"
        real_set, real_get = ("fmi3SetFloat64", "fmi3GetFloat64") if self.v3 else (
            "fmi2SetReal", "fmi2GetReal")  # fmt: skip
        der = "fmi3GetContinuousStateDerivatives" if self.v3 else "fmi2GetDerivatives"
        names = (f"{pre}SetTime", f"{pre}SetContinuousStates", real_set, der, real_get,
                 f"{pre}CompletedIntegratorStep", f"{pre}GetEventIndicators")  # fmt: skip
        vrs = []
        for typed, n, fname, what in (
            (x._in_typed, self.n_in, real_set, "inputs"),
            (x._out_typed, self.n_fmu, real_get, "outputs"),
        ):
            if n == 0 and not typed:
                vrs.append(None)
                continue
            gr = typed[0] if len(typed) == 1 else None
            if gr is None or gr.n != getattr(gr, "n_vr", gr.n) or gr.n != n or gr.fname != fname:
                raise FMUError(
                    f"FMU block '{self.block.name}': the C engine expected {n} FMI {v} "
                    f"{_REAL[v]} values for its {what}; run it with solver.engine: python"
                )
            vrs.append(gr.vr)
        n_d = self._layout()[4] + self.nx + self.n_in
        D = (ctypes.c_double * max(1, n_d))()
        L = (ctypes.c_long * 5)()
        self.buffers = (D, L)
        self.from_python()
        a = SLOTS * self.index
        FX[a] = f.component
        fns = f._functions
        for i, fname in enumerate(names):
            FX[a + 1 + i] = _address(fns[fname])
        callback = _CALLBACK(lambda j, kind, t, h: self.called_back(kind, t, h))
        FX[a + 8] = ctypes.cast(callback, ctypes.c_void_p).value
        FX[a + 9] = ctypes.addressof(vrs[0]) if vrs[0] is not None else None
        FX[a + 10] = ctypes.addressof(vrs[1]) if vrs[1] is not None else None
        FX[a + 11] = ctypes.addressof(D)
        FX[a + 12] = ctypes.addressof(L)
        return [D, L, callback, *(g for g in vrs if g is not None)]

    def _ports(self, flat: list[float]) -> list[tuple]:
        out, a = [], 0
        for k in self.in_sizes:
            out.append(tuple(flat[a : a + k]))
            a += k
        return out

    def to_python(self) -> None:
        """C's view of the instance into the Python ``_Instance`` (before a callback)."""
        inst = self.block._live()
        D, L = self.buffers
        ax, last, held, z, _ = self._layout()
        inst._at = (D[0], list(D[ax:last])) if L[0] else None
        inst._last_in = self._ports(list(D[last:held])) if L[1] else None
        inst._cached = (
            tuple(tuple(D[held + a : held + b]) for a, b in inst.out_slices) if L[2] else None
        )
        inst.z = list(D[z : z + self.nz])
        inst.next_event = D[1] if L[3] else None

    def from_python(self) -> None:
        """The Python ``_Instance``'s state into C's view (at the start, after a callback)."""
        inst = self.block._live()
        D, L = self.buffers
        ax, last, held, z, _ = self._layout()
        L[0] = int(inst._at is not None)
        if inst._at is not None:
            D[0] = inst._at[0]
            D[ax:last] = [float(v) for v in inst._at[1]]
        L[1] = int(inst._last_in is not None)
        if inst._last_in is not None:
            D[last:held] = [float(v) for port in inst._last_in for v in port]
        L[2] = int(inst._cached is not None)
        if inst._cached is not None:
            D[held : held + self.n_fmu] = [float(v) for port in inst._cached for v in port]
        zs = list(inst.z)
        if len(zs) != self.nz:  # before any indicators were read: no sign to compare
            zs = (zs + [0.0] * self.nz)[: self.nz]
        D[z : z + self.nz] = zs
        L[3] = int(inst.next_event is not None)
        D[1] = inst.next_event if inst.next_event is not None else 0.0
        L[4] = int(inst.terminated() is not None)  # a request to end the run, kept

    def called_back(self, kind: int, t: float, h: float) -> int:
        """The callback: the event iteration of event ``kind`` at ``t`` (s), or (``STEP``)
        the block's step from ``t`` over ``h``; 0, or 1 with the exception kept."""
        try:
            self.to_python()
            D, _ = self.buffers
            xio = self._layout()[4]
            inst = self.block._live()
            if kind == STEP:
                x = list(D[xio : xio + self.nx])
                u = self._ports(list(D[xio + self.nx : xio + self.nx + self.n_in]))
                xn = self.block.step(t, h, x, u, self.params)
            else:
                x = list(inst._at[1])
                u = inst._last_in
                what = f"{EVENTS[kind]} at t={t:.6g} s"
                xn = inst.event(t, x, u, what, point=False, at_point=True)  # after_step's
            self.from_python()
            D[xio : xio + self.nx] = [float(v) for v in xn]
            return 0
        except BaseException as e:  # raised again by raise_error, as it was
            self.error = e
            return 1

    def release(self) -> None:
        """The end of the C run: C's view of the instance back into the Python one (what
        runs after, as the instance's end, sees the state C left), the buffers let go."""
        if self.buffers is not None and self.block.inst is not None:
            self.to_python()
        self.buffers = None

    def raise_error(self, X: list, E: Any) -> None:
        """Raise the :class:`FMUError` of the call the C code stopped at (``E[1..5]``: the
        block's index, which call, its status, t in s, the phase), worded as Python's."""
        if int(E[2]) == PYTHON and self.error is not None:
            err, self.error = self.error, None
            raise err
        inst = self.block._live()
        what, status, t, phase = int(E[2]), int(E[3]), E[4], int(E[5])
        v = 3 if self.v3 else 2
        if what == TERMINATE:  # the kept request, or CompletedIntegratorStep's (as Python's)
            req = inst.terminated()
            if req is None:
                flag = f"fmi{v}CompletedIntegratorStep set terminateSimulation"
                req = RunTerminated(inst.name, t, inst.stop_reason(inst._mark, flag))
            raise req
        if what == COMPLETED:  # fmpy's own call: its exception
            from fmpy.fmi1 import FMICallException

            inner = FMICallException(function=f"fmi{v}CompletedIntegratorStep", status=status)
        else:
            fname = {
                SET_TIME: f"fmi{v}SetTime",
                SET_X: f"fmi{v}SetContinuousStates",
                SET_U: inst._in_typed[0].fname if inst._in_typed else "",
                GET_DX: "fmi3GetContinuousStateDerivatives" if self.v3 else "fmi2GetDerivatives",
                GET_Y: inst._out_typed[0].fname if inst._out_typed else "",
                GET_Z: f"fmi{v}GetEventIndicators",
            }[what]
            try:
                _checked(fname, lambda: status)()  # the handle's own check and wording
            except FMUError as e:
                inner = e
            else:  # pragma: no cover - the C code stops only on a failing status
                inner = FMUError(f"{fname} returned status {status}")
        raise fmu_error(inst, f"{PHASES[phase]} t={t:.6g} s", inner) from None


# -- generation (cosim.compiled.generator) ------------------------------------------------------
def _glue(gen, b: int) -> str:
    c = gen.c
    g = gen.P.glb.get(f"M{b}")
    if not isinstance(g, MECall):
        nx = len(c.x0[b])
        g = MECall(b, c.blocks[b], c.params[b], gen.in_sizes[b], gen.out_sizes[b], nx)
    return gen.P.global_name(f"M{b}", g)


def _args(gen, b: int, x: Any) -> str:
    P = gen.P
    xt = "(" + "".join(P.fmt(v) + ", " for v in x) + ")"
    return xt + "".join(", " + P.fmt(port) for port in gen.inputs_of(b))


def _multi(gen, text: str, n: int) -> list[Sym]:
    from cosim.compiled.program import Stmt

    P = gen.P
    if n == 0:
        P.effect(text)
        return []
    names = [f"v{P.counter + i}" for i in range(n)]
    P.counter += n
    P._add(Stmt(names, text, False, P.owner, P.region, multi=True))
    return [Sym(nm, P, P.region) for nm in names]


def emit_output(gen, b: int, t: Sym, x: Any) -> list[list[Sym]]:
    """Block ``b``'s output call at ``t``: one statement, its outputs as new values."""
    gen.concrete.add(b)
    gen.called.add(f"{gen.c.names[b]}.output")
    sizes = gen.out_sizes[b]
    flat = _multi(gen, f"{_glue(gen, b)}.output({t.text}, {_args(gen, b, x)})", sum(sizes))
    out, a = [], 0
    for k in sizes:
        out.append(flat[a : a + k])
        a += k
    return out


def emit_state(gen, b: int, what: str, t: Any, x: Any, h: float | None = None) -> list[Sym]:
    """Block ``b``'s ``derivative``, ``step`` (over ``h`` s) or ``after_step`` at ``t``:
    one statement, one new value per state."""
    gen.concrete.add(b)
    gen.called.add(f"{gen.c.names[b]}.{what}")
    th = t.text if h is None else f"{t.text}, {h!r}"
    return _multi(gen, f"{_glue(gen, b)}.{what}({th}, {_args(gen, b, x)})", len(x))


# -- the C functions ---------------------------------------------------------------------------
C_HEADER = r"""
/* Model Exchange (cosim.compiled.me_code). FX slots: [0] instance, [1] SetTime,
   [2] SetContinuousStates, [3] the inputs' setter, [4] GetDerivatives /
   GetContinuousStateDerivatives, [5] the outputs' getter, [6] CompletedIntegratorStep,
   [7] GetEventIndicators, [8] the Python callback, [9] input and [10] output value
   references, [11] D: time last set, nextEventTime, the states last set (nx), the inputs
   last set (n_in), the cached outputs (n_out), the indicators after the last step (nz), the
   states to and from a callback (nx) and its inputs (n_in); [12] L: states set, inputs set,
   outputs read since the last change, nextEventTime defined, a request to end the run kept
   (the point it was made at is read, nothing is set, the next step raises it). As
   cosim.fmi.model_exchange's _Instance: point, derivatives, outputs, after_step; the
   block's step. */
typedef int (*cm_time_t)(void *, double);
typedef int (*cm_vec_t)(void *, double *, size_t);
typedef int (*cm2_cis_t)(void *, int, int *, int *);
typedef int (*cm3_cis_t)(void *, bool, bool *, bool *);
typedef int (*cm_py_t)(long, int, double, double);

static int cm_fail(double *E, long *EI, long j, int what, int status, double t, int phase) {
    E[1] = (double)j; E[2] = what; E[3] = status; E[4] = t; E[5] = phase;
    EI[0] = ERR_FMU; EI[1] = 5;
    return 1;
}

static int cm_point(void **F, int v3, int nx, int ni, const double *x, const double *u,
                    double t, long j, int phase, double *E, long *EI) {
    double *D = (double *)F[11], *ax = D + 2, *last = D + 2 + nx;
    long *L = (long *)F[12];
    int same = L[0] && D[0] == t;
    for (int i = 0; same && i < nx; i++) same = ax[i] == x[i];
    if (!same && L[4]) return cm_fail(E, EI, j, 7, 0, t, phase); /* asked to end the run */
    if (!same) {
        int s = ((cm_time_t)F[1])(F[0], t);
        if (s > 1) return cm_fail(E, EI, j, 0, s, t, phase);
        s = ((cm_vec_t)F[2])(F[0], (double *)x, (size_t)nx);
        if (s > 1) return cm_fail(E, EI, j, 1, s, t, phase);
        D[0] = t;
        memcpy(ax, x, (size_t)nx * sizeof(double));
        L[0] = 1;
        L[2] = 0;
    }
    if (L[4]) return 0; /* after a request to end the run: the getters only */
    if (L[1]) { /* an unchanged input is not set again (the handle's u == _last_in) */
        int i = 0;
        while (i < ni && u[i] == last[i]) i++;
        if (i == ni) return 0;
    }
    if (ni > 0) {
        int s = v3 ? ((cf3_set_t)F[3])(F[0], (const uint32_t *)F[9], (size_t)ni, u, (size_t)ni)
                   : ((cf2_set_t)F[3])(F[0], (const unsigned int *)F[9], (size_t)ni, u);
        if (s > 1) return cm_fail(E, EI, j, 2, s, t, phase);
    }
    memcpy(last, u, (size_t)ni * sizeof(double));
    L[1] = 1;
    L[2] = 0;
    return 0;
}

static int cm_deriv(void **F, int v3, int nx, int ni, const double *x, const double *u,
                    double t, long j, int phase, double *dx, double *E, long *EI) {
    if (((long *)F[12])[4]) return cm_fail(E, EI, j, 7, 0, t, phase); /* the kept request */
    if (cm_point(F, v3, nx, ni, x, u, t, j, phase, E, EI)) return 1;
    int s = ((cm_vec_t)F[4])(F[0], dx, (size_t)nx);
    if (s > 1) return cm_fail(E, EI, j, 3, s, t, phase);
    return 0;
}

static int cm_output(void **F, int v3, int nx, int ni, int no, const double *x,
                     const double *u, double t, long j, double *y, double *dx, double *E,
                     long *EI) {
    if (cm_point(F, v3, nx, ni, x, u, t, j, 1, E, EI)) return 1;
    double *held = (double *)F[11] + 2 + nx + ni;
    long *L = (long *)F[12];
    if (!L[2]) {
        if (no > 0) {
            int s = v3 ? ((cf3_get_t)F[5])(F[0], (const uint32_t *)F[10], (size_t)no, held,
                                           (size_t)no)
                       : ((cf2_get_t)F[5])(F[0], (const unsigned int *)F[10], (size_t)no, held);
            if (s > 1) return cm_fail(E, EI, j, 4, s, t, 1);
        }
        L[2] = 1;
    }
    memcpy(y, held, (size_t)no * sizeof(double));
    int s = ((cm_vec_t)F[4])(F[0], dx, (size_t)nx);
    if (s > 1) return cm_fail(E, EI, j, 3, s, t, 1);
    return 0;
}

static int cm_reached(double t, double te) { return t >= te - 1e-12 * py_max2(1.0, fabs(te)); }

static int cm_python(void **F, int nx, int ni, int no, int nz, int kind, double t, double h,
                     long j, double *xr, double *E, long *EI) {
    double *xio = (double *)F[11] + 2 + nx + ni + no + nz;
    if (((cm_py_t)F[8])(j, kind, t, h)) return cm_fail(E, EI, j, 8, 0, t, 0);
    memcpy(xr, xio, (size_t)nx * sizeof(double));
    return 0;
}

static int cm_after(void **F, int v3, int nx, int ni, int no, int nz, const double *x,
                    const double *u, double t, long j, double *xr, double *E, long *EI) {
    if (((long *)F[12])[4]) return cm_fail(E, EI, j, 7, 0, t, 2); /* the kept request */
    if (cm_point(F, v3, nx, ni, x, u, t, j, 2, E, EI)) return 1;
    double *D = (double *)F[11], *z = D + 2 + nx + ni + no;
    long *L = (long *)F[12];
    int enter, stop, s;
    if (v3) {
        bool e = false, st = false;
        s = ((cm3_cis_t)F[6])(F[0], true, &e, &st);
        enter = e; stop = st;
    } else {
        int e = 0, st = 0;
        s = ((cm2_cis_t)F[6])(F[0], 1, &e, &st);
        enter = e != 0; stop = st != 0;
    }
    if (s > 1) return cm_fail(E, EI, j, 5, s, t, 2);
    if (stop) return cm_fail(E, EI, j, 7, s, t, 2);
    double zn[nz > 0 ? nz : 1];
    if (nz > 0) {
        s = ((cm_vec_t)F[7])(F[0], zn, (size_t)nz);
        if (s > 1) return cm_fail(E, EI, j, 6, s, t, 2);
    }
    int crossed = 0;
    for (int i = 0; i < nz; i++) crossed |= (z[i] > 0.0) != (zn[i] > 0.0);
    int timed = L[3] && cm_reached(t, D[1]);
    if (!(enter || crossed || timed)) {
        memcpy(z, zn, (size_t)nz * sizeof(double));
        memcpy(xr, x, (size_t)nx * sizeof(double));
        return 0;
    }
    return cm_python(F, nx, ni, no, nz, enter ? 1 : (crossed ? 2 : 3), t, 0.0, j, xr, E, EI);
}

/* the block's step: cosim.engine.block.rk4 where no event can be inside (no indicators, no
   time event before the end), else Python's (cosim.fmi.me_events.block_step; alone: the
   block integrates itself, integrator cvode) */
static int cm_step(void **F, int v3, int nx, int ni, int no, int nz, int alone,
                   const double *x, const double *u, double t, double h, long n, long j,
                   double *xr, double *E, long *EI) {
    double *D = (double *)F[11];
    long *L = (long *)F[12];
    double end = t + h;
    if (L[4]) return cm_fail(E, EI, j, 7, 0, t, 0); /* the kept request to end the run */
    if (alone || nz > 0 || (L[3] && !cm_reached(D[1], end))) { /* events located in Python */
        double *xio = D + 2 + nx + ni + no + nz;
        memcpy(xio, x, (size_t)nx * sizeof(double));
        memcpy(xio + nx, u, (size_t)ni * sizeof(double));
        return cm_python(F, nx, ni, no, nz, 4, t, h, j, xr, E, EI);
    }
    double dt = h / (double)n, half = 0.5 * dt, sixth = dt / 6.0;
    double xc[nx], xt[nx], k1[nx], k2[nx], k3[nx], k4[nx];
    memcpy(xc, x, (size_t)nx * sizeof(double));
    for (long i = 0; i < n; i++) {
        double ti = t + (double)i * dt;
        if (cm_deriv(F, v3, nx, ni, xc, u, ti, j, 0, k1, E, EI)) return 1;
        for (int a = 0; a < nx; a++) xt[a] = xc[a] + half * k1[a];
        if (cm_deriv(F, v3, nx, ni, xt, u, ti + half, j, 0, k2, E, EI)) return 1;
        for (int a = 0; a < nx; a++) xt[a] = xc[a] + half * k2[a];
        if (cm_deriv(F, v3, nx, ni, xt, u, ti + half, j, 0, k3, E, EI)) return 1;
        for (int a = 0; a < nx; a++) xt[a] = xc[a] + dt * k3[a];
        if (cm_deriv(F, v3, nx, ni, xt, u, ti + dt, j, 0, k4, E, EI)) return 1;
        for (int a = 0; a < nx; a++)
            xc[a] = xc[a] + sixth * (k1[a] + 2.0 * k2[a] + 2.0 * k3[a] + k4[a]);
    }
    memcpy(xr, xc, (size_t)nx * sizeof(double));
    return 0;
}
""".replace("ERR_FMU", str(ERR_FMU))

#: the C functions of FMU blocks (cosim.compiled.fmu_code's, then Model Exchange's)
FMU_HEADERS = C_HEADER_FMU + C_HEADER
