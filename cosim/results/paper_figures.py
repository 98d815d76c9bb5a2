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
- **What is missing.** A figure is drawn with the schemes there are (one column where one run
  of its pair is given) and its title says which figure is left out and why; a figure with
  neither run is not written. A run that did not record a signal a figure needs counts as
  missing for that figure.
"""

from __future__ import annotations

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


@dataclass(frozen=True)
class FigureSpec:
    """One file: a pair of the paper's figures (conventional's, proposed's)."""

    file: str
    noise: bool
    numbers: tuple[int, int]
    quantity: str  # "position" or "torque"
    a: str  # block.port of the master side (q_m, tau_h)
    b: str  # of the slave side (q_s, tau_e)
    a_label: str
    b_label: str
    unit: str
    errors: bool  # the (c), (d) panels of the error per joint


FIGURES = (
    FigureSpec(
        "fig3_4_positions.png", False, (3, 4), "position",
        "master.q", "slave.q", "q_m", "q_s", "rad", True,
    ),
    FigureSpec(
        "fig5_6_torques.png", False, (5, 6), "torque",
        "operator.tau", "environment.tau", "tau_h", "tau_e", "N m", True,
    ),
    FigureSpec(
        "fig7_8_positions_noise.png", True, (7, 8), "position",
        "master.q", "slave.q", "q_m", "q_s", "rad", False,
    ),
    FigureSpec(
        "fig9_10_torques_noise.png", True, (9, 10), "torque",
        "operator.tau", "environment.tau", "tau_h", "tau_e", "N m", False,
    ),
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
        figs = " and ".join(f"Fig. {p.number} ({p.controller})" for p in self.panels)
        noise = " with measurement noise" if spec.noise else ""
        runs = "; ".join(f"{p.controller}: run {p.label}" for p in self.panels)
        return "\n".join(
            [f"{spec.file}: the paper's {figs}, {spec.quantity}s{noise}", runs, *self.left_out]
        )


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


def paper_figure(fig_plan: PaperFigure):
    """A matplotlib figure: one column per scheme; per joint a row of ``a`` vs ``b`` and, with
    ``errors``, then per joint a row of ``a - b``; rows share their y-limits."""
    from matplotlib.figure import Figure

    spec = fig_plan.spec
    joints = max(p.joints for p in fig_plan.panels)
    nrows = joints * (2 if spec.errors else 1)
    ncols = len(fig_plan.panels)
    fig = Figure(figsize=(6.0 * ncols, 2.6 * nrows + 0.6 + 0.2 * len(fig_plan.left_out)))
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey="row")
    for col, p in enumerate(fig_plan.panels):
        for row in range(nrows):
            ax = axes[row][col]
            j = row % joints
            error = row >= joints
            what = f"{spec.quantity} error" if error else spec.quantity
            ax.set_title(
                f"Fig. {p.number}({_letter(row)}) {p.controller}: {what} of joint {j + 1}",
                fontsize=9,
            )
            if j < p.joints:
                a, b = p.data[f"{spec.a}[{j}]"], p.data[f"{spec.b}[{j}]"]
                if error:
                    ax.plot(
                        p.t, a - b, color="k", linewidth=0.9,
                        label=f"{spec.a_label} - {spec.b_label}",
                    )  # fmt: skip
                else:
                    ax.plot(p.t, a, color="tab:blue", linewidth=1.0, label=spec.a_label)
                    ax.plot(
                        p.t, b, color="tab:red", linewidth=1.0, linestyle="--",
                        label=spec.b_label,
                    )  # fmt: skip
                ax.legend(fontsize=8, loc="upper right")
            ax.set_ylabel(spec.unit)
            ax.grid(True, alpha=0.3)
        axes[-1][col].set_xlabel("time (s)")
    width = 70 * ncols + 10
    title = "\n".join(textwrap.fill(line, width) for line in fig_plan.title.splitlines())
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
