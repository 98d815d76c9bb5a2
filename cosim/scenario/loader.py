"""Scenario files: load (with ``extends``), override, and parse into a checked description.

A scenario is a YAML mapping::

    description: free text
    extends: base.yaml            # or a list; paths relative to this file
    blocks:
      plant: {type: mass_spring_damper, params: {m: 1, k: 4}, initial: {q: 1}}
      ctrl:  {type: pd_controller, params: {Kp: 10}}
    connections:
      - {from: plant.q, to: ctrl.q}
      - ctrl.f -> plant.f                      # short form
      - {from: plant.q[0], to: x.u, delayed: true, initial: [0]}
    solver: {step: 0.001, stop: 5, algorithm: gauss-seidel, record_every: 1,
             loops: {mode: error, method: newton, tolerance: 1e-10, max_iterations: 50}}
    record: all                                # or a list of signals
    metrics:
      rmse_q: {rmse: [plant.q, ref.y]}         # also max_abs: [a, b]
    plots:
      position: {signals: [plant.q, ref.y], error: true, title: ..., ylabel: ...}

``extends`` is merged first (:mod:`cosim.scenario.extends`), then ``--set`` overrides apply,
then the tree is parsed into a :class:`cosim.engine.spec.Scenario`, every problem collected
with its file and line.

An FMU block (``fmu``, ``fmu_model_exchange``) loads native code from its ``path``: one that
resolves (relative to the scenario's folder, symlinks followed) outside the folders the
scenario may extend from (its own folder, the shipped ``scenarios/``, ``--allow-extends``) is
not refused but noted in ``Scenario.notes``, which ``cosim validate`` prints.
"""

from __future__ import annotations

import math
import os
import re
import reprlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.engine.block import Param, ParamValueError, coerce_param
from cosim.engine.spec import (
    ALGORITHMS,
    COUPLINGS,
    ENGINES,
    ISOLATIONS,
    MAX_OUTPUT_BYTES,
    BlockSpec,
    ConnectionSpec,
    Scenario,
    SolverSpec,
)
from cosim.errors import Location, Problem, ScenarioError
from cosim.scenario.checks import is_number, signal_ref, unknown_keys
from cosim.scenario.extends import extends_roots, load_raw, load_raw_text
from cosim.scenario.outputs import parse_metrics, parse_plots, parse_record, parse_transparency
from cosim.scenario.overrides import apply_overrides
from cosim.scenario.yamlio import YList, YMap, tree_size_problem, where, ymap

TOP_KEYS = (
    "description",
    "extends",
    "blocks",
    "connections",
    "solver",
    "record",
    "metrics",
    "plots",
    "transparency",
)
BLOCK_KEYS = ("type", "params", "initial", "sample_time", "description")
CONNECTION_KEYS = ("from", "to", "delayed", "initial")
SOLVER_KEYS = (
    "step",
    "stop",
    "start",
    "algorithm",
    "engine",
    "coupling",
    "record_every",
    "loops",
    "max_output_bytes",
    "isolation",
    "fmu_timeout",
    "tolerance",
    "real_time",
    "real_time_priority",
)
LOOP_KEYS = ("mode", "method", "tolerance", "max_iterations", "relaxation")


# --------------------------------------------------------------------------------------------
# parsing


def parse(raw: YMap, path: Path | None = None) -> Scenario:
    """Check the structure of a merged scenario tree; raise :class:`ScenarioError` with every
    problem found. Block types, ports and sizes are checked later by the diagram builder."""
    problems: list[Problem] = []
    fname = str(path) if path else "<scenario>"
    if not isinstance(raw, YMap):
        raise ScenarioError([Problem("structure", "a scenario must be a mapping", Location(fname))])
    too_big = tree_size_problem(raw, "the scenario", raw.loc)  # after --set, or made in Python
    if too_big is not None:
        raise ScenarioError([too_big])
    unknown_keys(raw, TOP_KEYS, "the scenario", problems)

    desc = raw.get("description", "")
    if not isinstance(desc, str):
        problems.append(Problem("structure", "description must be text", raw.where("description")))
        desc = ""

    blocks: dict[str, BlockSpec] = {}
    bnode = raw.get("blocks")
    if bnode is None or (isinstance(bnode, dict) and not bnode):
        problems.append(
            Problem(
                "structure",
                "the scenario has no blocks: add a 'blocks:' mapping "
                "of name -> {type: ..., params: ...}",
                raw.where("blocks"),
            )
        )
    elif not isinstance(bnode, YMap):
        problems.append(
            Problem("structure", "'blocks' must be a mapping of name -> block", raw.where("blocks"))
        )
    else:
        for name, spec in bnode.items():
            loc = bnode.where(name)
            if not isinstance(name, str) or not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name):
                problems.append(
                    Problem(
                        "block-name",
                        f"block name {name!r} must be an identifier (letters, digits, _)",
                        loc,
                    )
                )
                continue
            if isinstance(spec, str):
                spec = ymap({"type": spec}, loc)
            if not isinstance(spec, YMap):
                problems.append(
                    Problem("structure", f"block '{name}' must be a mapping with a 'type'", loc)
                )
                continue
            unknown_keys(spec, BLOCK_KEYS, f"block '{name}'", problems)
            btype = spec.get("type")
            if not isinstance(btype, str):
                problems.append(
                    Problem(
                        "structure",
                        f"block '{name}' needs 'type: <block type>' (see `cosim blocks`)",
                        spec.where("type"),
                    )
                )
                continue
            params = spec.get("params") or ymap({}, loc)
            initial = spec.get("initial") or ymap({}, loc)
            ok = True
            for sec_name, sec in (("params", params), ("initial", initial)):
                if not isinstance(sec, dict):
                    problems.append(
                        Problem(
                            "structure",
                            f"block '{name}': '{sec_name}' must be a mapping",
                            spec.where(sec_name),
                        )
                    )
                    ok = False
            ts = spec.get("sample_time")  # s: whole multiples of the step (engine.rates)
            if ts is not None and not (is_number(ts) and math.isfinite(ts) and ts > 0):
                msg = f"block '{name}': 'sample_time' must be a positive number of seconds"
                problems.append(
                    Problem("structure", f"{msg}, got {ts!r}", spec.where("sample_time"))
                )
                ts = None  # the block stays (its wiring is checked), without the key
            if not ok:
                continue
            blocks[name] = BlockSpec(
                name,
                btype,
                dict(params),
                dict(initial),
                spec.where("type"),
                {k: where(params, k) if isinstance(params, YMap) else loc for k in params},
                {k: where(initial, k) if isinstance(initial, YMap) else loc for k in initial},
                None if ts is None else float(ts),
                spec.where("sample_time") if ts is not None else None,
            )

    connections = _parse_connections(raw, problems)
    solver = _parse_solver(raw, problems)
    record = parse_record(raw, problems)
    metrics = parse_metrics(raw, problems)
    plots = parse_plots(raw, problems)
    transparency = parse_transparency(raw, problems)
    sc = Scenario(
        path, raw, desc, blocks, connections, solver, record, metrics, plots, transparency
    )
    sc.notes = fmu_notes(sc) + sample_notes(sc)
    if "solver" in raw and isinstance(raw["solver"], YMap) and "stop" in raw["solver"]:
        _check_windows(sc, problems)  # times the file gives (an FMU's come later: api)
    if solver.tolerance is not None:  # the default of every co-simulation FMU's tolerance
        for bs in blocks.values():
            if bs.type == "fmu" and isinstance(bs.params, dict):
                bs.params.setdefault("tolerance", solver.tolerance)
    if problems:
        # report the blocks' and wiring's problems too, all at once
        from cosim.engine.diagram import build_diagram

        sc.solver.loops.mode = "iterate"  # a loop is not a problem while others are fixed
        try:
            build_diagram(sc)
        except ScenarioError as e:
            problems.extend(p for p in e.problems if p not in problems)
        raise ScenarioError(problems)
    return sc


def _parse_connections(raw: YMap, problems: list[Problem]) -> list[ConnectionSpec]:
    node = raw.get("connections")
    if node is None:
        return []
    if not isinstance(node, YList):
        problems.append(
            Problem("structure", "'connections' must be a list", raw.where("connections"))
        )
        return []
    out = []
    for i, c in enumerate(node):
        loc = node.where(i)
        if isinstance(c, str):
            if "->" not in c:
                problems.append(
                    Problem(
                        "connection",
                        f"connection {c!r}: expected "
                        "'from.port -> to.port' or {from: ..., to: ...}",
                        loc,
                    )
                )
                continue
            a, b = c.split("->", 1)
            c = ymap({"from": a.strip(), "to": b.strip()}, loc)
        if not isinstance(c, dict):
            problems.append(
                Problem(
                    "connection",
                    "a connection must be 'a.y -> b.u' or a mapping with 'from' and 'to'",
                    loc,
                )
            )
            continue
        if isinstance(c, YMap):
            unknown_keys(c, CONNECTION_KEYS, "a connection", problems)
        if "from" not in c or "to" not in c:
            problems.append(Problem("connection", "a connection needs both 'from' and 'to'", loc))
            continue
        if c["from"] is None:
            continue  # a removal that matched nothing in a base file
        src = signal_ref(c["from"], loc, "'from'", problems)
        dst = signal_ref(c["to"], loc, "'to'", problems)
        delayed = c.get("delayed", False)
        if not isinstance(delayed, bool):
            problems.append(Problem("connection", "'delayed' must be true or false", loc))
            delayed = False
        init = c.get("initial", 0.0)
        values = init if isinstance(init, list) else [init]
        if not all(is_number(v) and math.isfinite(v) for v in values):
            problems.append(
                Problem(
                    "connection",
                    f"'initial' must be a finite number or a list of finite numbers, got "
                    f"{reprlib.repr(init)}",
                    loc,
                )
            )
            init = 0.0
        if "initial" in c and not delayed:
            problems.append(
                Problem(
                    "connection",
                    "'initial' only applies to a delayed connection: "
                    "add 'delayed: true' or remove 'initial'",
                    loc,
                )
            )
        if src and dst:
            out.append(ConnectionSpec(src, dst, delayed, init, loc))
    return out


def _has_fmu(raw: YMap) -> bool:
    """Whether a block is an FMU (whose DefaultExperiment may give the solver's times)."""
    blocks = raw.get("blocks")
    return isinstance(blocks, dict) and any(
        isinstance(b, dict) and b.get("type") in ("fmu", "fmu_model_exchange")
        for b in blocks.values()
    )


@dataclass(frozen=True)
class Setting:
    """One setting of ``solver:`` (or ``solver.loops:``): a parameter declaration, coerced
    and checked as a block's parameter is (:func:`cosim.engine.block.coerce_param`: ``float``
    is a finite number, ``choice`` one of ``choices``, ``any`` as given), then ``ok`` on the
    coerced value and ``convert`` to what the spec holds. ``expected`` finishes the error
    "solver.<key> must be <expected>, got <value>"."""

    param: Param
    expected: str
    ok: Callable[[Any], bool] = lambda v: True
    convert: Callable[[Any], Any] = lambda v: v

    @property
    def key(self) -> str:
        return self.param.name


def _count(v: Any) -> bool:
    """An integer >= 1 (not a float, even 2.0: a count is written as one)."""
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1


def _choice(key: str, choices: tuple[str, ...], expected: str | None = None) -> Setting:
    return Setting(
        Param(key, choices[0], kind="choice", choices=choices),
        expected or "one of " + ", ".join(choices),
    )


#: solver.step, stop and start: seconds, finite (step and stop are required but with FMUs)
TIME_SETTINGS = tuple(Setting(Param(k, 0.0), "a number (s)") for k in ("step", "stop", "start"))
SOLVER_SETTINGS = (
    _choice("algorithm", ALGORITHMS),
    _choice("engine", ENGINES),
    _choice("coupling", COUPLINGS),
    Setting(Param("record_every", 1, kind="any"), "an integer >= 1", _count),
    Setting(
        Param("max_output_bytes", MAX_OUTPUT_BYTES, kind="any"),
        "a positive number of bytes of recorded CSV "
        f"(default {MAX_OUTPUT_BYTES:g}; .inf for no limit)",
        lambda v: is_number(v) and v > 0,  # NaN is not > 0; .inf means no limit
        float,
    ),
    _choice("isolation", ISOLATIONS),
    Setting(
        Param("fmu_timeout", None, kind="any"),
        "a positive number of seconds an FMU call may take, or null for no limit",
        lambda v: v is None or (is_number(v) and 0 < v < math.inf),
        lambda v: None if v is None else float(v),
    ),
    Setting(
        Param("tolerance", None, kind="any"),
        "a relative tolerance in (0, 1) the FMUs' own solvers are told at initialization "
        "(fmi2SetupExperiment / fmi3EnterInitializationMode), or null for none",
        lambda v: v is None or (is_number(v) and 0 < v < 1),
        lambda v: None if v is None else float(v),
    ),
    Setting(
        Param("real_time", None, kind="any"),
        "a positive number of simulated seconds per wall-clock second (1.0: the wall "
        "clock, 2.0: twice as fast), or null to run as fast as it computes",
        lambda v: v is None or (is_number(v) and 0 < v < math.inf),
        lambda v: None if v is None else float(v),
    ),
    _choice("real_time_priority", ("auto", "fifo", "normal")),
)
LOOP_SETTINGS = (
    _choice("mode", ("error", "iterate"), "'error' or 'iterate'"),
    _choice("method", ("newton", "fixed_point"), "'newton' or 'fixed_point'"),
    Setting(Param("tolerance", 1e-10), "a positive, finite number", lambda v: v > 0),
    Setting(Param("max_iterations", 50, kind="any"), "an integer >= 1", _count),
    Setting(Param("relaxation", 1.0), "in (0, 1]", lambda v: 0 < v <= 1),
)


def _apply_settings(
    node: YMap,
    settings: tuple[Setting, ...],
    prefix: str,
    target: Any,
    problems: list[Problem],
) -> None:
    """Each of ``settings`` that ``node`` gives, coerced onto ``target`` (the defaults stay
    where a key is left out or refused); each refusal a problem at its key's line."""
    for st in settings:
        if st.key not in node:
            continue
        value = node[st.key]
        try:
            out = coerce_param(st.param, value, {})
            good = st.ok(out)
            if good:
                out = st.convert(out)
        except (ParamValueError, ArithmeticError, TypeError):  # OverflowError: float(10**400)
            good = False
        if good:
            setattr(target, st.key, out)
        else:
            problems.append(
                Problem(
                    "solver",
                    f"{prefix}{st.key} must be {st.expected}, got {reprlib.repr(value)}",
                    node.where(st.key),
                )
            )


def _parse_solver(raw: YMap, problems: list[Problem]) -> SolverSpec:
    node = raw.get("solver")
    s = SolverSpec(loc=raw.where("solver") if "solver" in raw else raw.loc)
    # with an FMU, times left out may come from its DefaultExperiment: cosim.api.validate
    # takes them, or says they are required
    fmu = _has_fmu(raw)
    if node is None and fmu:
        return s
    if node is None:
        problems.append(
            Problem(
                "solver",
                "the scenario has no 'solver:' section; add e.g. solver: {step: 0.001, stop: 10}",
                raw.loc,
            )
        )
        return s
    if not isinstance(node, YMap):
        problems.append(Problem("solver", "'solver' must be a mapping", s.loc))
        return s
    unknown_keys(node, SOLVER_KEYS, "solver", problems)
    s.key_loc = dict(node.key_loc)
    _apply_settings(node, TIME_SETTINGS, "solver.", s, problems)
    if not fmu:
        for key in ("step", "stop"):
            if key not in node:
                problems.append(Problem("solver", f"solver.{key} is required (s)", s.loc))
    if not fmu or {"step", "stop"} <= set(node):  # else once the FMUs have given them
        _check_times(s, node, problems)
    _apply_settings(node, SOLVER_SETTINGS, "solver.", s, problems)
    loops = node.get("loops")
    if loops is not None:
        if not isinstance(loops, YMap):
            problems.append(
                Problem("solver", "solver.loops must be a mapping", node.where("loops"))
            )
        else:
            unknown_keys(loops, LOOP_KEYS, "solver.loops", problems)
            _apply_settings(loops, LOOP_SETTINGS, "solver.loops.", s.loops, problems)
    if s.fmu_timeout is not None and s.isolation == "none":
        problems.append(
            Problem(
                "solver",
                "solver.fmu_timeout needs the run in a process of its own (solver.isolation: "
                "auto or process): with isolation: none a hung FMU call cannot be stopped",
                node.where("fmu_timeout"),
            )
        )
    return s


def _check_windows(sc: Scenario, problems: list[Problem]) -> None:
    """A metric's ``window`` or a plot's ``ylim_after`` outside the run's time gives no value
    or no limits, and a window past the end is cut there: each said in a note (not an error:
    a run shortened with ``--set solver.stop=...`` for a quick look is still a run)."""
    start, stop = sc.solver.start, sc.solver.stop
    for m in sc.metrics:
        if m.window is None:
            continue
        t0, t1 = m.window
        if t0 > stop or t1 < start:
            sc.notes.append(
                f"metric '{m.name}' ({m.loc}): window [{t0:g}, {t1:g}] s lies outside the run "
                f"[{start:g}, {stop:g}] s, so it has no value; move the window or the "
                "solver's start/stop"
            )
        elif t1 != math.inf and t1 > stop:
            sc.notes.append(
                f"metric '{m.name}' ({m.loc}): window [{t0:g}, {t1:g}] s runs past the run's "
                f"end at {stop:g} s: it is taken over [{t0:g}, {stop:g}] s"
            )
    for pl in sc.plots:
        after = pl.ylim_after
        if after is not None and not start <= after < stop:
            sc.notes.append(
                f"plot '{pl.name}' ({pl.loc}): ylim_after {after:g} s is outside the run "
                f"[{start:g}, {stop:g}) s: its y-limits are the whole run's"
            )


def _check_times(s: SolverSpec, node: YMap, problems: list[Problem]) -> None:
    """``solver.step``, ``start`` and ``stop`` make a run of a whole number of distinct steps."""
    if s.step <= 0:
        problems.append(
            Problem("solver", f"solver.step must be positive, got {s.step}", node.where("step"))
        )
    elif s.stop <= s.start:
        problems.append(
            Problem(
                "solver",
                f"solver.stop ({s.stop}) must be after solver.start ({s.start})",
                node.where("stop"),
            )
        )
    else:
        span = s.stop - s.start
        n = span / s.step
        if not math.isfinite(n) or n > 1e9:
            problems.append(
                Problem("solver", f"{n:.3g} steps is too many (limit 1e9)", node.where("stop"))
            )
        elif round(n) < 1:
            problems.append(
                Problem(
                    "solver",
                    f"solver.step ({s.step:g} s) is longer than the run (solver.stop - "
                    f"solver.start = {span:g} s): no step would run; make solver.step at most "
                    f"{span:g} s (e.g. {span / 1000:g}) or solver.stop later",
                    node.where("step"),
                )
            )
        elif max(abs(s.start), abs(s.stop)) * 2.0**-52 * 1e6 > s.step:
            # the times t = start + k step must stay distinct to about one part in a million
            problems.append(
                Problem(
                    "solver",
                    f"solver.step ({s.step:g} s) is below the time resolution at "
                    f"{max(abs(s.start), abs(s.stop)):g} s (doubles: about "
                    f"{max(abs(s.start), abs(s.stop)) * 2.0**-52:.3g} s): recorded times would "
                    "repeat; start nearer 0 or use a longer step",
                    node.where("step"),
                )
            )
        elif abs(n - round(n)) > 1e-6 * max(1.0, n):
            problems.append(
                Problem(
                    "solver",
                    f"solver.stop - solver.start ({s.stop - s.start}) "
                    f"is not a whole number of steps of {s.step} s",
                    node.where("stop"),
                )
            )


#: block types that load native code from their ``path`` parameter
FMU_TYPES = ("fmu", "fmu_model_exchange")


def sample_notes(sc: Scenario) -> list[str]:
    """A note for each block whose ``sample_time`` ``Ts`` (s) is longer than the run the file
    gives, ``Ts > stop - start``: it samples once, at ``t0``, and holds that output to the end
    (the sample instants are ``t0 + k Ts``, :mod:`cosim.engine.rates`)."""
    solver = sc.raw.get("solver") if isinstance(sc.raw, dict) else None
    if not (isinstance(solver, dict) and "stop" in solver):
        return []  # the stop comes later (an FMU's default experiment): not known here
    span = sc.solver.stop - sc.solver.start
    return [
        f"block '{name}': sample_time {b.sample_time:g} s is longer than the run "
        f"(solver.stop - solver.start = {span:g} s): it samples once, at t = "
        f"{sc.solver.start:g} s, and holds that output to the end ({b.sample_loc or b.loc})"
        for name, b in sc.blocks.items()
        if b.sample_time is not None and span > 0 and b.sample_time > span
    ]


def fmu_notes(sc: Scenario) -> list[str]:
    """A note for each FMU block whose ``path`` resolves (as the FMU block resolves it:
    relative to the scenario's folder, symlinks followed) outside the folders the scenario
    was allowed to read (``trusted_roots`` of the merged tree: its folder, the shipped
    scenarios, ``--allow-extends``; those of the scenario's folder where the tree does not
    say). Whether the file exists is the FMU block's to say."""
    roots = getattr(sc.raw, "trusted_roots", None) or extends_roots(sc.base_dir)
    notes = []
    for name, b in sc.blocks.items():
        fp = b.params.get("path")
        if b.type not in FMU_TYPES or not isinstance(fp, str) or not fp:
            continue
        try:
            real = Path(os.path.realpath(Path(sc.base_dir) / fp))
        except (OSError, ValueError):  # a NUL in the name: the FMU block refuses it
            continue
        if any(real == r or r in real.parents for r in roots):
            continue
        notes.append(
            f"block '{name}' loads native code from {real}, outside the scenario's folder "
            f"and the folders it may extend from ({b.param_loc.get('path', b.loc)}); pass "
            "--allow-extends DIR to trust it (allow_extends=[DIR] in the Python API)"
        )
    return notes


def load_scenario(
    path: str | Path,
    overrides: list[str] | None = None,
    *,
    allow_extends: list[str | Path] | None = None,
) -> Scenario:
    """Load, merge ``extends``, apply ``--set`` overrides and parse a scenario file.

    ``extends`` reads only under ``path``'s folder, the shipped ``scenarios/`` and the
    folders in ``allow_extends`` (off by default); see :func:`extends_roots`."""
    path = Path(path)
    raw = load_raw(path, allow_extends=allow_extends)
    if overrides:
        raw = apply_overrides(raw, overrides)
    return parse(raw, path)


def load_scenario_text(
    text: str,
    filename: str = "<scenario>",
    base_dir: str = ".",
    overrides: list[str] | None = None,
    *,
    allow_extends: list[str | Path] | None = None,
) -> Scenario:
    """Like :func:`load_scenario` for a YAML string (tests, notebooks); ``extends`` is relative
    to, and may read only under, ``base_dir`` (and the shipped scenarios, ``allow_extends``)."""
    raw = load_raw_text(text, filename, base_dir, allow_extends=allow_extends)
    if overrides:
        raw = apply_overrides(raw, overrides)
    path = Path(base_dir) / filename if filename != "<scenario>" else None
    return parse(raw, path)
