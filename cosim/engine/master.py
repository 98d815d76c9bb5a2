"""The fixed-step master algorithm (FMI co-simulation semantics).

Phases (fixed, documented):

1. **setup**: every block's ``setup`` (FMUs load), initial states.
2. **initialize**: the output pass at ``t0`` (below).
3. per communication point ``t_k = t0 + k h``:

   a. *output pass*: every output evaluated in the topological order of the feedthrough graph,
      so each block sees the values of this instant (algebraic loops solved by iteration when
      ``solver.loops.mode: iterate``);
   b. *record* every ``record_every``-th point; non-finite values stop the run;
   c. *step*: every block advanced from ``t_k`` to ``t_k + h`` with its inputs held. With
      ``jacobi`` all blocks use the inputs of ``t_k``. With ``gauss-seidel`` (default) blocks
      step one after another, in the order in which the output pass first evaluates them, and a
      block stepping later sees the outputs at ``t_k + h`` of blocks that stepped before it
      (their outputs re-evaluated right after their step). Sampled (discrete) blocks take
      their sample at ``t_k`` under both: with ``gauss-seidel`` they step first, on the inputs
      of ``t_k``, and pass on their outputs at ``t_k + h`` at their place in the sweep;
   d. delayed connections take the values of ``t_k``, to be seen at ``t_{k+1}``.

4. **terminate**: every block's ``terminate``, also when the run failed.

Everything name-based is resolved once in :func:`compile_diagram`; the per-step loop indexes
preallocated lists and calls bound methods.

This is the reference interpreter (``solver.engine: interpreted``). By default a run uses the
compiled engine (:mod:`cosim.compiled.generator`, :mod:`cosim.compiled.c_translate`): the same
phases and the same
numerical method generated as one function, which gives this interpreter's results bit for bit.
"""

from __future__ import annotations

import importlib
import math
import struct
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from cosim.engine import coupling as _coupling
from cosim.engine import realtime as _realtime
from cosim.engine.block import ExternalStateBlock
from cosim.engine.culprits import RunTerminated, find_culprit, own_error, raise_nonfinite
from cosim.engine.diagram import Diagram
from cosim.engine.interrupts import InterruptGuard, describe_interrupt
from cosim.engine.loop_solver import LoopSolver
from cosim.engine.schedule import compile_diagram
from cosim.errors import (
    BlockRuntimeError,
    CosimError,
    RunInterrupted,
)

# --------------------------------------------------------------------------------------------


class NotCompilable(Exception):
    """A compiler's answer for a diagram that needs the interpreter (the message says why)."""


#: the compiled engine: ``generate(master)`` returns the run function, or raises
#: :class:`NotCompilable`. :mod:`cosim.compiled` plugs itself in (:func:`use_compiler`), so
#: that this reference interpreter knows nothing of code generation.
_COMPILER: Callable[[Master], Any] | None = None


def use_compiler(generate: Callable[[Master], Any] | None) -> None:
    """Make ``generate`` the compiled engine of every :class:`Master` (None: interpret)."""
    global _COMPILER
    _COMPILER = generate


@dataclass
class RunResult:
    """What a run produced. ``data`` is row-major: ``len(columns)`` floats per recorded row."""

    status: str
    error: str | None
    error_type: str | None
    t_end: float  # s: start + steps * h, the last communication point the run reached
    steps: int  # steps completed (the states at t_end are valid)
    sim_wall_s: float
    columns: list[str]
    data: array
    loop_stats: list[dict] = field(default_factory=list)
    engine: str = "interpreted"  # compiled | interpreted: which engine ran
    engine_note: str = ""  # why a compiled run was interpreted
    coupling: str = "cosimulation"  # monolithic | cosimulation (cosim.engine.coupling)
    terminated: dict | None = None  # status terminated: the FMU's {block, time, reason}
    real_time: dict | None = None  # solver.real_time: the pacing's figures (engine.realtime)

    @property
    def rows(self) -> int:
        return len(self.data) // len(self.columns) if self.columns else 0


class Master(LoopSolver):
    """Runs a compiled diagram with fixed step ``h`` from ``start`` to ``stop``."""

    def __init__(self, dg: Diagram):
        self.dg = dg
        self.c = compile_diagram(dg)
        s = dg.scenario.solver
        self.h = s.step
        self.t0 = s.start
        self.n_steps = round((s.stop - s.start) / s.step)
        self.record_every = s.record_every
        self.algorithm = s.algorithm
        self.loop_cfg = s.loops
        self.engine = getattr(s, "engine", "compiled")
        self.real_time = getattr(s, "real_time", None)  # sim s per wall s (engine.realtime)
        self.real_time_priority = getattr(s, "real_time_priority", "auto")
        self.pacer: _realtime.Pacer | None = None
        c = self.c
        self.coupling = _coupling.resolve(getattr(s, "coupling", "auto"), c.blocks)
        self.mono = (
            _coupling.plan(c.blocks, c.params, c.stepping, c.schedule)
            if self.coupling == "monolithic"
            else None
        )
        #: values per block of rows the interpreter hands to ``on_rows`` (a supervised run
        #: hands smaller blocks: the rows a crash loses are those of the last block)
        self.flush_values = 2000
        self.compiled = None  # the generated run function (cosim.compiled), made on first run
        self.engine_used = "interpreted"
        self.engine_note = ""
        c = self.c
        for lp in c.loops:  # each pass through a loop, resolved once
            lp.passes = [
                (
                    c.blocks[b].output,
                    b,
                    c.U[b],
                    c.params[b],
                    c.simple_routes[b],
                    c.general_routes[b],
                    pins,
                )
                for b, pins in lp.sequence
            ]
            k = 0
            lp.slices = []
            for _, _, n in lp.torn:
                lp.slices.append((k, k + n))
                k += n

    # -- what the generated code (cosim.compiled) calls on its failure paths -----------------------
    def _nonfinite_from(self, t: float, states: tuple, outputs: tuple) -> None:
        """:meth:`_raise_nonfinite` on the generated code's values."""
        self._raise_nonfinite(t, list(states), outputs)

    def _check_states_from(self, t: float, states: tuple) -> None:
        """The interpreter's per-block state check, on the generated code's values (a
        non-finite state is found before any output is looked at)."""
        c = self.c
        ext = {
            b for b in range(len(self.c.blocks)) if isinstance(self.c.blocks[b], ExternalStateBlock)
        }
        for b in self.c.stepping:
            xb = states[b]
            if b in ext or xb is None:
                continue
            if not math.isfinite(sum(xb)) and not all(map(math.isfinite, xb)):
                self._raise_nonfinite(t, list(states), c.Y)

    def _compile(self) -> None:
        """Generate the run function once (``solver.engine: compiled``); note why not."""
        if self.engine == "interpreted" or self.compiled is not None:
            return
        if _COMPILER is None:  # plugged in by name on first use, as the registry loads blocks
            try:
                importlib.import_module("cosim.compiled")
            except ImportError as e:  # pragma: no cover - a broken install
                self.engine_note = f"interpreted: the compiled engine cannot be loaded ({e})"
                return
        if _COMPILER is None:  # pragma: no cover
            self.engine_note = "interpreted: the compiled engine (cosim.compiled) is not loaded"
            return
        try:
            self.compiled = _COMPILER(self)
        except NotCompilable as e:
            self.engine_note = f"interpreted: {e}"
        except Exception as e:  # a generator bug must not cost the run: interpret it
            self.engine_note = f"interpreted: code generation failed ({type(e).__name__}: {e})"

    # -- the run ------------------------------------------------------------------------------
    def output_pass(self, t: float, X: list, schedule: list | None = None) -> None:
        c = self.c
        blocks, params, U, Y = c.blocks, c.params, c.U, c.Y
        simple, general = c.simple_routes, c.general_routes
        for item in c.schedule if schedule is None else schedule:
            if item.__class__ is int:
                ys = blocks[item].output(t, X[item], U[item], params[item])
                Y[item] = ys
                for o, tgt, i in simple[item]:
                    tgt[i] = ys[o]
                for tgt, i, fn in general[item]:
                    tgt[i] = fn()
            else:
                self._solve_loop(item, t, X)

    def run(
        self,
        *,
        on_rows: Callable[[list[float]], None] | None = None,
        progress: Callable[[float], None] | None = None,
        progress_every: int = 0,
    ) -> RunResult:
        """Run to the stop time. ``on_rows`` receives blocks of recorded rows (flat floats) as
        they are produced (streaming); everything recorded also lands in the result."""
        c = self.c
        h, t0, n_steps = self.h, self.t0, self.n_steps
        blocks, params, U, Y = c.blocks, c.params, c.U, c.Y
        simple, general = c.simple_routes, c.general_routes
        stepping = c.stepping
        step_fns = [b.step for b in blocks]
        X = list(c.x0)
        rec_get = c.rec_get
        ncol = 1 + len(rec_get)
        data = array("d")
        pending: list[float] = []
        chunks: list[bytes] = []
        flush_every = max(1, self.flush_values // ncol) * ncol
        record_every = self.record_every
        mono = self.mono
        gs = self.algorithm == "gauss-seidel" and mono is None
        gs_order = c.gs_order
        schedule = c.schedule
        if gs:
            # a source re-evaluated at t + h in the sweep already holds (and has routed) its
            # value for the next output pass: a function of time alone need not be called twice
            swept = {b for b, _, reeval, _ in gs_order if reeval}
            schedule = [
                it
                for it in c.schedule
                if not (it.__class__ is int and it in swept and blocks[it].kind == "source")
            ]
        delayed = bool(c.delayed_whole or c.delayed_pieces)
        external = [b for b in range(len(blocks)) if isinstance(blocks[b], ExternalStateBlock)]
        check_states = [b for b in stepping if b not in external]
        after = [b for b in stepping if hasattr(blocks[b], "after_step")]  # block.after_step
        status, err, err_type = "complete", None, None
        k = 0
        t = t0
        cur = None  # the block the interpreter's step phase is at (for an error's culprit)
        sink_time = 0.0
        op = "setup"
        started = [False] * len(blocks)
        self.error, self.terminated = None, None  # the failure, or an FMU's request to end
        self._cur = None  # the block a monolithic step is at (for an error's culprit)

        def flush() -> None:
            """Move the pending rows to the results and the sink, never half-way: a Ctrl-C
            arriving meanwhile waits until the rows are in both."""
            nonlocal sink_time
            with guard:
                if chunks:  # rows of the compiled engine, packed doubles
                    buf = b"".join(chunks)
                    chunks.clear()
                    data.frombytes(buf)
                    rows = None
                else:
                    rows = pending[:]
                    pending.clear()
                    data.extend(rows)
                if on_rows is not None:
                    batch = rows if rows is not None else array("d", buf).tolist()
                    if batch:  # an empty batch is no rows to hand over
                        ts = time.perf_counter()
                        on_rows(batch)
                        sink_time += time.perf_counter() - ts

        guard = InterruptGuard()
        wall0 = time.perf_counter()
        self._compile()
        run: Any = self.compiled
        self.engine_used = (
            "interpreted" if run is None else ("c" if run.c is not None else "python")
        )
        if run is not None and run.c is None and run.c_note:
            self.engine_note = f"python, not c: {run.c_note}"
        self.codegen_s = time.perf_counter() - wall0
        pacer = self.pacer = (
            None
            if self.real_time is None
            else _realtime.Pacer(self.real_time, h, priority=self.real_time_priority)
        )
        pace = None if pacer is None else pacer.wait
        add = chunks.append  # real time: rows handed over in blocks of ~10 ms of wall time
        if pacer is not None:
            rt_rows = pacer.rows_per_flush(record_every)
            flush_every = min(flush_every, rt_rows * ncol)
            add = _realtime.appender(chunks, flush, rt_rows)
        if run is not None and run.glb:  # the generated loop's pacing hook (None: none)
            run.glb["_pace"] = pace
        try:
            if pacer is not None:
                pacer.enter()  # SCHED_FIFO for this thread, where allowed
            for b, blk in enumerate(blocks):
                blk.setup(c.names[b], params[b], self.dg.scenario.base_dir)
                started[b] = True
            for b in external:
                X[b] = blocks[b].initial_state(params[b], self.dg.nodes[c.names[b]].x0 or {})
            for b in stepping:  # a state its setup knows (a Model Exchange FMU's, at t0)
                if hasattr(blocks[b], "initialize_state"):
                    X[b] = blocks[b].initialize_state(t0, X[b], params[b])
            if run is not None:
                op = "output"
                every = progress_every if progress is not None else 0
                if run.c is not None:
                    run.c.run(self, X, chunks.append, flush, progress, every, guard)
                else:
                    pack = struct.Struct(f"{ncol}d").pack  # native, as array("d")
                    run.fn(X, add, chunks, pack, flush, progress, every)
                k = n_steps
            while run is None:
                t = t0 + k * h
                if pace is not None:  # real time: wait for the deadline of t_k
                    pace(k)
                op = "output"
                self.output_pass(t, X, schedule if k else None)
                if k % record_every == 0 or k == n_steps:
                    row = [t]
                    row.extend([Y[b][o][j] for b, o, j in rec_get])
                    if not math.isfinite(sum(row)) and not all(map(math.isfinite, row)):
                        self._raise_nonfinite(t, X)
                    pending.extend(row)
                    if len(pending) >= flush_every:
                        flush()
                if k == n_steps:
                    if progress is not None:
                        progress(t)
                    break
                if progress is not None and progress_every and k % progress_every == 0:
                    progress(t)
                op = "step"
                if delayed:
                    captured = self._capture_delayed()
                if mono is not None:
                    self._monolithic_step(t, X, mono)
                elif gs:
                    t1 = t0 + (k + 1) * h  # the next point exactly as the next pass sees it
                    for b, st, reeval, part in gs_order:
                        cur = b
                        if st:
                            X[b] = step_fns[b](t, h, X[b], U[b], params[b])
                        if reeval:
                            ys = blocks[b].output(t1, X[b], U[b], params[b])
                            if part is None:
                                Y[b] = ys
                                for o, tgt, i in simple[b]:
                                    tgt[i] = ys[o]
                                for tgt, i, fn in general[b]:
                                    tgt[i] = fn()
                            else:  # a loop member: only its state-only outputs
                                outs, psimple, pgeneral = part
                                old = list(Y[b])
                                for o in outs:
                                    old[o] = ys[o]
                                Y[b] = tuple(old)
                                for o, tgt, i in psimple:
                                    tgt[i] = ys[o]
                                for tgt, i, fn in pgeneral:
                                    tgt[i] = fn()
                else:
                    for b in stepping:
                        cur = b
                        X[b] = step_fns[b](t, h, X[b], U[b], params[b])
                for b in after:  # the event hook of an accepted step (at t_{k+1})
                    cur = self._cur = b
                    X[b] = blocks[b].after_step(t0 + (k + 1) * h, X[b], U[b], params[b])
                cur = self._cur = None
                for b in check_states:
                    xb = X[b]
                    if not math.isfinite(sum(xb)) and not all(map(math.isfinite, xb)):
                        self._raise_nonfinite(t + h, X)
                if delayed:
                    self._apply_delayed(captured)
                k += 1
        except CosimError as e:  # RunTerminated: an FMU asked to end the run, no failure
            if run is not None:
                k = run.locate(e.__traceback__)[1].get("k", k)
            if isinstance(e, RunTerminated):
                status, self.terminated = "terminated", e.record()
            else:
                status, err, err_type = "failed", str(e), type(e).__name__
                self.error = e
        except KeyboardInterrupt as e:
            if run is not None:
                loc = run.locate(e.__traceback__)[1]
                k, t = loc.get("k", k), loc.get("t", t)
            e = RunInterrupted(describe_interrupt(e, t))
            status, err, err_type = "failed", str(e), "RunInterrupted"
            self.error = e
        except Exception as e:  # a bug in a block: name it, keep the results
            import traceback

            frame = traceback.extract_tb(e.__traceback__)[-1]
            if run is not None and frame.filename == run.filename:
                where = " (generated code)"
            else:
                where = f" ({frame.filename}:{frame.lineno})"
            own = None
            if run is not None:
                owner, loc = run.locate(e.__traceback__)
                k = loc.get("k", k)
                culprit, op = owner if owner is not None else ("<unknown>", op)
                t = loc.get("t", t)
                where = "" if owner is None else where
                own = self._own_error(culprit, loc.get("t1", t) if op == "step" else t)
            elif op == "step" and mono is not None:  # a block's derivative, or a stage's pass
                b = self._cur
                culprit = (
                    c.names[b]
                    if b is not None
                    else find_culprit(c, "output", self._stage_t, X, self.h)
                )
            elif op == "step" and cur is not None:
                culprit = c.names[cur]
            else:
                culprit = self._culprit(op, t, X)
            not_real = self._not_real(t, X) if culprit == "<unknown>" else None
            if own is not None:  # a source's own error (an expression names itself)
                status, err, err_type = "failed", str(own), type(own).__name__
                self.error = own
            elif not_real is not None:  # a value no block raised for: not a real number
                name, port, j, v = not_real
                be = BlockRuntimeError(
                    name, "output", t, f"output {port}[{j}] is {v!r}, not a real number"
                )
                status, err, err_type = "failed", str(be), "BlockRuntimeError"
                self.error = be
            else:
                be = BlockRuntimeError(culprit, op, t, f"{type(e).__name__}: {e}{where}")
                status, err, err_type = "failed", str(be), "BlockRuntimeError"
                self.error = be
        finally:
            wall = time.perf_counter() - wall0
            if pacer is not None:
                pacer.finish()
            guard.closing = True
            try:
                if pending or chunks:
                    flush()
            finally:
                guard.close()
            ends = [X[b] for b in external] + [blocks[b] for b in after]  # handles, ME blocks
            req = RunTerminated.pending(ends) if status == "complete" else None
            if req is not None:  # a request at the last step: the run ended there anyway
                status, self.terminated = "terminated", req.record()
            for b, blk in enumerate(blocks):
                if started[b]:
                    try:
                        blk.terminate(X[b])
                    except CosimError as e:  # keep the first error
                        if status == "complete":
                            status, err, err_type = "failed", str(e), type(e).__name__
        self.X = X  # final states (handles of FMUs are closed by now)
        # every engine and outcome: ``steps`` steps completed, their states valid, and the run
        # reached t_end = t0 + steps h (computed as the engines compute t); the last row is
        # at t_end, or one step earlier where the output pass of t_end failed or was cut short
        steps_done = k
        t_end = t0 + steps_done * h
        result = RunResult(
            status,
            err,
            err_type,
            t_end,
            steps_done,
            wall - sink_time,
            ["time", *c.rec_names],
            data,
            [
                {"loop": lp.names, "evaluations": lp.evaluations, "jacobians": lp.jacobians}
                for lp in c.loops
            ],
            self.engine_used,
            self.engine_note,
            self.coupling,
            self.terminated,
            None if pacer is None else pacer.stats(),
        )
        return result

    def _monolithic_step(self, t: float, X: list, mono: _coupling.MonolithicPlan) -> None:
        """One step of ``coupling: monolithic`` (:func:`cosim.engine.coupling.step`)."""

        def at(b: int | None, ti: float) -> None:
            self._cur, self._stage_t = b, ti

        _coupling.step(self.c, self.h, t, X, mono, self.output_pass, at)
        self._cur = None

    def _capture_delayed(self) -> tuple[list, list]:
        c = self.c
        return ([get() for _, _, get in c.delayed_whole], [get() for _, get in c.delayed_pieces])

    def _apply_delayed(self, captured: tuple[list, list]) -> None:
        c = self.c
        whole, pieces = captured
        for (tgt, i, _), v in zip(c.delayed_whole, whole):
            tgt[i] = v
        for (wi, _), v in zip(c.delayed_pieces, pieces):
            c.DV[wi] = v
        for tgt, i, build in c.delayed_rebuild:
            tgt[i] = build()

    def _own_error(self, name: str, t: float) -> CosimError | None:
        return own_error(self.c, name, t)

    def _not_real(self, t: float, X: list) -> tuple[str, str, int, Any] | None:
        """(block, port, element, value) of the first output that is not a real number (a
        block returning a complex number or None), found by the interpreter's output pass at
        ``t`` on the states ``X`` (slow path, after a failure no block raised)."""
        import contextlib

        c = self.c
        with contextlib.suppress(Exception):
            self.output_pass(t, X)
        for b, name in enumerate(c.names):
            for o, port in enumerate(c.blocks[b].outputs):
                for j, v in enumerate(c.Y[b][o]):
                    if v.__class__ is not float and not (
                        isinstance(v, int | float) and not isinstance(v, bool)
                    ):
                        return name, port.name, j, v
        return None

    def _culprit(self, op: str, t: float, X: list) -> str:
        return find_culprit(self.c, op, t, X, self.h)

    def _raise_nonfinite(self, t: float, X: list, Y: Any = None) -> None:
        raise_nonfinite(self.c, t, X, Y, self.dg.wires)  # blames the producer
