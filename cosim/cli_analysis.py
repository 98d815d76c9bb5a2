"""The analysis commands: ``cosim transparency`` (the two-port from the linearized diagram and
from runs) and ``cosim stability`` (stability and passivity boundaries, Z-width)."""

from __future__ import annotations

import sys
from pathlib import Path

from cosim.cli_common import (
    add_set,
    band_arg,
    not_a_run_folder,
    terminal_safe,
    unique_names,
)
from cosim.errors import CosimError, ScenarioError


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
    add_stability_parser(sub)  # cosim stability


def _simulate(api, sc, out: Path, name: str) -> tuple[Path, Path, object, object]:
    """Run the two experiments of :func:`cosim.analysis.estimate.experiments`."""
    from cosim.analysis import estimate as es

    sc_op, sc_env = es.experiments(sc)
    runs = out / "runs" / name.replace("/", "_")
    dirs = []
    for sub, s in (("operator", sc_op), ("environment", sc_env)):
        res = api.run(s, out_dir=runs / sub, plots=False)
        if res.status != "complete":
            raise CosimError(
                f"--simulate: {name}, the experiment excited at the {sub}: "
                f"{res.run.get('error', res.status)} (the run's folder: {runs / sub})"
            )
        dirs.append(runs / sub)
    return dirs[0], dirs[1], api.validate(sc_op), api.validate(sc_env)


def _table(rows: list[tuple[str, dict]]) -> None:
    keys = sorted({k for _, d in rows for k in d})
    if not keys:
        return
    w = max(len(n) for n, _ in rows)
    print(terminal_safe(f"{'scenario':<{w}}  " + "  ".join(keys)))
    for name, d in rows:
        # "-": not computed for that scenario; "none": no frequency of the band fails
        cells = ["-" if k not in d else "none" if d[k] is None else f"{d[k]:.4g}" for k in keys]
        print(
            terminal_safe(
                f"{name:<{w}}  " + "  ".join(f"{c:>{len(k)}}" for c, k in zip(cells, keys))
            )
        )


def cmd_transparency(args) -> int:
    """Z_t and Z_e of each scenario from its linearization (and from its run, with
    ``--from-run``), the two-port's absolute stability and passivity, and H estimated from two
    runs (``--from-run`` with ``--from-env-run``, or ``--simulate``): tables of the metrics and
    the two-port's summary, ``transparency.csv``, ``transparency.png`` (all scenarios on one
    figure), ``twoport.png``, ``transparency.json`` (and ``transparency_run.csv``) in
    ``--out``. A scenario the model refuses (a sampled controller in the loop) is estimated
    from runs alone, with the reason noted; without runs its refusal is the error."""
    from cosim import api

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
    results = []
    refused: list[tuple[str, str]] = []
    names = unique_names(args.scenarios)
    for k, path in enumerate(args.scenarios):
        dg = None
        try:
            sc = api.load(path, args.set, allow_extends=args.allow_extends)
            dg = api.validate(sc)
            results.append(_transparency_of(api, args, k, path, names[k], sc, dg, out))
        except CosimError as e:
            if len(args.scenarios) == 1:  # one scenario: its refusal is the error
                if isinstance(e, ScenarioError):
                    raise
                raise CosimError(refusal(path, dg, e)) from None
            refused.append((path, refusal(path, dg, e)))
    if results:
        _write_transparency(results, out)
    for _, why in refused:
        print(terminal_safe(f"refused: {why}"), file=sys.stderr)
    if refused:
        print(terminal_safe(f"error: {len(refused)} of {len(args.scenarios)} scenario(s) "
                            "refused (above); the others' results are written"
                            if results else "error: every scenario refused (above)"),
              file=sys.stderr)  # fmt: skip
        return 1
    return 0


def refusal(path: str, dg, e: Exception) -> str:
    """``e``'s message beginning with the scenario file, and the line of the block it names
    (``block 'pc'``) where the diagram knows it."""
    import re

    msg = str(e)
    m = re.search(r"block '([^']+)'", msg)
    loc = None
    if m and dg is not None and m.group(1) in getattr(dg, "nodes", {}):
        loc = dg.nodes[m.group(1)].loc
    if loc is not None and getattr(loc, "line", 0):
        head = f"{loc.file}:{loc.line}"
        if Path(str(loc.file)).resolve() != Path(path).resolve():  # the block from an extends
            head = f"{path}: {head} (via extends)"
        return msg if msg.startswith(head) else f"{head}: {msg}"
    if msg.startswith(str(path)) or isinstance(e, ScenarioError):
        return msg  # a scenario's own problems name their file and line already
    return f"{path}: {msg}"


def _set_notes(args, dg) -> list[str]:
    """A note for each ``--set BLOCK.initial...`` that the transparency section's ``initial``
    overrides at the operating point (the section's wins: it is the point analysed)."""
    spec = dg.scenario.transparency
    notes = []
    for item in args.set or []:
        key = item.partition("=")[0].strip()
        parts = key.split(".")
        block = parts[1] if parts[0] == "blocks" and len(parts) > 2 else parts[0]
        rest = parts[2:] if parts[0] == "blocks" else parts[1:]
        if spec is not None and rest[:1] == ["initial"] and block in spec.initial:
            notes.append(
                f"--set {key}: the operating point takes transparency.initial.{block} "
                f"({spec.initial[block]}) instead (the section's point wins; to move it, "
                f"--set transparency.initial.{block}.{'.'.join(rest[1:]) or 'q'}=...)"
            )
    return notes


def _unstable_note(dg) -> str:
    """A note where the model's closed loop is unstable at the operating point: its Z_t is a
    formal frequency response, not one a run can measure."""
    from cosim.analysis import zwidth as zw
    from cosim.analysis.linearize import LinearizationError
    from cosim.analysis.stability import NoStepMap, StabilityError

    try:
        try:
            v = zw.evaluate(dg, twoport=False).verdict
        except NoStepMap:
            v = zw.evaluate(dg, delay_model="zoh", twoport=False).verdict
    except (LinearizationError, StabilityError):
        return ""
    if v.stable is False:
        return (
            f"the model's closed loop is unstable at the operating point ({v.unstable_roots} "
            f"root(s) right of the axis, {v.method}): its Z_t is a formal frequency response, "
            "not one a run can measure (a run grows or settles into a limit cycle; see cosim "
            "stability)"
        )
    return ""


def _transparency_of(api, args, k: int, path: str, name: str, sc, dg, out: Path):
    """One scenario's :class:`~cosim.analysis.transparency.Transparency`, runs included."""
    from cosim.analysis import estimate as es
    from cosim.analysis import transparency as tr
    from cosim.analysis import twoport
    from cosim.analysis.linearize import LinearizationError

    band = args.band
    run_op = Path(args.from_run[k]) if args.from_run else None
    run_env = Path(args.from_env_run[k]) if args.from_env_run else None
    if run_op is not None:
        same_run(run_op, path, "--from-run")
        es.check_run(sc, dg, run_op, "operator")
    if run_env is not None:
        same_run(run_env, path, "--from-env-run")
        if run_env.resolve() == run_op.resolve():
            raise CosimError(
                f"--from-run and --from-env-run are the same folder ({run_op}): H needs the "
                "run excited at the operator and the one excited at the environment"
            )
        es.check_run(sc, dg, run_env, "environment")
    try:
        r = tr.analyse(dg, name, band)
    except LinearizationError as e:
        if not (args.from_run or args.simulate):
            raise
        r = tr.without_model(dg, name, refusal(path, dg, e))
    else:
        note = _unstable_note(dg)
        if note:
            r.notes.append(note)
    r.notes += _set_notes(args, dg)
    dg_op = dg_env = dg
    if args.simulate:
        run_op, run_env, dg_op, dg_env = _simulate(api, sc, out, name)
    if run_op is not None:
        r.estimate = tr.estimate_from_run(dg_op, run_op, band, r.notes)
        _, ezt, eze = r.estimate
        r.metrics.update(tr.metrics_of(ezt, eze, prefix="run_", notes=r.notes))
        if len(r.freqs):
            r.metrics.update(tr.agreement(r))
    if run_op is not None and run_env is not None:
        est = es.estimate_h(dg_op, run_op, dg_env, run_env, band, notes=r.notes)
        r.run_h = est
        r.twoport.update(
            twoport.summary(est.freqs[est.kept], est.H[est.kept], "run_", r.llewellyn_signs)
        )
        r.metrics["run_h_points_kept"] = float(est.kept.sum())
    r.notes = list(dict.fromkeys(r.notes))
    return r


def same_run(run_dir: Path, scenario: str, opt: str) -> None:
    """``run_dir`` is a run (``run.json``) of ``scenario``, the paths compared resolved: the
    recorded path resolved from here, or (a run made from another folder) a relative one that
    the scenario's resolved path ends with; the content is compared by
    :func:`cosim.analysis.estimate.check_run`."""
    from cosim.results.rundir import read_run_json

    run = read_run_json(run_dir / "run.json")
    if run is None or "scenario" not in run:
        raise CosimError(
            f"{opt} {run_dir}: not a run folder (no readable run.json); give the --out folder "
            "of `cosim run`"
        )
    recorded = Path(str(run["scenario"]))
    want = Path(scenario).resolve()
    if recorded.resolve() == want:
        return
    if not recorded.is_absolute() and want.parts[-len(recorded.parts) :] == recorded.parts:
        return  # made from another folder: the content check decides
    raise CosimError(
        f"{opt} {run_dir} is a run of {recorded}, not of {scenario}: give the runs in the "
        "scenarios' order"
    )


def _write_transparency(results: list, out: Path) -> None:
    """The files and tables of ``cosim transparency`` for the scenarios analysed."""
    from cosim.analysis import estimate as es
    from cosim.analysis import transparency as tr
    from cosim.analysis import twoport
    from cosim.results.records import write_json

    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CosimError(f"cannot write {out}: {e.strerror or e}") from None
    tr.write_table(results, out / "transparency.csv")
    tr.plot(results, out / "transparency.png")
    series = [(r.name, r.freqs, r.H) for r in results if r.H is not None]
    series += [
        (f"{r.name} (run)", r.run_h.freqs[r.run_h.kept], r.run_h.H[r.run_h.kept])
        for r in results
        if r.run_h is not None
    ]
    written = ["transparency.csv", "transparency.png", "transparency.json"]
    if series:
        twoport.plot(series, out / "twoport.png")
        written.append("twoport.png")
    if any(r.run_h is not None for r in results):
        es.write_table(
            [(r.name, r.run_h) for r in results if r.run_h is not None],
            out / "transparency_run.csv",
            signs={r.name: r.llewellyn_signs for r in results},
        )
        written.append("transparency_run.csv")
    write_json(out / "transparency.json", {r.name: tr.json_of(r) for r in results})
    _table([(r.name, r.metrics) for r in results])
    if any(r.twoport for r in results):
        print(terminal_safe("two-port: minimum over the band; first frequency that fails (Hz)"))
        _table([(r.name, r.twoport) for r in results])
    for r in results:
        for note in r.notes:
            print(terminal_safe(f"note: {r.name}: {note}"))
    print(terminal_safe(f"wrote {out}: {', '.join(written)}"))


# -- cosim stability ---------------------------------------------------------------------------
def _range_arg(text: str) -> tuple[float, float]:
    """``--range LO:HI``; an argparse type (a bad one is a usage error)."""
    import argparse
    import math

    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO:HI, e.g. 100:1e6, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise argparse.ArgumentTypeError(f"expected finite LO < HI, got {text!r}")
    return lo, hi


def _zwidth_arg(text: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """``--zwidth K0:K1,B0:B1`` (N/m, N s/m): 0 < K0 < K1 (log axis), 0 <= B0 < B1."""
    import argparse

    try:
        k, b = text.split(",")
        K, B = _range_arg(k), _range_arg(b)
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(
            f"expected K0:K1,B0:B1 (N/m, N s/m), e.g. 100:1e6,0:50, got {text!r}"
        ) from None
    if K[0] <= 0 or B[0] < 0:
        raise argparse.ArgumentTypeError(f"expected 0 < K0 (a log axis) and 0 <= B0, got {text!r}")
    return K, B


def _points_arg(text: str) -> tuple[int, int]:
    import argparse

    try:
        nk, nb = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NKxNB, e.g. 20x10, got {text!r}") from None
    if not (2 <= nk <= 200 and 2 <= nb <= 200):
        raise argparse.ArgumentTypeError(f"expected 2 to 200 points per axis, got {text!r}")
    return nk, nb


def add_stability_parser(sub) -> None:
    """``cosim stability``: the stability and passivity boundaries along a parameter, and the
    Z-width region."""
    p = sub.add_parser(
        "stability",
        help="where the linearized closed loop, delays included, loses stability (as the "
        "engine steps it, and in continuous time) and passivity along a parameter; the "
        "Z-width region of walls rendered stably and passively",
    )
    p.add_argument("scenarios", nargs="+", help="scenarios (a transparency: section gives the "
                   "operating point and the passivity tests)")  # fmt: skip
    p.add_argument(
        "--param",
        metavar="BLOCK.PARAM[,BLOCK.PARAM...]",
        help="the parameter searched (several, comma-separated, are set to the same value: "
        "forward.delay,backward.delay)",
    )
    p.add_argument(
        "--range",
        metavar="LO:HI",
        type=_range_arg,
        help="the range searched (default: the current value times 1e-4 to 1e4; log-spaced "
        "scan where LO > 0)",
    )
    p.add_argument(
        "--direction",
        choices=("up", "down"),
        default="up",
        help="up (default): the boundary is the smallest value above which the loop is "
        "unstable; down: the largest value below which it is",
    )
    p.add_argument(
        "--delay-model",
        choices=("sampled", "zoh", "exact"),
        default=None,
        help="the model decided on: the engine's own step map (sampled, the default: RK4 of "
        "h, the channels as shift registers: what a run computes; the continuous zoh model's "
        "boundary is reported beside it; by default zoh where the step map cannot be built), the "
        "continuous loop with each packet's hold exp(-sT) (1 - exp(-sh))/(sh) (zoh), or "
        "exp(-sT) alone (exact)",
    )
    p.add_argument(
        "--zwidth",
        metavar="K0:K1,B0:B1",
        type=_zwidth_arg,
        help="grid the environment's stiffness (N/m, log) and damping (N s/m): zwidth.png",
    )
    p.add_argument(
        "--zwidth-params",
        default="wall.k,wall.b",
        metavar="K_PARAM,B_PARAM",
        help="the stiffness and damping parameters of the grid (default wall.k,wall.b)",
    )
    p.add_argument(
        "--zwidth-points",
        default=(16, 9),
        type=_points_arg,
        metavar="NKxNB",
        help="grid points along K and B (default 16x9)",
    )
    p.add_argument("--out", default="runs/stability", help="folder for stability.json, zwidth.png")
    add_set(p)
    p.set_defaults(fn=cmd_stability)


def _stability_of(api, path: str, args, name: str) -> dict:
    """One scenario's entry of stability.json."""
    from cosim.analysis import zwidth as zw

    def build(values: dict[str, float]):
        sets = list(args.set) + [f"{k}={v!r}" for k, v in values.items()]
        return api.validate(api.load(path, sets, allow_extends=args.allow_extends))

    from cosim.analysis.linearize import LinearizationError
    from cosim.analysis.stability import DEFAULT_DECADES, NoStepMap, StabilityError

    dg0 = build({})
    model, why = args.delay_model or "sampled", ""
    if args.delay_model is None:  # the default: the step map where it can be built
        try:
            zw.evaluate(dg0, delay_model=model, twoport=False)
        except NoStepMap as e:  # the held continuous model instead, said so
            model, why = "zoh", f"the engine's step map cannot be built here: {e}; decided on zoh"
        except (LinearizationError, StabilityError):
            pass  # refused below, with the reason
    ev = zw.Evaluator(build, delay_model=model)
    here = ev({}, twoport=True)
    if here.verdict.method == "none":  # the model refused at the scenario's own values
        why = CosimError(f"no linear model to test: {here.verdict.note}")
        raise CosimError(refusal(path, dg0, why))
    out: dict = {"scenario": path, "delay_model": model, "nominal": here.as_dict()}
    if why:
        out["delay_model_note"] = why
    if args.param:
        params = [q.strip() for q in args.param.split(",") if q.strip()]
        current = [zw.parameter_value(dg0, q) for q in params]
        if args.range is not None:
            lo, hi = args.range
        elif current[0] > 0:
            lo, hi = current[0] * 10**-DEFAULT_DECADES, current[0] * 10**DEFAULT_DECADES
        else:
            raise CosimError(
                f"--param {params[0]} is {current[0]:g}: give --range LO:HI (the default range, "
                f"1e-{DEFAULT_DECADES:g} to 1e{DEFAULT_DECADES:g} times the current value, needs "
                "a positive value)"
            )

        res = zw.boundaries(_OneParam(ev, params), ",".join(params), lo, hi,
                            direction=args.direction)  # fmt: skip
        out.update({"param": ",".join(params), "current": current[0], **res})
    if args.zwidth is not None:
        import numpy as np

        (k0, k1), (b0, b1) = args.zwidth
        nk, nb = args.zwidth_points
        kp, bp = (q.strip() for q in args.zwidth_params.split(","))
        nominal = (zw.parameter_value(dg0, kp), zw.parameter_value(dg0, bp))
        Ks, Bs = np.geomspace(k0, k1, nk), np.linspace(b0, b1, nb)
        out["zwidth_result"] = zw.zwidth(ev, name, (kp, bp), Ks, Bs, nominal)
    return out


class _OneParam:
    """A one-parameter view of an evaluator: ``({name: v}) -> Point`` with ``v`` set on every
    parameter of the list (``name`` their comma-joined list)."""

    def __init__(self, ev, params: list[str]):
        self.ev, self.params = ev, params
        self.delay_model = ev.delay_model

    def __call__(self, values: dict[str, float], twoport: bool = False):
        (v,) = values.values()
        return self.ev({q: v for q in self.params}, twoport)

    @property
    def no_step_map(self) -> dict[tuple, str]:
        name = ",".join(self.params)
        return {((name, dict(k)[self.params[0]]),): why for k, why in self.ev.no_step_map.items()
                if self.params[0] in dict(k)}  # fmt: skip

    def held(self) -> _OneParam:
        return _OneParam(self.ev.held(), self.params)


def cmd_stability(args) -> int:
    """The stability (and passivity) boundary of each scenario along ``--param``:
    ``stability.json`` (one scenario: its entry; several: ``{"scenarios": {name: entry}}``), a
    table, and with ``--zwidth`` the region plot ``zwidth.png``."""
    from cosim import api
    from cosim.analysis import zwidth as zw
    from cosim.results.records import write_json

    if not args.param and args.zwidth is None:
        raise CosimError("cosim stability: give --param BLOCK.PARAM, --zwidth K0:K1,B0:B1, or both")
    if len([q for q in args.zwidth_params.split(",") if q.strip()]) != 2:
        raise CosimError(f"--zwidth-params {args.zwidth_params!r}: expected K_PARAM,B_PARAM")
    out = Path(args.out)
    not_a_run_folder(out, "--out")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CosimError(f"cannot write {out}: {e.strerror or e}") from None
    names = unique_names(args.scenarios)
    entries: dict[str, dict] = {}
    regions = []
    refused: list[str] = []
    for name, path in zip(names, args.scenarios):
        try:
            entry = _stability_of(api, path, args, name)
        except CosimError as e:  # a batch goes on: the refusals are listed at the end
            if len(names) == 1:
                if isinstance(e, ScenarioError):
                    raise
                raise CosimError(refusal(path, None, e)) from None
            refused.append(refusal(path, None, e))
            continue
        if "zwidth_result" in entry:
            z = entry.pop("zwidth_result")
            regions.append(z)
            entry["zwidth"] = z.as_dict()
        entries[name] = entry
        doc = entries[names[0]] if len(names) == 1 else {"scenarios": entries}
        write_json(out / "stability.json", doc)  # after each scenario: an interrupt keeps them
    names = [n for n in names if n in entries]
    if regions:
        models = {entries[n]["delay_model"] for n in names}
        zw.plot(regions, out / "zwidth.png", models.pop() if len(models) == 1 else "mixed")

    def num(v) -> str:
        return "none" if v is None else f"{v:.6g}"

    w = max([len(n) for n in names] + [8])
    # boundary: the model's (delay_model: sampled, the step map a run computes); continuous:
    # the continuous-time loop's (zoh), where the model is the step map
    head = "model  stable  port-passive  two-port-passive  param  current  boundary  "
    head += "continuous-boundary  passivity-boundary"
    print(terminal_safe(f"{'scenario':<{w}}  {head}"))
    for name in names:
        e = entries[name]
        nom = e["nominal"]
        model = e["delay_model"]
        if e.get("boundary", {}).get("model", model) != model:
            model += f" (search: {e['boundary']['model']})"
        cells = [model, str(nom["stable"]), str(nom["port_passive"]),
                 str(nom["twoport_passive"])]  # fmt: skip
        if "boundary" in e:
            cont = e.get("continuous_boundary", {}).get("value", e["boundary"]["value"])
            cells += [e["param"], num(e["current"]), num(e["boundary"]["value"]), num(cont),
                      num(e["passivity_boundary"]["value"])]  # fmt: skip
        print(terminal_safe(f"{name:<{w}}  " + "  ".join(cells)))
        if e.get("delay_model_note"):
            print(terminal_safe(f"  model: {e['delay_model_note']}"))
        if e.get("boundary", {}).get("model_note"):
            print(terminal_safe(f"  boundary model: {e['boundary']['model_note']}"))
        if e.get("boundary", {}).get("reading"):
            print(terminal_safe(f"  boundary: {e['boundary']['reading']}"))
        for key in ("boundary", "continuous_boundary", "passivity_boundary"):
            note = e.get(key, {}).get("note")
            if note:
                print(terminal_safe(f"  {key}: {note}"))
        if nom["note"]:
            print(terminal_safe(f"  nominal: {nom['note']}"))
    if entries:
        print(
            terminal_safe(f"wrote {out / 'stability.json'}" + (", zwidth.png" if regions else ""))
        )
    for why in refused:
        print(terminal_safe(f"refused: {why}"), file=sys.stderr)
    if refused:
        print(f"error: {len(refused)} of {len(args.scenarios)} scenario(s) refused (above)",
              file=sys.stderr)  # fmt: skip
        return 1
    return 0
