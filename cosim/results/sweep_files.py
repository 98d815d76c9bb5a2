"""A sweep's files: its rows (``runs.jsonl``, one JSON object a line, read back tolerating
damage), and what is made of them (``runs.csv``, ``summary.csv`` with Student's 95 % intervals
and paired differences, the plots of each metric against each swept parameter).
:mod:`cosim.sweep` plans and runs the sweep; this is the part that needs no run."""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import stat
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from cosim.errors import CosimError
from cosim.results.rundir import write_atomic

STATUSES = ("complete", "terminated", "failed")
#: a run done for resuming: it ran to its end (``terminated``: an FMU asked to end it there)
DONE = ("complete", "terminated")
MAX_LINE_WARNINGS = 10  # damaged lines of runs.jsonl named one by one, then counted
MAX_LINE_BYTES = 1_000_000  # a longer line of runs.jsonl is no row of ours: skipped unread
_JSON_NAMES = {dict: "object", list: "array", str: "string", int: "number", float: "number",
               bool: "boolean", type(None): "null"}  # fmt: skip


class SweepError(CosimError):
    """A sweep that cannot run as given (the message says why)."""


def _row_problem(row: Any) -> str | None:
    """What is wrong with a parsed line of ``runs.jsonl`` as a row, or None."""
    if not isinstance(row, dict):
        return f"a JSON {_JSON_NAMES.get(type(row), type(row).__name__)}, not a row (an object)"
    checks: list[tuple[str, Callable[[Any], bool], str]] = [
        ("key", lambda v: isinstance(v, str) and bool(v), "a non-empty string"),
        ("scenario", lambda v: isinstance(v, str), "a string"),
        ("status", lambda v: v in STATUSES, " or ".join(STATUSES)),
        (
            "point",
            lambda v: isinstance(v, dict) and all(isinstance(k, str) for k in v),
            "an object",
        ),
        (
            "seed",
            lambda v: v is None or (isinstance(v, int) and not isinstance(v, bool)),
            "an integer or null",
        ),
        (
            "metrics",
            lambda v: isinstance(v, dict) and all(_is_metric(m) for m in v.values()),
            "an object of numbers (or null)",
        ),
    ]
    for name, ok, expected in checks:
        if name not in row:
            return f"no {name!r}"
        if not ok(row[name]):
            return f"{name!r} is {json.dumps(row[name], default=str)[:60]}, expected {expected}"
    if not (row.get("error") is None or isinstance(row["error"], str)):
        return "'error' is not a string"
    wall = row.get("wall_s", 0.0)
    if not isinstance(wall, int | float) or isinstance(wall, bool):
        return "'wall_s' is not a number"
    return None


def _is_metric(v: Any) -> bool:
    """A metric's value as a run writes it: a number (NaN and infinities included: a run's
    metric may be one) or null; never a boolean or a string."""
    return v is None or (isinstance(v, int | float) and not isinstance(v, bool))


def check_rows_file(path: Path) -> None:
    """Refuse a ``runs.jsonl`` that is not a regular file of its own: a symbolic link would
    have the sweep append its rows wherever it points, a FIFO would hang it."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as e:
        raise SweepError(f"cannot read {path}: {e.strerror or e}") from None
    if not stat.S_ISREG(st.st_mode):
        what = "a symbolic link" if stat.S_ISLNK(st.st_mode) else "not a regular file"
        raise SweepError(
            f"{path} is {what}: a sweep reads and appends its rows only to a file of its "
            "own; remove it, or choose another --out"
        )


def open_rows_file(path: Path):
    """``runs.jsonl`` opened to append rows (created 0644; a symbolic link refused by the
    kernel, not followed)."""
    check_rows_file(path)
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    return os.fdopen(fd, "a", encoding="utf-8")


def read_done(path: Path, warnings: list[str] | None = None) -> dict[str, dict[str, Any]]:
    """The rows of ``runs.jsonl`` by key (the last one of a key wins). A damaged line (not
    UTF-8, not JSON, e.g. cut by a crash, or not a well-formed row) is skipped, and named in
    ``warnings`` (``file:line: what``): its run counts as not done."""
    done: dict[str, dict[str, Any]] = {}
    check_rows_file(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return done
    except OSError as e:
        raise SweepError(f"cannot read {path}: {e.strerror or e}") from None
    bad: list[str] = []
    lines = data.split(b"\n")
    for n, raw in enumerate(lines, 1):
        if not raw.strip():
            continue
        last = n == len(lines)  # no newline after it
        if len(raw) > MAX_LINE_BYTES:
            bad.append(f"{path}:{n}: {len(raw):,} bytes, longer than any row ({MAX_LINE_BYTES:,})")
            continue
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            bad.append(f"{path}:{n}: not UTF-8 (byte {e.start + 1})")
            continue
        try:
            row = json.loads(text)
        except ValueError:
            cut = " (cut short: the sweep writing it was killed?)" if last else ""
            bad.append(f"{path}:{n}: not a JSON row{cut}")
            continue
        why = _row_problem(row)
        if why is not None:
            bad.append(f"{path}:{n}: {why}")
            continue
        done[row["key"]] = row
    if warnings is not None and bad:
        tail = "; the line is skipped and its run done again"
        warnings.extend(b + tail for b in bad[:MAX_LINE_WARNINGS])
        if len(bad) > MAX_LINE_WARNINGS:
            warnings.append(f"{path}: {len(bad) - MAX_LINE_WARNINGS} more damaged lines skipped")
    return done


def end_with_newline(path: Path) -> bool:
    """Make ``path`` end with a newline (a line cut by a crash stays a line of its own, and
    the next row is not glued onto it); True when one was added."""
    check_rows_file(path)
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            if f.tell() == 0:
                return False
            f.seek(-1, os.SEEK_END)
            if f.read(1) == b"\n":
                return False
    except FileNotFoundError:
        return False
    with open(path, "ab") as f:
        f.write(b"\n")
    return True


def _t95(n: int) -> float:
    from scipy.stats import t

    return float(t.ppf(0.975, n - 1)) if n > 1 else math.nan


def _stats(values: Sequence[float]) -> dict[str, float]:
    n = len(values)
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else math.nan
    half = _t95(n) * std / math.sqrt(n) if n > 1 else math.nan
    return {"n": n, "mean": mean, "std": std, "ci95_low": mean - half, "ci95_high": mean + half}


def fmt_interval(stats: dict[str, Any], digits: int = 4) -> str:
    """A summary row's mean and 95 % interval as a table prints them, ``0.07425 [0.07424,
    0.07427]``: the mean alone where the interval says nothing, with ``(n=1)`` where it is
    undefined (one run) and alone where its ends print as the mean does (zero width at the
    digits shown, such as identical values over the seeds)."""

    def num(v: float) -> str:
        return f"{v:.{digits}g}" if math.isfinite(v) else "nan"

    mean, lo, hi, n = stats["mean"], stats["ci95_low"], stats["ci95_high"], stats["n"]
    if n < 2 or not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{num(mean)} (n={n})"
    if num(lo) == num(hi):
        return num(mean)
    return f"{num(mean)} [{num(lo)}, {num(hi)}]"


def summary_lines(summary: list[dict[str, Any]], digits: int = 4) -> list[str]:
    """The summary as text, one line per scenario, point and metric: ``scenario {point}
    metric: mean [95 % interval]`` (:func:`fmt_interval`)."""
    out = []
    for s in summary:
        point = json.loads(s["point"]) if isinstance(s["point"], str) else s["point"]
        where = f" {json.dumps(point, sort_keys=True)}" if point else ""
        out.append(f"{s['scenario']}{where} {s['metric']}: {fmt_interval(s, digits)}")
    return out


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
            # the unit the metric's name implies (the paper's metrics: rmse_q* rad, rmse_tau* N m)
            unit = (
                " (rad)" if metric.startswith("rmse_q")
                else " (N m)" if metric.startswith("rmse_tau")
                else " (share of the run)" if metric.startswith("deadzone_active")
                else ""
            )  # fmt: skip
            ax.set_ylabel(metric + unit)
            ax.set_title(f"{metric}: mean and 95 % interval against {param}", fontsize=9)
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
