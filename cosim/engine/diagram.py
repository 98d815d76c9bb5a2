"""The diagram: blocks, resolved parameters and sizes, and checked wiring.

:func:`build_diagram` turns a parsed :class:`~cosim.scenario.loader.Scenario` into a
:class:`Diagram`,
validating everything before the first step and raising one
:class:`~cosim.errors.ScenarioError` with every problem found (file and line each): unknown block
type, unknown port, unknown or ill-typed parameter, size mismatch, input driven twice,
unconnected input, a declared feedthrough that leaves out an input the block's traced
``output`` reads (:mod:`cosim.engine.dependencies`), algebraic loop, and a run whose recorded
output would exceed ``solver.max_output_bytes``. A declaration that claims more than the trace
shows is kept and reported in :attr:`Diagram.notes`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from cosim.engine import rates
from cosim.engine.assumed import loop_hint, settle
from cosim.engine.block import Block, ExternalStateBlock, Params, ParamValueError, Port
from cosim.engine.coupling import held_in_loop
from cosim.engine.dependencies import feedthrough_messages
from cosim.engine.registry import close_matches, lookup
from cosim.engine.spec import ConnectionSpec, Scenario, SignalRef
from cosim.errors import AlgebraicLoopError, Location, Problem, ScenarioError, printable


@dataclass
class Node:
    """One block of the diagram, resolved."""

    name: str
    block: Block
    params: Params
    x0: Any
    in_sizes: dict[str, int]
    out_sizes: dict[str, int]
    loc: Location

    @property
    def in_index(self) -> dict[str, int]:
        return {p.name: i for i, p in enumerate(self.block.inputs)}

    @property
    def out_index(self) -> dict[str, int]:
        return {p.name: i for i, p in enumerate(self.block.outputs)}


@dataclass
class Wire:
    """A checked connection: source output (block, port index, element indices) to destination
    input (block, port index, element indices)."""

    src: str
    src_port: int
    src_idx: list[int]
    dst: str
    dst_port: int
    dst_idx: list[int]
    delayed: bool
    initial: list[float]
    spec: ConnectionSpec

    @property
    def whole(self) -> bool:
        return self.dst_idx is None


@dataclass
class Diagram:
    """A validated diagram. ``notes``: findings that are no problem but worth a word
    (``file:line: note: ...``, escaped): a declared feedthrough wider than the traced code
    reads, kept as declared."""

    scenario: Scenario
    nodes: dict[str, Node]
    wires: list[Wire]
    loops: list[list[tuple[str, str]]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def output_ref_size(self, ref: SignalRef) -> int:
        n = self.nodes[ref.block]
        return len(ref.indices(n.out_sizes[ref.port]))

    def signal_names(self, ref: SignalRef) -> list[str]:
        n = self.nodes[ref.block]
        return [f"{ref.block}.{ref.port}[{i}]" for i in ref.indices(n.out_sizes[ref.port])]


# bytes a recorded value takes in signals.csv, for the output estimate: a float as repr writes
# it (up to 17 significant digits, a sign, a point, an exponent such as e-308: 24 at most,
# ~20 typical) and its separator
CSV_BYTES_PER_VALUE = 24


def _non_finite(value: Any) -> float | None:
    """The first NaN or infinity in ``value`` (a number or nested lists), else ``None``."""
    if isinstance(value, float) and not math.isfinite(value):
        return value
    if isinstance(value, list | tuple):
        for v in value:
            bad = _non_finite(v)
            if bad is not None:
                return bad
    return None


def _ports_list(ports: tuple[Port, ...], sizes: dict[str, int]) -> str:
    return ", ".join(f"{p.name}({sizes.get(p.name, '?')})" for p in ports) or "none"


def build_diagram(sc: Scenario) -> Diagram:
    """Resolve and validate ``sc``; raise :class:`ScenarioError` listing every problem."""
    problems: list[Problem] = []
    notes: list[str] = []
    nodes: dict[str, Node] = {}
    for name, bs in sc.blocks.items():
        cls = lookup(bs.type)
        if cls is None:
            close = close_matches(bs.type)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            problems.append(
                Problem(
                    "unknown-block-type",
                    f"block '{name}': unknown type "
                    f"'{bs.type}'{hint} (`cosim blocks` lists the types)",
                    bs.loc,
                )
            )
            continue
        block = cls()
        p, msgs = block.resolve_params(bs.params)
        params_ok = not msgs
        for m in msgs:
            key = m.split("'")[1] if m.count("'") >= 2 else None
            problems.append(
                Problem(
                    "parameter", f"block '{name}' ({bs.type}): {m}", bs.param_loc.get(key, bs.loc)
                )
            )
        # with bad parameters replaced by their defaults, the wiring can still be checked
        if msgs and isinstance(block, ExternalStateBlock):
            continue  # its ports come from its parameters (an FMU file): nothing to check
        try:
            msgs = block.configure(name, p, sc.base_dir)
            msgs = list(msgs)  # a list of messages (None from a user's configure: a bug)
        except ScenarioError as e:
            for pr in e.problems:
                problems.append(
                    Problem(pr.kind, f"block '{name}' ({bs.type}): {pr.message}", bs.loc)
                )
            continue
        except Exception as e:  # a bug in the block's own code, not in the scenario
            where = f"{type(block).__module__}.{type(block).__qualname__}.configure"
            problems.append(Problem("configure", f"block '{name}' ({bs.type}): {where} "
                                    f"failed: {type(e).__name__}: {e}", bs.loc))  # fmt: skip
            continue
        for m in msgs:
            problems.append(Problem("configure", f"block '{name}' ({bs.type}): {m}", bs.loc))
        if msgs:
            continue
        in_sizes = {pt.name: block.port_size(pt, p) for pt in block.inputs}
        out_sizes = {pt.name: block.port_size(pt, p) for pt in block.outputs}
        # a block may take initial values by other names (a Model Exchange FMU's variables)
        state_names = {s.name for s in block.states} | set(getattr(block, "initial_names", ()))
        bad_init = False
        for k in bs.initial:
            if k not in state_names and block.states:
                problems.append(
                    Problem(
                        "initial",
                        f"block '{name}' ({bs.type}): unknown state "
                        f"'{k}'; states: {', '.join(sorted(state_names))}",
                        bs.initial_loc.get(k, bs.loc),
                    )
                )
                bad_init = True
        try:
            if isinstance(block, ExternalStateBlock):
                x0 = dict(bs.initial)  # the handle is made at setup, from these start values
                for m in block.check_initial(x0):
                    problems.append(Problem("initial", f"block '{name}' ({bs.type}): {m}", bs.loc))
                for k, v in x0.items():
                    bad = _non_finite(v)
                    if bad is not None:
                        problems.append(
                            Problem(
                                "initial",
                                f"block '{name}' ({bs.type}): initial '{k}': expected a finite "
                                f"number, got {bad}",
                                bs.initial_loc.get(k, bs.loc),
                            )
                        )
            else:
                x0 = None if bad_init else block.initial_state(p, bs.initial)
        except (ParamValueError, TypeError, ValueError) as e:
            name_of = getattr(e, "name", None)
            loc = bs.initial_loc.get(name_of) or next(iter(bs.initial_loc.values()), bs.loc)
            problems.append(Problem("initial", f"block '{name}' ({bs.type}): {e}", loc))
            x0 = None
        nodes[name] = Node(name, block, p, x0, in_sizes, out_sizes, bs.loc)
        if params_ok and not isinstance(block, ExternalStateBlock):  # FMUs: their description
            head = f"block '{name}' ({bs.type})"
            x_0 = x0 if isinstance(x0, list) else None
            errors, wider = feedthrough_messages(head, block, p, in_sizes, x_0, sc.solver.start)
            problems += [Problem("feedthrough", m, bs.loc) for m in errors]
            notes += [printable(f"{bs.loc}: note: {m}") for m in wider]

    wires = _check_wires(sc, nodes, problems)
    _check_unconnected(sc, nodes, wires, problems)
    _check_refs(sc, nodes, problems)
    _check_output_size(sc, nodes, problems)
    problems += rates.problems(sc, nodes)  # blocks' own sample_time keys
    if problems:
        raise ScenarioError(problems)
    dg = Diagram(sc, nodes, wires, notes=notes)
    loops = settle(dg, find_loops)  # an FMU's assumed dependencies: probed
    dg.loops = loops
    rates.wrap(dg)  # blocks at their own sample_time: their sampled, held form
    if loops and sc.solver.loops.mode == "error":
        raise AlgebraicLoopError([_loop_problem(dg, loop) for loop in loops])
    held = held_in_loop(dg) if getattr(sc.solver, "coupling", "auto") == "monolithic" else []
    if held:
        raise ScenarioError(
            [
                Problem(
                    "solver",
                    "solver.coupling: monolithic holds an FMU's (and a sampled block's) "
                    "outputs over the step, but "
                    f"{', '.join(repr(n) for n in held)} {'is' if len(held) == 1 else 'are'} "
                    "in an algebraic loop; use coupling: cosimulation (or auto), or break "
                    "the loop with a delayed connection",
                    sc.solver.where("coupling"),
                )
            ]
        )
    return dg


def _check_wires(sc: Scenario, nodes: dict[str, Node], problems: list[Problem]) -> list[Wire]:
    wires: list[Wire] = []
    driven: dict[tuple[str, str, int], Location] = {}
    for c in sc.connections:
        ok = True
        ends = []
        for ref, role in ((c.src, "from"), (c.dst, "to")):
            if ref.block not in sc.blocks:
                from difflib import get_close_matches

                close = get_close_matches(ref.block, list(sc.blocks), n=3)
                hint = f" (did you mean {', '.join(close)}?)" if close else ""
                problems.append(
                    Problem(
                        "unknown-block",
                        f"connection {role} '{ref}': no block "
                        f"'{ref.block}'{hint}; blocks: {', '.join(sc.blocks)}",
                        c.loc,
                    )
                )
                ok = False
                continue
            node = nodes.get(ref.block)
            if node is None:
                ok = False  # the block itself has a problem, already reported
                continue
            ports = node.block.outputs if role == "from" else node.block.inputs
            sizes = node.out_sizes if role == "from" else node.in_sizes
            names = [p.name for p in ports]
            if ref.port not in names:
                other = node.block.inputs if role == "from" else node.block.outputs
                wrong_dir = ref.port in [p.name for p in other]
                kind = "input" if role == "from" else "output"
                if wrong_dir:
                    msg = (
                        f"connection {role} '{ref}': '{ref.port}' is an {kind} of "
                        f"'{ref.block}' ({node.block.type_name}); 'from' takes an output, "
                        "'to' an input"
                    )
                else:
                    direction = "output" if role == "from" else "input"
                    msg = (
                        f"connection {role} '{ref}': block '{ref.block}' "
                        f"({node.block.type_name}) has no {direction} '{ref.port}'; its "
                        f"{direction}s: {_ports_list(ports, sizes)}"
                    )
                problems.append(Problem("unknown-port", msg, c.loc))
                ok = False
                continue
            size = sizes[ref.port]
            if ref.start is not None and ref.stop > size:
                problems.append(
                    Problem(
                        "index",
                        f"connection {role} '{ref}': index out of range, "
                        f"{ref.block}.{ref.port} has size {size} (0-based)",
                        c.loc,
                    )
                )
                ok = False
                continue
            ends.append((node, names.index(ref.port), ref.indices(size), size))
        if not ok:
            continue
        (sn, sp, sidx, _ssize), (dn, dp, didx, dsize) = ends
        if len(sidx) != len(didx):
            problems.append(
                Problem(
                    "size-mismatch",
                    f"connection '{c.src}' -> '{c.dst}': sizes "
                    f"differ, '{c.src}' has {len(sidx)} element(s) and '{c.dst}' "
                    f"{len(didx)}; select elements with [i] or [a:b]",
                    c.loc,
                )
            )
            continue
        clash = False
        for i in didx:
            key = (dn.name, c.dst.port, i)
            if key in driven:
                problems.append(
                    Problem(
                        "driven-twice",
                        f"input '{c.dst.block}.{c.dst.port}[{i}]' "
                        f"is driven twice (also by the connection at line "
                        f"{driven[key].line}); an input takes one source: remove "
                        "one connection or add a sum block",
                        c.loc,
                    )
                )
                clash = True
                break
            driven[key] = c.loc
        if clash:
            continue
        init = c.initial
        init_v = (
            [float(init)] * len(didx) if isinstance(init, int | float) else [float(v) for v in init]
        )
        if len(init_v) != len(didx):
            problems.append(
                Problem(
                    "size-mismatch",
                    f"connection '{c.src}' -> '{c.dst}': "
                    f"'initial' has {len(init_v)} values, the signal {len(didx)}",
                    c.loc,
                )
            )
            continue
        whole_dst = c.dst.start is None or len(didx) == dsize
        wires.append(
            Wire(sn.name, sp, sidx, dn.name, dp, None if whole_dst else didx, c.delayed, init_v, c)
        )
    return wires


def _check_unconnected(sc, nodes, wires, problems):
    # inputs named by a connection whose other end has its own problem count as wired
    targeted = {(c.dst.block, c.dst.port) for c in sc.connections}
    covered: dict[tuple[str, int], set[int]] = {}
    for w in wires:
        n = nodes[w.dst]
        size = n.in_sizes[n.block.inputs[w.dst_port].name]
        covered.setdefault((w.dst, w.dst_port), set()).update(
            range(size) if w.dst_idx is None else w.dst_idx
        )
    for name, n in nodes.items():
        for i, port in enumerate(n.block.inputs):
            size = n.in_sizes[port.name]
            got = covered.get((name, i), set())
            if not got and (name, port.name) in targeted:
                continue
            if port.default is None and len(got) < size:
                missing = sorted(set(range(size)) - got)
                part = "" if not got else f" (elements {missing} are not driven)"
                problems.append(
                    Problem(
                        "unconnected-input",
                        f"input '{name}.{port.name}' "
                        f"(size {size}) of block '{name}' "
                        f"({n.block.type_name}) is not connected{part} and has "
                        f"no default: add a connection "
                        f"{{from: <block.output>, to: {name}.{port.name}}}",
                        n.loc,
                    )
                )


def _check_refs(sc: Scenario, nodes, problems):
    refs = [(r, loc, "recorded signal") for r, loc in (sc.record or [])]
    for m in sc.metrics:
        refs += [(r, m.loc, f"metric '{m.name}'") for r in m.signals]
    for pl in sc.plots:
        refs += [(r, pl.loc, f"plot '{pl.name}'") for r in pl.signals]
    for r, loc, what in refs:
        if r.block not in sc.blocks:
            problems.append(
                Problem(
                    "unknown-block",
                    f"{what} '{r}': no block '{r.block}'; blocks: {', '.join(sc.blocks)}",
                    loc,
                )
            )
            continue
        n = nodes.get(r.block)
        if n is None:
            continue
        if r.port not in n.out_sizes:
            problems.append(
                Problem(
                    "unknown-port",
                    f"{what} '{r}': block '{r.block}' has no output"
                    f" '{r.port}'; its outputs: "
                    f"{_ports_list(n.block.outputs, n.out_sizes)}",
                    loc,
                )
            )
            continue
        if r.start is not None and r.stop > n.out_sizes[r.port]:
            problems.append(
                Problem(
                    "index", f"{what} '{r}': index out of range, size {n.out_sizes[r.port]}", loc
                )
            )
    for m in sc.metrics:
        sizes = []
        for r in m.signals:
            n = nodes.get(r.block)
            if n is None or r.port not in n.out_sizes:
                break
            sizes.append(len(r.indices(n.out_sizes[r.port])))
        if len(sizes) == 2 and sizes[0] != sizes[1]:
            problems.append(
                Problem(
                    "size-mismatch",
                    f"metric '{m.name}': '{m.signals[0]}' has "
                    f"{sizes[0]} element(s), '{m.signals[1]}' {sizes[1]}",
                    m.loc,
                )
            )


def recorded_columns(sc: Scenario, nodes: dict[str, Node]) -> int:
    """Signal columns a run records besides time, selected as
    ``cosim.engine.schedule.compile_diagram`` does: every output element with ``record: all``,
    else the recorded signals and those of the metrics and plots, each element once. Signals
    with their own problems do not count."""
    if sc.record is None:
        return sum(sum(n.out_sizes.values()) for n in nodes.values())
    refs = [r for r, _ in sc.record]
    refs += [r for m in sc.metrics for r in m.signals] + [r for pl in sc.plots for r in pl.signals]
    seen: set[tuple[str, str, int]] = set()
    for r in refs:
        n = nodes.get(r.block)
        size = n.out_sizes.get(r.port) if n is not None else None
        if size is None or (r.stop is not None and r.stop > size):
            continue
        seen.update((r.block, r.port, k) for k in r.indices(size))
    return len(seen)


def _size_text(nbytes: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} bytes"


def _check_output_size(sc: Scenario, nodes: dict[str, Node], problems: list[Problem]) -> None:
    """Refuse a run whose signals.csv would exceed ``solver.max_output_bytes``: recorded rows
    (``n_steps // record_every + 1``) x (1 + recorded columns) x :data:`CSV_BYTES_PER_VALUE`."""
    s = sc.solver
    n = (s.stop - s.start) / s.step if s.step > 0 else math.inf
    if not math.isfinite(n) or n > 1e9:
        return  # the solver's own problem, already reported
    n_steps = round(n)
    rows = n_steps // s.record_every + 1
    cols = 1 + recorded_columns(sc, nodes)
    estimate = rows * cols * CSV_BYTES_PER_VALUE
    if estimate <= s.max_output_bytes:
        return
    fit = math.floor(s.max_output_bytes / (cols * CSV_BYTES_PER_VALUE))  # rows that fit
    fewer_rows = (
        f"record fewer rows (solver.record_every: {n_steps // fit + 1} or more)"
        if fit >= 1
        else "record fewer rows"
    )
    problems.append(
        Problem(
            "solver",
            f"the run would write about {_size_text(estimate)} of CSV ({rows} rows x {cols} "
            f"columns x ~{CSV_BYTES_PER_VALUE} bytes), more than solver.max_output_bytes = "
            f"{s.max_output_bytes:g}: {fewer_rows}, fewer signals (record: [block.port, ...]) "
            "or raise solver.max_output_bytes",
            s.where("max_output_bytes"),
        )
    )


# --------------------------------------------------------------------------------------------
# the feedthrough graph


def feedthrough_graph(dg: Diagram) -> dict[tuple[str, int], set[tuple[str, int]]]:
    """Edges between output nodes ``(block, output index)``: ``a -> b`` when a non-delayed wire
    from output ``a`` feeds an input that output ``b`` depends on directly."""
    edges: dict[tuple[str, int], set[tuple[str, int]]] = {}
    for name, n in dg.nodes.items():
        for j in range(len(n.block.outputs)):
            edges.setdefault((name, j), set())
    for w in dg.wires:
        if w.delayed:
            continue
        dn = dg.nodes[w.dst]
        in_name = dn.block.inputs[w.dst_port].name
        for j, out in enumerate(dn.block.outputs):
            if in_name in dn.block.feedthrough_of(out):
                edges[(w.src, w.src_port)].add((w.dst, j))
    return edges


def strongly_connected(edges: dict) -> list[list]:
    """Tarjan's SCCs in reverse topological order (iterative, no recursion limit)."""
    index: dict = {}
    low: dict = {}
    on: set = set()
    stack: list = []
    out: list[list] = []
    counter = 0
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(edges[w]))))
                    advanced = True
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                out.append(comp)
    return out


def find_loops(dg: Diagram) -> list[list[tuple[str, str]]]:
    """Algebraic loops: the non-trivial SCCs of the feedthrough graph, as (block, port) lists."""
    edges = feedthrough_graph(dg)
    loops = []
    for comp in strongly_connected(edges):
        if len(comp) > 1 or comp[0] in edges[comp[0]]:
            loops.append([(b, dg.nodes[b].block.outputs[j].name) for b, j in comp])
    return loops


def loop_cycle(dg: Diagram, loop: list[tuple[str, str]]) -> list[str]:
    """One cycle through the loop, as the ports passed: out -> in (feedthrough) -> out ..."""
    edges = feedthrough_graph(dg)
    members = {(b, dg.nodes[b].out_index[p]) for b, p in loop}
    start = min(members)
    # BFS for the shortest cycle back to start inside the SCC
    prev = {start: None}
    queue = [start]
    found = None
    while queue and found is None:
        v = queue.pop(0)
        for w in sorted(edges[v]):
            if w not in members:
                continue
            if w == start:
                found = v
                break
            if w not in prev:
                prev[w] = v
                queue.append(w)
    path = [start]
    if found is not None:
        chain = []
        v = found
        while v is not None and v != start:
            chain.append(v)
            v = prev[v]
        path = [start, *reversed(chain), start]
    steps = []
    for a, b in zip(path, path[1:]):
        wire = next(
            w
            for w in dg.wires
            if not w.delayed
            and (w.src, w.src_port) == a
            and w.dst == b[0]
            and dg.nodes[b[0]].block.inputs[w.dst_port].name
            in dg.nodes[b[0]].block.feedthrough_of(dg.nodes[b[0]].block.outputs[b[1]])
        )
        an = dg.nodes[a[0]].block.outputs[a[1]].name
        inp = dg.nodes[b[0]].block.inputs[wire.dst_port].name
        bn = dg.nodes[b[0]].block.outputs[b[1]].name
        steps.append(
            f"{a[0]}.{an} is connected to {b[0]}.{inp}, which is direct-feedthrough to {b[0]}.{bn}"
        )
    return steps


def _loop_problem(dg: Diagram, loop) -> Problem:
    steps = loop_cycle(dg, loop)
    wires_in = [
        w
        for w in dg.wires
        if not w.delayed
        and any((w.src, dg.nodes[w.src].block.outputs[w.src_port].name) == m for m in loop)
    ]
    loc = wires_in[0].spec.loc if wires_in else dg.scenario.solver.loc
    msg = (
        "algebraic loop: " + "; ".join(steps) + ". Break it by marking one of these "
        "connections 'delayed: true' (one communication step late), or let the master solve "
        "it at each step with solver: {loops: {mode: iterate}}" + loop_hint(dg, loop)
    )
    return Problem("algebraic-loop", msg, loc)
