"""``cosim report RUN_DIR...``: the metrics of several runs side by side, beside the paper's
Table 3 (which is for the runs with measurement noise), and for the paper's runs which scheme
wins each metric (:func:`comparison`); with ``--plots DIR``, the signals the runs share
overlaid, one figure per ``block.port`` (:func:`plot_runs`), and for the paper's runs its
Figs 3-10 (:mod:`cosim.results.paper_figures`)."""

from __future__ import annotations

import csv
import io
import json
import re
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim.errors import CosimError
from cosim.results.paper_figures import (
    CONTROLLERS,
    FIGURES,
    PAIRS,
    PaperFigure,
    PaperRuns,
    columns_needed,
    find_paper_runs,
    paper_figure,
    plan_figures,
    run_notes,
    scenario_name,
)
from cosim.results.ranking import fmt_value, ranking_section, units_of
from cosim.results.records import lower_is_better, metric_kinds, metric_windows
from cosim.results.rundir import OutputWriteError, write_atomic

# Table 3 of the paper ("MSE", evidently RMSE: eqs 36-37), with measurement noise
PAPER_TABLE3 = {
    "paper conventional": {
        "rmse_q1": 0.2373,
        "rmse_q2": 0.2779,
        "rmse_tau1": 0.4963,
        "rmse_tau2": 0.6713,
    },
    "paper proposed": {
        "rmse_q1": 0.1286,
        "rmse_q2": 0.2016,
        "rmse_tau1": 0.2135,
        "rmse_tau2": 0.2355,
    },
}
TABLE3_ROWS = ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2")


def load_run(d: Path) -> tuple[str, dict[str, float], dict]:
    mf, rf = d / "metrics.json", d / "run.json"
    if not mf.is_file() or not rf.is_file():
        raise CosimError(
            f"{d}: not a run folder (needs metrics.json and run.json; make one "
            "with `cosim run SCENARIO --out DIR`)"
        )
    try:
        metrics = json.loads(mf.read_text())
        run = json.loads(rf.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise CosimError(f"{d}: cannot read the run's JSON files: {e}") from None
    if not isinstance(run, dict) or not isinstance(metrics, dict):
        raise CosimError(f"{d}: run.json and metrics.json must each hold a JSON object")
    bad = [
        k
        for k, v in metrics.items()
        if v is not None and (isinstance(v, bool) or not isinstance(v, int | float))
    ]
    if bad:
        raise CosimError(f"{d}/metrics.json: not numbers: {', '.join(bad)}")
    name = Path(run.get("scenario", d.name)).stem
    return name, metrics, run


def _when(run: dict) -> str:
    t = run.get("t_end")
    return f"{t:.6g} s" if isinstance(t, int | float) else "an unknown time"


def report(
    dirs: list[Path],
    *,
    paper: bool = True,
    markdown: bool = False,
    rank: list[str] | None = None,
) -> str:
    """The table as text (or markdown); with ``paper``, Table 3's columns beside the runs when
    one of them is of a scenario in ``scenarios/paper/``, then which scheme wins each metric
    for the paper's runs given (:func:`comparison`) and which of its four runs are missing.
    ``rank``: metrics to rank the runs on, best first (:mod:`cosim.results.ranking`; ``["all"]``
    every metric with a direction); by default all of them for two or more runs that are not
    the paper's, none otherwise."""
    cols: list[tuple[str, dict[str, float]]] = []
    notes = []
    of_paper = False
    runs: list[dict] = []
    for d in dirs:
        name, metrics, run = load_run(d)
        label = name if name not in [c for c, _ in cols] else f"{name} ({d})"
        cols.append((label, metrics))
        runs.append(run)
        of_paper |= "paper" in Path(str(run.get("scenario", ""))).parts
        if run.get("status") != "complete":
            notes.append(f"{label}: {run.get('status')} at t = {_when(run)}")
    paper = paper and of_paper  # Table 3 beside runs of the paper's scenarios only
    if paper:
        cols += list(PAPER_TABLE3.items())
    given = {k for _, m in cols for k in m}  # rows that some column has (Table 3's first)
    rows = [r for r in TABLE3_ROWS if r in given] + sorted(given - set(TABLE3_ROWS))
    if not rows:
        rows = list(TABLE3_ROWS)

    def cell(m, r):
        return fmt_value(m.get(r))

    units = units_of(dirs, rows)
    label = {r: f"{r} ({units[r]})" if units.get(r) else r for r in rows}

    if markdown:
        lines = [
            "| metric | " + " | ".join(c for c, _ in cols) + " |",
            "|---|" + "---|" * len(cols),
        ]
        lines += [f"| {label[r]} | " + " | ".join(cell(m, r) for _, m in cols) + " |" for r in rows]
    else:
        w0 = max(len(label[r]) for r in rows)
        ws = [max(len(c), 8) for c, _ in cols]
        lines = [f"{'metric':<{w0}}  " + "  ".join(f"{c:>{w}}" for (c, _), w in zip(cols, ws))]
        lines.append("-" * len(lines[0]))
        for r in rows:
            lines.append(
                f"{label[r]:<{w0}}  "
                + "  ".join(f"{cell(m, r):>{w}}" for (_, m), w in zip(cols, ws))
            )
    if paper:
        lines.append("")
        lines.append(
            "paper columns: Table 3, runs with measurement noise; see "
            "docs/paper-notes.md for why the numbers differ"
        )
        found = find_paper_runs(runs)
        if found:
            labels = [c for c, _ in cols]
            used = set(found.runs.values())
            kinds = [metric_kinds(d) if i in used else {} for i, d in enumerate(dirs)]
            lines += ["", *comparison(found, cols, kinds, runs, markdown=markdown)]
            lines += run_notes(found, labels)
    lines += ranking_section(dirs, cols[: len(dirs)], rank, paper, markdown)
    lines += window_notes(dirs, [c for c, _ in cols])
    lines += notes
    return "\n".join(lines)


def window_notes(dirs: list[Path], labels: list[str]) -> list[str]:
    """One line per window used by the runs' metrics: which metrics are over which part of
    the run, in which runs (a metric without a window is over the whole run)."""
    by: dict[tuple[str, str], list[str]] = {}
    for d, label in zip(dirs, labels):
        for name, w in metric_windows(d).items():
            by.setdefault((w, label), []).append(name)
    grouped: dict[tuple[str, tuple[str, ...]], list[str]] = {}
    for (w, label), names in by.items():
        grouped.setdefault((w, tuple(names)), []).append(label)
    return [
        f"over {w} only (the rest over the whole run): {', '.join(names)} in {', '.join(runs)}"
        for (w, names), runs in grouped.items()
    ]


# --- which scheme wins: the paper's runs, proposed vs conventional --------------------------
#
# Choices:
# - **Pairs.** Without noise, ``proposed`` vs ``conventional``; with measurement noise,
#   ``proposed_noise`` vs ``conventional_noise`` (which run is which:
#   :mod:`cosim.results.paper_figures`). A pair is compared when both of its runs are given.
# - **Which metrics.** Those of kind ``rmse`` or ``max_abs`` (lower is better), the kind read
#   from the run's ``scenario.resolved.yaml``; where that file cannot tell, a name beginning
#   ``rmse``. Other kinds (``min``, ``max``, ``final``, ``fraction_outside``, ...) have no
#   better direction and are listed as not ranked.
# - **Verdict.** The lower value wins; the difference is relative to the loser's value,
#   ``(loser - winner) / loser``, "proposed, 45.8% lower". Values that print the same in the
#   table (4 decimals, or 3 significant digits for tiny and huge ones) are a "tie". A value
#   that is null (not finite) or absent gives no winner.
# - **The paper.** Its Table 3 verdict (with noise) is shown beside, for its four rows.


def verdict(proposed: float | None, conventional: float | None) -> str:
    """Which is lower, by how much relative to the other (see the choices above)."""
    if proposed is None or conventional is None or not np.isfinite([proposed, conventional]).all():
        vals = {"proposed": proposed, "conventional": conventional}
        bad = [k for k, v in vals.items() if v is None or not np.isfinite(v)]
        return f"no winner ({', '.join(bad)}: null)"
    if fmt_value(proposed) == fmt_value(conventional):
        return "tie"
    winner, w, loser = (
        ("proposed", proposed, conventional)
        if proposed < conventional
        else ("conventional", conventional, proposed)
    )
    if loser <= 0:
        return winner
    return f"{winner}, {100.0 * (loser - w) / loser:.3g}% lower"


def comparison(
    found: PaperRuns,
    cols: list[tuple[str, dict[str, float]]],
    kinds: list[dict[str, str]],
    runs: list[dict],
    *,
    markdown: bool = False,
) -> list[str]:
    """Lines: per metric, the winner of each pair given and the paper's (Table 3); where a
    run of a pair did not complete, or the two end at different times, a line saying so
    (their metrics then cover different spans)."""
    pairs = []
    for noise, title in PAIRS:
        ids = [found.runs.get((c, noise)) for c in ("proposed", "conventional")]
        if None not in ids:
            pairs.append((title, ids))
    if not pairs:
        return ["proposed vs conventional: no pair of the paper's runs given (see below)"]
    names: set[str] = set()
    unranked: set[str] = set()
    for _, ids in pairs:
        for i in ids:
            for k in cols[i][1]:
                (names if lower_is_better(k, kinds[i]) else unranked).add(k)
    unranked -= names
    rows = [r for r in TABLE3_ROWS if r in names] + sorted(names - set(TABLE3_ROWS))
    paper_p, paper_c = PAPER_TABLE3["paper proposed"], PAPER_TABLE3["paper conventional"]
    header = ["metric", *(t for t, _ in pairs), "paper, with noise (Table 3)"]
    table = []
    for r in rows:
        cells = [r]
        for _, (ip, ic) in pairs:
            mp, mc = cols[ip][1], cols[ic][1]
            cells.append(verdict(mp.get(r), mc.get(r)) if r in mp and r in mc else "")
        cells.append(verdict(paper_p[r], paper_c[r]) if r in paper_p else "")
        table.append(cells)
    head = (
        "proposed vs conventional, lower is better (rmse, max_abs); the difference is "
        "relative to the loser's value:"
    )
    if markdown:
        lines = [head, "", "| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
        lines += ["| " + " | ".join(c) + " |" for c in table]
    else:
        ws = [max(len(x) for x in col) for col in zip(header, *table)]
        lines = [head, "  ".join(f"{h:<{w}}" for h, w in zip(header, ws)).rstrip()]
        lines.append("-" * len(lines[-1]))
        lines += ["  ".join(f"{c:<{w}}" for c, w in zip(cells, ws)).rstrip() for cells in table]
    if markdown:
        lines.append("")  # the notes below are a paragraph, not rows of the table
    if not rows:
        lines.append("(no rmse or max_abs metric in these runs)")
    if unranked:
        lines.append(f"not ranked (no better direction): {', '.join(sorted(unranked))}")
    for title, ids in pairs:
        ends = {runs[i].get("t_end") for i in ids}
        if len(ends) > 1 or any(runs[i].get("status") != "complete" for i in ids):
            said = ", ".join(
                f"{cols[i][0]} {runs[i].get('status')} at {_when(runs[i])}" for i in ids
            )
            lines.append(f"caution, {title}: {said}; the metrics cover different spans")
    return lines


# --- overlaid plots of the signals the runs share (``cosim report ... --plots DIR``) ---------
#
# Choices:
# - **What is plotted.** Every column ``block.port[i]`` that the header of *every* run's
#   ``signals.csv`` holds; columns are grouped by ``block.port`` into one figure each (its
#   elements as panels, side by side, at most ``PANELS_PER_ROW`` to a row), in the order of
#   the first run's columns. All shared signals are plotted (a paper run with ``record: all``
#   gives some thirty figures); ``DIR/index.md`` lists the runs, the figures, and the signals
#   left out because some run did not record them.
# - **Time.** Each run is drawn on its own time column, so runs of different lengths, steps or
#   ``record_every`` overlay as they are, without resampling.
# - **Labels.** The run folder's name; where two runs' folder names are the same, the
#   scenario's stem from ``run.json`` (then the folder as given, then ``#k``). A run that did
#   not complete is drawn with the rows it has and marked ``(failed)`` (its status) in the
#   legend.
# - **Reading.** Each ``signals.csv`` is parsed once by numpy's C reader, converting only the
#   shared columns: linear in the file's size.
# - **Writing.** ``DIR`` is created if missing; every file is written atomically
#   (:func:`~cosim.results.rundir.write_atomic`); other files in ``DIR`` are left alone, so
#   ``index.md`` is the list of what this report drew.

#: at most this many element panels side by side; a larger vector wraps onto more rows
PANELS_PER_ROW = 4
INDEX_NAME = "index.md"
_ELEMENT = re.compile(r"^(?P<signal>.+)\[(?P<i>\d+)\]$")
_UNSAFE = re.compile(r"[^A-Za-z0-9_.\-]")


@dataclass
class RunSignals:
    """One run as :func:`plan_plots` sees it: where it is, its legend label and the columns of
    its ``signals.csv``."""

    folder: Path
    label: str
    status: str
    columns: list[str]

    @property
    def csv(self) -> Path:
        return self.folder / "signals.csv"


@dataclass
class PlotPlan:
    """What :func:`write_overlay_plots` draws: the runs, and each shared ``block.port`` with
    its shared columns (``"plant.q" -> ["plant.q[0]", "plant.q[1]"]``); ``unshared`` maps a
    column some run lacks to the labels of the runs that have it."""

    runs: list[RunSignals]
    groups: dict[str, list[str]]
    unshared: dict[str, list[str]] = field(default_factory=dict)
    #: which runs are the paper's (drawn also as its Figs 3-10)
    paper: PaperRuns = field(default_factory=PaperRuns)


@dataclass
class OverlayPlot:
    """One figure: its signal, file and, per panel (keyed by column), the lines drawn
    (label, t, y), read back from the figure itself."""

    signal: str
    path: Path
    panels: dict[str, list[tuple[str, np.ndarray, np.ndarray]]]
    #: why the figure could not be drawn (then no file was written)
    error: str | None = None


def signal_of(column: str) -> str:
    """``"plant.q[1]" -> "plant.q"``; a column without an element index is its own signal."""
    m = _ELEMENT.match(column)
    return m.group("signal") if m else column


def read_header(path: Path) -> list[str]:
    """The column names of a ``signals.csv`` (first ``time``), without reading its rows."""
    try:
        with open(path, encoding="utf-8", newline="") as f:
            line = f.readline()
    except FileNotFoundError:
        raise CosimError(
            f"{path.parent}: no signals.csv (the run recorded no signals to plot)"
        ) from None
    except (OSError, UnicodeDecodeError) as e:
        raise CosimError(f"{path}: cannot read: {e}") from None
    columns = next(csv.reader([line]), [])
    if not columns:
        raise CosimError(f"{path}: empty (no header line)")
    if columns[0] != "time":
        raise CosimError(
            f"{path}: not a cosim signals.csv (its first column is {columns[0]!r}, not 'time')"
        )
    return columns


def _labels(dirs: list[Path], scenarios: list[str]) -> list[str]:
    """Folder names; scenario stems for folders whose names collide; then the folder as
    given; then ``#k`` for the same folder given twice."""
    names = [d.name or d.resolve().name or str(d) for d in dirs]
    steps = (scenarios, [str(d) for d in dirs])
    for alt in steps:
        counts = Counter(names)
        names = [a if counts[n] > 1 else n for n, a in zip(names, alt)]
    seen: Counter[str] = Counter()
    out = []
    counts = Counter(names)
    for n in names:
        seen[n] += 1
        out.append(f"{n} #{seen[n]}" if counts[n] > 1 else n)
    return out


def plan_plots(dirs: list[Path]) -> PlotPlan:
    """Check every folder is a run with a ``signals.csv`` and find the signals all of them
    recorded; raise :class:`CosimError` naming the folder or saying that none is shared.
    Reads the headers only."""
    infos, headers = [], []
    for d in dirs:
        _, _, run = load_run(d)
        headers.append(read_header(d / "signals.csv"))
        infos.append(run)
    scen = [
        Path(r["scenario"]).stem if isinstance(r.get("scenario"), str) else d.name
        for d, r in zip(dirs, infos)
    ]
    runs = []
    for d, label, run, cols in zip(dirs, _labels(dirs, scen), infos, headers):
        status = str(run.get("status"))
        if status != "complete":
            label += f" ({status})"
        runs.append(RunSignals(d, label, status, cols))
    shared = set(headers[0][1:]).intersection(*(h[1:] for h in headers[1:]))
    groups: dict[str, list[str]] = {}
    for c in headers[0][1:]:
        if c in shared:
            groups.setdefault(signal_of(c), []).append(c)
    unshared: dict[str, list[str]] = {}
    for r in runs:
        for c in r.columns[1:]:
            if c not in shared:
                unshared.setdefault(c, []).append(r.label)
    if not groups:
        have = "; ".join(
            f"{r.label}: {_some(list(dict.fromkeys(map(signal_of, r.columns[1:]))))}" for r in runs
        )
        raise CosimError(
            f"no signal is recorded in all {len(runs)} runs, nothing to plot ({have}); "
            "record the same signals (`record:` in the scenarios) to overlay them"
        )
    return PlotPlan(runs, groups, unshared, find_paper_runs(infos))


def _some(names: list[str], n: int = 6) -> str:
    if not names:
        return "nothing"
    more = f" and {len(names) - n} more" if names[n:] else ""
    return ", ".join(names[:n]) + more


def read_columns(path: Path, header: list[str], columns: list[str]) -> dict[str, np.ndarray]:
    """``time`` and ``columns`` of a ``signals.csv`` as arrays, in one pass of numpy's C
    reader that converts only those columns (``nan``, ``inf`` as written by a run)."""
    index = {c: i for i, c in reversed(list(enumerate(header)))}
    wanted = ["time", *(c for c in columns if c != "time")]
    use = [index[c] for c in wanted]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # a header with no rows
            data = np.loadtxt(
                path,
                delimiter=",",
                skiprows=1,
                usecols=use,
                ndmin=2,
                dtype=float,
                comments=None,
                encoding="utf-8",
            )
    except (OSError, ValueError, UnicodeDecodeError) as e:
        raise CosimError(f"{path}: cannot read the signals: {e}") from None
    return {c: data[:, k] for k, c in enumerate(wanted)}


def overlay_figure(
    signal: str,
    columns: list[str],
    series: list[tuple[str, np.ndarray, dict[str, np.ndarray]]],
):
    """A figure of ``signal``: one panel per element (``columns``), in each one line per run
    (``series``: label, time, the run's columns), every run on its own time axis."""
    from matplotlib.figure import Figure

    n = len(columns)
    ncols = min(n, PANELS_PER_ROW)
    nrows = -(-n // ncols)
    fig = Figure(figsize=(5.5 * ncols, 3.2 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True).ravel()
    for ax, col in zip(axes, columns):
        for label, t, cols in series:
            ax.plot(t, cols[col], label=label, linewidth=1.0)
        ax.set_title(col)
        ax.set_xlabel("time (s)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig


def _file_name(signal: str, taken: set[str]) -> str:
    base = _UNSAFE.sub("_", signal)
    if base.startswith("."):
        base = "_" + base
    name, k = f"{base}.png", 1
    while name in taken or name == INDEX_NAME:
        k += 1
        name = f"{base}-{k}.png"
    taken.add(name)
    return name


def _cell(text: object) -> str:
    return str(text).replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def _index(
    plan: PlotPlan,
    made: list[OverlayPlot],
    data: list[dict[str, np.ndarray]],
    paper: list[tuple[PaperFigure | None, OverlayPlot | None]],
) -> str:
    lines = [
        "# Signals of the runs, overlaid",
        "",
        "Written by `cosim report --plots`. Each run is a line in every figure, on its own "
        "time axis.",
        "",
        "| run | folder | status | rows | time (s) |",
        "|---|---|---|---|---|",
    ]
    for r, d in zip(plan.runs, data):
        t = d["time"]
        span = f"{t[0]:.6g} to {t[-1]:.6g}" if len(t) else "none"
        lines.append(
            f"| {_cell(r.label)} | {_cell(r.folder)} | {_cell(r.status)} | {len(t)} | {span} |"
        )
    drawn = [p for p in made if p.error is None]
    lines += ["", f"Signals recorded in every run, one figure each ({len(drawn)} drawn):", ""]
    lines += ["| signal | elements | figure |", "|---|---|---|"]
    for p in made:
        fig = f"[{p.path.name}]({p.path.name})" if p.error is None else f"not drawn: {p.error}"
        lines.append(f"| {_cell(p.signal)} | {len(plan.groups[p.signal])} | {_cell(fig)} |")
    if plan.unshared:
        lines += ["", "Not plotted (not recorded in every run):", ""]
        lines += ["| column | recorded in |", "|---|---|"]
        for c, who in plan.unshared.items():
            lines.append(f"| {_cell(c)} | {_cell(', '.join(who))} |")
    if paper:
        lines += _paper_index(paper)
    return "\n".join(lines) + "\n"


def _paper_index(paper: list[tuple[PaperFigure | None, OverlayPlot | None]]) -> list[str]:
    lines = [
        "",
        "The paper's figures (conventional left, proposed right; rows share their y-limits):",
        "",
        "| file | paper's figures | runs drawn | left out |",
        "|---|---|---|---|",
    ]
    for spec, (plan, made) in zip(FIGURES, paper):
        figs = ", ".join(f"Fig. {n} ({c})" for c, n in zip(CONTROLLERS, spec.numbers)) + (
            " (with noise)" if spec.noise else ""
        )
        if plan is None or made is None:
            names = " or ".join(scenario_name(c, spec.noise) for c in CONTROLLERS)
            lines.append(f"| {spec.file} | {figs} | none | not drawn: no run of {names} given |")
            continue
        link = f"[{spec.file}]({spec.file})" if made.error is None else spec.file
        runs = ", ".join(f"{p.label} ({p.controller})" for p in plan.panels)
        left = list(plan.left_out) + ([f"not drawn: {made.error}"] if made.error else [])
        lines.append(f"| {link} | {figs} | {_cell(runs)} | {_cell('; '.join(left) or 'nothing')} |")
    return lines


def _render(make) -> tuple[bytes | None, object, str | None]:
    """PNG bytes, the figure and no error; or no bytes, no figure and why matplotlib could
    not draw it (values near the float limits, a diverging run, defeat its axes)."""
    buf = io.BytesIO()
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            fig = make()
            fig.savefig(buf, dpi=110, format="png")
    except (ValueError, OverflowError, FloatingPointError, MemoryError) as e:
        return None, None, f"{type(e).__name__}: {e}"
    return buf.getvalue(), fig, None


def _lines_of(fig) -> dict[str, list[tuple[str, np.ndarray, np.ndarray]]]:
    return {
        ax.get_title(): [(ln.get_label(), ln.get_xdata(), ln.get_ydata()) for ln in ax.lines]
        for ax in fig.axes
        if ax.get_visible()
    }


def write_overlay_plots(plan: PlotPlan, out_dir: Path) -> list[OverlayPlot]:
    """One PNG per shared signal in ``out_dir`` (created if missing) and ``index.md``, each
    written atomically; where the paper's runs are among them, also its Figs 3-10
    (:mod:`cosim.results.paper_figures`, after the overlays in the list). Returns what each
    figure holds. A figure matplotlib cannot draw (values near the float limits) is left out
    with its ``error``, said in ``index.md``."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputWriteError(out_dir, e) from None
    wanted = [c for cols in plan.groups.values() for c in cols]
    of_paper = set(plan.paper.runs.values())
    data = [
        read_columns(
            r.csv,
            r.columns,
            list(dict.fromkeys(wanted + (columns_needed(r.columns) if i in of_paper else []))),
        )
        for i, r in enumerate(plan.runs)
    ]
    taken: set[str] = {f.file for f in FIGURES} if of_paper else set()
    made = []
    for signal, cols in plan.groups.items():
        series = [(r.label, d["time"], d) for r, d in zip(plan.runs, data)]
        path = out_dir / _file_name(signal, taken)
        png, fig, error = _render(lambda: overlay_figure(signal, cols, series))  # noqa: B023
        if png is None:
            made.append(OverlayPlot(signal, path, {}, error=error))
            continue
        write_atomic(path, png)
        made.append(OverlayPlot(signal, path, _lines_of(fig)))
    paper = _write_paper_figures(plan, data, out_dir) if of_paper else []
    write_atomic(out_dir / INDEX_NAME, _index(plan, made, data, paper))
    return made + [p for _, p in paper if p is not None]


def _write_paper_figures(
    plan: PlotPlan, data: list[dict[str, np.ndarray]], out_dir: Path
) -> list[tuple[PaperFigure | None, OverlayPlot | None]]:
    """Per entry of :data:`~cosim.results.paper_figures.FIGURES`, its plan and what was
    drawn, or (None, None) where neither run of its pair is there."""
    planned = plan_figures(plan.paper, [(r.label, r.columns) for r in plan.runs], list(data))
    by_file = {f.spec.file: f for f in planned}
    out: list[tuple[PaperFigure | None, OverlayPlot | None]] = []
    for spec in FIGURES:
        f = by_file.get(spec.file)
        if f is None:
            out.append((None, None))
            continue
        path = out_dir / spec.file
        png, fig, error = _render(lambda: paper_figure(f))  # noqa: B023
        name = Path(spec.file).stem
        if png is None:
            out.append((f, OverlayPlot(name, path, {}, error=error)))
            continue
        write_atomic(path, png)
        out.append((f, OverlayPlot(name, path, _lines_of(fig))))
    return out


def plot_runs(dirs: list[Path], out_dir: Path) -> list[OverlayPlot]:
    """:func:`plan_plots` then :func:`write_overlay_plots`."""
    return write_overlay_plots(plan_plots(dirs), out_dir)
