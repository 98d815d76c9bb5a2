"""The Python API: load a scenario, override parameters, validate, run, get named arrays.

The CLI (:mod:`cosim.cli`) is a thin layer over these functions; notebooks, tests and a sweep
runner call them directly.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import cosim.compiled  # noqa: F401  (plugs the compiled engine into the master)
from cosim.analysis.linearize import Linearization
from cosim.analysis.linearize import linearize as linearize_diagram
from cosim.analysis.transparency import analyse as analyse_transparency
from cosim.analysis.transparency import check as check_transparency
from cosim.engine import supervise
from cosim.engine.diagram import Diagram, build_diagram
from cosim.engine.interrupts import InterruptGuard, describe_interrupt, ending_signals_raise
from cosim.engine.master import Master, RunResult
from cosim.engine.spec import Scenario
from cosim.errors import CosimError, Problem, RunInterrupted, ScenarioError
from cosim.results.records import (
    CsvSink,
    Results,
    compute_metrics,
    json_text,
    make_plots,
    versions,
    write_json,
)
from cosim.results.rundir import OutputWriteError, RunFolder, overwrite_in_place, write_atomic
from cosim.scenario.loader import load_scenario, load_scenario_text, parse
from cosim.scenario.overrides import apply_overrides


def load(
    path: str | Path,
    overrides: list[str] | None = None,
    *,
    allow_extends: list[str | Path] | None = None,
) -> Scenario:
    """Load a scenario file (``extends`` merged, ``overrides`` like ``"plant.k=4"`` applied).
    ``extends`` reads only under the file's folder and the shipped ``scenarios/``, and under
    the folders in ``allow_extends``."""
    return load_scenario(path, overrides, allow_extends=allow_extends)


def loads(
    text: str,
    *,
    base_dir: str = ".",
    filename: str = "<scenario>",
    overrides: list[str] | None = None,
    allow_extends: list[str | Path] | None = None,
) -> Scenario:
    """Load a scenario from a YAML string (``extends`` rooted at ``base_dir``)."""
    return load_scenario_text(text, filename, base_dir, overrides, allow_extends=allow_extends)


def validate(sc: Scenario) -> Diagram:
    """Build and check the diagram (and its ``transparency:`` section); raise
    :class:`~cosim.errors.ScenarioError` with every problem (file and line each).

    ``solver.start``, ``stop`` and ``step`` the scenario leaves out are taken from its FMUs'
    ``<DefaultExperiment>`` where every FMU gives the same value
    (:func:`cosim.fmi.model.default_experiment`); the diagram's ``scenario`` is then the
    scenario with those values, and ``run.json`` says which came from the FMUs."""
    dg = build_diagram(sc)
    taken = _from_fmus(sc, dg)
    missing = [k for k in ("step", "stop") if k not in sc.solver.key_loc and k not in taken]
    if missing:  # a scenario with FMUs may leave them to the FMUs, which here give none
        raise ScenarioError(
            [
                Problem(
                    "solver",
                    f"solver.{k} is required (s): the scenario gives none, nor does every FMU's "
                    f"DefaultExperiment (with one value): {_experiments(dg)}; set solver.{k} "
                    "in the scenario"
                    + (
                        f" (the run starts at {taken['start']:g} s, the FMUs' startTime)"
                        if taken.get("start")
                        else ""
                    ),
                    sc.solver.loc,
                )
                for k in missing
            ]
        )
    if taken:
        raw = apply_overrides(sc.raw, [f"solver.{k}={v!r}" for k, v in taken.items()])
        try:
            sc2 = parse(raw, sc.path)
            dg = build_diagram(sc2)
        except ScenarioError as e:
            note = ", ".join(f"solver.{k} = {v:g} s" for k, v in taken.items())
            why = Problem(
                "solver",
                f"{note}: taken from the FMUs' DefaultExperiment ({_experiments(dg)}), as the "
                "scenario gives none"
                + (
                    f"; the FMUs start at {taken['start']:g} s: give solver.start (e.g. 0.0) "
                    "or a solver.stop after it"
                    if taken.get("start")
                    and any("after solver.start" in p.message for p in e.problems)
                    else ""
                )
                + f"; to run another span, set {', '.join(f'solver.{k}' for k in taken)} in "
                "the scenario's solver section",
                sc.solver.loc,
            )
            # what the taken values broke is the scenario's solver section, not a command line
            here = [
                Problem(p.kind, p.message, sc.solver.loc) if p.kind == "solver" else p
                for p in e.problems
            ]
            raise ScenarioError([*here, why]) from None
        sc2.solver_from_fmus = taken
        sc = sc2
    problems = check_transparency(dg)
    if problems:
        raise ScenarioError(problems)
    return dg


FMU_TYPES = ("fmu", "fmu_model_exchange")  # blocks whose FMU's DefaultExperiment counts


def _experiments(dg: Diagram) -> str:
    """Each FMU block's DefaultExperiment, for messages: ``p (a.fmu): startTime=1,
    stopTime=3, no stepSize; q (b.fmu): none``."""
    parts = []
    for name, nd in dg.nodes.items():
        if getattr(nd.block, "type_name", "") not in FMU_TYPES or nd.block.info is None:
            continue
        de = nd.block.info.md.defaultExperiment
        given = [
            f"{a}={getattr(de, a)}" if getattr(de, a, None) is not None else f"no {a}"
            for a in ("startTime", "stopTime", "stepSize")
        ]
        what = ", ".join(given) if de is not None else "no DefaultExperiment"
        parts.append(f"{name} ({nd.block.info.path.name}): {what}")
    return "; ".join(parts[:6]) + ("; ..." if len(parts) > 6 else "")


def _from_fmus(sc: Scenario, dg: Diagram) -> dict[str, float]:
    """The solver keys the scenario leaves out that its FMUs' DefaultExperiment gives (the
    FMUs of ``fmu`` and ``fmu_model_exchange`` blocks alike)."""
    from cosim.fmi.model import default_experiment

    infos = [
        nd.block.info for nd in dg.nodes.values() if getattr(nd.block, "type_name", "") in FMU_TYPES
    ]
    given = sc.solver.key_loc
    return {k: v for k, v in default_experiment(infos).items() if k not in given}


def simulate(
    dg: Diagram,
    *,
    on_rows: Callable[[list[float]], None] | None = None,
    progress: Callable[[float], None] | None = None,
    master: Master | None = None,
    supervised: bool = False,
) -> tuple[RunResult, Results]:
    """Run a validated diagram in memory. A failed run returns what was computed so far with
    ``status == "failed"`` (it does not raise).

    ``supervised`` (as :func:`run` runs it): under ``solver.isolation: process`` (``auto``:
    where the diagram has FMU blocks) the simulation runs in a forked process that this one
    supervises (:mod:`cosim.engine.supervise`): an FMU that crashes, hangs past
    ``solver.fmu_timeout`` or ignores a signal fails the run (``run.json`` names the
    block, the FMI call and the time) instead of ending or freezing this process. The
    results are the same bit for bit; the master's final states (``master.X``) stay in that
    process. Not ``supervised`` (the default), the run is in this process."""
    m = master if master is not None else Master(dg)
    every = max(1, m.n_steps // 200)
    isolate, how = supervise.isolated(m) if supervised else (False, "none")
    if isolate:
        timeout = getattr(dg.scenario.solver, "fmu_timeout", None)
        rr = supervise.run_supervised(
            m, on_rows=on_rows, progress=progress, progress_every=every, timeout=timeout
        )
    else:
        rr = m.run(on_rows=on_rows, progress=progress, progress_every=every)
    data = np.frombuffer(rr.data, dtype=float)  # a view: the run's array is not changed again
    res = Results(rr.columns, data, {}, {})
    res.metrics = compute_metrics(dg.scenario.metrics, res)
    res.run = run_info(dg.scenario, rr, isolation=how)
    res.error = getattr(m, "error", None)
    return rr, res


def add_transparency(dg: Diagram, res: Results) -> None:
    """The model's transparency metrics (a ``transparency:`` section), to rank variants by;
    where the model has none, ``run.json`` says why and the run stands."""
    if dg.scenario.transparency is None:
        return
    try:
        res.metrics.update(analyse_transparency(dg).metrics)
    except CosimError as e:
        res.run["transparency_error"] = str(e)


def linearize(
    scenario: Scenario | str | Path,
    inputs: list[str],
    outputs: list[str],
    *,
    t: float | None = None,
    initial: dict[str, dict[str, Any]] | None = None,
    overrides: list[str] | None = None,
) -> Linearization:
    """The wired diagram linearized about the states at ``t`` (default: the solver's start),
    the blocks' initial states overridden by ``initial`` (``{block: {state: value}}``), from
    the signals ``inputs`` (a perturbation added there, ``block.port[i]``) to ``outputs``.
    ``.system()`` is the python-control ``StateSpace`` with the signals' names;
    ``.frequency_response(freqs_hz)`` its response. See :mod:`cosim.analysis.linearize`."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario, overrides)
    return linearize_diagram(validate(sc), inputs, outputs, t=t, initial=initial)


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
        "coupling": rr.coupling if rr else sc.solver.coupling,
        "scenario": sc.file,
        "versions": versions(),
        **({"solver_from_fmus": sc.solver_from_fmus} if sc.solver_from_fmus else {}),
    }
    if rr and rr.terminated:  # status terminated: which FMU asked to end the run, when, why
        info["terminated"] = rr.terminated
    if rr and rr.engine_note:
        info["engine_note"] = rr.engine_note
    if rr and getattr(rr, "real_time", None):  # solver.real_time: the pacing's figures
        info["real_time"] = rr.real_time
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
    allow_extends: list[str | Path] | None = None,
) -> Results:
    """Validate and run a scenario (a path is loaded with ``overrides`` and
    ``allow_extends``). With ``out_dir``: ``signals.csv`` (streamed during the run),
    ``metrics.json``, ``run.json`` (provenance, status), ``scenario.resolved.yaml`` and
    ``plots/*.png``. Returns :class:`Results` also when the run failed (check ``.status``).

    The folder is the run's alone (:class:`~cosim.results.rundir.RunFolder`): locked while it runs
    (a second run on it raises :class:`~cosim.results.rundir.OutputFolderError`), emptied of an
    earlier run's files first, and refused if it holds anything else. SIGTERM and SIGHUP end
    the run as Ctrl-C does, with a ``run.json`` that says so. If even ``run.json`` cannot be
    written, :class:`~cosim.results.rundir.OutputWriteError` is raised.

    ``solver.isolation`` (``auto``: ``process`` where the diagram has FMU blocks and this
    process runs one thread, else ``none``) runs the simulation in a supervised process
    (:mod:`cosim.engine.supervise`): an FMU's crash, a call past ``solver.fmu_timeout`` s, or
    a hung call under a signal fails the run naming the block, the FMI call and the time."""
    if isinstance(scenario, Scenario):
        sc = scenario
    else:
        sc = load(scenario, overrides, allow_extends=allow_extends)
    dg = validate(sc)
    sc = dg.scenario  # with the solver values taken from the FMUs, if any
    if out_dir is None:
        res = simulate(dg, progress=progress, supervised=True)[1]
        add_transparency(dg, res)
        return res
    with ending_signals_raise(), RunFolder(out_dir) as folder:
        return _run_in_folder(folder.path, sc, dg, plots=plots, progress=progress)


def _run_in_folder(
    out: Path,
    sc: Scenario,
    dg: Diagram,
    *,
    plots: bool,
    progress: Callable[[float], None] | None,
) -> Results:
    started = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    info_path = out / "run.json"
    sink: CsvSink | None = None
    last = [0.0]

    def on_rows(flat: list[float]) -> None:
        assert sink is not None
        sink(flat)
        now = time.monotonic()
        if now - last[0] > 1.0:  # say how far it got, at most once a second
            last[0] = now
            write_json(info_path, run_info(sc, None, started=started, t_end=flat[-sink.ncol]))

    try:
        write_resolved(sc, out / "scenario.resolved.yaml")
        master = Master(dg)  # compiled once: its columns open the CSV before the run
        sink = CsvSink(out / "signals.csv", ["time", *master.c.rec_names])
        write_json(info_path, run_info(sc, None, started=started))
        _, res = simulate(dg, on_rows=on_rows, progress=progress, master=master, supervised=True)
    except (CosimError, KeyboardInterrupt) as e:  # before the run proper: nothing computed
        error = e if isinstance(e, CosimError) else RunInterrupted(describe_interrupt(e, 0.0))
        info = run_info(sc, None, started=started, status="failed")
        info.update(error=str(error), error_type=type(error).__name__, t_end=sc.solver.start)
        with contextlib.suppress(OutputWriteError):
            _write_run_json(info_path, info)
        raise
    finally:
        if sink is not None:
            sink.close()
    res.run["started"] = started
    if sink is not None and sink.writer.error is not None:
        # signals.csv stopped at a write error: the results are its rows, nothing beyond
        res.data = res.data[: sink.rows]
        res.metrics = compute_metrics(sc.metrics, res)
    res.run["rows"] = len(res.time)
    try:
        add_transparency(dg, res)
    except KeyboardInterrupt as e:  # the run is computed: keep it, say what stopped
        _fail(res, RunInterrupted(describe_interrupt(e, res.run["t_end"]) + " (while analysing)"))
        plots = False
    if plots and len(res.time):
        try:
            made = make_plots(sc.plots, res, out / "plots")
        except (ValueError, OverflowError, MemoryError) as e:  # matplotlib on extreme data
            res.run["plot_error"] = f"{type(e).__name__}: {e}"
        except OutputWriteError as e:
            _fail(res, e)
        except KeyboardInterrupt as e:
            msg = describe_interrupt(e, res.run["t_end"]) + " (while writing the plots)"
            _fail(res, RunInterrupted(msg))
        else:
            res.run["plots"] = [str(p.relative_to(out)) for p in made]
    guard = InterruptGuard()  # the last files are short: a signal now waits for them
    guard.closing = True
    try:
        with guard:
            try:
                write_json(out / "metrics.json", res.metrics)
            except OutputWriteError as e:
                _fail(res, e)
            _write_run_json(info_path, res.run)
    finally:
        guard.close()
    return res


def _fail(res: Results, e: CosimError) -> None:
    """Mark a run failed by ``e`` after its simulation (a result file that could not be
    written): the first error is the run's, later ones are listed."""
    if res.run.get("status") in ("complete", "terminated"):
        res.run.update(status="failed", error=str(e), error_type=type(e).__name__)
        res.error = e
    else:
        res.run.setdefault("write_errors", []).append(str(e))


def _write_run_json(path: Path, info: dict) -> None:
    """``run.json``, atomically; on a full disk, in place (truncating the old one frees the
    room). If neither works, :class:`OutputWriteError` says so and what the run's outcome
    was."""
    try:
        write_json(path, info)
    except OutputWriteError as first:
        try:
            overwrite_in_place(path, json_text(info))
        except OutputWriteError:
            outcome = info.get("status", "?")
            if info.get("error"):
                outcome += f" ({info['error']})"
            raise OutputWriteError(
                path, first.args[0].split(": ", 1)[-1], f"; the run's outcome: {outcome}"
            ) from None


def plain_tree(v: Any) -> Any:
    """A merged scenario tree as plain dicts and lists (the file positions dropped)."""
    if isinstance(v, dict):
        return {str(k): plain_tree(x) for k, x in v.items()}
    if isinstance(v, list):
        return [plain_tree(x) for x in v]
    return v


def write_resolved(sc: Scenario, path: Path) -> None:
    """The merged scenario (after ``extends`` and overrides) as plain YAML."""
    import yaml

    write_atomic(path, yaml.safe_dump(plain_tree(sc.raw), sort_keys=False))
