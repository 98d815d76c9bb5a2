"""The Python API: load a scenario, override parameters, validate, run, get named arrays.

The CLI (:mod:`cosim.cli`) is a thin layer over these functions; notebooks, tests and a sweep
runner call them directly.
"""

from __future__ import annotations

import datetime as _dt
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cosim.diagram import Diagram, build_diagram
from cosim.master import Master, RunResult
from cosim.results import (
    CsvSink,
    Results,
    compute_metrics,
    make_plots,
    versions,
    write_json,
)
from cosim.scenario import Scenario, load_scenario, load_scenario_text


def load(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Load a scenario file (``extends`` merged, ``overrides`` like ``"plant.k=4"`` applied)."""
    return load_scenario(path, overrides)


def loads(
    text: str,
    *,
    base_dir: str = ".",
    filename: str = "<scenario>",
    overrides: list[str] | None = None,
) -> Scenario:
    """Load a scenario from a YAML string."""
    return load_scenario_text(text, filename, base_dir, overrides)


def validate(sc: Scenario) -> Diagram:
    """Build and check the diagram; raise :class:`~cosim.errors.ScenarioError` with every
    problem (file and line each)."""
    return build_diagram(sc)


def simulate(
    dg: Diagram,
    *,
    on_rows: Callable[[list[float]], None] | None = None,
    progress: Callable[[float], None] | None = None,
    master: Master | None = None,
) -> tuple[RunResult, Results]:
    """Run a validated diagram in memory. A failed run returns what was computed so far with
    ``status == "failed"`` (it does not raise)."""
    m = master if master is not None else Master(dg)
    every = max(1, m.n_steps // 200)
    rr = m.run(on_rows=on_rows, progress=progress, progress_every=every)
    data = np.frombuffer(rr.data, dtype=float).copy()
    res = Results(rr.columns, data, {}, {})
    res.metrics = compute_metrics(dg.scenario.metrics, res)
    res.run = run_info(dg.scenario, rr)
    res.error = getattr(m, "error", None)
    return rr, res


def run_info(sc: Scenario, rr: RunResult | None, **extra) -> dict:
    info = {
        "status": rr.status if rr else "running",
        "error": rr.error if rr else None,
        "error_type": rr.error_type if rr else None,
        "t_end": rr.t_end if rr else sc.solver.start,
        "t_stop": sc.solver.stop,
        "steps": rr.steps if rr else 0,
        "sim_wall_s": rr.sim_wall_s if rr else 0.0,
        "step": sc.solver.step,
        "algorithm": sc.solver.algorithm,
        "engine": rr.engine if rr else sc.solver.engine,
        "scenario": sc.file,
        "versions": versions(),
    }
    if rr and rr.engine_note:
        info["engine_note"] = rr.engine_note
    if rr and rr.loop_stats:
        info["algebraic_loops"] = rr.loop_stats
    info.update(extra)
    return info


def run(
    scenario: Scenario | str | Path,
    *,
    out_dir: str | Path | None = None,
    overrides: list[str] | None = None,
    plots: bool = True,
    progress: Callable[[float], None] | None = None,
) -> Results:
    """Validate and run a scenario. With ``out_dir``: ``signals.csv`` (streamed during the run),
    ``metrics.json``, ``run.json`` (provenance, status), ``scenario.resolved.yaml`` and
    ``plots/*.png``. Returns :class:`Results` also when the run failed (check ``.status``)."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario, overrides)
    dg = validate(sc)
    if out_dir is None:
        return simulate(dg, progress=progress)[1]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_resolved(sc, out / "scenario.resolved.yaml")
    started = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    sink_holder: dict = {}
    last = [0.0]

    def on_rows(flat: list[float]) -> None:
        sink = sink_holder["sink"]
        sink(flat)
        now = time.monotonic()
        if now - last[0] > 1.0:  # say how far it got, at most once a second
            last[0] = now
            write_json(
                out / "run.json", run_info(sc, None, started=started, t_end=flat[-sink.ncol])
            )

    master = Master(dg)  # compiled once: its columns open the CSV before the run
    m_cols = ["time", *master.c.rec_names]
    sink_holder["sink"] = CsvSink(out / "signals.csv", m_cols)
    write_json(out / "run.json", run_info(sc, None, started=started))
    try:
        _, res = simulate(dg, on_rows=on_rows, progress=progress, master=master)
    finally:
        sink_holder["sink"].close()
    res.run["started"] = started
    write_json(out / "metrics.json", res.metrics)
    write_json(out / "run.json", res.run)  # the run's outcome, whatever the plots do
    if plots and len(res.time):
        try:
            made = make_plots(sc.plots, res, out / "plots")
        except (ValueError, OverflowError, MemoryError) as e:  # matplotlib on extreme data
            res.run["plot_error"] = f"{type(e).__name__}: {e}"
        else:
            res.run["plots"] = [str(p.relative_to(out)) for p in made]
        write_json(out / "run.json", res.run)
    return res


def write_resolved(sc: Scenario, path: Path) -> None:
    """The merged scenario (after ``extends`` and overrides) as plain YAML."""
    import yaml

    def plain(v):
        if isinstance(v, dict):
            return {str(k): plain(x) for k, x in v.items()}
        if isinstance(v, list):
            return [plain(x) for x in v]
        return v

    path.write_text(yaml.safe_dump(plain(sc.raw), sort_keys=False), encoding="utf-8")
