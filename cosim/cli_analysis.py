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
        help="a run of the scenario (one per scenario, in order) to estimate Z_t from",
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
    not_a_run_folder(Path(args.out), "--out")
    if args.from_run and len(args.from_run) != len(args.scenarios):
        raise CosimError(
            f"--from-run: give one run per scenario ({len(args.scenarios)} scenario(s), "
            f"{len(args.from_run)} run(s))"
        )
    for k, path in enumerate(args.scenarios if args.from_run else ()):
        run_of(Path(args.from_run[k]), path)
    results = []
    names = unique_names(args.scenarios)
    for k, path in enumerate(args.scenarios):
        dg = api.validate(api.load(path, args.set, allow_extends=args.allow_extends))
        r = tr.analyse(dg, names[k], band)
        if args.from_run:
            r.estimate = tr.estimate_from_run(dg, Path(args.from_run[k]), band)
            _, ezt, eze = r.estimate
            r.metrics.update(tr.metrics_of(ezt, eze, prefix="run_"))
            r.metrics.update(tr.agreement(r))
        results.append(r)
    out = Path(args.out)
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
