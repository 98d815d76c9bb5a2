"""The fixed-step master algorithm (FMI co-simulation semantics).

Phases (fixed, documented):

1. **setup**: every block's ``setup`` (FMUs load), initial states.
2. **initialize**: the output pass at ``t0`` (below).
3. per communication point ``t_k = t0 + k h``:

   a. *output pass*: every output evaluated in the topological order of the feedthrough graph,
      so each block sees the values of this instant (algebraic loops solved by iteration when
      ``solver.loops.mode: iterate``);
   b. *record* every ``record_every``-th point; non-finite values stop the run;
   c. *step*: every block advanced from ``t_k`` to ``t_k + h`` with its inputs held. With
      ``jacobi`` all blocks use the inputs of ``t_k``. With ``gauss-seidel`` (default) blocks
      step one after another, in the order in which the output pass first evaluates them, and a
      block stepping later sees the outputs at ``t_k + h`` of blocks that stepped before it
      (their outputs re-evaluated right after their step). Sampled (discrete) blocks take
      their sample at ``t_k`` under both: with ``gauss-seidel`` they step first, on the inputs
      of ``t_k``, and pass on their outputs at ``t_k + h`` at their place in the sweep;
   d. delayed connections take the values of ``t_k``, to be seen at ``t_{k+1}``.

4. **terminate**: every block's ``terminate``, also when the run failed.

Everything name-based is resolved once in :func:`compile_diagram`; the per-step loop indexes
preallocated lists and calls bound methods.

This is the reference interpreter (``solver.engine: interpreted``). By default a run uses the
compiled engine (:mod:`cosim.compiled.generator`, :mod:`cosim.compiled.c_backend`): the same
phases and the same
numerical method generated as one function, which gives this interpreter's results bit for bit.
"""

from __future__ import annotations

import math
import struct
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field
from operator import itemgetter
from typing import Any

from cosim.engine.block import ExternalStateBlock
from cosim.engine.diagram import Diagram, feedthrough_graph, strongly_connected
from cosim.engine.interrupts import InterruptGuard, describe_interrupt
from cosim.engine.symbolic import dot, total
from cosim.errors import (
    BlockRuntimeError,
    CosimError,
    LoopConvergenceError,
    NonFiniteError,
    RunInterrupted,
)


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
    # sample late under both algorithms)
    discrete = [b for b in seen if blocks[b].kind == "discrete" and stateful[b]]
    sweeps = [stateful[b] and b not in discrete for b in range(len(names))]
    pos = {b: k for k, b in enumerate(seen)}
    needed: dict[int, bool] = {}
    for b in reversed(seen):
        needed[b] = any(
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


# --------------------------------------------------------------------------------------------


def _solve_inverse(J: list[list[float]]) -> list[list[float]] | None:
    """Inverse of a small dense matrix by Gauss-Jordan with partial pivoting; None if singular."""
    n = len(J)
    A = [row[:] + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(J)]
    scale = max((abs(v) for row in J for v in row), default=0.0) or 1.0
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(A[r][c]))
        if abs(A[p][c]) <= 1e-14 * scale:
            return None
        A[c], A[p] = A[p], A[c]
        piv = A[c][c]
        A[c] = [v / piv for v in A[c]]
        for r in range(n):
            if r != c and A[r][c] != 0.0:
                f = A[r][c]
                A[r] = [a - f * b for a, b in zip(A[r], A[c])]
    return [row[n:] for row in A]


def _broyden(Ji: list[list[float]], dz: list[float], dr: list[float]) -> list[list[float]]:
    """Broyden's ("good") update of an inverse Jacobian after the step ``dz`` changed the
    residual by ``dr`` (Sherman-Morrison): ``Ji + (dz - Ji dr) dz' Ji / (dz' Ji dr)``."""
    Jdr = [dot(row, dr) for row in Ji]
    n = len(dz)
    dzJ = [total(dz[i] * Ji[i][j] for i in range(n)) for j in range(n)]
    den = dot(dz, Jdr)
    if den == 0.0 or not math.isfinite(den):
        return Ji
    u = [(a - b) / den for a, b in zip(dz, Jdr)]
    return [[Ji[i][j] + u[i] * dzJ[j] for j in range(n)] for i in range(n)]


@dataclass
class RunResult:
    """What a run produced. ``data`` is row-major: ``len(columns)`` floats per recorded row."""

    status: str
    error: str | None
    error_type: str | None
    t_end: float  # s: start + steps * h, the last communication point the run reached
    steps: int  # steps completed (the states at t_end are valid)
    sim_wall_s: float
    columns: list[str]
    data: array
    loop_stats: list[dict] = field(default_factory=list)
    engine: str = "interpreted"  # compiled | interpreted: which engine ran
    engine_note: str = ""  # why a compiled run was interpreted

    @property
    def rows(self) -> int:
        return len(self.data) // len(self.columns) if self.columns else 0


class Master:
    """Runs a compiled diagram with fixed step ``h`` from ``start`` to ``stop``."""

    def __init__(self, dg: Diagram):
        self.dg = dg
        self.c = compile_diagram(dg)
        s = dg.scenario.solver
        self.h = s.step
        self.t0 = s.start
        self.n_steps = round((s.stop - s.start) / s.step)
        self.record_every = s.record_every
        self.algorithm = s.algorithm
        self.loop_cfg = s.loops
        self.engine = getattr(s, "engine", "compiled")
        self.compiled = None  # the generated run function (cosim.compiled), made on first run
        self.engine_used = "interpreted"
        self.engine_note = ""
        c = self.c
        for lp in c.loops:  # each pass through a loop, resolved once
            lp.passes = [
                (
                    c.blocks[b].output,
                    b,
                    c.U[b],
                    c.params[b],
                    c.simple_routes[b],
                    c.general_routes[b],
                    pins,
                )
                for b, pins in lp.sequence
            ]
            k = 0
            lp.slices = []
            for _, _, n in lp.torn:
                lp.slices.append((k, k + n))
                k += n

    # -- loops --------------------------------------------------------------------------------
    def _eval_block(self, b: int, t: float, X: list) -> None:
        c = self.c
        ys = c.blocks[b].output(t, X[b], c.U[b], c.params[b])
        c.Y[b] = ys
        for o, tgt, i in c.simple_routes[b]:
            tgt[i] = ys[o]
        for tgt, i, fn in c.general_routes[b]:
            tgt[i] = fn()

    def _set_torn(self, loop: Loop, k: int, value: tuple) -> None:
        """Give torn output ``k`` the value ``value`` and route it to its consumers."""
        b, o, _ = loop.torn[k]
        Y = self.c.Y
        ys = Y[b]
        Y[b] = (*ys[:o], value, *ys[o + 1 :])
        simple, general = loop.routes[k]
        for tgt, i in simple:
            tgt[i] = value
        for tgt, i, fn in general:
            tgt[i] = fn()

    def _loop_G(self, loop: Loop, z: list[float], t: float, X: list) -> list[float]:
        """The torn outputs' values after one pass through the loop with them set to ``z``."""
        vals = [tuple(z[a:b]) for a, b in loop.slices]
        set_torn = self._set_torn
        for j, v in enumerate(vals):
            set_torn(loop, j, v)
        Y = self.c.Y
        for out, b, u, p, simple, general, pins in loop.passes:
            ys = out(t, X[b], u, p)
            Y[b] = ys
            for o, tgt, i in simple:
                tgt[i] = ys[o]
            for tgt, i, fn in general:
                tgt[i] = fn()
            for j in pins:
                set_torn(loop, j, vals[j])
        loop.evaluations += 1
        out_z: list[float] = []
        for b, o, _ in loop.torn:
            out_z.extend(Y[b][o])
        return out_z

    def _solve_loop(self, loop: Loop, t: float, X: list) -> None:
        cfg = self.loop_cfg
        hist = loop.history
        if len(hist) == 2:  # linear extrapolation of the last two solutions
            z = [2.0 * a - b for a, b in zip(hist[1], hist[0])]
        else:
            z = []
            for b, o, _ in loop.torn:
                z.extend(self.c.Y[b][o])
        tol = cfg.tolerance
        last_norm = math.inf
        norm = math.nan
        prev = None  # (z, r, dz) of the last quasi-Newton step, for Broyden's update
        for it in range(1, cfg.max_iterations + 1):
            g = self._loop_G(loop, z, t, X)
            r = [gi - zi for gi, zi in zip(g, z)]
            norm = max(map(abs, r), default=0.0)
            scale = 1.0 + max(map(abs, z), default=0.0)
            if norm <= tol * scale:
                hist.append(z)
                del hist[:-2]
                return
            if not math.isfinite(norm):
                break
            if cfg.method == "fixed_point":
                w = cfg.relaxation
                z = [zi + w * ri for zi, ri in zip(z, r)]
                continue
            if loop.jac_inv is None or norm > 0.5 * last_norm:
                # not contracting fast enough: a fresh finite-difference Jacobian
                loop.jac_inv = self._jacobian_inverse(loop, z, r, t, X)
                loop.jacobians += 1
                prev = None
                if loop.jac_inv is None:
                    raise LoopConvergenceError(
                        t,
                        loop.names,
                        norm,
                        it,
                        "The loop's Jacobian is singular; mark a connection in the loop "
                        "'delayed: true' or try solver.loops.method: fixed_point.",
                    )
            elif prev is not None:
                loop.jac_inv = _broyden(loop.jac_inv, prev[2], [a - b for a, b in zip(r, prev[1])])
            last_norm = norm
            Ji = loop.jac_inv
            dz = [-dot(row, r) for row in Ji]
            prev = (z, r, dz)
            z = [zi + d for zi, d in zip(z, dz)]
        raise LoopConvergenceError(
            t,
            loop.names,
            norm,
            cfg.max_iterations,
            "Raise solver.loops.max_iterations or tolerance, reduce the step, or break the loop "
            "with a delayed connection.",
        )

    def _jacobian_inverse(self, loop, z, r, t, X):
        n = len(z)
        cols = []
        for j in range(n):
            dz = 1e-7 * max(1.0, abs(z[j]))
            zp = z[:]
            zp[j] += dz
            gp = self._loop_G(loop, zp, t, X)
            rp = [gi - zi for gi, zi in zip(gp, zp)]
            cols.append([(a - b) / dz for a, b in zip(rp, r)])
        J = [[cols[j][i] for j in range(n)] for i in range(n)]
        return _solve_inverse(J)

    # -- what the generated code (cosim.compiled) calls on its failure paths -----------------------
    def _loop_fail(self, li: int, t: float, norm: float) -> None:
        raise LoopConvergenceError(
            t,
            self.c.loops[li].names,
            norm,
            self.loop_cfg.max_iterations,
            "Raise solver.loops.max_iterations or tolerance, reduce the step, or break the loop "
            "with a delayed connection.",
        )

    def _loop_singular(self, li: int, t: float, norm: float, it: int) -> None:
        raise LoopConvergenceError(
            t,
            self.c.loops[li].names,
            norm,
            it,
            "The loop's Jacobian is singular; mark a connection in the loop "
            "'delayed: true' or try solver.loops.method: fixed_point.",
        )

    def _nonfinite_from(self, t: float, states: tuple, outputs: tuple) -> None:
        """:meth:`_raise_nonfinite` on the generated code's values."""
        self._raise_nonfinite(t, list(states), outputs)

    def _check_states_from(self, t: float, states: tuple) -> None:
        """The interpreter's per-block state check, on the generated code's values (a
        non-finite state is found before any output is looked at)."""
        c = self.c
        ext = {
            b for b in range(len(self.c.blocks)) if isinstance(self.c.blocks[b], ExternalStateBlock)
        }
        for b in self.c.stepping:
            xb = states[b]
            if b in ext or xb is None:
                continue
            if not math.isfinite(sum(xb)) and not all(map(math.isfinite, xb)):
                self._raise_nonfinite(t, list(states), c.Y)

    def _compile(self) -> None:
        """Generate the run function once (``solver.engine: compiled``); note why not."""
        if self.engine == "interpreted" or self.compiled is not None:
            return
        from cosim.compiled.generator import NotCompilable, generate

        try:
            self.compiled = generate(self)
        except NotCompilable as e:
            self.engine_note = f"interpreted: {e}"
        except Exception as e:  # a generator bug must not cost the run: interpret it
            self.engine_note = f"interpreted: code generation failed ({type(e).__name__}: {e})"

    # -- the run ------------------------------------------------------------------------------
    def output_pass(self, t: float, X: list, schedule: list | None = None) -> None:
        c = self.c
        blocks, params, U, Y = c.blocks, c.params, c.U, c.Y
        simple, general = c.simple_routes, c.general_routes
        for item in c.schedule if schedule is None else schedule:
            if item.__class__ is int:
                ys = blocks[item].output(t, X[item], U[item], params[item])
                Y[item] = ys
                for o, tgt, i in simple[item]:
                    tgt[i] = ys[o]
                for tgt, i, fn in general[item]:
                    tgt[i] = fn()
            else:
                self._solve_loop(item, t, X)

    def run(
        self,
        *,
        on_rows: Callable[[list[float]], None] | None = None,
        progress: Callable[[float], None] | None = None,
        progress_every: int = 0,
    ) -> RunResult:
        """Run to the stop time. ``on_rows`` receives blocks of recorded rows (flat floats) as
        they are produced (streaming); everything recorded also lands in the result."""
        c = self.c
        h, t0, n_steps = self.h, self.t0, self.n_steps
        blocks, params, U, Y = c.blocks, c.params, c.U, c.Y
        simple, general = c.simple_routes, c.general_routes
        stepping = c.stepping
        step_fns = [b.step for b in blocks]
        X = list(c.x0)
        rec_get = c.rec_get
        ncol = 1 + len(rec_get)
        data = array("d")
        pending: list[float] = []
        chunks: list[bytes] = []
        flush_every = max(1, 2000 // ncol) * ncol
        record_every = self.record_every
        gs = self.algorithm == "gauss-seidel"
        gs_order = c.gs_order
        schedule = c.schedule
        if gs:
            # a source re-evaluated at t + h in the sweep already holds (and has routed) its
            # value for the next output pass: a function of time alone need not be called twice
            swept = {b for b, _, reeval, _ in gs_order if reeval}
            schedule = [
                it
                for it in c.schedule
                if not (it.__class__ is int and it in swept and blocks[it].kind == "source")
            ]
        delayed = bool(c.delayed_whole or c.delayed_pieces)
        external = [b for b in range(len(blocks)) if isinstance(blocks[b], ExternalStateBlock)]
        check_states = [b for b in stepping if b not in external]
        status, err, err_type = "complete", None, None
        k = 0
        t = t0
        cur = None  # the block the interpreter's step phase is at (for an error's culprit)
        sink_time = 0.0
        op = "setup"
        started = [False] * len(blocks)
        self.error = None

        def flush() -> None:
            """Move the pending rows to the results and the sink, never half-way: a Ctrl-C
            arriving meanwhile waits until the rows are in both."""
            nonlocal sink_time
            with guard:
                if chunks:  # rows of the compiled engine, packed doubles
                    buf = b"".join(chunks)
                    chunks.clear()
                    data.frombytes(buf)
                    rows = None
                else:
                    rows = pending[:]
                    pending.clear()
                    data.extend(rows)
                if on_rows is not None:
                    ts = time.perf_counter()
                    on_rows(rows if rows is not None else array("d", buf).tolist())
                    sink_time += time.perf_counter() - ts

        guard = InterruptGuard()
        wall0 = time.perf_counter()
        self._compile()
        run: Any = self.compiled
        self.engine_used = (
            "interpreted" if run is None else ("c" if run.c is not None else "python")
        )
        if run is not None and run.c is None and run.c_note:
            self.engine_note = f"python, not c: {run.c_note}"
        self.codegen_s = time.perf_counter() - wall0
        try:
            for b, blk in enumerate(blocks):
                blk.setup(c.names[b], params[b], self.dg.scenario.base_dir)
                started[b] = True
            for b in external:
                X[b] = blocks[b].initial_state(params[b], self.dg.nodes[c.names[b]].x0 or {})
            if run is not None:
                op = "output"
                every = progress_every if progress is not None else 0
                if run.c is not None:
                    run.c.run(self, X, chunks.append, flush, progress, every, guard)
                else:
                    pack = struct.Struct(f"{ncol}d").pack  # native, as array("d")
                    run.fn(X, chunks.append, chunks, pack, flush, progress, every)
                k = n_steps
            while run is None:
                t = t0 + k * h
                op = "output"
                self.output_pass(t, X, schedule if k else None)
                if k % record_every == 0 or k == n_steps:
                    row = [t]
                    row.extend([Y[b][o][j] for b, o, j in rec_get])
                    if not math.isfinite(sum(row)) and not all(map(math.isfinite, row)):
                        self._raise_nonfinite(t, X)
                    pending.extend(row)
                    if len(pending) >= flush_every:
                        flush()
                if k == n_steps:
                    if progress is not None:
                        progress(t)
                    break
                if progress is not None and progress_every and k % progress_every == 0:
                    progress(t)
                op = "step"
                if delayed:
                    captured = self._capture_delayed()
                if gs:
                    t1 = t0 + (k + 1) * h  # the next point exactly as the next pass sees it
                    for b, st, reeval, part in gs_order:
                        cur = b
                        if st:
                            X[b] = step_fns[b](t, h, X[b], U[b], params[b])
                        if reeval:
                            ys = blocks[b].output(t1, X[b], U[b], params[b])
                            if part is None:
                                Y[b] = ys
                                for o, tgt, i in simple[b]:
                                    tgt[i] = ys[o]
                                for tgt, i, fn in general[b]:
                                    tgt[i] = fn()
                            else:  # a loop member: only its state-only outputs
                                outs, psimple, pgeneral = part
                                old = list(Y[b])
                                for o in outs:
                                    old[o] = ys[o]
                                Y[b] = tuple(old)
                                for o, tgt, i in psimple:
                                    tgt[i] = ys[o]
                                for tgt, i, fn in pgeneral:
                                    tgt[i] = fn()
                else:
                    for b in stepping:
                        cur = b
                        X[b] = step_fns[b](t, h, X[b], U[b], params[b])
                cur = None
                for b in check_states:
                    xb = X[b]
                    if not math.isfinite(sum(xb)) and not all(map(math.isfinite, xb)):
                        self._raise_nonfinite(t + h, X)
                if delayed:
                    self._apply_delayed(captured)
                k += 1
        except CosimError as e:
            if run is not None:
                k = run.locate(e.__traceback__)[1].get("k", k)
            status, err, err_type = "failed", str(e), type(e).__name__
            self.error = e
        except KeyboardInterrupt as e:
            if run is not None:
                loc = run.locate(e.__traceback__)[1]
                k, t = loc.get("k", k), loc.get("t", t)
            e = RunInterrupted(describe_interrupt(e, t))
            status, err, err_type = "failed", str(e), "RunInterrupted"
            self.error = e
        except Exception as e:  # a bug in a block: name it, keep the results
            import traceback

            frame = traceback.extract_tb(e.__traceback__)[-1]
            if run is not None and frame.filename == run.filename:
                where = " (generated code)"
            else:
                where = f" ({frame.filename}:{frame.lineno})"
            own = None
            if run is not None:
                owner, loc = run.locate(e.__traceback__)
                k = loc.get("k", k)
                culprit, op = owner if owner is not None else ("<unknown>", op)
                t = loc.get("t", t)
                where = "" if owner is None else where
                own = self._own_error(culprit, loc.get("t1", t) if op == "step" else t)
            elif op == "step" and cur is not None:
                culprit = c.names[cur]
            else:
                culprit = self._culprit(op, t, X)
            not_real = self._not_real(t, X) if culprit == "<unknown>" else None
            if own is not None:  # a source's own error (an expression names itself)
                status, err, err_type = "failed", str(own), type(own).__name__
                self.error = own
            elif not_real is not None:  # a value no block raised for: not a real number
                name, port, j, v = not_real
                be = BlockRuntimeError(
                    name, "output", t, f"output {port}[{j}] is {v!r}, not a real number"
                )
                status, err, err_type = "failed", str(be), "BlockRuntimeError"
                self.error = be
            else:
                be = BlockRuntimeError(culprit, op, t, f"{type(e).__name__}: {e}{where}")
                status, err, err_type = "failed", str(be), "BlockRuntimeError"
                self.error = be
        finally:
            wall = time.perf_counter() - wall0
            guard.closing = True
            try:
                if pending or chunks:
                    flush()
            finally:
                guard.close()
            for b, blk in enumerate(blocks):
                if started[b]:
                    try:
                        blk.terminate(X[b])
                    except CosimError as e:  # keep the first error
                        if status == "complete":
                            status, err, err_type = "failed", str(e), type(e).__name__
        self.X = X  # final states (handles of FMUs are closed by now)
        # every engine and outcome: ``steps`` steps completed, their states valid, and the run
        # reached t_end = t0 + steps h (computed as the engines compute t); the last row is
        # at t_end, or one step earlier where the output pass of t_end failed or was cut short
        steps_done = k
        t_end = t0 + steps_done * h
        result = RunResult(
            status,
            err,
            err_type,
            t_end,
            steps_done,
            wall - sink_time,
            ["time", *c.rec_names],
            data,
            [
                {"loop": lp.names, "evaluations": lp.evaluations, "jacobians": lp.jacobians}
                for lp in c.loops
            ],
            self.engine_used,
            self.engine_note,
        )
        return result

    def _capture_delayed(self) -> tuple[list, list]:
        c = self.c
        return ([get() for _, _, get in c.delayed_whole], [get() for _, get in c.delayed_pieces])

    def _apply_delayed(self, captured: tuple[list, list]) -> None:
        c = self.c
        whole, pieces = captured
        for (tgt, i, _), v in zip(c.delayed_whole, whole):
            tgt[i] = v
        for (wi, _), v in zip(c.delayed_pieces, pieces):
            c.DV[wi] = v
        for tgt, i, build in c.delayed_rebuild:
            tgt[i] = build()

    def _own_error(self, name: str, t: float) -> CosimError | None:
        """The error a source block raises itself at ``t`` (an ExpressionError naming its
        expression), where generated code raised a bare arithmetic error for it."""
        c = self.c
        if name not in c.names:
            return None
        b = c.names.index(name)
        if c.blocks[b].kind != "source":
            return None
        try:
            c.blocks[b].output(t, c.x0[b], [], c.params[b])
        except CosimError as e:
            return e
        except Exception:
            return None
        return None

    def _not_real(self, t: float, X: list) -> tuple[str, str, int, Any] | None:
        """(block, port, element, value) of the first output that is not a real number (a
        block returning a complex number or None), found by the interpreter's output pass at
        ``t`` on the states ``X`` (slow path, after a failure no block raised)."""
        import contextlib

        c = self.c
        with contextlib.suppress(Exception):
            self.output_pass(t, X)
        for b, name in enumerate(c.names):
            for o, port in enumerate(c.blocks[b].outputs):
                for j, v in enumerate(c.Y[b][o]):
                    if v.__class__ is not float and not (
                        isinstance(v, int | float) and not isinstance(v, bool)
                    ):
                        return name, port.name, j, v
        return None

    def _culprit(self, op: str, t: float, X: list) -> str:
        """Find which block raises, re-running the phase block by block (slow path)."""
        c = self.c
        for b in range(len(c.blocks)):
            try:
                ys = c.blocks[b].output(t, X[b], c.U[b], c.params[b])
                if op == "step" and c.blocks[b].has_state:
                    c.blocks[b].step(t, self.h, X[b], c.U[b], c.params[b])
                del ys
            except Exception:
                return c.names[b]
        return "<unknown>"

    def _raise_nonfinite(self, t: float, X: list, Y: Any = None) -> None:
        c = self.c
        Y = c.Y if Y is None else Y
        for b, name in enumerate(c.names):
            blk = c.blocks[b]
            if not isinstance(blk, ExternalStateBlock) and blk.has_state:
                for s, start, n in blk.state_layout(c.params[b]):
                    for j in range(n):
                        v = X[b][start + j]
                        if not math.isfinite(v):
                            raise NonFiniteError(name, f"state {s.name}[{j}]", t, v)
        for b, name in enumerate(c.names):
            for o, port in enumerate(c.blocks[b].outputs):
                for j, v in enumerate(Y[b][o]):
                    if not math.isfinite(v):
                        raise NonFiniteError(name, f"output {port.name}[{j}]", t, v)
        # the sum overflowed but every value is finite: nothing to stop for
