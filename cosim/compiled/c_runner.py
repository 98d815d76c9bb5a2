"""The C backend at run time: the translated C built by gcc into a shared library (cached by a
hash of the code, the flags and the compiler, under ``$TELEOP_COSIM_CACHE/codegen``, a private
folder, each library checked against its digest record before it is loaded), and
:class:`CRunner`, which runs it chunk by chunk through ctypes and hands its failures back to
Python, where the interpreter names them.
"""

from __future__ import annotations

import ast
import ctypes
import hashlib
import logging
import os
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

from blocks.discrete import noise_values
from cosim.compiled import fmu_code
from cosim.compiled.c_translate import (
    E_SIZE,
    ERR_LOOP_FAIL,
    ERR_LOOP_SINGULAR,
    ERR_NONFINITE,
    ERR_OP,
    ERR_STATES,
    NotTranslatable,
    Translation,
    translate,
)

O2_FROM_STEPS = 2_000_000
CFLAGS = [
    "-fPIC",
    "-shared",
    "-ffp-contract=off",  # no fused multiply-add: every rounding as in Python
    "-fno-math-errno",
    *(f"-fno-builtin-{f}" for f in ("sin", "cos", "tan", "tanh", "atan", "exp", "log", "pow")),
]


def cache_dir() -> Path:
    env = os.environ.get("TELEOP_COSIM_CACHE")
    base = Path(env).expanduser() if env else Path.home() / ".cache" / "teleop-cosim"
    return base / "codegen"


def optimization_flag(n_steps: int) -> str:
    """``$TELEOP_COSIM_COPT`` if set, else -O0 (fast to build) below
    :data:`O2_FROM_STEPS` steps and -O2 (fast to run) from there on."""
    return os.environ.get("TELEOP_COSIM_COPT") or ("-O2" if n_steps >= O2_FROM_STEPS else "-O0")


#: gcc runs this process made (a cached library is not a build): what a sweep counts
BUILDS = [0]

log = logging.getLogger(__name__)
_warned: set[str] = set()  # the refused cache folders this process has warned of


def build(source: str, opt: str = "-O0") -> tuple[ctypes.CDLL, float]:
    """Compile ``source`` to a shared library (cached); returns it and the build seconds.

    The source holds no parameter values (they are run-time constants, ``KD``/``KU``), so a
    diagram's structure builds once and every run of it with other numbers loads the same
    library. The cache folder must be private (:func:`fmus.build.private_cache_dir`): one
    that others could write to is refused, and the run goes on as generated Python
    (:class:`NotTranslatable` says why). gcc reads the source on its standard input and
    writes ``run_KEY.so`` (mode 0600) beside its digest record ``run_KEY.json``: the
    library's sha256, the whole key and the source's sha256. A library that does not match
    its record (corrupted, planted, built for another source) is rebuilt, never loaded."""
    from fmus.build import (
        NO_RECORD,
        FMUBuildError,
        UnsafeCacheError,
        _compiler_identity,
        find_compiler,
        private_cache_dir,
        seal_cached,
        verify_cached,
    )

    cc = find_compiler()
    flags = [opt, *CFLAGS]
    full_key = hashlib.sha256(
        "\n".join([_compiler_identity(cc), " ".join(flags), source]).encode()
    ).hexdigest()
    key = full_key[:24]
    binding = {"key": full_key, "source_sha256": hashlib.sha256(source.encode()).hexdigest()}
    t0 = time.perf_counter()
    try:
        try:
            d = private_cache_dir(cache_dir(), "compiled run")
        except UnsafeCacheError as e:
            if str(e) not in _warned:
                _warned.add(str(e))
                log.warning("%s", e)
            raise NotTranslatable(str(e)) from None
        lib = d / f"run_{key}.so"
        why = verify_cached(lib, binding) if os.path.lexists(lib) else NO_RECORD
        if why is not None:
            if why != NO_RECORD:  # not an older version's library: worth saying
                log.warning("rebuilding the compiled run %s: %s", lib, why)
            # a unique temporary name: runs in other processes or threads may build it too
            tmp = d / f"run_{key}.{os.getpid()}.{threading.get_ident()}.so"
            BUILDS[0] += 1
            try:
                r = subprocess.run(
                    [*cc, *flags, "-x", "c", "-", "-x", "none", "-o", str(tmp), "-lm"],
                    input=source,
                    capture_output=True,
                    text=True,
                    timeout=600,
                )
                if r.returncode != 0:
                    raise NotTranslatable(f"the C compiler failed: {r.stderr[-2000:]}")
                seal_cached(tmp, lib, binding)  # 0600, its digest recorded, renamed
            finally:
                tmp.unlink(missing_ok=True)
        return ctypes.CDLL(str(lib)), time.perf_counter() - t0
    except (OSError, subprocess.SubprocessError, FMUBuildError) as e:  # a broken compiler
        raise NotTranslatable(f"cannot build the C code: {e}") from e


def _signed(v: int) -> int:
    """A 64-bit value as C's long holds it (a seed's hash from 2^63 up wraps, and C gives it
    back to the noise as the same unsigned bits)."""
    return v - 2**64 if v >= 2**63 else v


def _rebuild(shape, it):
    if shape is None:
        return None
    if shape == 1:
        return next(it)
    return tuple(_rebuild(s, it) for s in shape)


class CRunner:
    """Runs the compiled C function chunk by chunk; Python keeps its part of the run."""

    def __init__(self, tr: Translation, lib, init, final, glb: dict, owners: dict, rows: int):
        self.tr = tr
        self.fn = lib.run_chunk
        P = ctypes.POINTER
        self.fn.argtypes = [
            P(ctypes.c_double),
            P(ctypes.c_long),
            P(ctypes.c_double),
            ctypes.c_long,
            P(ctypes.c_long),
            P(ctypes.c_double),
            P(ctypes.c_long),
            P(ctypes.c_double),
            P(ctypes.c_uint64),
            P(ctypes.c_void_p),
        ]
        self.fn.restype = ctypes.c_int
        self.rt_set = lib.cosim_rt_set  # the pacing array of a real-time run (engine.realtime)
        self.rt_set.argtypes = [P(ctypes.c_double)]
        self.rt_set.restype = None
        self.init = compile(ast.Module(init, []), "<cosim-c-init>", "exec")
        self.final = compile(ast.Module(final, []), "<cosim-c-final>", "exec")
        self.glb = glb
        self.owners = owners
        self.rows = rows
        self.k = 0
        self.t = 0.0

    def run(self, master, X, append, flush, progress, every, guard) -> None:
        tr = self.tr
        ns: dict[str, Any] = {"X": X}
        exec(self.init, self.glb, ns)
        S = (ctypes.c_double * max(1, len(tr.doubles)))(
            *[float(ns.get(n, 0.0)) for n in tr.doubles]
        )
        SI = (ctypes.c_long * (2 + len(tr.longs)))(
            0, 0, *[_signed(int(ns.get(n, 0))) for n in tr.longs]
        )
        cap = self.rows
        shared = getattr(master, "shared_rows", None)  # a supervised run's (engine.supervise)
        if shared is not None and len(shared) >= 8 * (1 + cap * tr.ncol):
            # the count first, then the rows: a supervisor reads what a crash left there
            nrows = ctypes.c_long.from_buffer(shared, 0)
            R = (ctypes.c_double * (cap * tr.ncol)).from_buffer(shared, 8)
        else:
            R = (ctypes.c_double * (cap * tr.ncol))()
            nrows = ctypes.c_long(0)
        E = (ctypes.c_double * E_SIZE)()
        EI = (ctypes.c_long * 4)()
        ki = tr.longs.index("k") + 2 if "k" in tr.longs else None
        KD = (ctypes.c_double * max(1, len(tr.kd)))(*tr.kd)  # the run's numbers
        KU = (ctypes.c_uint64 * max(1, len(tr.ku)))(*tr.ku)
        next_progress = 0
        self.k, self.t = 0, master.t0
        self._X = X
        pacer = getattr(master, "pacer", None)
        if pacer is not None:  # real time: C sleeps to each deadline; chunks of ~10 ms wall
            self.rt_set(pacer.c_buffer(master.n_steps))
            cap = max(1, min(cap, pacer.rows_per_flush(master.record_every)))
        try:
            # the FMUs' instances and buffers (initialized here, at the first point)
            FX, self._fx_buffers = fmu_code.bind(tr.fmus, X, master.t0 + 0 * master.h)
            while True:
                nrows.value = 0
                with guard:  # a Ctrl-C waits until this chunk's rows are delivered
                    status = self.fn(S, SI, R, cap, ctypes.byref(nrows), E, EI, KD, KU, FX)
                    if ki is not None:
                        self.k = SI[ki]
                        self.t = master.t0 + self.k * master.h
                    delivered = nrows.value
                    if delivered:
                        append(ctypes.string_at(R, delivered * tr.ncol * 8))
                if delivered:  # a chunk that failed before its first row (at the start
                    flush()  # point, or between rows) hands the sink no empty batch
                if progress is not None and every and self.k >= next_progress:
                    progress(master.t0 + self.k * master.h)
                    next_progress = self.k + every
                if status == 0:
                    if progress is not None:
                        progress(master.t0 + self.k * master.h)
                    return
                if status == 2:
                    self._raise(master, S, E, EI)
        finally:
            if pacer is not None:
                self.rt_set(None)
            for g in tr.fmus:  # a Model Exchange block's state back to Python (me_code)
                getattr(g, "release", lambda: None)()
            vals = dict(ns)  # the init's names (an FMU's handle), then the C code's
            vals.update(zip(tr.doubles, S))
            vals.update(zip(tr.longs, list(SI)[2:]))
            vals["X"] = X
            exec(self.final, self.glb, vals)

    def _raise(self, master, S, E, EI) -> None:
        from cosim.errors import BlockRuntimeError

        kind, n = EI[0], EI[1]
        t = master.t0 + self.k * master.h
        if kind == fmu_code.ERR_TERMINATED:  # an FMU's request to end the run: no failure
            fmu_code.raise_terminated(self.tr.fmus, self._X, E)
        if kind == fmu_code.ERR_FMU:
            fmu_code.raise_error(self.tr.fmus, self._X, E)
        if kind == ERR_OP:  # an operation that raises in Python: repeat it there
            fn, nargs, line = self.tr.ops[EI[2]]
            args = [E[0], E[1], E[2]][:nargs]
            owner = self.owners.get(line, ("<unknown>", "output"))
            t_eval = dict(zip(self.tr.doubles, S)).get("t1", t) if owner[1] == "step" else t
            own = master._own_error(owner[0], t_eval)
            if own is not None:
                raise own
            try:
                if fn is noise_values:
                    noise_values(0, E[0], (), ())
                else:
                    fn(*args)
            except Exception as e:  # the genuine Python exception and message
                raise BlockRuntimeError(
                    owner[0], owner[1], t, f"{type(e).__name__}: {e} (generated code)"
                ) from None
            raise BlockRuntimeError(owner[0], owner[1], t, "arithmetic error (generated code)")
        vals = [E[i + 1] for i in range(n)]
        if kind in (ERR_NONFINITE, ERR_STATES):
            shape1, shape2 = self.tr.shapes[kind]
            it = iter(vals)
            t_ = next(it)
            states = _rebuild(shape1, it)
            if kind == ERR_STATES:
                master._check_states_from(t_, states)
            else:
                outputs = _rebuild(shape2, it)
                master._nonfinite_from(t_, states, outputs)
            raise RuntimeError("a non-finite value the checks did not name")  # pragma: no cover
        if kind == ERR_LOOP_FAIL:
            master._loop_fail(int(vals[0]), vals[1], vals[2])
        if kind == ERR_LOOP_SINGULAR:
            master._loop_singular(int(vals[0]), vals[1], vals[2], int(vals[3]))
        raise RuntimeError(f"unknown failure {kind}")  # pragma: no cover


def make_runner(
    source: str, glb: dict, owners: dict, ncol: int, loop_sizes: dict, rows: int, n_steps: int
):
    """A :class:`CRunner` for the generated Python ``source``, or raise
    :class:`NotTranslatable`."""
    tr, init, final = translate(source, glb, owners, ncol, loop_sizes)
    lib, build_s = build(tr.source, optimization_flag(n_steps))
    runner = CRunner(tr, lib, init, final, glb, owners, rows)
    runner.build_s = build_s
    runner.parts = (tr, lib, init, final, rows)  # what a kept program's next run reuses
    return runner
