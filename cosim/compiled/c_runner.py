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
#: a structure kept in a process (a sweep's worker) is rebuilt at -O2 once its runs there have
#: spent this many times its -O0 build in C: at half the C time, -O2 then saves what its build
#: (8-14 times the -O0 one, benchmarks/bench_delay.py) costs on as many runs again (ski
#: rental); a 100-seed sweep of the paper's scenario stays at -O0
O2_PAYBACK = 30.0
#: s per line of C: the least an -O0 build is taken to cost (a cache hit measures nothing)
O0_S_PER_LINE = 2e-4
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


def optimization_flag(n_steps: int, source: str | None = None) -> str:
    """The optimization the C of ``source`` is built with: ``$TELEOP_COSIM_COPT`` if set;
    else -O2 (fast to run) from :data:`O2_FROM_STEPS` steps or where the -O2 library of
    ``source`` is in the cache already (built for a structure reused: :func:`upgrade`); else
    -O0 (5-15 times faster to build than -O2). Both give the interpreter's bits
    (``-ffp-contract=off``, no fast-math: :data:`CFLAGS`)."""
    env = os.environ.get("TELEOP_COSIM_COPT")
    if env:
        return env
    if n_steps >= O2_FROM_STEPS or (source is not None and cached(source, "-O2")):
        return "-O2"
    return "-O0"


def upgrade(parts: tuple) -> tuple:
    """A kept program's C parts (:attr:`CRunner.parts`) for its next run: rebuilt at -O2
    once its runs in this process have spent :data:`O2_PAYBACK` times its -O0 build in the C
    function (the -O2 library then in the cache for every later run of the structure), else
    as they are."""
    tr, _, init, final, rows, stats = parts
    build_s = max(stats["build_s"], O0_S_PER_LINE * tr.source.count("\n"))
    if (
        stats["opt"] != "-O0"
        or stats["run_s"] < O2_PAYBACK * build_s
        or os.environ.get("TELEOP_COSIM_COPT")
    ):
        return parts
    try:
        lib2, _ = build(tr.source, "-O2")
    except NotTranslatable:
        stats["opt"] = "failed"
        return parts
    return (tr, lib2, init, final, rows, {**stats, "opt": "-O2"})


def _entry(source: str, opt: str) -> tuple[list[str], list[str], str, dict]:
    """(compiler, flags, key, digest binding) of the library of ``source`` built with ``opt``."""
    from fmus.build import _compiler_identity, find_compiler

    cc = find_compiler()
    flags = [opt, *CFLAGS]
    full_key = hashlib.sha256(
        "\n".join([_compiler_identity(cc), " ".join(flags), source]).encode()
    ).hexdigest()
    binding = {"key": full_key, "source_sha256": hashlib.sha256(source.encode()).hexdigest()}
    return cc, flags, full_key[:24], binding


def cached(source: str, opt: str) -> bool:
    """Whether the library of ``source`` built with ``opt`` is in the cache, matching its
    digest record (a folder others could write to, no compiler: not)."""
    from fmus.build import CompilerNotFoundError, FMUBuildError, private_cache_dir, verify_cached

    try:
        _, _, key, binding = _entry(source, opt)
        lib = private_cache_dir(cache_dir(), "compiled run") / f"run_{key}.so"
        return os.path.lexists(lib) and verify_cached(lib, binding) is None
    except (OSError, FMUBuildError, CompilerNotFoundError):
        return False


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
        private_cache_dir,
        seal_cached,
        verify_cached,
    )

    try:
        cc, flags, key, binding = _entry(source, opt)
    except (OSError, FMUBuildError) as e:  # no compiler
        raise NotTranslatable(f"cannot build the C code: {e}") from e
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
        in_c = 0.0  # s spent in the C function (what -O2 speeds up: see upgrade)
        try:
            # the FMUs' instances and buffers (initialized here, at the first point)
            FX, self._fx_buffers = fmu_code.bind(tr.fmus, X, master.t0 + 0 * master.h)
            while True:
                nrows.value = 0
                with guard:  # a Ctrl-C waits until this chunk's rows are delivered
                    c0 = time.perf_counter()
                    status = self.fn(S, SI, R, cap, ctypes.byref(nrows), E, EI, KD, KU, FX)
                    in_c += time.perf_counter() - c0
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
            stats = getattr(self, "parts", None)
            if stats is not None:  # what this structure's C has cost (see upgrade)
                stats[-1]["run_s"] += in_c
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
    opt = optimization_flag(n_steps, tr.source)
    lib, build_s = build(tr.source, opt)
    runner = CRunner(tr, lib, init, final, glb, owners, rows)
    runner.build_s = build_s
    # what a kept program's next run reuses (cosim.compiled.reuse), and how it was built
    runner.parts = (tr, lib, init, final, rows, {"opt": opt, "build_s": build_s, "run_s": 0.0})
    return runner
