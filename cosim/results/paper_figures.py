"""The paper's four runs recognised among the runs given to ``cosim report``, and its Figs 3-10
drawn from them (``cosim report ... --plots DIR``).

Choices:
- **Which run is which.** A run is one of the paper's when its ``run.json`` names a scenario in
  a ``paper`` folder (as Table 3 is shown beside runs of ``scenarios/paper/``) whose stem is
  in :data:`PAPER_RUNS`: ``conventional``, ``proposed`` (noise-free) and their ``_noise``
  variants; the ``_fmu`` variants (the same schemes with FMU plants) stand for the noise-free
  ones. Where two runs are the same one of the four, the first given is used and the other
  is said in the report.
- **The figures** (:data:`FIGURES`). Each file holds a pair of the paper's figures side by
  side, conventional on the left and proposed on the right, as the paper numbers them
  (Fig. 3 is the conventional scheme, Fig. 4 the proposed one); every row of panels shares
  its y-limits and all panels share the time axis, so the two schemes compare at a glance.
  Figs 3-6 have the paper's four panels per scheme, (a) and (b) the signals of joints 1 and 2,
  (c) and (d) their errors ``q_m - q_s`` or ``tau_h - tau_e``; Figs 7-10 (with measurement
  noise) have (a) and (b) only, as in the paper. The torques are the true ones
  (``operator.tau``, ``environment.tau``), not the noisy measurements the controllers see.
- **Readable after the start-up.** In the flagship's reading the springs pull 500-1500 N m
  for the first ~50 ms and the torques settle to tens of N m, their errors to hundredths: at
  full scale everything after the start is a flat line. A spec with a ``transient`` (s) takes
  its panels' y-limits from the samples after it and draws the first ``inset`` seconds at full
  scale in an inset (upper right), so both the start and the rest can be read; a panel whose
  signal stays inside those limits has no inset. Lines are labelled with the signal, the
  side it belongs to and the scheme (``q_m master, proposed``); axes carry their units.
- **The dead-zone.** :data:`DEADZONE_FIGURE` (not one of the paper's figures) draws the
  slave's dead-zone input ``v`` and output ``DZ(v)`` per joint with the dead band shaded; the
  paper report (``cosim paper``) draws it.
- **What is missing.** A figure is drawn with the schemes there are (one column where one run
  of its pair is given) and its title says which figure is left out and why; a figure with
  neither run is not written. A run that did not record a signal a figure needs counts as
  missing for that figure.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: scenario stem -> (controller, with measurement noise)
PAPER_RUNS: dict[str, tuple[str, bool]] = {
    "conventional": ("conventional", False),
    "proposed": ("proposed", False),
    "conventional_noise": ("conventional", True),
    "proposed_noise": ("proposed", True),
    "conventional_fmu": ("conventional", False),
    "proposed_fmu": ("proposed", False),
}
#: left to right, as the paper numbers its figures
CONTROLLERS = ("conventional", "proposed")
#: the two pairs compared: (with measurement noise, title)
PAIRS = ((False, "without noise"), (True, "with noise"))


def scenario_name(controller: str, noise: bool) -> str:
    """The shipped scenario of one of the four runs: ``proposed_noise``."""
    return controller + ("_noise" if noise else "")


def paper_role(run: dict) -> tuple[str, bool] | None:
    """(controller, noise) of a run of one of the paper's scenarios, from its ``run.json``."""
    scenario = run.get("scenario")
    if not isinstance(scenario, str):
        return None
    p = Path(scenario)
    return PAPER_RUNS.get(p.stem) if "paper" in p.parts[:-1] else None


@dataclass
class PaperRuns:
    """Which of the given runs (by index) are the paper's, keyed by (controller, noise);
    ``unused`` the later runs of a role already taken."""

    runs: dict[tuple[str, bool], int] = field(default_factory=dict)
    unused: list[tuple[int, tuple[str, bool]]] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.runs)

    def missing(self) -> list[str]:
        """The shipped scenarios of the four roles no given run has."""
        roles = [(c, n) for n in (False, True) for c in CONTROLLERS]
        return [scenario_name(*r) for r in roles if r not in self.runs]


def find_paper_runs(runs: list[dict]) -> PaperRuns:
    """The paper's runs among ``runs`` (their ``run.json`` objects, in the order given)."""
    found = PaperRuns()
    for i, run in enumerate(runs):
        role = paper_role(run)
        if role is None:
            continue
        if role in found.runs:
            found.unused.append((i, role))
        else:
            found.runs[role] = i
    return found


#: the ``numbers`` of a figure that is not one of the paper's
NOT_PAPER = (0, 0)


@dataclass(frozen=True)
class FigureSpec:
    """One file: a pair of the paper's figures (conventional's, proposed's)."""

    file: str
    noise: bool
    numbers: tuple[int, int]  # the paper's figure numbers; NOT_PAPER: not one of the paper's
    quantity: str  # "position" or "torque"
    a: str  # block.port of the master side (q_m, tau_h)
    b: str  # of the slave side (q_s, tau_e)
    a_label: str
    b_label: str
    unit: str
    errors: bool  # the (c), (d) panels of the error per joint
    a_side: str = "master"  # what ``a`` is, in the legend
    b_side: str = "slave"
    symbol: str = "q"  # the y-axis name of the signal panels: "q (rad)"
    transient: float | None = None  # y-limits from t >= transient (s); the start in an inset
    inset: float = 0.1  # the inset's time span (s)
    band: tuple[float, float] | None = None  # a band [lo, hi] shaded (the dead band)


FIGURES = (
    FigureSpec(
        "fig3_4_positions.png", False, (3, 4), "position",
        "master.q", "slave.q", "q_m", "q_s", "rad", True,
    ),
    FigureSpec(
        "fig5_6_torques.png", False, (5, 6), "torque",
        "operator.tau", "environment.tau", "tau_h", "tau_e", "N m", True,
        a_side="operator", b_side="environment", symbol="tau", transient=1.0,
    ),
    FigureSpec(
        "fig7_8_positions_noise.png", True, (7, 8), "position",
        "master.q", "slave.q", "q_m", "q_s", "rad", False,
    ),
    FigureSpec(
        "fig9_10_torques_noise.png", True, (9, 10), "torque",
        "operator.tau", "environment.tau", "tau_h", "tau_e", "N m", False,
        a_side="operator", b_side="environment", symbol="tau", transient=1.0,
    ),
)  # fmt: skip

#: the slave's dead-zone, input and output (the paper report's; not one of the paper's figures)
DEADZONE_FIGURE = FigureSpec(
    "deadzone.png", False, NOT_PAPER, "dead-zone signal",
    "slave_ctrl.v", "deadzone.tau", "v", "DZ(v)", "N m", False,
    a_side="dead-zone input", b_side="output", symbol="torque", transient=1.0, band=(-15.0, 15.0),
)  # fmt: skip


def joints_in(spec: FigureSpec, header: list[str]) -> int:
    """Joints ``0..n-1`` for which ``header`` has both ``a[i]`` and ``b[i]``."""
    cols = set(header)
    n = 0
    while f"{spec.a}[{n}]" in cols and f"{spec.b}[{n}]" in cols:
        n += 1
    return n


def columns_needed(header: list[str]) -> list[str]:
    """The columns of ``header`` that some figure draws."""
    out: list[str] = []
    for spec in FIGURES:
        for j in range(joints_in(spec, header)):
            for c in (f"{spec.a}[{j}]", f"{spec.b}[{j}]"):
                if c not in out:
                    out.append(c)
    return out


@dataclass
class PaperPanel:
    """One column of a figure: one scheme's run (label, time, its columns)."""

    controller: str
    number: int
    label: str
    t: np.ndarray
    data: dict[str, np.ndarray]
    joints: int


@dataclass
class PaperFigure:
    """A figure as planned: its spec, the schemes drawn and what is left out (and why)."""

    spec: FigureSpec
    panels: list[PaperPanel]
    left_out: list[str]

    @property
    def title(self) -> str:
        """The file, the paper's figures drawn, the runs, and what is left out (one line each)."""
        spec = self.spec
        noise = " with measurement noise" if spec.noise else ""
        runs = "; ".join(f"{p.controller}: run {p.label}" for p in self.panels)
        if spec.numbers == NOT_PAPER:
            schemes = " and ".join(p.controller for p in self.panels)
            head = f"{spec.file}: the {spec.quantity}s of the slave, {schemes}{noise}"
        else:
            figs = " and ".join(f"Fig. {p.number} ({p.controller})" for p in self.panels)
            head = f"{spec.file}: the paper's {figs}, {spec.quantity}s{noise}"
        return "\n".join([head, runs, *self.left_out])


def plan_figures(
    paper: PaperRuns,
    runs: list[tuple[str, list[str]]],
    data: list[dict[str, np.ndarray] | None],
) -> list[PaperFigure]:
    """The figures there is something for: ``runs`` are (label, header) of every given run,
    ``data`` their columns read (``time`` and at least :func:`columns_needed`), by index."""
    out = []
    for spec in FIGURES:
        panels, left_out = [], []
        for controller, number in zip(CONTROLLERS, spec.numbers):
            i = paper.runs.get((controller, spec.noise))
            name = scenario_name(controller, spec.noise)
            if i is None:
                left_out.append(f"Fig. {number} not drawn: no run of {name} given")
                continue
            label, header = runs[i]
            d = data[i]
            joints = joints_in(spec, header)
            if not joints or d is None:
                left_out.append(
                    f"Fig. {number} not drawn: run {label} did not record {spec.a} and {spec.b}"
                )
                continue
            panels.append(PaperPanel(controller, number, label, d["time"], d, joints))
        if panels:
            out.append(PaperFigure(spec, panels, left_out))
    return out


def _letter(k: int) -> str:
    return chr(ord("a") + k) if k < 26 else str(k)


def _late_limits(panels: list[PaperPanel], curves, after: float) -> tuple[float, float] | None:
    """y-limits of ``curves`` (per panel, a list of arrays) over ``t >= after``, with a margin;
    None where there is no such sample or they are all equal."""
    lo, hi = math.inf, -math.inf
    for p, ys in zip(panels, curves):
        late = p.t >= after
        for y in ys:
            y = y[late & np.isfinite(y)]
            if y.size:
                lo, hi = min(lo, float(y.min())), max(hi, float(y.max()))
    if not hi > lo:
        return None
    pad = 0.08 * (hi - lo)
    return lo - pad, hi + pad


#: where an inset or a legend may go, in axes coordinates (x0, y0, width, height)
_CORNERS = {
    "upper right": (0.66, 0.52, 0.32, 0.44),
    "lower right": (0.66, 0.04, 0.32, 0.44),
    "upper left": (0.02, 0.52, 0.32, 0.44),
    "lower left": (0.02, 0.04, 0.32, 0.44),
    "upper center": (0.34, 0.52, 0.32, 0.44),
    "lower center": (0.34, 0.04, 0.32, 0.44),
}


def _crowding(p: PaperPanel, ys, limits: tuple[float, float], after: float) -> dict[str, int]:
    """Per corner of :data:`_CORNERS`, how many samples after ``after`` fall in it."""
    t0, t1 = float(p.t[0]), float(p.t[-1])
    late = p.t >= after
    xs = (p.t[late] - t0) / ((t1 - t0) or 1.0)
    out = {}
    for name, (x0, y0, w, h) in _CORNERS.items():
        n = 0
        for y in ys:
            v = (y[late] - limits[0]) / (limits[1] - limits[0])
            n += int(np.count_nonzero((xs >= x0) & (xs <= x0 + w) & (v >= y0) & (v <= y0 + h)))
        out[name] = n
    return out


def _inset(ax, p: PaperPanel, ys, styles, spec: FigureSpec, corner: str) -> None:
    """The first ``spec.inset`` s at full scale, in ``corner`` of ``ax``."""
    x0, y0, w, h = _CORNERS[corner]
    ins = ax.inset_axes([x0 + 0.03, y0 + 0.04, w - 0.04, h - 0.06])
    early = p.t <= spec.inset
    for y, (color, style) in zip(ys, styles):
        ins.plot(p.t[early], y[early], color=color, linestyle=style, linewidth=0.9)
    ins.text(
        0.97, 0.93, f"first {spec.inset:g} s, full scale", transform=ins.transAxes,
        ha="right", va="top", fontsize=6, bbox={"facecolor": "white", "alpha": 0.7, "lw": 0},
    )  # fmt: skip
    ins.tick_params(labelsize=6)
    ins.grid(True, alpha=0.3)


def _row_curves(spec: FigureSpec, panels: list[PaperPanel], j: int, error: bool):
    """Per panel, the arrays drawn in joint ``j``'s row (empty where the run lacks it)."""
    out = []
    for p in panels:
        if j >= p.joints:
            out.append([])
            continue
        a, b = p.data[f"{spec.a}[{j}]"], p.data[f"{spec.b}[{j}]"]
        out.append([a - b] if error else [a, b])
    return out


def paper_figure(fig_plan: PaperFigure):
    """A matplotlib figure: one column per scheme; per joint a row of ``a`` vs ``b`` and, with
    ``errors``, then per joint a row of ``a - b``; rows share their y-limits (with a
    ``transient``, those of the samples after it, the start in an inset)."""
    from matplotlib.figure import Figure

    spec = fig_plan.spec
    panels = fig_plan.panels
    joints = max(p.joints for p in panels)
    nrows = joints * (2 if spec.errors else 1)
    ncols = len(panels)
    fig = Figure(figsize=(6.0 * ncols, 2.7 * nrows + 0.7 + 0.2 * len(fig_plan.left_out)))
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey="row")
    for row in range(nrows):
        j = row % joints
        error = row >= joints
        curves = _row_curves(spec, panels, j, error)
        limits = None
        if spec.transient is not None:
            limits = _late_limits(panels, curves, spec.transient)
            if limits is not None and spec.band is not None and not error:
                limits = (min(limits[0], 1.3 * spec.band[0]), max(limits[1], 1.3 * spec.band[1]))
        for col, p in enumerate(panels):
            ax = axes[row][col]
            what = f"{spec.quantity} error" if error else spec.quantity
            where = f"Fig. {p.number}({_letter(row)}) " if spec.numbers != NOT_PAPER else ""
            ax.set_title(f"{where}{p.controller}: {what} of joint {j + 1}", fontsize=9)
            ys = curves[col]
            if error:
                styles = [("k", "-")]
                labels = [f"{spec.a_label} - {spec.b_label}, {p.controller}"]
            else:
                styles = [("tab:blue", "-"), ("tab:red", "--")]
                labels = [
                    f"{spec.a_label} {spec.a_side}, {p.controller}",
                    f"{spec.b_label} {spec.b_side}, {p.controller}",
                ]
            if spec.band is not None and not error:
                ax.axhspan(*spec.band, color="0.85", alpha=0.6, linewidth=0, label="dead band")
            for y, (color, style), label in zip(ys, styles, labels):
                width = 0.9 if error else 1.0
                ax.plot(p.t, y, color=color, linestyle=style, linewidth=width, label=label)
            legend_at = None
            if limits is not None and ys:
                ax.set_ylim(*limits)
                crowd = _crowding(p, ys, limits, spec.transient or 0.0)
                free = sorted(crowd, key=lambda k: (crowd[k], list(_CORNERS).index(k)))
                if any(np.nanmax(np.abs(y)) > max(abs(limits[0]), abs(limits[1])) for y in ys):
                    at = next(k for k in free if "left" not in k)  # the start's spike is left
                    free.remove(at)
                    _inset(ax, p, ys, styles, spec, at)
                legend_at = free[0]
            if ys and legend_at is None:
                ax.legend(fontsize=7, loc="best")
            elif ys:  # inside its corner's box, clear of the inset's
                ax.legend(fontsize=7, loc=legend_at, bbox_to_anchor=_CORNERS[legend_at])
            name = "error" if error else spec.symbol
            ax.set_ylabel(f"{name} ({spec.unit})")
            ax.grid(True, alpha=0.3)
    for col in range(ncols):
        axes[-1][col].set_xlabel("time (s)")
    width = 70 * ncols + 10
    title = "\n".join(textwrap.fill(line, width) for line in fig_plan.title.splitlines())
    if spec.transient is not None:
        title += (
            f"\ny-limits from t >= {spec.transient:g} s (after the start-up transient); "
            f"insets: the first {spec.inset:g} s at full scale"
        )
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _figures_of(controllers: list[str], noise: bool) -> str:
    """``Figs 3 and 5``: the paper's figures of these schemes."""
    nums = sorted(
        f.numbers[CONTROLLERS.index(c)] for f in FIGURES if f.noise == noise for c in controllers
    )
    words = [str(n) for n in nums]
    return "Figs " + (", ".join(words[:-1]) + " and " + words[-1] if len(words) > 1 else words[0])


def run_notes(found: PaperRuns, labels: list[str]) -> list[str]:
    """Which of the paper's four runs are given (and as which column), which are missing
    and what that leaves out."""
    order = sorted(found.runs.items(), key=lambda kv: (kv[0][1], CONTROLLERS.index(kv[0][0])))
    given = ", ".join(f"{scenario_name(*role)} ({labels[i]})" for role, i in order)
    lines = [f"paper runs given: {given}"]
    for noise, title in PAIRS:
        absent = [c for c in CONTROLLERS if (c, noise) not in found.runs]
        if not absent:
            continue
        names = " and ".join(scenario_name(c, noise) for c in absent)
        figs = _figures_of(absent, noise)
        lines.append(
            f"missing: {names} (scenarios/paper/): no comparison {title}; --plots leaves out {figs}"
        )
    for i, role in found.unused:
        first = labels[found.runs[role]]
        lines.append(
            f"{labels[i]}: another run of {scenario_name(*role)}, not compared "
            f"(the first given, {first}, is)"
        )
    return lines
