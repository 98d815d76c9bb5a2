"""The ``cosim`` command line: a thin layer over :mod:`cosim.api`.

Exit codes: 0 success, 1 invalid scenario or failed run, 2 usage error.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from cosim.cli_common import (
    add_set,
    not_a_run_folder,
    terminal_safe,
)
from cosim.engine.interrupts import RunSignal, ending_signals_raise
from cosim.errors import CosimError


def _progress_bar(stop: float, start: float, real_time: float | None = None):
    """A one-line progress bar on a terminal; None in a CI log or a pipe. A real-time run's
    line adds its misses and worst lateness so far (:mod:`cosim.engine.realtime`)."""
    if not sys.stderr.isatty() or os.environ.get("CI"):
        return None
    t_wall = time.monotonic()
    from cosim.engine.realtime import LIVE

    def show(t: float) -> None:
        frac = (t - start) / (stop - start) if stop > start else 1.0
        n = int(30 * frac)
        el = time.monotonic() - t_wall
        pacer = LIVE[0] if real_time is not None else None
        rt = pacer.live_text() if pacer is not None and pacer.end is None else ""
        with contextlib.suppress(OSError):  # the terminal went away (SIGHUP follows)
            sys.stderr.write(
                f"\r[{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%  t={t:8.3f} s  {el:6.1f} s wall"
                + rt
            )
            sys.stderr.flush()

    return show


def _print_metrics(metrics: dict[str, float]) -> None:
    if not metrics:
        return
    w = max(len(k) for k in metrics)
    print(f"{'metric':<{w}}  value")
    print(f"{'-' * w}  {'-' * 12}")
    for k, v in metrics.items():
        print(terminal_safe(f"{k:<{w}}  {v:.6g}"))


def cmd_run(args) -> int:
    from cosim import api

    sc = api.load(args.scenario, args.set, allow_extends=args.allow_extends)
    for note in sc.notes:  # what the user should know before it runs (native code, ...)
        _err(f"note: {note}")
    out = Path(args.out) if args.out else Path("runs") / Path(args.scenario).stem
    bar = _progress_bar(sc.solver.stop, sc.solver.start, getattr(sc.solver, "real_time", None))
    try:
        res = api.run(sc, out_dir=out, plots=not args.no_plots, progress=bar)
    finally:
        if bar is not None:
            sys.stderr.write("\n")
    _print_metrics(res.metrics)
    info = res.run
    print(
        terminal_safe(
            f"status: {info['status']}  t_end: {info['t_end']:.6g} s  steps: {info['steps']}  "
            f"sim_wall_s: {info['sim_wall_s']:.3f}  engine: {info.get('engine', '?')}  "
            f"results: {out}"
        )
    )
    rt = info.get("real_time")
    if rt:  # solver.real_time: the pacing's figures (run.json real_time)
        print(
            f"real time x{rt['factor']:g}: {rt['misses']} of {rt['steps']} steps late, late "
            f"max {1e3 * rt['late_max_s']:.3f} ms, p99 {1e3 * rt['late_p99_s']:.3f} ms, loop "
            f"{rt['loop_time_s']:.3f} s"
        )
    stop = info.get("terminated") if info["status"] == "terminated" else None
    if stop:  # an FMU asked to end the run: a clean end, exit 0
        print(
            terminal_safe(
                f"terminated: block '{stop['block']}' asked to end the run at "
                f"t={stop['time']:.6g} s: {stop['reason']}"
            )
        )
        return 0
    if info["status"] != "complete":
        _err(f"error: {info['error']}")
        return 1
    return 0


def cmd_validate(args) -> int:
    from cosim import api

    dg = api.validate(api.load(args.scenario, args.set, allow_extends=args.allow_extends))
    n_loops = len(dg.loops)
    print(
        terminal_safe(
            f"{args.scenario}: valid ({len(dg.nodes)} blocks, {len(dg.wires)} connections"
            + (f", {n_loops} algebraic loop(s) solved by iteration" if n_loops else "")
            + ")"
        )
    )
    for note in dg.scenario.notes:  # an FMU's native code from outside the scenario's folder
        print(terminal_safe(f"  note: {note}"))
    from cosim.engine.assumed import assumption_notes

    # file:line: note: a declared feedthrough wider than the code reads; an FMU's outputs
    # without declared dependencies, with what a probe at the first communication point shows
    for note in [*dg.notes, *assumption_notes(dg)]:
        print(terminal_safe(f"  {note}"))
    return 0


def cmd_blocks(args) -> int:
    from cosim.engine.registry import block_types, close_matches

    types = block_types()
    if args.type is None:
        w = max(len(n) for n in types)
        for name, cls in types.items():
            doc = (cls.__doc__ or "").strip().splitlines()
            print(f"{name:<{w}}  {cls.kind:<10}  {doc[0] if doc else ''}")
        return 0
    cls = types.get(args.type)
    if cls is None:
        close = close_matches(args.type)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        _err(f"unknown block type '{args.type}'{hint}")
        return 1
    from cosim.describe import describe_block

    print(describe_block(args.type, cls))
    return 0


def cmd_graph(args) -> int:
    from cosim import api

    sc = api.load(args.scenario, args.set, allow_extends=args.allow_extends)
    from cosim.engine.diagram import build_diagram

    try:
        dg = build_diagram(sc)
    except CosimError:
        # an algebraic loop is worth drawing: draw with loops allowed
        sc.solver.loops.mode = "iterate"
        dg = build_diagram(sc)
    from cosim.describe import to_dot

    dot = to_dot(dg)
    if not args.output:
        sys.stdout.write(dot)
        return 0
    out = Path(args.output)
    fmt = out.suffix.lstrip(".").lower()
    if fmt in ("svg", "png", "pdf"):
        exe = shutil.which("dot")
        if exe is None:
            dot_path = out.with_suffix(".dot")
            dot_path.write_text(dot, encoding="utf-8")
            print(
                f"Graphviz 'dot' not found: wrote {dot_path} instead (install graphviz to "
                f"render {fmt.upper()})",
                file=sys.stderr,
            )
            return 0
        subprocess.run([exe, f"-T{fmt}", "-o", str(out)], input=dot.encode(), check=True)
    else:
        out.write_text(dot, encoding="utf-8")
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="cosim",
        description="teleop-cosim: co-simulation of bilateral teleoperation from YAML scenarios",
    )
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run a scenario and write results")
    p.add_argument("scenario")
    p.add_argument("--out", help="output folder (default runs/<scenario name>)")
    p.add_argument("--no-plots", action="store_true", help="do not write plots")
    add_set(p)
    p.set_defaults(fn=cmd_run)

    p = sub.add_parser("validate", help="check a scenario; exit 1 with every problem")
    p.add_argument("scenario")
    add_set(p)
    p.set_defaults(fn=cmd_validate)

    p = sub.add_parser("blocks", help="list block types, or describe one")
    p.add_argument("type", nargs="?")
    p.set_defaults(fn=cmd_blocks)

    p = sub.add_parser("graph", help="the wired diagram as Graphviz DOT (or SVG/PNG)")
    p.add_argument("scenario")
    p.add_argument("-o", "--output", help="file (.dot, or .svg/.png with Graphviz)")
    add_set(p)
    p.set_defaults(fn=cmd_graph)

    p = sub.add_parser("report", help="metrics of runs side by side, beside the paper's Table 3")
    p.add_argument("runs", nargs="+", help="run folders written by `cosim run --out`")
    p.add_argument("--no-paper", action="store_true", help="leave out the paper's columns")
    p.add_argument("--markdown", action="store_true", help="a markdown table")
    p.add_argument(
        "--rank", action="append", default=None, metavar="METRIC",
        help="rank the runs on this metric, best first, with its unit (repeatable; 'all': "
        "every metric with a better direction; the default for runs that are not the paper's)",
    )  # fmt: skip
    p.add_argument(
        "--plots",
        metavar="DIR",
        help="also overlay the signals all the runs recorded: DIR/BLOCK.PORT.png, DIR/index.md",
    )
    p.set_defaults(fn=cmd_report)

    p = sub.add_parser(
        "paper", help="run the flagship pair (proposed, conventional) and write one report"
    )
    p.add_argument("--out", default="runs/paper", help="folder for the runs and report.md")
    p.add_argument(
        "--set", action="append", default=[], metavar="BLOCK.PARAM=VALUE",
        help="override a parameter in both runs (repeatable), e.g. solver.stop=5",
    )  # fmt: skip
    p.set_defaults(fn=cmd_paper)

    p = sub.add_parser("sweep", help="many runs: a grid of parameters times noise seeds")
    p.add_argument("scenarios", nargs="+", help="scenario files (paired on the same seeds)")
    p.add_argument(
        "--grid", action="append", default=[], metavar="BLOCK.PARAM=V1,V2,...",
        help="a swept parameter (repeatable: the cartesian product)",
    )  # fmt: skip
    p.add_argument(
        "--zip", action="append", default=[], metavar="BLOCK.PARAM=V1,V2,...",
        help="parameters varied together (same number of values each)",
    )  # fmt: skip
    p.add_argument("--seeds", metavar="A:B", help="noise seeds A to B-1 (every noise block)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a Dask distributed scheduler")
    p.add_argument("--out", default="runs/sweep", help="folder for runs.csv, summary.csv, plots")
    p.add_argument(
        "--keep-signals", action="store_true", help="keep each run's folder (DIR/runs/KEY)"
    )
    p.add_argument("--allow-extends", action="append", default=None, metavar="DIR")
    p.add_argument(
        "--max-runs", type=int, default=None, metavar="N",
        help="refuse a sweep of more than N runs (default: 100000)",
    )  # fmt: skip
    p.set_defaults(fn=cmd_sweep)

    from cosim.cli_analysis import add_analysis_parsers

    add_analysis_parsers(sub)  # cosim transparency

    p = sub.add_parser("fmu", help="build or inspect FMUs")
    fsub = p.add_subparsers(dest="fmu_command", required=True)
    b = fsub.add_parser("build", help="compile a built-in plant FMU with gcc")
    b.add_argument("plant", nargs="?", default="robot2dof")
    b.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version")
    b.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PARAM=VALUE",
        help="parameter start value baked into the FMU (repeatable)",
    )
    b.add_argument("--out", help="folder to copy the FMU to (default: the build cache)")
    b.set_defaults(fn=cmd_fmu_build)
    i = fsub.add_parser("inspect", help="variables, FMI version and capabilities of an FMU")
    i.add_argument("fmu")
    i.set_defaults(fn=cmd_fmu_inspect)
    c = fsub.add_parser("compile", help="build a source FMU's binary for this platform (fmpy)")
    c.add_argument("fmu")
    c.add_argument("--out", help="FMU file to write (default: replace the given one)")
    c.set_defaults(fn=cmd_fmu_compile)
    p = sub.add_parser("cache", help="the build caches (FMUs, compiled runs): size, or clear")
    p.add_argument("--clear", action="store_true", help="delete the compiled runs' libraries")
    p.set_defaults(fn=cmd_cache)
    from cosim.ssp import add_ssp_parser

    add_ssp_parser(sub)  # cosim ssp export / import
    return ap


def cmd_sweep(args) -> int:
    """Plan (its size checked first, every point validated), run what is not done yet,
    summarise. Ctrl-C, SIGTERM and SIGHUP stop it at once with what finished kept (exit 1)."""
    from cosim import sweep as sw

    out = Path(args.out)
    not_a_run_folder(out, "--out")
    if args.workers is not None and args.workers < 1:
        raise CosimError(f"--workers {args.workers}: expected at least 1")
    max_runs = sw.MAX_RUNS if args.max_runs is None else args.max_runs
    if max_runs < 1:
        raise CosimError(f"--max-runs {max_runs}: expected at least 1")
    specs = sw.plan(
        args.scenarios,
        sw.parse_axes(args.grid, "--grid"),
        sw.parse_axes(args.zip, "--zip"),
        sw.parse_seeds(args.seeds),
        allow_extends=args.allow_extends or (),
        keep_signals=(out / "runs") if args.keep_signals else None,
        max_runs=max_runs,
    )
    bar = sw.progress_bar()

    def warn(message: str) -> None:
        if bar is not None:
            sys.stderr.write("\n")
        _err(f"warning: {message}")

    try:
        res = sw.execute(
            specs, out, workers=args.workers, scheduler=args.scheduler, progress=bar, warn=warn
        )
    finally:
        if bar is not None:
            sys.stderr.write("\n")
    failed = [r for r in res.rows if r["status"] == "failed"]
    ended = sum(r["status"] == "terminated" for r in res.rows)  # an FMU asked to stop
    missing = len(specs) - len(res.rows)  # not run: the sweep was interrupted
    print(
        terminal_safe(
            f"{len(specs)} runs: {res.ran} run now, {res.skipped} already complete, "
            f"{len(failed)} failed"
            + (f", {ended} terminated by an FMU" if ended else "")
            + (f", {missing} not run yet" if missing else "")
            + f"; {out / 'runs.csv'}, {out / 'summary.csv'}"
        )
    )
    for r in failed[:5]:
        _err(f"failed: {r['scenario']} {r['point']} seed {r['seed']}: {r.get('error')}")
    if res.interrupted:
        _err(f"error: {res.interrupted}: rerun the same command to finish the sweep")
        return 1
    return 1 if failed else 0


def cmd_cache(args) -> int:
    """Where the caches are, what they hold, and why the runs refuse one (others could write
    to it); ``--clear`` empties the compiled-run cache (every distinct diagram adds a library;
    the FMU cache is left alone), but not a refused one (exit 1: the fix comes first)."""
    from cosim.compiled.c_runner import cache_dir
    from fmus.build import cache_problem, default_cache_dir, refusal

    runs = cache_dir()
    for label, d in (("FMUs", default_cache_dir()), ("compiled runs", runs)):
        files = [f for f in d.rglob("*") if f.is_file()] if d.is_dir() else []
        if d != runs:  # $TELEOP_COSIM_CACHE holds both: count each once
            files = [f for f in files if runs not in f.parents]
        size = sum(f.stat().st_size for f in files)
        print(terminal_safe(f"{label:<14} {d}  {len(files)} files, {size / 1e6:.1f} MB"))
        if problem := d.exists() and cache_problem(d):
            print(terminal_safe(f"{'':<14} refused: {refusal(label[:-1], d, problem)}"))
    if args.clear:
        if runs.exists() and cache_problem(runs):
            _err(f"error: {runs} is not cleared: it is refused (see above)")
            return 1
        removed = 0
        if runs.is_dir():
            for f in runs.glob("run_*"):
                f.unlink(missing_ok=True)
                removed += 1
        print(terminal_safe(f"cleared {removed} files from {runs}"))
    return 0


def cmd_report(args) -> int:
    """The metrics table on stdout; with ``--plots DIR`` the shared signals overlaid (checked
    before anything is printed: a folder that is not a run, or no shared signal, is an error),
    and a line on stderr saying what was written, so stdout stays the table."""
    from cosim.results.report import plan_plots, report, write_overlay_plots

    dirs = [Path(d) for d in args.runs]
    if args.plots:
        not_a_run_folder(Path(args.plots), "--plots")
    plan = plan_plots(dirs) if args.plots else None
    text = report(dirs, paper=not args.no_paper, markdown=args.markdown, rank=args.rank)
    print(terminal_safe(text))
    if plan is not None:
        out = Path(args.plots)
        made = write_overlay_plots(plan, out)
        bad = [p.signal for p in made if p.error]
        _err(
            f"wrote {len(made) - len(bad)} figures of the shared signals to {out} "
            f"(list: {out / 'index.md'})"
        )
        if bad:
            _err(f"warning: could not draw {', '.join(bad)} (see {out / 'index.md'})")
    return 0


def cmd_paper(args) -> int:
    """The flagship pair (proposed, conventional) run into DIR/proposed, DIR/conventional and
    drawn in DIR/report.md (figures, metrics and their differences); exit 1 if a run failed."""
    from cosim.paper import run_paper

    out = Path(args.out)
    made = run_paper(out, overrides=args.set)
    for controller, folder in made.runs.items():
        print(terminal_safe(f"{controller}: {made.status[controller]}  results: {folder}"))
    print(terminal_safe(f"report: {made.report}"))
    return 0 if made.ok else 1


def cmd_fmu_build(args) -> int:
    from cosim.errors import FMUError
    from cosim.scenario.yamlio import load_yaml_text

    try:
        from fmus import build as fb
    except ImportError as e:  # pragma: no cover
        raise FMUError(f"built-in FMU sources missing: {e}") from None
    params = {}
    for s in args.set:  # each has an "=" (checked in main)
        k, v = s.split("=", 1)
        params[k.strip()] = load_yaml_text(v)
    if args.plant not in fb.list_plants():
        raise FMUError(f"unknown plant '{args.plant}'; available: {', '.join(fb.list_plants())}")
    try:
        r = fb.build(
            args.plant,
            fmi_version=args.fmi,
            params=params or None,
            out_dir=Path(args.out) if args.out else None,
        )
    except fb.CompilerNotFoundError as e:
        raise FMUError(str(e)) from None
    except (fb.FMUBuildError, fb.FMUParameterError, ValueError) as e:
        raise FMUError(f"build failed: {e}") from None
    print(f"{r.path}  ({'built' if r.rebuilt else 'cached'}, FMI {r.fmi_version}.0)")
    return 0


def cmd_fmu_inspect(args) -> int:
    from cosim.fmi.model import inspect_fmu

    print(terminal_safe(inspect_fmu(Path(args.fmu))))
    return 0


def cmd_fmu_compile(args) -> int:
    from cosim.fmi.model import compile_fmu

    out = compile_fmu(Path(args.fmu), Path(args.out) if args.out else None)
    print(terminal_safe(f"{out}  (binary built for this platform with fmpy)"))
    return 0


def _err(text: str) -> None:
    print(terminal_safe(text), file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    for s in getattr(args, "set", None) or []:
        if "=" not in s:  # a usage error in every subcommand
            _err(f"error: --set {s}: expected NAME=VALUE (e.g. --set plant.k=4)")
            return 2
    try:
        with ending_signals_raise():
            return args.fn(args)
    except CosimError as e:
        _err(f"error: {e}")
        return 1
    except OSError as e:  # an output folder or file that cannot be written
        name = f" {e.filename}" if getattr(e, "filename", None) else ""
        _err(f"error: cannot write{name}: {e.strerror or e}")
        return 1
    except subprocess.CalledProcessError as e:
        _err(f"error: {e.cmd[0]} failed with exit code {e.returncode}")
        return 1
    except RunSignal as e:
        _err(f"terminated by {e.name}" if e.signum != signal.SIGINT else "interrupted")
        return 1
    except KeyboardInterrupt:
        _err("interrupted")
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
