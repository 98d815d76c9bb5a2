"""A run's simulation in a process of its own, watched (``solver.isolation: process``).

An FMU is foreign native code in this process: a segfault in its ``doStep`` ends the
program at once (nothing after it runs: no ``run.json``, no metrics), and a ``doStep`` that
never returns holds the thread inside C, where Python's handlers for SIGINT, SIGTERM and
SIGHUP never run. :func:`run_supervised` contains both. It forks: the child runs
:meth:`Master.run <cosim.engine.master.Master.run>` and sends its recorded rows (packed
doubles, so the parent's copy is bit for bit the child's) and its progress over a pipe, then
its :class:`~cosim.engine.master.RunResult` less the rows; this process (the supervisor)
keeps everything else the run owns (the run folder's lock, ``signals.csv``, ``run.json``:
the caller's ``on_rows``) and watches:

* the child's death without a result (a signal: ``block 'slave' (FMU) crashed with SIGSEGV in
  fmi2DoStep at t=0.512 s``, the block, call and time read from the shared
  :class:`~cosim.engine.heartbeat.Heartbeat` that the FMU code writes around each call);
* an FMU call that has not returned within ``fmu_timeout`` s (the heartbeat's call count
  unchanged, inside a call, for that long): the child is killed, ``did not return``;
* its own SIGINT, SIGTERM and SIGHUP: forwarded to the child, which ends as an unsupervised
  run does (rows kept, ``interrupted at t=...``); where it has not ended within
  :data:`GRACE_S` (a hung FMU call), it is killed and the result names the call it hung in.

Every outcome is a :class:`RunResult` whose rows are those the supervisor received, each
whole (a row block is sent in one frame; a frame cut short by the child's death is dropped).
Rows the child computed but had not yet handed over (the last block, up to ``flush`` rows of
the interpreter or one C chunk) die with it.

The child is its own process group (a terminal's Ctrl-C reaches the supervisor alone, which
forwards it once) and is killed by the kernel if the supervisor dies (Linux
``PR_SET_PDEATHSIG``). Fork needs POSIX and is safe only where this process runs one thread
(:func:`can_fork`): ``isolation: auto`` runs in-process elsewhere.
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import math
import mmap
import os
import pickle
import select
import shutil
import signal
import struct
import tempfile
import threading
import time
from array import array
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from cosim.engine import heartbeat
from cosim.engine.heartbeat import Heartbeat
from cosim.engine.interrupts import (
    ENDING_SIGNALS,
    InterruptGuard,
    RunSignal,
    describe_interrupt,
)
from cosim.engine.master import Master, RunResult
from cosim.errors import CosimError, FMUError, RunInterrupted

#: s a forwarded signal has to end the child before it is killed
GRACE_S = 0.5
_FLUSH_ROWS = 32  # rows per block the interpreter sends (what a crash can lose)
_POLL_S = 0.05  # s between the supervisor's looks at the child
_HEAD = struct.Struct("<cQ")  # a frame: kind (b"R" rows, b"P" progress, b"D" done), length
_FMU_TYPES = ("fmu", "fmu_model_exchange")


def can_fork() -> bool:
    """Whether this process may fork a simulation: POSIX, and one thread (a fork copies
    only the calling thread, so another thread's locks would stay held in the child)."""
    return hasattr(os, "fork") and threading.active_count() == 1


def has_fmus(master: Master) -> bool:
    """Whether the diagram has FMU blocks (foreign native code)."""
    return any(getattr(b, "type_name", "") in _FMU_TYPES for b in master.c.blocks)


def isolated(master: Master) -> tuple[bool, str]:
    """Whether ``master``'s run goes in a supervised process (``solver.isolation``), and
    the word ``run.json`` gives for it (``process``, ``none`` or why not)."""
    mode = getattr(master.dg.scenario.solver, "isolation", "auto")
    if mode == "none" or (mode == "auto" and not has_fmus(master)):
        return False, "none"
    if not hasattr(os, "fork"):
        return False, "none (this platform cannot fork)"
    if mode == "auto" and not can_fork():
        return False, "none (auto: this process runs other threads, which a fork would break)"
    return True, "process"


def run_supervised(
    master: Master,
    *,
    on_rows: Callable[[list[float]], None] | None = None,
    progress: Callable[[float], None] | None = None,
    progress_every: int = 0,
    timeout: float | None = None,
) -> RunResult:
    """:meth:`Master.run` in a forked child, watched (see the module). Sets
    ``master.error`` as :meth:`Master.run` does; never raises for what the child did."""
    master._compile()  # here, so that this process keeps the generated code for reuse
    run = master.compiled
    engine = "interpreted" if run is None else ("c" if run.c is not None else "python")
    note = master.engine_note
    if run is not None and run.c is None and run.c_note:
        note = f"python, not c: {run.c_note}"
    hb = Heartbeat(master.c.names)
    master.flush_values = _FLUSH_ROWS * (1 + len(master.c.rec_get))
    # the C engine's row buffer in memory both processes see: the rows of the chunk a crash
    # cuts short are read from it (cosim.compiled.c_runner writes its count after each row)
    crunner = getattr(run, "c", None)
    shared = None
    if crunner is not None:
        ncol = 1 + len(master.c.rec_get)
        shared = mmap.mmap(-1, 8 * (1 + crunner.rows * ncol))  # anonymous: MAP_SHARED
        master.shared_rows = shared
    tmp = tempfile.mkdtemp(prefix="teleop-cosim-run-")  # the child's unpacked FMUs
    r, w = os.pipe()
    wall0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child (its coverage dies with os._exit)
        os.close(r)
        tempfile.tempdir = tmp  # a killed child's folders are removed with this one
        os.environ["TMPDIR"] = tmp
        _child(master, hb, w, progress is not None, progress_every)
    os.close(w)
    master.shared_rows = None
    watch = _Watch(master, hb, pid, r, timeout, on_rows, progress)
    try:
        watch.loop()
    finally:
        os.close(r)
        watch.reap()
        if shared is not None:
            watch.recover_rows(shared)
            shared.close()
        shutil.rmtree(tmp, ignore_errors=True)
    rr = watch.result(engine, note, time.perf_counter() - wall0)
    master.engine_used, master.engine_note = rr.engine, rr.engine_note
    return rr


# -- the child ---------------------------------------------------------------------------------
def _child(master: Master, hb: Heartbeat, w: int, progress: bool, every: int) -> None:
    """Run the simulation, send rows, progress and the result on ``w``; never returns."""
    code = 0
    try:
        with contextlib.suppress(OSError):
            os.setpgid(0, 0)  # the supervisor forwards the terminal's signals, once
        _die_with_parent()
        faulthandler.disable()  # a crash is the supervisor's to tell, not a stack dump
        heartbeat.ACTIVE = hb

        def send(kind: bytes, payload: bytes) -> None:
            data = memoryview(_HEAD.pack(kind, len(payload)) + payload)
            while data:
                data = data[os.write(w, data) :]

        def rows(flat: list[float]) -> None:
            send(b"R", array("d", flat).tobytes())

        def at(t: float) -> None:
            send(b"P", struct.pack("<d", t))

        rr = master.run(on_rows=rows, progress=at if progress else None, progress_every=every)
        err = getattr(master, "error", None)
        try:
            pickle.loads(pickle.dumps(err))
        except Exception:  # an exception whose arguments do not pickle: its words
            err = (
                RunInterrupted(str(err))
                if isinstance(err, RunInterrupted)
                else CosimError(str(err))
            )
        send(b"D", pickle.dumps((replace(rr, data=array("d")), err)))
    except BaseException:  # a broken pipe (the supervisor is gone) or a signal before the run
        code = 1
    finally:
        os._exit(code)


def _die_with_parent() -> None:
    """Linux: the kernel kills this child when the supervisor dies (PR_SET_PDEATHSIG)."""
    with contextlib.suppress(Exception):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
        if os.getppid() == 1:  # the supervisor died before the call
            os._exit(1)


# -- the supervisor -----------------------------------------------------------------------------
class _Watch:
    """The supervisor's side of one run: frames read, the watchdog, forwarded signals."""

    def __init__(
        self,
        master: Master,
        hb: Heartbeat,
        pid: int,
        fd: int,
        timeout: float | None,
        on_rows: Callable[[list[float]], None] | None,
        progress: Callable[[float], None] | None,
    ):
        self.master, self.hb, self.pid, self.fd = master, hb, pid, fd
        self.timeout, self.on_rows, self.progress = timeout, on_rows, progress
        self.ncol = 1 + len(master.c.rec_get)
        self.data = array("d")
        self.buf = bytearray()
        self.done: tuple[RunResult, Any] | None = None
        self.status: int | None = None  # os.waitpid's, once reaped
        self.eof = False
        self.signal: KeyboardInterrupt | None = None  # the first one forwarded
        self.deadline: float | None = None  # a forwarded signal's: kill after
        self.killed: str | None = None  # why the supervisor killed the child
        self.failure: CosimError | None = None  # the supervisor's own (a write error)
        self.seen = (-1, 0.0)  # the heartbeat's call count, when first seen inside a call
        self.hung: tuple[str | None, str | None, float, float] | None = None

    def loop(self) -> None:
        guard = InterruptGuard()  # a signal waits while a row block is being delivered
        try:
            while not self.eof:
                try:
                    self._poll(guard)
                except KeyboardInterrupt as e:
                    self._forward(e)
        finally:
            guard.closing = True
            guard.close()

    def _poll(self, guard: InterruptGuard) -> None:
        ready = select.select([self.fd], [], [], _POLL_S)[0]
        if ready:
            chunk = os.read(self.fd, 1 << 20)
            if not chunk:
                self.eof = True
                return
            self.buf += chunk
            with guard:
                self._frames()
        now = time.monotonic()
        if self.done is not None:  # the result is in: the child is exiting
            return
        if self.deadline is not None and now > self.deadline:
            self._kill("signal")
            return
        seq, _, func, _ = self.hb.read()
        if func is None or seq != self.seen[0]:
            self.seen = (seq if func is not None else -1, now)
        elif self.timeout is not None and now - self.seen[1] > self.timeout:
            self._kill("timeout")

    def _frames(self) -> None:
        buf, n = self.buf, _HEAD.size
        while len(buf) >= n:
            kind, size = _HEAD.unpack_from(buf)
            if len(buf) < n + size:
                return
            payload = bytes(buf[n : n + size])
            del buf[: n + size]
            if kind == b"R":
                self.data.frombytes(payload)
                if self.on_rows is not None and self.failure is None:
                    try:
                        self.on_rows(array("d", payload).tolist())
                    except CosimError as e:  # signals.csv could not be written: stop
                        self.failure = e
                        self._kill("failure")
            elif kind == b"P" and self.progress is not None:
                self.progress(struct.unpack("<d", payload)[0])
            elif kind == b"D":
                self.done = pickle.loads(payload)

    def _forward(self, e: KeyboardInterrupt) -> None:
        """Hand a signal to the child once; a second one kills it at once."""
        if self.signal is None:
            self.signal = e
            signum = e.signum if isinstance(e, RunSignal) else signal.SIGINT
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signum)
            self.deadline = time.monotonic() + GRACE_S
        else:
            self._kill("signal")

    def _kill(self, why: str) -> None:
        if self.killed is None:
            _, block, func, t = self.hb.read()
            self.hung = (block, func, t, time.monotonic() - self.seen[1])
            self.killed = why
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, signal.SIGKILL)
        self.eof = True

    def reap(self) -> None:
        """Wait for the child (killed where it is still running)."""
        if self.status is not None:
            return
        for _ in range(2):
            try:
                pid, status = os.waitpid(self.pid, os.WNOHANG if not self.eof else 0)
            except ChildProcessError:
                self.status = 0
                return
            except KeyboardInterrupt:
                self._kill("signal")
                continue
            if pid:
                self.status = status
                return
            self._kill(self.killed or "signal")

    def recover_rows(self, shared: mmap.mmap) -> None:
        """After a child that died without its result: the rows its C chunk had written to
        the shared buffer but not handed over (those later than the last row received)."""
        if self.done is not None and self.killed is None:
            return
        n = min(struct.unpack_from("<q", shared, 0)[0], (len(shared) // 8 - 1) // self.ncol)
        if n <= 0:
            return
        rows = array("d", bytes(shared[8 : 8 + 8 * n * self.ncol]))
        whole = len(self.data) // self.ncol * self.ncol
        last = self.data[whole - self.ncol] if whole else -math.inf
        first = next((i for i in range(n) if rows[i * self.ncol] > last), n)
        fresh = rows[first * self.ncol :]
        if not fresh:
            return
        self.data = self.data[:whole]
        self.data.extend(fresh)
        if self.on_rows is not None and self.failure is None:
            with contextlib.suppress(CosimError):  # signals.csv full: the rows stay in memory
                self.on_rows(fresh.tolist())

    # -- the outcome ----------------------------------------------------------------------
    def result(self, engine: str, note: str, wall: float) -> RunResult:
        m = self.master
        if self.done is not None and self.killed is None:
            rr, err = self.done
            rr.data = self.data
            m.error = err
            return rr
        # the child died, or was killed: the supervisor's own account
        n_rows = len(self.data) // self.ncol
        self.data = self.data[: n_rows * self.ncol]
        t_row = self.data[(n_rows - 1) * self.ncol] if n_rows else None
        _, block, func, t_call = self.hb.read()
        if self.killed is not None and self.hung is not None:
            block, func, t_call = self.hung[0], self.hung[1], self.hung[2]
        t = t_call if func is not None else (t_row if t_row is not None else m.t0)
        k = max(0, min(m.n_steps, math.floor((t - m.t0) / m.h + 1e-9)))
        err = self._error(block, func, t)
        m.error = err
        return RunResult(
            "failed",
            str(err),
            type(err).__name__,
            m.t0 + k * m.h,
            k,
            wall,
            ["time", *m.c.rec_names],
            self.data,
            [],
            engine,
            note,
            m.coupling,
        )

    def _error(self, block: str | None, func: str | None, t: float) -> CosimError:
        where = f"block '{block}' (FMU)" if block else "the simulation"
        call = f" in {func}" if func else ""
        if self.killed == "failure" and self.failure is not None:
            return self.failure
        if self.killed == "timeout":
            return FMUError(
                f"{where} did not return from {func} (called at t={t:.6g} s) within "
                f"{self.timeout:g} s (solver.fmu_timeout); its process was killed"
            )
        if self.killed == "signal" and self.signal is not None:
            what = describe_interrupt(self.signal, t)
            stuck = self.hung[3] if self.hung else 0.0
            if func:
                detail = f"{where} had not returned from {func} (for {stuck:.3g} s)"
            else:
                detail = f"{where} did not stop within {GRACE_S:g} s"
            return RunInterrupted(f"{what}: {detail}; its process was killed")
        st = self.status or 0
        if self.signal is not None and not (
            os.WIFSIGNALED(st) and os.WTERMSIG(st) not in ENDING_SIGNALS
        ):
            # a forwarded signal ended the child before its run could say so
            return RunInterrupted(describe_interrupt(self.signal, t))
        if os.WIFSIGNALED(st):
            sig = signal.Signals(os.WTERMSIG(st)).name
            if func:
                return FMUError(f"{where} crashed with {sig}{call} at t={t:.6g} s")
            return FMUError(
                f"the simulation process crashed with {sig} at t={t:.6g} s (outside any FMU "
                "call: in a block's native code, or out of memory)"
            )
        code = os.WEXITSTATUS(st) if os.WIFEXITED(st) else st
        return FMUError(
            f"the simulation process ended (exit status {code}) at t={t:.6g} s"
            + (f", {where} inside{call}" if func else "")
            + " without its result"
        )
