"""The analysis commands: ``cosim transparency`` (the two-port from the linearized diagram and
from runs)."""

from __future__ import annotations

from pathlib import Path

from cosim.cli_common import (
    add_set,
    band_arg,
    not_a_run_folder,
    run_of,
    terminal_safe,
    unique_names,
)
from cosim.errors import CosimError


def add_analysis_parsers(sub) -> None:
    """Register the analysis subcommands on ``sub`` (the ``cosim`` subparsers)."""
    p = sub.add_parser(
        "transparency",
        help="Z_t (what the operator feels) against Z_e, from the linearized diagram and runs",
    )
    p.add_argument("scenarios", nargs="+", help="scenarios with a transparency: section")
    p.add_argument(
        "--from-run",
        action="append",
        default=[],
        metavar="RUN_DIR",
        help="a run of the scenario (one per scenario, in order) to estimate Z_t from; "
        "with --from-env-run, H too",
    )
    p.add_argument(
        "--from-env-run",
        action="append",
        default=[],
        metavar="RUN_DIR",
        help="a run of the scenario excited at the environment instead (one per scenario, with "
        "--from-run): H from the two runs (H1 estimator, coherence reported)",
    )
    p.add_argument(
        "--simulate",
        action="store_true",
        help="run both experiments (excited at the operator, then at the environment) into "
        "OUT/runs/SCENARIO/{operator,environment} and estimate Z_t and H from them",
    )
    p.add_argument(
        "--band", metavar="F0:F1", type=band_arg, help="frequency band (Hz), e.g. 0.1:100"
    )
    p.add_argument(
        "--out", default="runs/transparency", help="folder for transparency.csv/.png/.json"
    )
    add_set(p)
    p.set_defaults(fn=cmd_transparency)


def cmd_transparency(args) -> int:
    """Z_t and Z_e of each scenario from its linearization (and from its run, with
    ``--from-run``): a table of the metrics, ``transparency.csv``, ``transparency.png`` (all
    scenarios on one figure) and ``transparency.json`` in ``--out``."""
    from cosim import api
    from cosim.analysis import transparency as tr
    from cosim.results.records import write_json

    band = args.band
    out = Path(args.out)
    not_a_run_folder(out, "--out")
    for opt, given in (("--from-run", args.from_run), ("--from-env-run", args.from_env_run)):
        if given and len(given) != len(args.scenarios):
            raise CosimError(
                f"{opt}: give one run per scenario ({len(args.scenarios)} scenario(s), "
                f"{len(given)} run(s))"
            )
    if args.from_env_run and not args.from_run:
        raise CosimError("--from-env-run: give the operator-excited runs too (--from-run)")
    if args.simulate and args.from_run:
        raise CosimError("--simulate runs the experiments itself: leave out --from-run")
    for k, path in enumerate(args.scenarios if args.from_run else ()):
        run_of(Path(args.from_run[k]), path)
        if args.from_env_run:
            run_of(Path(args.from_env_run[k]), path)
    results = []
    names = unique_names(args.scenarios)
    for k, path in enumerate(args.scenarios):
        sc = api.load(path, args.set, allow_extends=args.allow_extends)
        dg = api.validate(sc)
        try:
            r = tr.analyse(dg, names[k], band)
        except LinearizationError as e:
            if not (args.from_run or args.simulate):
                raise
            r = tr.without_model(dg, names[k], str(e))
        run_op = Path(args.from_run[k]) if args.from_run else None
        run_env = Path(args.from_env_run[k]) if args.from_env_run else None
        dg_op = dg_env = dg
        if args.simulate:
            run_op, run_env, dg_op, dg_env = _simulate(api, sc, out, names[k])
        if run_op is not None:
            r.estimate = tr.estimate_from_run(dg_op, run_op, band)
            _, ezt, eze = r.estimate
            r.metrics.update(tr.metrics_of(ezt, eze, prefix="run_"))
            if len(r.freqs):
                r.metrics.update(tr.agreement(r))
        if run_op is not None and run_env is not None:
            est = es.estimate_h(dg_op, run_op, dg_env, run_env, band)
            r.run_h = est
            r.twoport.update(twoport.summary(est.freqs[est.kept], est.H[est.kept], "run_"))
            r.metrics["run_h_points_kept"] = float(est.kept.sum())
        results.append(r)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CosimError(f"cannot write {out}: {e.strerror or e}") from None
    tr.write_table(results, out / "transparency.csv")
    tr.plot(results, out / "transparency.png")
    write_json(out / "transparency.json", {r.name: r.metrics for r in results})
    keys = sorted({k for r in results for k in r.metrics})
    w = max(len(r.name) for r in results)
    print(terminal_safe(f"{'scenario':<{w}}  " + "  ".join(keys)))
    for r in results:
        cells = [f"{r.metrics[k]:.4g}" if k in r.metrics else "-" for k in keys]
        print(
            terminal_safe(
                f"{r.name:<{w}}  " + "  ".join(f"{c:>{len(k)}}" for c, k in zip(cells, keys))
            )
        )
    print(terminal_safe(f"wrote {out / 'transparency.csv'}, transparency.png, transparency.json"))
    return 0
