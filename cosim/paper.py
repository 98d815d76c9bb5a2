"""``cosim paper``: the flagship pair run and drawn in one report.

Runs ``scenarios/paper/proposed.yaml`` and ``conventional.yaml`` (each into a run folder of
its own under ``DIR``, as ``cosim run`` writes them) and writes ``DIR/report.md`` with the
figures and metrics of :mod:`cosim.results.paper_report`. A failed run is drawn up to its
failure and named in the report (and the command exits 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from cosim import api
from cosim.results.paper_report import REPORT_FIGURES, SchemeRun, write_report

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios" / "paper"
#: the report's pair: controller -> scenario file
PAIR: dict[str, Path] = {
    "proposed": SCENARIOS / "proposed.yaml",
    "conventional": SCENARIOS / "conventional.yaml",
}


@dataclass
class PaperReport:
    """What ``cosim paper`` made: the report, the run folders, each run's status."""

    report: Path
    runs: dict[str, Path]
    status: dict[str, str]

    @property
    def ok(self) -> bool:
        return all(s == "complete" for s in self.status.values())


def _columns(res) -> dict[str, list[str]]:
    wanted: dict[str, list[str]] = {}
    for spec in REPORT_FIGURES:
        for c in res.columns:
            if c.startswith((spec.a + "[", spec.b + "[")):
                wanted.setdefault(c, [])
    return wanted


def _dead_band(sc) -> tuple[float, float] | None:
    spec = sc.blocks.get("deadzone")
    if spec is None:
        return None
    try:
        return float(spec.params.get("b_l", -15.0)), float(spec.params.get("b_r", 15.0))
    except (TypeError, ValueError):
        return None


def run_paper(
    out: str | Path,
    *,
    overrides: list[str] | None = None,
    pair: dict[str, Path] | None = None,
) -> PaperReport:
    """Run the pair (``overrides`` apply to both, e.g. ``solver.stop=2``) into
    ``out/proposed`` and ``out/conventional``, then write ``out/report.md``."""
    out = Path(out)
    runs: list[SchemeRun] = []
    folders: dict[str, Path] = {}
    status: dict[str, str] = {}
    for controller, scenario in (pair or PAIR).items():
        sc = api.load(scenario, overrides)
        folder = out / controller
        res = api.run(sc, out_dir=folder)
        folders[controller] = folder
        status[controller] = res.status
        data = {c: res[c] for c in _columns(res)}
        try:
            shown = str(scenario.relative_to(SCENARIOS.parents[0]))
        except ValueError:
            shown = str(scenario)
        runs.append(
            SchemeRun(
                controller,
                f"{out.name}/{controller}",
                shown,
                res.status,
                res.run.get("error"),
                res.time,
                data,
                dict(res.metrics),
                _dead_band(sc),
            )
        )
    report = write_report(out, runs)
    return PaperReport(report, folders, status)
