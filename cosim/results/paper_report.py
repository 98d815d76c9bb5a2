"""The paper's point in one report: the flagship pair (proposed and conventional, noise-free)
drawn and compared in ``DIR/report.md`` (``cosim paper``; the runs are made by
:mod:`cosim.paper`, this module only draws and writes).

Choices:
- **What it shows.** Figs 3-4 (positions of master and slave, both schemes, with the errors
  ``q_m - q_s``), Figs 5-6 (``tau_h``, ``tau_e`` and their errors, readable after the start-up
  transient: y-limits from the samples after 1 s, the first 0.1 s at full scale in an inset),
  the slave's dead-zone (its input ``v`` and output ``DZ(v)``, the dead band shaded) and the
  metrics of the two runs with their differences (proposed minus conventional, and the change
  relative to the conventional). The figures are those of ``cosim report --plots``
  (:mod:`cosim.results.paper_figures`), so the two commands draw the same thing.
- **Noise-free only.** One noisy run per scheme says little (docs/sweeps.md has the noisy pair
  over 100 paired seeds with 95 % intervals); the report says where to find that.
- **Nothing is lost silently.** A run that failed, or a figure matplotlib cannot draw, is named
  in the report; the figures drawn are listed with what each holds.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from cosim.results.paper_figures import (
    CONTROLLERS,
    DEADZONE_FIGURE,
    FIGURES,
    FigureSpec,
    PaperFigure,
    PaperPanel,
    joints_in,
    paper_figure,
)
from cosim.results.rundir import write_atomic

REPORT_NAME = "report.md"
#: the figures of the report, in order: Figs 3-4, Figs 5-6 (noise-free), the dead-zone
REPORT_FIGURES: tuple[FigureSpec, ...] = (FIGURES[0], FIGURES[1], DEADZONE_FIGURE)

#: metric -> (what it is, unit); the metrics of the flagship's scenarios
METRIC_WORDS: dict[str, tuple[str, str]] = {
    "rmse_q1": ("position error q_m - q_s of joint 1, RMSE", "rad"),
    "rmse_q2": ("position error of joint 2, RMSE", "rad"),
    "rmse_tau1": ("torque error tau_h - tau_e of joint 1, RMSE over the run", "N m"),
    "rmse_tau2": ("torque error of joint 2, RMSE over the run", "N m"),
    "rmse_tau1_after_1s": ("torque error of joint 1, RMSE over [1, 20] s", "N m"),
    "rmse_tau2_after_1s": ("torque error of joint 2, RMSE over [1, 20] s", "N m"),
    "rmse_tau1_all": ("torque error of joint 1, RMSE over the whole run", "N m"),
    "rmse_tau2_all": ("torque error of joint 2, RMSE over the whole run", "N m"),
    "deadzone_active1": ("share of the run with |v_1| outside the dead band", "-"),
    "deadzone_active2": ("share of the run with |v_2| outside the dead band", "-"),
}


@dataclass
class SchemeRun:
    """One scheme's run as the report needs it."""

    controller: str  # "proposed" or "conventional"
    label: str  # the run folder, as the report names it
    scenario: str
    status: str
    error: str | None
    t: np.ndarray
    data: dict[str, np.ndarray]  # block.port[i] -> samples
    metrics: dict[str, float]
    dead_band: tuple[float, float] | None = None  # (b_l, b_r) of the slave's dead-zone


@dataclass
class ReportFigure:
    """A figure written (or not: ``error``)."""

    spec: FigureSpec
    path: Path
    error: str | None = None


def fmt(v: float | None) -> str:
    """Four significant digits (a percentage for shares)."""
    if v is None or not math.isfinite(v):
        return "-"
    return f"{v:.4g}"


def _figure_plan(spec: FigureSpec, runs: list[SchemeRun]) -> PaperFigure | None:
    panels, left_out = [], []
    by = {r.controller: r for r in runs}
    for controller, number in zip(CONTROLLERS, spec.numbers):
        r = by.get(controller)
        if r is None:
            left_out.append(f"{controller}: no run")
            continue
        joints = joints_in(spec, list(r.data))
        if not joints:
            left_out.append(f"{controller}: run {r.label} did not record {spec.a} and {spec.b}")
            continue
        panels.append(PaperPanel(controller, number, r.label, r.t, r.data, joints))
    return PaperFigure(spec, panels, left_out) if panels else None


def draw(spec: FigureSpec, runs: list[SchemeRun], out: Path) -> ReportFigure:
    """Write ``out/spec.file``; the dead band is the runs' own where they say it."""
    bands = {r.dead_band for r in runs if r.dead_band is not None}
    if spec.band is not None and len(bands) == 1:
        spec = replace(spec, band=bands.pop())
    path = out / spec.file
    plan = _figure_plan(spec, runs)
    if plan is None:
        return ReportFigure(spec, path, "no run recorded its signals")
    buf = io.BytesIO()
    try:
        with np.errstate(all="ignore"):
            fig = paper_figure(plan)
            fig.savefig(buf, dpi=100, format="png")
    except (ValueError, OverflowError, FloatingPointError, MemoryError) as e:
        return ReportFigure(spec, path, f"{type(e).__name__}: {e}")
    write_atomic(path, buf.getvalue())
    return ReportFigure(spec, path)


def metrics_table(proposed: dict[str, float], conventional: dict[str, float]) -> list[str]:
    """Markdown rows: metric, unit, both schemes, the difference and the relative change."""
    lines = [
        "| metric | unit | proposed | conventional | proposed - conventional | change |",
        "|---|---|---|---|---|---|",
    ]
    names = [m for m in METRIC_WORDS if m in proposed or m in conventional]
    names += sorted(m for m in {*proposed, *conventional} if m not in METRIC_WORDS)
    for m in names:
        p, c = proposed.get(m), conventional.get(m)
        diff = p - c if p is not None and c is not None else None
        unit = METRIC_WORDS.get(m, ("", ""))[1]
        rel = diff / abs(c) if diff is not None and c and unit != "-" else None
        change = f"{100 * rel:+.1f} %" if rel is not None and math.isfinite(rel) else "-"
        lines.append(f"| {m} | {unit} | {fmt(p)} | {fmt(c)} | {fmt(diff)} | {change} |")
    return lines


FIGURE_WORDS = {
    "fig3_4_positions.png": (
        "Figs 3-4: joint positions of master (q_m) and slave (q_s), conventional left, "
        "proposed right, and the errors q_m - q_s (rad)."
    ),
    "fig5_6_torques.png": (
        "Figs 5-6: the operator's torque tau_h on the master and the environment's tau_e on "
        "the slave, and the errors tau_h - tau_e (N m). The springs pull 500-1500 N m in the "
        "first ~50 ms: the y-limits are those after 1 s and each inset shows the first 0.1 s "
        "at full scale."
    ),
    "deadzone.png": (
        "The slave's dead-zone: its input v (the slave law's command) and its output DZ(v) "
        "(the torque the actuator passes), the dead band shaded (N m). y-limits after 1 s; "
        "insets: the first 0.1 s."
    ),
}


def write_report(out: Path, runs: list[SchemeRun], *, command: str = "cosim paper") -> Path:
    """Draw :data:`REPORT_FIGURES` and write ``out/report.md``; returns its path."""
    out.mkdir(parents=True, exist_ok=True)
    by = {r.controller: r for r in runs}
    figures = [draw(spec, runs, out) for spec in REPORT_FIGURES]
    lines = [
        "# The paper's point: proposed vs conventional, the flagship pair",
        "",
        f"Written by `{command}`: `scenarios/paper/proposed.yaml` and "
        "`scenarios/paper/conventional.yaml` (docs/paper-notes.md, section 17: the reading in "
        "which the slave's actuator dead-zone acts), 20 s at h = 1 ms, no measurement noise. "
        "The conventional scheme is the proposed slave law with `eta = 0` (phi_hat frozen "
        "at 2) and `K_s* = 0`; docs/ablations.md takes the difference apart.",
        "",
        "| scheme | run | scenario | status |",
        "|---|---|---|---|",
    ]
    for c in CONTROLLERS:
        r = by.get(c)
        if r is None:
            lines.append(f"| {c} | - | - | not run |")
            continue
        status = r.status + (f": {r.error}" if r.error else "")
        lines.append(f"| {c} | `{r.label}` | `{r.scenario}` | {status} |")
    lines += ["", "## Metrics", ""]
    if "proposed" in by and "conventional" in by:
        lines += metrics_table(by["proposed"].metrics, by["conventional"].metrics)
        lines += [
            "",
            "Lower is better for every RMSE. `change` is the difference relative to the "
            "conventional value. Noise-free runs are deterministic, so the difference of the "
            "pair is exact; with measurement noise, docs/sweeps.md has both schemes over 100 "
            "paired seeds with 95 % intervals.",
        ]
    else:
        lines.append("Only one scheme ran: no comparison.")
    lines += ["", "## Figures", ""]
    for f in figures:
        words = FIGURE_WORDS.get(f.spec.file, f.spec.file)
        if f.error:
            lines += [f"- `{f.spec.file}` not drawn: {f.error}", ""]
            continue
        lines += [f"{words}", "", f"![{f.spec.file}]({f.spec.file})", ""]
    path = out / REPORT_NAME
    write_atomic(path, "\n".join(lines).rstrip("\n") + "\n")
    return path
