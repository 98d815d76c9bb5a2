"""Sweeps and Monte Carlo: many runs of scenarios over a grid of parameters and noise seeds,
on local processes (the default) or a Dask distributed cluster, resumable, summarised with
confidence intervals.

A run is one scenario with ``--set`` overrides: a point of the cartesian product of the
``--grid`` axes (``block.param=v1,v2,...``; ``--zip`` axes vary together instead), times a seed.
A seed ``s`` sets every ``noise`` block's seed to ``seed0 + 1009 s`` (``seed0`` its seed in the
scenario, below 1009), so the blocks keep distinct streams and a seed gives the same draws in
every scenario: two scenarios on the same seeds are paired. (A block's seed is at most 1e6, so
``s`` goes to about 990.)

Each run is keyed by a hash of its resolved scenario (after the overrides) and its seed. Rows
are appended to ``DIR/runs.jsonl`` as runs finish, so an interrupted sweep loses only the runs
in flight, and rerunning it skips every run already complete (a failed run is tried again).
``DIR/runs.csv`` (one row per run) and ``DIR/summary.csv`` (per scenario and grid point: n,
mean, standard deviation and the 95 % confidence interval of each metric over the seeds, from
Student's t; for two scenarios on the same seeds the paired difference and its interval) are
written at the end, and on an interruption. Two sweeps into one folder at once are refused.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim import api
from cosim.errors import CosimError
from cosim.results.rundir import RunFolder, write_atomic

SEED_STRIDE = 1009  # seed of a noise block in run s: seed0 + SEED_STRIDE * s
MAX_SEED = 1_000_000  # the noise block's largest seed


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


class SweepError(CosimError):
    """A sweep that cannot run as given (the message says why)."""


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


def parse_seeds(text: str | None) -> list[int | None]:
    """``A:B`` -> A ... B-1; None -> one run with the scenario's own seeds."""
    if text is None:
        return [None]
    a, colon, b = text.partition(":")
    try:
        lo, hi = int(a), int(b)
    except ValueError:
        raise SweepError(f"--seeds {text!r}: expected A:B (A to B-1), e.g. 0:100") from None
    if not colon or not 0 <= lo < hi:
        raise SweepError(f"--seeds {text!r}: expected 0 <= A < B")
    return list(range(lo, hi))


def plan(
    scenarios: Sequence[str],
    grid: Sequence[tuple[str, list[str]]] = (),
    zipped: Sequence[tuple[str, list[str]]] = (),
    seeds: Sequence[int | None] = (None,),
    *,
    allow_extends: Sequence[str] = (),
    keep_signals: Path | None = None,
) -> list[RunSpec]:
    """Every run: scenario x grid point (cartesian over ``grid``, together over ``zipped``)
    x seed. Each scenario and point is loaded and validated here, so a mistake stops the sweep
    before any run (naming the point)."""
    if zipped and len({len(v) for _, v in zipped}) != 1:
        sizes = ", ".join(f"{n}: {len(v)}" for n, v in zipped)
        raise SweepError(f"--zip axes must have as many values each ({sizes})")
    names = [n for n, _ in grid] + [n for n, _ in zipped]
    if len(set(names)) != len(names):
        raise SweepError("a parameter is swept twice (in --grid or --zip)")
    zip_points = list(zip(*[v for _, v in zipped])) if zipped else [()]
    specs: list[RunSpec] = []
    for path in scenarios:
        for combo in itertools.product(*[v for _, v in grid]):
            for zp in zip_points:
                point = tuple(zip(names, (*combo, *zp)))
                sets = [f"{n}={v}" for n, v in point]
                try:
                    sc = api.load(path, sets, allow_extends=list(allow_extends) or None)
                    api.validate(sc)
                except CosimError as e:
                    where = ", ".join(sets) or "no override"
                    raise SweepError(f"{path} at {where}:\n{e}") from None
                noise = {
                    name: int(spec.params.get("seed", 0))
                    for name, spec in sc.blocks.items()
                    if spec.type == "noise"
                }
                resolved = json.dumps(api.plain_tree(sc.raw), sort_keys=True, default=str)
                for s in seeds:
                    if s is not None and not noise:
                        raise SweepError(f"{path}: --seeds given, but it has no noise block")
                    if s is not None and any(
                        not 0 <= seed0 < SEED_STRIDE or seed0 + SEED_STRIDE * s > MAX_SEED
                        for seed0 in noise.values()
                    ):
                        raise SweepError(
                            f"{path}: seed {s} does not fit: noise seeds become seed0 + "
                            f"{SEED_STRIDE} s (seed0 below {SEED_STRIDE}, at most {MAX_SEED})"
                        )
                    extra = [] if s is None else [
                        f"{b}.seed={seed0 + SEED_STRIDE * s}" for b, seed0 in noise.items()
                    ]  # fmt: skip
                    key = hashlib.sha256(f"{resolved}\n{s}".encode()).hexdigest()[:16]
                    specs.append(
                        RunSpec(
                            str(path), (*sets, *extra), point, s, key, tuple(allow_extends),
                            None if keep_signals is None else str(keep_signals / key),
                        )
                    )  # fmt: skip
    return specs


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` and return its row (never raises for a failing run: it is recorded)."""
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
    except CosimError as e:
        row.update(status="failed", error=str(e), metrics={})
    except Exception as e:  # a bug must not cost the sweep: record it
        row.update(status="failed", error=f"{type(e).__name__}: {e}", metrics={})
    row["wall_s"] = time.perf_counter() - t0
    return row


@dataclass
class Outcome:
    """What a sweep did: its rows (old and new), how many it ran now, whether it was cut."""

    rows: list[dict[str, Any]]
    ran: int = 0
    skipped: int = 0
    interrupted: str | None = None
    files: list[Path] = field(default_factory=list)


def read_done(path: Path) -> dict[str, dict[str, Any]]:
    """The rows of ``runs.jsonl`` by key (the last one of a key wins)."""
    done: dict[str, dict[str, Any]] = {}
    if not path.is_file():
        return done
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except ValueError:  # a line cut by a crash
            continue
        if isinstance(row, dict) and "key" in row:
            done[row["key"]] = row
    return done


def execute(
    specs: Sequence[RunSpec],
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> Outcome:
    """Run what is not already complete in ``out`` (locked meanwhile), appending each row to
    ``out/runs.jsonl`` as it finishes; then write ``runs.csv``, ``summary.csv`` and plots.
    An interrupt (Ctrl-C, SIGTERM) stops submitting, waits for nothing, and still writes the
    files for what is done."""
    from cosim.engine.interrupts import describe_interrupt, ending_signals_raise

    out.mkdir(parents=True, exist_ok=True)
    lock = RunFolder(out)
    lock.acquire()
    try:
        with ending_signals_raise():
            jsonl = out / "runs.jsonl"
            done = read_done(jsonl)
            todo = [s for s in specs if done.get(s.key, {}).get("status") != "complete"]
            outcome = Outcome([], skipped=len(specs) - len(todo))
            t0 = time.monotonic()
            with open(jsonl, "a", encoding="utf-8") as log:

                def record(row: dict[str, Any]) -> None:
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
                        _on_processes(todo, workers, record)
                except KeyboardInterrupt as e:
                    outcome.interrupted = describe_interrupt(e, 0.0).split(" at t=")[0]
                except BrokenExecutor as e:  # a worker process died (killed, out of memory)
                    outcome.interrupted = f"a worker process was lost ({e})"
            outcome.rows = [done[s.key] for s in specs if s.key in done]
            outcome.files = write_outputs(outcome.rows, out)
            return outcome
    finally:
        lock.release()


def _on_processes(todo: Sequence[RunSpec], workers: int | None, record) -> None:
    n = workers or os.cpu_count() or 1
    if n == 1 or len(todo) <= 1:
        for s in todo:
            record(run_one(s))
        return
    with ProcessPoolExecutor(max_workers=n) as pool:
        pending = {pool.submit(run_one, s) for s in todo}
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    record(f.result())
        except BaseException:
            for f in pending:
                f.cancel()
            raise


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
            client.cancel(futures)
            raise
    finally:
        client.close()


# -- outputs ---------------------------------------------------------------------------------


def _t95(n: int) -> float:
    from scipy.stats import t

    return float(t.ppf(0.975, n - 1)) if n > 1 else math.nan


def _stats(values: Sequence[float]) -> dict[str, float]:
    n = len(values)
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else math.nan
    half = _t95(n) * std / math.sqrt(n) if n > 1 else math.nan
    return {"n": n, "mean": mean, "std": std, "ci95_low": mean - half, "ci95_high": mean + half}


def summarise(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per scenario and grid point, per metric: n, mean, std, 95 % CI over the complete runs'
    seeds; and for each pair of scenarios with runs on the same seeds at a point, the paired
    difference (first minus second, in the order given)."""
    groups: dict[tuple[str, str], dict[int | None, dict[str, float]]] = {}
    order: list[str] = []
    for r in rows:
        if r.get("status") != "complete":
            continue
        point = json.dumps(r["point"], sort_keys=True)
        groups.setdefault((r["scenario"], point), {})[r["seed"]] = r["metrics"]
        if r["scenario"] not in order:
            order.append(r["scenario"])
    out = []
    for (scen, point), by_seed in groups.items():
        metrics = sorted({m for ms in by_seed.values() for m in ms})
        for m in metrics:
            vals = [ms[m] for ms in by_seed.values() if isinstance(ms.get(m), int | float)]
            if vals:
                out.append({"scenario": scen, "point": point, "metric": m, **_stats(vals)})
    for a, b in itertools.combinations(order, 2):
        for (scen, point), by_a in groups.items():
            if scen != a or (b, point) not in groups:
                continue
            by_b = groups[(b, point)]
            seeds = [s for s in by_a if s in by_b]
            if not seeds:
                continue
            for m in sorted(
                {m for s in seeds for m in by_a[s]} & {m for s in seeds for m in by_b[s]}
            ):
                diff = [
                    by_a[s][m] - by_b[s][m]
                    for s in seeds
                    if isinstance(by_a[s].get(m), int | float)
                    and isinstance(by_b[s].get(m), int | float)
                ]
                if diff:
                    out.append(
                        {"scenario": f"{a} - {b}", "point": point, "metric": m, **_stats(diff)}
                    )
    return out


def write_outputs(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """``runs.csv``, ``summary.csv`` and the plots of the metrics against each swept
    parameter with their confidence bands."""
    params = sorted({p for r in rows for p in r["point"]})
    metrics = sorted({m for r in rows for m in r.get("metrics", {})})
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["key", "scenario", *params, "seed", "status", "error", "wall_s", *metrics])
    for r in rows:
        w.writerow(
            [r["key"], r["scenario"], *[r["point"].get(p, "") for p in params], r["seed"],
             r["status"], r.get("error") or "", f"{r.get('wall_s', 0.0):.4f}",
             *[_num(r.get("metrics", {}).get(m)) for m in metrics]]
        )  # fmt: skip
    write_atomic(out / "runs.csv", buf.getvalue())
    summary = summarise(rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["scenario", *params, "metric", "n", "mean", "std", "ci95_low", "ci95_high"])
    for s in summary:
        point = json.loads(s["point"])
        w.writerow(
            [s["scenario"], *[point.get(p, "") for p in params], s["metric"], s["n"],
             *[_num(s[k]) for k in ("mean", "std", "ci95_low", "ci95_high")]]
        )  # fmt: skip
    write_atomic(out / "summary.csv", buf.getvalue())
    files = [out / "runs.csv", out / "summary.csv"]
    files += plot_summary(summary, params, out / "plots")
    return files


def _num(v: Any) -> str:
    return repr(float(v)) if isinstance(v, int | float) and math.isfinite(v) else ""


def plot_summary(summary: list[dict[str, Any]], params: list[str], folder: Path) -> list[Path]:
    """One PNG per metric and swept parameter with numeric values: the mean against the
    parameter, one line per scenario, its 95 % band shaded (the other parameters' points as
    separate lines)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made: list[Path] = []
    points = [json.loads(s["point"]) for s in summary]
    for param in params:
        # parameters that vary with this one (a --zip group) do not split the lines
        tied = {
            q
            for q in params
            if q != param
            and all(
                len({pt.get(q) for pt in points if pt.get(param) == v}) == 1
                for v in {pt.get(param) for pt in points}
            )
        }
        for metric in sorted({s["metric"] for s in summary}):
            lines: dict[str, list[tuple[float, float, float, float]]] = {}
            for s in summary:
                if s["metric"] != metric or " - " in s["scenario"]:
                    continue
                point = json.loads(s["point"])
                try:
                    x = float(point[param])
                except (KeyError, ValueError):
                    continue
                rest = ", ".join(
                    f"{k}={v}" for k, v in point.items() if k != param and k not in tied
                )
                label = Path(s["scenario"]).stem + (f" ({rest})" if rest else "")
                lines.setdefault(label, []).append((x, s["mean"], s["ci95_low"], s["ci95_high"]))
            if not lines or all(len(v) < 2 for v in lines.values()):
                continue
            fig, ax = plt.subplots(figsize=(6.0, 3.8))
            for label, pts in sorted(lines.items()):
                pts.sort()
                xs, ys, lo, hi = zip(*pts)
                (line,) = ax.plot(xs, ys, "o-", label=label)
                if all(math.isfinite(v) for v in lo + hi):
                    ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.2)
            ax.set_xlabel(param)
            ax.set_ylabel(metric)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
            fig.tight_layout()
            b = io.BytesIO()
            try:
                fig.savefig(b, format="png", dpi=110)
            finally:
                plt.close(fig)
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"{_safe(metric)}_vs_{_safe(param)}.png"
            write_atomic(path, b.getvalue())
            made.append(path)
    return made


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "_.-" else "_" for c in name)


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


__all__ = ["RunSpec", "SweepError", "execute", "parse_axes", "parse_seeds", "plan", "run_one"]
