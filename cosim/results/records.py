"""Run outputs: streaming ``signals.csv``, ``run.json``, ``metrics.json``, plots, and
:class:`Results`, the named arrays a notebook or a test reads."""

from __future__ import annotations

import functools
import io
import json
import math
import platform
import re
from pathlib import Path
from typing import Any

import numpy as np

from cosim.engine.spec import PlotSpec, SignalRef
from cosim.errors import CosimError
from cosim.results.metrics import compute_metrics, fraction_outside  # noqa: F401 (re-export)
from cosim.results.rundir import CsvWriter, write_atomic


class Results:
    """Recorded signals as named numpy arrays: ``res["master.q[0]"]``, ``res.time``,
    ``res.signal("master.q")`` (all elements, shape (rows, n))."""

    def __init__(
        self, columns: list[str], data: np.ndarray, metrics: dict[str, float], run: dict[str, Any]
    ):
        self.columns = columns
        self.data = data.reshape(-1, len(columns)) if len(columns) else data
        self._index = {c: i for i, c in enumerate(columns)}
        self.metrics = metrics
        self.run = run

    @property
    def time(self) -> np.ndarray:
        return self.data[:, 0]

    @property
    def status(self) -> str:
        return self.run.get("status", "")

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, self._index[name]]

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def signal(self, ref: str | SignalRef) -> np.ndarray:
        """All recorded elements of ``block.port`` (or a selection), shape (rows, n)."""
        if isinstance(ref, str):
            from cosim.engine.spec import parse_ref

            r = parse_ref(ref)
            if r is None:
                raise KeyError(ref)
            ref = r
        prefix = f"{ref.block}.{ref.port}["
        cols = [c for c in self.columns if c.startswith(prefix)]
        if ref.start is not None:
            cols = [f"{prefix}{i}]" for i in range(ref.start, ref.stop)]
        if not cols:
            raise KeyError(str(ref))
        return self.data[:, [self._index[c] for c in cols]]

    def as_dict(self) -> dict[str, np.ndarray]:
        return {c: self.data[:, i] for i, c in enumerate(self.columns)}


def _fmt(v: float) -> str:
    return repr(v) if math.isfinite(v) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))


class CsvSink:
    """Streams rows to ``signals.csv`` as they arrive, in whole rows (see
    :class:`cosim.results.rundir.CsvWriter`); the file is valid after every block of rows."""

    def __init__(self, path: Path, columns: list[str]):
        self.path = path
        self.ncol = len(columns)
        self.writer = CsvWriter(path, ",".join(columns) + "\n")

    def __call__(self, flat: list[float]) -> None:
        n = self.ncol
        lines = [",".join(map(_fmt, flat[i : i + n])) for i in range(0, len(flat), n)]
        self.writer.write("\n".join(lines) + "\n", len(lines))

    @property
    def rows(self) -> int:
        """Rows in the file."""
        return self.writer.rows

    def close(self) -> None:
        self.writer.close()


#: metric kinds where a lower value is better (``cosim report`` ranks runs by these)
LOWER_IS_BETTER = ("rmse", "max_abs")
#: a metric's options beside its kind (``{rmse: [a, b], window: [1, 20], weight: time}``)
OPTIONS = ("window", "weight", "unit", "better")


def metric_kinds(d: Path) -> dict[str, str]:
    """Metric name -> kind (``rmse_q1 -> rmse``), from the run's ``scenario.resolved.yaml``;
    empty where that file is missing or unreadable."""
    from cosim.scenario.yamlio import load_yaml_file

    try:
        raw = load_yaml_file(d / "scenario.resolved.yaml")
    except (CosimError, OSError):
        return {}
    node = raw.get("metrics") if isinstance(raw, dict) else None
    if not isinstance(node, dict):
        return {}
    out = {}
    for k, v in node.items():
        kinds = [key for key in v if key not in OPTIONS] if isinstance(v, dict) else []
        if kinds:
            out[str(k)] = str(kinds[0])
    return out


def metric_windows(d: Path) -> dict[str, str]:
    """Metric name -> its window as text (``rmse_tau1 -> "[1, end] s"``) for the metrics of a
    run with a ``window``, from its ``scenario.resolved.yaml`` (empty where unreadable)."""
    from cosim.scenario.yamlio import load_yaml_file

    try:
        raw = load_yaml_file(d / "scenario.resolved.yaml")
    except (CosimError, OSError):
        return {}
    node = raw.get("metrics") if isinstance(raw, dict) else None
    out = {}
    for k, v in (node or {}).items() if isinstance(node, dict) else ():
        w = v.get("window") if isinstance(v, dict) else None
        if isinstance(w, list) and len(w) == 2:
            ends = ["end" if x is None else f"{x:g}" for x in w if x is None or is_num(x)]
            if len(ends) == 2:
                out[str(k)] = f"[{ends[0]}, {ends[1]}] s"
    return out


def is_num(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def lower_is_better(name: str, kinds: dict[str, str]) -> bool:
    """Whether metric ``name`` ranks lower-is-better: its kind (from :func:`metric_kinds`) is
    one of :data:`LOWER_IS_BETTER`; of unknown kind, its name begins ``rmse``."""
    base = re.sub(r"\[\d+\]$", "", name)  # rmse_q[0] is an element of metric rmse_q
    kind = kinds.get(name, kinds.get(base))
    return kind in LOWER_IS_BETTER if kind is not None else name.startswith("rmse")


def versions() -> dict[str, str]:
    """The versions a run's results depend on (``run.json``)."""
    return dict(_versions())


@functools.cache
def _versions() -> dict[str, str]:  # a process's versions do not change (4 ms a call)
    import fmpy

    from cosim._version import __version__

    return {
        "teleop-cosim": __version__,
        "fmpy": fmpy.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def _strict(obj: Any) -> Any:
    """Non-finite floats as null: strict JSON has no NaN or Infinity."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_strict(v) for v in obj]
    return obj


def json_text(obj: Any) -> str:
    """Strict JSON (non-finite floats as null), indented."""
    return json.dumps(_strict(obj), indent=2, allow_nan=False) + "\n"


def write_json(path: Path, obj: Any) -> None:
    """Write strict JSON atomically (a reader never sees half a file); a write error is an
    :class:`~cosim.results.rundir.OutputWriteError` naming the file, with no temporary file left."""
    write_atomic(path, json_text(obj))


def _limits_after(axes, t, t0: float) -> bool:
    """Each panel's y-limits from its lines' samples at ``t >= t0``, 5 % margin (a start-up
    transient would otherwise flatten the rest); panels with no such finite sample keep
    theirs. True where any panel's limits were set."""
    import numpy as np

    keep = np.asarray(t) >= t0
    done = False
    for row in axes:
        for ax in row:
            ys = [np.asarray(ln.get_ydata(), dtype=float) for ln in ax.lines]
            vals = [y[keep][np.isfinite(y[keep])] for y in ys if len(y) == len(keep)]
            vals = [v for v in vals if v.size]
            if not vals:
                continue
            lo, hi = min(float(v.min()) for v in vals), max(float(v.max()) for v in vals)
            pad = 0.05 * (hi - lo) or 0.05 * max(abs(hi), 1e-12)
            ax.set_ylim(lo - pad, hi + pad)
            done = True
    return done


def make_plots(specs: list[PlotSpec], res: Results, out_dir: Path) -> list[Path]:
    """One PNG per plot: the signals drawn together; with ``error: true`` a second panel of
    the differences (the first signal minus each other one, like the paper's q_m - q_s)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    t = res.time
    for pl in specs:
        try:
            sigs = [(str(r), res.signal(r)) for r in pl.signals]
        except KeyError:
            continue
        n_el = max(s.shape[1] for _, s in sigs)
        rows = 2 if pl.error else 1
        fig, axes = plt.subplots(
            rows, n_el, figsize=(5.5 * n_el, 3.2 * rows), squeeze=False, sharex=True
        )
        for e in range(n_el):
            ax = axes[0][e]
            for name, s in sigs:
                if e < s.shape[1]:
                    lbl = name if s.shape[1] == 1 else f"{name}, {pl.elements} {e + 1}"
                    ax.plot(t, s[:, e], label=lbl, linewidth=1.0)
            ax.set_title(pl.title if n_el == 1 else f"{pl.title}, {pl.elements} {e + 1}")
            ax.set_ylabel(pl.ylabel)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
            if pl.error:
                ax2 = axes[1][e]
                base_name, base = sigs[0]
                for name, s in sigs[1:]:
                    if e < s.shape[1] and e < base.shape[1]:
                        ax2.plot(
                            t, base[:, e] - s[:, e], linewidth=1.0, label=f"{base_name} - {name}"
                        )
                ax2.set_ylabel(f"error ({pl.ylabel})" if pl.ylabel else "error")
                ax2.grid(True, alpha=0.3)
                ax2.legend(fontsize=8)
        if pl.ylim_after is not None and _limits_after(axes, t, pl.ylim_after):
            fig.suptitle(f"y-limits from t >= {pl.ylim_after:g} s (after the start-up transient)",
                         fontsize=9)  # fmt: skip
        for ax in axes[-1]:
            ax.set_xlabel("time (s)")
        fig.tight_layout()
        p = out_dir / f"{pl.name}.png"
        buf = io.BytesIO()
        try:
            fig.savefig(buf, dpi=110, format="png")
        finally:
            plt.close(fig)
        write_atomic(p, buf.getvalue())
        paths.append(p)
    return paths
