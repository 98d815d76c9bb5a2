"""The schedule of a diagram: everything name-based resolved once into indices, lists and
routes (:func:`compile_diagram`), the output pass in the order of the feedthrough graph, each
algebraic loop torn at a small set of outputs (:class:`Loop`), and the Gauss-Seidel sweep order.

:class:`cosim.engine.master.Master` runs what this produces; the compiled engine
(:mod:`cosim.compiled`) generates code from the same schedule, so both evaluate in one order.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from operator import itemgetter
from typing import Any

from cosim.engine.diagram import Diagram, feedthrough_graph, strongly_connected


@dataclass
class Loop:
    """An algebraic loop solved at each communication point."""

    names: list[str]
    # evaluation sequence: (block index, torn outputs to pin back to z after it)
    sequence: list[tuple[int, list[int]]]
    torn: list[tuple[int, int, int]]  # torn outputs: (block, output index, size)
    routes: list[tuple[list, list]] = field(default_factory=list)  # per torn output
    passes: list[tuple] = field(default_factory=list)  # the sequence, resolved (Master)
    slices: list[tuple[int, int]] = field(default_factory=list)  # of z, per torn output
    jac_inv: list[list[float]] | None = None
    evaluations: int = 0
    jacobians: int = 0
    history: list[list[float]] = field(default_factory=list)  # solutions of the last 2 steps

    @property
    def members(self) -> list[int]:
        """Blocks of the loop in order of first evaluation."""
        out: list[int] = []
        for b, _ in self.sequence:
            if b not in out:
                out.append(b)
        return out


@dataclass
class Compiled:
    """The diagram resolved into indices, lists and bound methods."""

    names: list[str]
    blocks: list[Any]
    params: list[Any]
    x0: list[Any]
    U: list[list[Any]]
    Y: list[tuple]
    schedule: list[Any]  # items: int (block index) or Loop
    simple_routes: list[list[tuple[int, list, int]]]
    general_routes: list[list[tuple[list, int, Callable[[], tuple]]]]
    # (block, steps, re-evaluate outputs, None = pass on all | (outputs, simple, general))
    gs_order: list[tuple[int, bool, bool, Any]]
    stepping: list[int]
    delayed_whole: list[tuple[list, int, Callable[[], tuple]]]
    delayed_pieces: list[tuple[int, Callable[[], tuple]]]
    delayed_rebuild: list[tuple[list, int, Callable[[], tuple]]]
    DV: dict[int, tuple]
    rec_names: list[str]
    rec_get: list[tuple[int, int, int]]
    loops: list[Loop] = field(default_factory=list)


def _selector(idx: list[int], size: int) -> Callable[[tuple], tuple]:
    if idx == list(range(size)):
        return lambda v: v
    if len(idx) == 1:
        k = idx[0]
        return lambda v: (v[k],)
    g = itemgetter(*idx)
    return lambda v: g(v)


def compile_diagram(dg: Diagram) -> Compiled:
    names = list(dg.nodes)
    bidx = {n: i for i, n in enumerate(names)}
    nodes = [dg.nodes[n] for n in names]
    blocks = [n.block for n in nodes]
    params = [n.params for n in nodes]
    U: list[list[Any]] = []
    for n in nodes:
        u = []
        for port in n.block.inputs:
            size = n.in_sizes[port.name]
            d = port.default if port.default is not None else 0.0
            u.append(
                tuple(float(d) for _ in range(size))
                if isinstance(d, int | float)
                else tuple(float(v) for v in d)
            )
        U.append(u)
    Y = [
        tuple(tuple(0.0 for _ in range(n.out_sizes[p.name])) for p in n.block.outputs)
        for n in nodes
    ]

    simple: list[list] = [[] for _ in names]
    general: list[list] = [[] for _ in names]
    delayed_whole: list = []  # (target list, index, getter of the value at t_k)
    delayed_pieces: list = []  # (wire index, getter): pieces of assembled ports
    delayed_rebuild: list = []  # (target list, index, builder) of assembled ports
    DV: dict[int, tuple] = {}  # committed delayed pieces, read by the builders
    # routes by source output, for loops that set one torn output at a time
    out_routes: dict[tuple[int, int], tuple[list, list]] = {}

    def routes_of(s: int, o: int) -> tuple[list, list]:
        return out_routes.setdefault((s, o), ([], []))

    by_port: dict[tuple[int, int], list] = {}
    for wi, w in enumerate(dg.wires):
        by_port.setdefault((bidx[w.dst], w.dst_port), []).append((wi, w))
    for (d, i), ws in by_port.items():
        size = len(U[d][i])
        if len(ws) == 1 and ws[0][1].dst_idx is None:
            wi, w = ws[0]
            s = bidx[w.src]
            ssize = len(Y[s][w.src_port])
            sel = _selector(w.src_idx, ssize)
            getter = lambda s=s, o=w.src_port, sel=sel: sel(Y[s][o])
            if w.delayed:
                U[d][i] = tuple(w.initial)
                delayed_whole.append((U[d], i, getter))
            elif w.src_idx == list(range(ssize)):
                simple[s].append((w.src_port, U[d], i))
                routes_of(s, w.src_port)[0].append((U[d], i))
            else:
                general[s].append((U[d], i, getter))
                routes_of(s, w.src_port)[1].append((U[d], i, getter))
            continue
        # assembled port: elements from several wires (and possibly its default)
        buf = list(U[d][i])
        pieces = []
        has_delayed = False
        for wi, w in ws:
            s = bidx[w.src]
            didx = w.dst_idx if w.dst_idx is not None else list(range(size))
            getter = lambda s=s, o=w.src_port, idx=tuple(w.src_idx): tuple(Y[s][o][k] for k in idx)
            if w.delayed:
                DV[wi] = tuple(w.initial)
                pieces.append((lambda wi=wi: DV[wi], didx))
                delayed_pieces.append((wi, getter))
                has_delayed = True
            else:
                pieces.append((getter, didx))

        def build(buf=buf, pieces=pieces) -> tuple:
            for get, didx in pieces:
                for j, v in zip(didx, get()):
                    buf[j] = v
            return tuple(buf)

        U[d][i] = build()
        for _wi, w in ws:
            if not w.delayed:
                general[bidx[w.src]].append((U[d], i, build))
                routes_of(bidx[w.src], w.src_port)[1].append((U[d], i, build))
        if has_delayed:
            delayed_rebuild.append((U[d], i, build))

    schedule, loops = _schedule(dg, bidx)
    for lp in loops:
        lp.routes = [routes_of(b, o) for b, o, _ in lp.torn]
    # Gauss-Seidel order: producers before consumers along every (non-delayed) wire, ties in
    # the output pass's order (itself by name, never by the order of the YAML file)
    first: dict[int, int] = {}
    for item in schedule:
        for b in [item] if isinstance(item, int) else item.members:
            first.setdefault(b, len(first))
    for b in sorted(range(len(names)), key=names.__getitem__):
        first.setdefault(b, len(first))
    preds: dict[int, set[int]] = {b: set() for b in range(len(names))}
    consumers: dict[int, set[int]] = {b: set() for b in range(len(names))}
    for w in dg.wires:
        if not w.delayed and w.src != w.dst:
            preds[bidx[w.dst]].add(bidx[w.src])
            consumers[bidx[w.src]].add(bidx[w.dst])
    # where a cycle must be cut: the block feeding the most of it through outputs that depend on
    # its state alone (a plant's q, qd) goes first
    state_fed: dict[int, set[int]] = {b: set() for b in range(len(names))}
    for w in dg.wires:
        src = dg.nodes[w.src].block
        if not w.delayed and w.src != w.dst and not src.feedthrough_of(src.outputs[w.src_port]):
            state_fed[bidx[w.src]].add(bidx[w.dst])
    seen: list[int] = []
    done: set[int] = set()
    remaining = set(range(len(names)))
    while remaining:
        ready = [b for b in remaining if preds[b] <= done]
        if ready:
            pick = min(ready, key=first.__getitem__)
        else:
            pick = min(remaining, key=lambda b: (-len(state_fed[b] & remaining), first[b]))
        seen.append(pick)
        done.add(pick)
        remaining.discard(pick)
    stateful = [blocks[b].has_state for b in range(len(names))]
    # a sampled (discrete) block takes its sample with the inputs of t_k, whatever steps
    # before it: every discrete block steps first, before any output of t_k + h exists, and
    # passes on its outputs at t_k + h at its place in the sweep (a unit delay stays one
    # sample late under both algorithms). A block at its own sample_time (cosim.engine.rates,
    # kind "sampled") steps first too, and passes nothing on: its outputs hold until t_k + Ts
    discrete = [b for b in seen if blocks[b].kind in ("discrete", "sampled") and stateful[b]]
    sweeps = [stateful[b] and b not in discrete for b in range(len(names))]
    pos = {b: k for k, b in enumerate(seen)}
    needed: dict[int, bool] = {}
    for b in reversed(seen):
        needed[b] = blocks[b].kind != "sampled" and any(
            pos[c] > pos[b] and (sweeps[c] or needed.get(c, False)) for c in consumers[b]
        )
    # in the sweep a block inside an algebraic loop passes on only its outputs that depend on
    # its state alone: its feedthrough outputs keep the loop's solution at t_k
    in_loop = {b for lp in loops for b in lp.members}
    gs_order = [(b, True, False, None) for b in discrete]
    for b in seen:
        part = None
        if needed[b] and b in in_loop:
            blk = blocks[b]
            part = [o for o, out in enumerate(blk.outputs) if not blk.feedthrough_of(out)]
            if not part:
                needed[b] = False
        if sweeps[b] or needed[b]:
            routes = None
            if part is not None and needed[b]:
                rs = [routes_of(b, o) for o in part]
                routes = (
                    part,
                    [(o, tgt, i) for o, (sl, _) in zip(part, rs) for tgt, i in sl],
                    [g for _, gl in rs for g in gl],
                )
            gs_order.append((b, sweeps[b], needed[b], routes))
    stepping = [b for b in range(len(names)) if stateful[b]]

    rec_names, rec_get = [], []
    refs = dg.scenario.record
    if refs is None:
        for b, n in enumerate(nodes):
            for o, port in enumerate(n.block.outputs):
                for k in range(n.out_sizes[port.name]):
                    rec_names.append(f"{n.name}.{port.name}[{k}]")
                    rec_get.append((b, o, k))
    else:
        extra = [r for m in dg.scenario.metrics for r in m.signals] + [
            r for pl in dg.scenario.plots for r in pl.signals
        ]
        for r in [ref for ref, _ in refs] + extra:
            n = dg.nodes[r.block]
            o = n.out_index[r.port]
            for k in r.indices(n.out_sizes[r.port]):
                name = f"{r.block}.{r.port}[{k}]"
                if name not in rec_names:
                    rec_names.append(name)
                    rec_get.append((bidx[r.block], o, k))
    x0 = [n.x0 for n in nodes]
    return Compiled(
        names,
        blocks,
        params,
        x0,
        U,
        Y,
        schedule,
        simple,
        general,
        gs_order,
        stepping,
        delayed_whole,
        delayed_pieces,
        delayed_rebuild,
        DV,
        rec_names,
        rec_get,
        loops,
    )


def _schedule(dg: Diagram, bidx: dict[str, int]) -> tuple[list[Any], list[Loop]]:
    """Evaluation items in feedthrough order: block indices, and :class:`Loop` for each SCC."""
    edges = feedthrough_graph(dg)
    comps = strongly_connected(edges)
    comp_of = {}
    for ci, comp in enumerate(comps):
        for v in comp:
            comp_of[v] = ci
    cedges: dict[int, set[int]] = {ci: set() for ci in range(len(comps))}
    indeg = dict.fromkeys(range(len(comps)), 0)
    for v, ws in edges.items():
        for w in ws:
            a, b = comp_of[v], comp_of[w]
            if a != b and b not in cedges[a]:
                cedges[a].add(b)
                indeg[b] += 1
    is_loop = [len(c) > 1 or c[0] in edges[c[0]] for c in comps]
    # ties broken by (block name, output index), never by the order of the YAML file; outputs
    # nothing reads at this instant (an estimate that is only recorded) wait for the end,
    # where their block is evaluated anyway
    key = [(not cedges[ci] and not is_loop[ci], min(c)) for ci, c in enumerate(comps)]
    ready = sorted((ci for ci in indeg if indeg[ci] == 0), key=key.__getitem__)
    items: list[Any] = []
    loops: list[Loop] = []
    last_block = None
    while ready:
        # prefer a ready component of the block evaluated last: one evaluation serves both
        pick = None
        if last_block is not None:
            pick = next(
                (ci for ci in ready if not is_loop[ci] and bidx[comps[ci][0][0]] == last_block),
                None,
            )
        if pick is None:
            pick = ready[0]
        ready.remove(pick)
        comp = comps[pick]
        if is_loop[pick]:
            loop = _make_loop(dg, comp, bidx, edges)
            loops.append(loop)
            items.append(loop)
            last_block = None
        else:
            b = bidx[comp[0][0]]
            if b != last_block:
                items.append(b)
            last_block = b
        for nxt in cedges[pick]:
            indeg[nxt] -= 1
            if indeg[nxt] == 0:
                ready.append(nxt)
        ready.sort(key=key.__getitem__)
    return items, loops


def _acyclic(nodes: list, edges: dict, removed: set) -> bool:
    """Whether the graph on ``nodes`` stays acyclic with the out-edges of ``removed`` cut."""
    indeg = dict.fromkeys(nodes, 0)
    for v in nodes:
        if v in removed:
            continue
        for w in edges[v]:
            indeg[w] += 1
    ready = [v for v in nodes if indeg[v] == 0]
    seen = 0
    while ready:
        v = ready.pop()
        seen += 1
        if v in removed:
            continue
        for w in edges[v]:
            indeg[w] -= 1
            if indeg[w] == 0:
                ready.append(w)
    return seen == len(nodes)


def _tear_set(nodes: list, edges: dict, weight: dict) -> set:
    """A feedback vertex set of small total weight (scalar unknowns): the lightest among all
    sets of up to 4 outputs (loops of up to 16 outputs) or 3 (up to 40); for larger loops, or
    when no such set breaks every cycle, a greedy one."""
    from itertools import combinations

    limit = 4 if len(nodes) <= 16 else (3 if len(nodes) <= 40 else 0)  # bounded search
    best: tuple[float, tuple] | None = None
    for k in range(1, min(limit, len(nodes)) + 1):
        for cand in combinations(nodes, k):
            wsum = sum(weight[v] for v in cand)
            if best is not None and wsum >= best[0]:
                continue
            if _acyclic(nodes, edges, set(cand)):
                best = (wsum, cand)
        if best is not None and k >= 2 and len(nodes) > 16:
            break
    if best is not None:
        return set(best[1])
    removed: set = set()
    while not _acyclic(nodes, edges, removed):
        live = [v for v in nodes if v not in removed]
        indeg = {v: 0 for v in live}
        for v in live:
            for w in edges[v]:
                if w in indeg:
                    indeg[w] += 1
        removed.add(max(live, key=lambda v: (indeg[v] * len(edges[v]), -weight[v])))
    return removed


def _make_loop(dg: Diagram, comp, bidx, edges) -> Loop:
    """Tear the loop at a few outputs (the unknowns), order the rest topologically."""
    names = list(dg.nodes)
    in_comp = set(comp)
    nodes = sorted(comp)
    sub = {v: sorted(w for w in edges[v] if w in in_comp) for v in nodes}
    weight = {v: dg.nodes[v[0]].out_sizes[dg.nodes[v[0]].block.outputs[v[1]].name] for v in nodes}
    torn_nodes = _tear_set(nodes, sub, weight)
    # topological order with the torn outputs' out-edges cut: they become sources of values z
    indeg = dict.fromkeys(nodes, 0)
    for v in nodes:
        if v not in torn_nodes:
            for w in sub[v]:
                indeg[w] += 1
    ready = sorted(v for v in nodes if indeg[v] == 0 and v not in torn_nodes)
    order = []
    last = None
    while ready:
        pick = next((v for v in ready if v[0] == last), ready[0])
        ready.remove(pick)
        order.append(pick)
        last = pick[0]
        for w in sub[pick]:
            indeg[w] -= 1
            if indeg[w] == 0 and w not in torn_nodes:
                ready.append(w)
        ready.sort()
    torn = sorted(torn_nodes)
    torn_index = {v: k for k, v in enumerate(torn)}
    body: list[int] = []
    for v in order:
        b = bidx[v[0]]
        if not body or body[-1] != b:
            body.append(b)
    tail: list[int] = []  # the torn outputs' blocks, last: their evaluation gives G(z)
    for v in torn:
        if bidx[v[0]] not in tail:
            tail.append(bidx[v[0]])
    if body and body[-1] == tail[0]:
        body.pop()  # the same evaluation at the same place
    # a torn output's block evaluated before the end routes G(z) onward: pin it back to z
    seq: list[tuple[int, list[int]]] = [
        (b, [torn_index[v] for v in torn if bidx[v[0]] == b]) for b in body
    ]
    seq += [(b, []) for b in tail]
    member_names = []
    for b, _ in seq:
        if names[b] not in member_names:
            member_names.append(names[b])
    return Loop(member_names, seq, [(bidx[b], o, weight[(b, o)]) for b, o in torn])
