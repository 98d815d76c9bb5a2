"""Sweeps and Monte Carlo: many runs of scenarios over a grid of parameters and noise seeds,
on local processes (the default) or a Dask distributed cluster, resumable, summarised with
confidence intervals.

A run is one scenario with ``--set`` overrides: a point of the cartesian product of the
``--grid`` axes (``block.param=v1,v2,...``; ``--zip`` axes vary together instead), times a seed.
A seed ``s`` sets every ``noise`` block's seed to ``seed0 + 1009 s`` (``seed0`` its seed in the
scenario, below 1009), so the blocks keep distinct streams and a seed gives the same draws in
every scenario: two scenarios on the same seeds are paired. (A block's seed is at most 1e6, so
``s`` goes to 991.) A sweep of more than :data:`MAX_RUNS` runs is refused before anything is
planned (``max_runs`` raises the limit).

Each run is keyed by a hash of its resolved scenario (after the overrides), its seed, and the
content (sha256) of every file it reads: the scenario and the bases it ``extends``, and each
FMU (a ``path``, or the built-in plant's built FMU). Replacing a file under the same name makes
its runs new ones. Rows are appended to ``DIR/runs.jsonl`` as runs finish, so an interrupted
sweep loses only the runs in flight, and rerunning it skips every run already complete (a
failed run is tried again). A damaged line of ``runs.jsonl`` (not UTF-8, cut by a crash, not a
row) is skipped with a warning naming it, and its run is done again.

``DIR/runs.csv`` (one row per run) and ``DIR/summary.csv`` (per scenario and grid point: n,
mean, standard deviation and the 95 % confidence interval of each metric over the seeds, from
Student's t; for two scenarios on the same seeds the paired difference and its interval) are
written at the end, and on an interruption. While a sweep adds rows they are out of date: it
removes them when it starts running and leaves ``DIR/summary.stale`` saying so until they are
written again (only a sweep killed outright leaves it behind; the next one says so).

Ctrl-C, SIGTERM and SIGHUP stop a sweep at once: the runs in flight are abandoned (their worker
processes killed), the rows already finished are kept. Worker processes die with the sweep
however it ends (``PR_SET_PDEATHSIG`` on Linux), and never hold the folder's lock, so a killed
sweep's folder is free again at once. Two sweeps into one folder at once are refused.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim import api
from cosim.errors import CosimError, RunInterrupted
from cosim.results.rundir import LOCK_NAME, RunFolder, write_atomic
from cosim.results.sweep_files import (
    DONE,
    SweepError,
    end_with_newline,
    open_rows_file,
    read_done,
    write_outputs,
)

SEED_STRIDE = 1009  # seed of a noise block in run s: seed0 + SEED_STRIDE * s
MAX_SEED = 1_000_000  # the noise block's largest seed
MAX_RUNS = 100_000  # the most runs a sweep plans unless told otherwise (``max_runs``)
STALE_NAME = "summary.stale"  # beside summary.csv while it is out of date


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep."""

    scenario: str
    overrides: tuple[str, ...]
    point: tuple[tuple[str, str], ...]  # the grid values, as given
    seed: int | None
    key: str
    allow_extends: tuple[str, ...] = ()
    keep_signals: str | None = None  # a folder for the run's files, or None


def parse_axes(specs: Sequence[str], what: str) -> list[tuple[str, list[str]]]:
    """``block.param=v1,v2,...`` -> (name, values); values kept as text (YAML at load)."""
    out = []
    for s in specs:
        name, eq, values = s.partition("=")
        if not eq or not name.strip() or not values.strip():
            raise SweepError(f"{what} {s!r}: expected NAME=V1,V2,... (e.g. plant.k=1,2,4)")
        vals = _split(values)
        if len(set(vals)) != len(vals):
            raise SweepError(f"{what} {s!r}: a value is given twice")
        out.append((name.strip(), vals))
    return out


def _split(text: str) -> list[str]:
    """Split on commas outside brackets: ``[0,0],[5,-5]`` is two values."""
    vals, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            vals.append(cur.strip())
            cur = ""
        else:
            cur += ch
    vals.append(cur.strip())
    return [v for v in vals if v]


def parse_seeds(text: str | None) -> Sequence[int | None]:
    """``A:B`` -> A ... B-1 (a ``range``: nothing is materialised); None -> one run with the
    scenario's own seeds."""
    if text is None:
        return [None]
    a, colon, b = text.partition(":")
    try:
        lo, hi = int(a), int(b)
    except ValueError:
        raise SweepError(f"--seeds {text!r}: expected A:B (A to B-1), e.g. 0:100") from None
    if not colon or not 0 <= lo < hi:
        raise SweepError(f"--seeds {text!r}: expected 0 <= A < B")
    top = MAX_SEED // SEED_STRIDE
    if hi - 1 > top:
        raise SweepError(
            f"--seeds {text!r}: seeds go up to {top} (a noise block's seed becomes seed0 + "
            f"{SEED_STRIDE} s, at most {MAX_SEED}), so B is at most {top + 1}"
        )
    return range(lo, hi)


def count_runs(
    scenarios: Sequence[str],
    grid: Sequence[tuple[str, list[str]]] = (),
    zipped: Sequence[tuple[str, list[str]]] = (),
    seeds: Sequence[int | None] = (None,),
) -> tuple[int, str]:
    """The number of runs of a sweep and how it is made up (``2 scenarios x 6 grid points x
    100 seeds``), from the axes' lengths alone."""
    points = math.prod(len(v) for _, v in grid) * (len(zipped[0][1]) if zipped else 1)
    total = len(scenarios) * points * len(seeds)
    parts = [f"{len(scenarios)} scenario(s)", f"{points:,} grid point(s)"]
    if len(seeds) != 1 or seeds[0] is not None:
        parts.append(f"{len(seeds):,} seed(s)")
    return total, " x ".join(parts)


class _FileDigests:
    """sha256 of files' contents, each file read once per plan (cached by path, size and
    modification time)."""

    def __init__(self) -> None:
        self._cache: dict[tuple[str, int, int], str] = {}

    def __call__(self, path: Path) -> str:
        st = path.stat()
        key = (str(path), st.st_size, st.st_mtime_ns)
        digest = self._cache.get(key)
        if digest is None:
            h = hashlib.sha256()
            with open(path, "rb") as f:
                for chunk in iter(lambda: f.read(1 << 20), b""):
                    h.update(chunk)
            digest = self._cache[key] = h.hexdigest()
        return digest


def _tree_files(node: Any, found: set[str]) -> None:
    """Every file a loaded tree's mappings, lists and keys remember coming from (the scenario
    and the bases it extends; see :mod:`cosim.scenario.yamlio`)."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, dict):
            locs = [getattr(n, "loc", None), *getattr(n, "key_loc", {}).values()]
            stack.extend(n.values())
        elif isinstance(n, list):
            locs = [getattr(n, "loc", None), *getattr(n, "item_loc", ())]
            stack.extend(n)
        else:
            continue
        for loc in locs:
            name = getattr(loc, "file", None)
            if name:
                found.add(name)


def run_inputs(sc: Any, dg: Any, digest: Callable[[Path], str]) -> list[str]:
    """``name<TAB>sha256`` of every file the run of ``sc`` (validated as ``dg``) reads: the
    scenario file and its ``extends`` bases (named relative to the scenario's folder), each
    FMU a block opens (``path``, or a built-in plant's built FMU: named by the block) and any
    other block parameter naming an existing file beside the scenario (a data file)."""
    base = Path(sc.base_dir)
    files: set[str] = set()
    if sc.path is not None:
        files.add(str(sc.path))
    _tree_files(sc.raw, files)
    out: dict[str, str] = {}
    for name in files:
        p = Path(name)
        if p.is_file():  # not "<scenario>", "--set", ...
            out[f"file {os.path.relpath(p.resolve(), base.resolve())}"] = digest(p)
    for bname, node in dg.nodes.items():
        fmu = getattr(getattr(node.block, "info", None), "path", None)
        if isinstance(fmu, Path) and fmu.is_file():
            out[f"block {bname} fmu"] = digest(fmu)
        spec = sc.blocks.get(bname)
        for pname, v in spec.params.items() if spec is not None else ():
            if isinstance(v, str) and v and len(v) < 4096 and "\0" not in v:
                p = base / v
                with contextlib.suppress(OSError, ValueError):
                    if p.is_file():
                        out[f"block {bname} {pname}"] = digest(p)
    return [f"{k}\t{v}" for k, v in sorted(out.items())]


def plan(
    scenarios: Sequence[str],
    grid: Sequence[tuple[str, list[str]]] = (),
    zipped: Sequence[tuple[str, list[str]]] = (),
    seeds: Sequence[int | None] = (None,),
    *,
    allow_extends: Sequence[str] = (),
    keep_signals: Path | None = None,
    max_runs: int = MAX_RUNS,
) -> list[RunSpec]:
    """Every run: scenario x grid point (cartesian over ``grid``, together over ``zipped``)
    x seed. Each scenario and point is loaded and validated here, so a mistake stops the sweep
    before any run (naming the point). More than ``max_runs`` runs are refused first, from
    the axes' lengths, before anything is loaded."""
    if zipped and len({len(v) for _, v in zipped}) != 1:
        sizes = ", ".join(f"{n}: {len(v)}" for n, v in zipped)
        raise SweepError(f"--zip axes must have as many values each ({sizes})")
    names = [n for n, _ in grid] + [n for n, _ in zipped]
    if len(set(names)) != len(names):
        raise SweepError("a parameter is swept twice (in --grid or --zip)")
    total, made_of = count_runs(scenarios, grid, zipped, seeds)
    if total > max_runs:
        raise SweepError(
            f"the sweep has {total:,} runs ({made_of}), more than the limit of {max_runs:,}: "
            "sweep fewer values or seeds, or raise the limit with --max-runs N "
            "(max_runs=N in the Python API)"
        )
    zip_points = list(zip(*[v for _, v in zipped])) if zipped else [()]
    numbered = [s for s in seeds if s is not None]
    top = max(numbered) if numbered else None
    digest = _FileDigests()
    specs: list[RunSpec] = []
    for path in scenarios:
        for combo in itertools.product(*[v for _, v in grid]):
            for zp in zip_points:
                point = tuple(zip(names, (*combo, *zp)))
                sets = [f"{n}={v}" for n, v in point]
                try:
                    sc = api.load(path, sets, allow_extends=list(allow_extends) or None)
                    dg = api.validate(sc)
                    inputs = run_inputs(sc, dg, digest)
                except CosimError as e:
                    where = ", ".join(sets) or "no override"
                    raise SweepError(f"{path} at {where}:\n{e}") from None
                except OSError as e:
                    raise SweepError(
                        f"{path}: cannot read {e.filename or 'a file it uses'}: {e.strerror or e}"
                    ) from None
                noise = {
                    name: int(spec.params.get("seed", 0))
                    for name, spec in sc.blocks.items()
                    if spec.type == "noise"
                }
                if top is not None and not noise:
                    raise SweepError(f"{path}: --seeds given, but it has no noise block")
                if top is not None and any(
                    not 0 <= seed0 < SEED_STRIDE or seed0 + SEED_STRIDE * top > MAX_SEED
                    for seed0 in noise.values()
                ):
                    raise SweepError(
                        f"{path}: seed {top} does not fit: noise seeds become seed0 + "
                        f"{SEED_STRIDE} s (seed0 below {SEED_STRIDE}, at most {MAX_SEED})"
                    )
                resolved = json.dumps(api.plain_tree(sc.raw), sort_keys=True, default=str)
                reads = "\n".join(inputs)
                for s in seeds:
                    extra = [] if s is None else [
                        f"{b}.seed={seed0 + SEED_STRIDE * s}" for b, seed0 in noise.items()
                    ]  # fmt: skip
                    key = hashlib.sha256(f"{resolved}\n{s}\n{reads}".encode()).hexdigest()[:16]
                    specs.append(
                        RunSpec(
                            str(path), (*sets, *extra), point, s, key, tuple(allow_extends),
                            None if keep_signals is None else str(keep_signals / key),
                        )
                    )  # fmt: skip
    return specs


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` and return its row (never raises for a failing run: it is recorded). A run
    ended by a signal is marked with ``_signal`` (its number): the sweep stops there and does
    not record it."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {
        "key": spec.key,
        "scenario": spec.scenario,
        "point": dict(spec.point),
        "seed": spec.seed,
    }
    try:
        sc = api.load(
            spec.scenario, list(spec.overrides), allow_extends=list(spec.allow_extends) or None
        )
        res = api.run(sc, out_dir=spec.keep_signals, plots=False)
        row.update(status=res.status, error=res.run.get("error"), metrics=res.metrics)
        if isinstance(res.error, RunInterrupted) or res.run.get("error_type") == "RunInterrupted":
            row["_signal"] = _signal_of(str(res.run.get("error") or ""))
    except CosimError as e:
        row.update(status="failed", error=str(e), metrics={})
    except Exception as e:  # a bug must not cost the sweep: record it
        row.update(status="failed", error=f"{type(e).__name__}: {e}", metrics={})
    row["wall_s"] = time.perf_counter() - t0
    return row


def _signal_of(error: str) -> int:
    """The signal behind a run's ``interrupted at ...`` / ``terminated by SIGTERM at ...``
    (:meth:`cosim.engine.interrupts.RunSignal.describe`)."""
    for part in error.replace("(", " ").split():
        if part.startswith("SIG") and hasattr(signal, part):
            return int(getattr(signal, part))
    return int(signal.SIGINT)


@dataclass
class Outcome:
    """What a sweep did: its rows (old and new), how many it ran now, whether it was cut, and
    the warnings about its folder (damaged lines of ``runs.jsonl``, an out-of-date summary)."""

    rows: list[dict[str, Any]]
    ran: int = 0
    skipped: int = 0
    interrupted: str | None = None
    files: list[Path] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _stale_note(out: Path) -> str:
    return (
        f"runs.csv and summary.csv of this sweep are being rewritten: a sweep (pid {os.getpid()}"
        f") began adding rows to {out / 'runs.jsonl'} at "
        f"{time.strftime('%Y-%m-%d %H:%M:%S')}. If this file is still here, it stopped before "
        "writing them (it was killed), and plots/ is out of date too: run the same cosim "
        "sweep command again, it runs only what is missing and writes them.\n"
    )


def execute(
    specs: Sequence[RunSpec],
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    warn: Callable[[str], None] | None = None,
) -> Outcome:
    """Run what is not already complete in ``out`` (locked meanwhile), appending each row to
    ``out/runs.jsonl`` as it finishes; then write ``runs.csv``, ``summary.csv`` and plots.
    An interrupt (Ctrl-C, SIGTERM, SIGHUP) stops at once: the runs in flight are abandoned,
    and the files are still written for what is done. ``warn`` is told each warning as it
    arises (they are also in :attr:`Outcome.warnings`)."""
    from cosim.engine.interrupts import InterruptGuard, describe_interrupt

    out.mkdir(parents=True, exist_ok=True)
    lock = RunFolder(out)
    lock.acquire()
    guard = InterruptGuard()  # every ending signal raises; deferred while a row is written
    warnings: list[str] = []

    def say(message: str) -> None:
        warnings.append(message)
        if warn is not None:
            warn(message)

    try:
        _load_output_modules()  # now, so that a signal later ends the sweep in a blink
        jsonl = out / "runs.jsonl"
        found: list[str] = []
        done = read_done(jsonl, found)
        for w in found:
            say(w)
        stale = out / STALE_NAME
        if stale.exists():
            say(
                f"the last sweep into {out} was killed before writing runs.csv and "
                "summary.csv (they were out of date, or missing); they are written now"
            )
        todo = [s for s in specs if done.get(s.key, {}).get("status") not in DONE]
        outcome = Outcome([], skipped=len(specs) - len(todo), warnings=warnings)
        if todo:  # the summary is about to fall behind runs.jsonl: say so, remove it
            write_atomic(stale, _stale_note(out))
            for name in ("runs.csv", "summary.csv"):
                with contextlib.suppress(FileNotFoundError):
                    (out / name).unlink()
            if end_with_newline(jsonl):
                say(f"{jsonl} ended in a cut line: a newline was added before the new rows")
        t0 = time.monotonic()
        with open_rows_file(jsonl) as log:

            def record(row: dict[str, Any]) -> None:
                signum = row.pop("_signal", None)
                if signum is not None:  # the run was stopped by a signal: so is the sweep
                    from cosim.engine.interrupts import RunSignal

                    raise RunSignal(signum)
                with guard:  # a signal now waits for the whole line
                    done[row["key"]] = row
                    log.write(json.dumps(row, default=str) + "\n")
                    log.flush()
                    outcome.ran += 1
                if progress is not None:
                    progress(outcome.ran, len(todo), time.monotonic() - t0)

            try:
                if scheduler is not None:
                    _on_dask(todo, scheduler, record)
                else:
                    _on_processes(todo, workers, record, lock_file=out / LOCK_NAME)
            except KeyboardInterrupt as e:
                outcome.interrupted = describe_interrupt(e, 0.0).split(" at t=")[0]
            except BrokenExecutor as e:  # a worker process died (killed, out of memory)
                outcome.interrupted = f"a worker process was lost ({e})"
        outcome.rows = [done[s.key] for s in specs if s.key in done]
        guard.closing = True
        with guard:  # the summary is short: a signal now waits for it
            outcome.files = write_outputs(outcome.rows, out)
            with contextlib.suppress(FileNotFoundError):
                stale.unlink()
        if guard.deferred is not None and outcome.interrupted is None:
            from cosim.engine.interrupts import RunSignal

            outcome.interrupted = describe_interrupt(RunSignal(guard.deferred), 0.0).split(
                " at t="
            )[0]
        return outcome
    finally:
        guard.close()
        lock.release()


def _load_output_modules() -> None:
    """Import what :func:`write_outputs` needs (SciPy's t, Matplotlib: a second or so) before
    the runs rather than after them: an interrupted sweep then writes its files at once."""
    import matplotlib
    from scipy.stats import t  # noqa: F401

    matplotlib.use("Agg")
    import matplotlib.pyplot


# -- local worker processes ------------------------------------------------------------------


def _worker_start(parent: int, lock_id: tuple[int, int] | None) -> None:
    """Initializer of a local worker process: it dies with the sweep (``PR_SET_PDEATHSIG``
    on Linux, else a thread watching ``os.getppid()``), drops its copy of the folder's lock
    (a forked worker inherits the descriptor, and an ``flock`` lasts while any copy is open),
    and leaves Ctrl-C, SIGTERM and SIGHUP to the sweep, which stops its workers itself."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            PR_SET_PDEATHSIG = 1
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:  # the sweep ended before the line above
        os._exit(1)
    if not sys.platform.startswith("linux"):

        def watch() -> None:
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=watch, name="cosim-sweep-parent-watch", daemon=True).start()
    if lock_id is not None:
        _close_copies(lock_id)
    with contextlib.suppress(AttributeError, ValueError, OSError):
        signal.pthread_sigmask(
            signal.SIG_BLOCK,
            [getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)],
        )


def _close_copies(ident: tuple[int, int]) -> None:
    """Close every descriptor of this process open on the file ``(st_dev, st_ino)``."""
    folder = "/proc/self/fd" if os.path.isdir("/proc/self/fd") else "/dev/fd"
    try:
        fds = [int(n) for n in os.listdir(folder) if n.isdigit()]
    except OSError:
        fds = list(range(3, 1024))
    for fd in fds:
        if fd < 3:
            continue
        try:
            st = os.fstat(fd)
        except OSError:
            continue
        if (st.st_dev, st.st_ino) == ident:
            with contextlib.suppress(OSError):
                os.close(fd)


def _kill_workers(pool: ProcessPoolExecutor) -> None:
    """End the pool's worker processes now (they ignore the ending signals: SIGKILL)."""
    procs = getattr(pool, "_processes", None) or {}  # the pool's own table of its workers
    for proc in list(procs.values()):
        with contextlib.suppress(OSError, AttributeError, ValueError):
            proc.kill()


def _on_processes(
    todo: Sequence[RunSpec], workers: int | None, record, *, lock_file: Path | None = None
) -> None:
    n = workers or os.cpu_count() or 1
    if n == 1 or len(todo) <= 1:
        for s in todo:
            record(run_one(s))
        return
    lock_id = None
    if lock_file is not None:
        with contextlib.suppress(OSError):
            st = os.stat(lock_file)
            lock_id = (st.st_dev, st.st_ino)
    pool = ProcessPoolExecutor(
        max_workers=n, initializer=_worker_start, initargs=(os.getpid(), lock_id)
    )
    try:
        pending = {pool.submit(run_one, s) for s in todo}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                record(f.result())
    except BaseException:
        _kill_workers(pool)  # the runs in flight are abandoned, not waited for
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _on_dask(todo: Sequence[RunSpec], address: str, record) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SweepError(
            "--scheduler needs Dask distributed: pip install 'teleop-cosim[dask]'"
        ) from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError) as e:
        raise SweepError(f"--scheduler {address}: cannot connect ({e})") from None
    try:
        futures = client.map(run_one, list(todo), pure=False)
        try:
            for f in as_completed(futures):
                record(f.result())
        except BaseException:
            with contextlib.suppress(Exception):
                client.cancel(futures, asynchronous=False)
            raise
    finally:
        with contextlib.suppress(Exception):
            client.close(timeout=2)


def progress_bar() -> Callable[[int, int, float], None] | None:
    """Runs done, of how many, elapsed and the time left, on a terminal (None elsewhere)."""
    if not sys.stderr.isatty() or os.environ.get("CI"):
        return None

    def show(done: int, total: int, elapsed: float) -> None:
        left = elapsed / done * (total - done) if done else math.nan
        n = int(30 * done / total) if total else 30
        with contextlib.suppress(OSError):
            sys.stderr.write(
                f"\r[{'#' * n}{'.' * (30 - n)}] {done}/{total} runs  {elapsed:6.1f} s, "
                f"{left:6.1f} s left"
            )
            sys.stderr.flush()

    return show


__all__ = [
    "MAX_RUNS",
    "RunSpec",
    "SweepError",
    "count_runs",
    "execute",
    "parse_axes",
    "parse_seeds",
    "plan",
    "read_done",
    "run_one",
]
