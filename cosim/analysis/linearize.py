"""A wired diagram linearized about an operating point, as a python-control state-space model
between named signals.

Each block is linearized on its own, at the inputs it sees at the operating point (one output
pass of the master at ``t`` with the states ``x0``, algebraic loops solved): its Jacobians

    A_b = df/dx,  B_b = df/du,  C_b = dg/dx,  D_b = dg/du

of the derivative ``f = derivative(t, x, u)`` and the outputs ``g = output(t, x, u)``, by central
differences (a block may give them exactly with a method ``linearization(t, x, u, p) -> (A, B,
C, D)``). The wiring then closes the diagram exactly, as a linear interconnection: with ``u = M
y`` (M: which output element drives which input element) plus the exogenous inputs,

    (I - M D) u = M C x + (what the inputs inject)

solved once (a singular ``I - M D`` is an algebraic loop without a unique solution). A delayed
connection counts as direct: in continuous time a delay of one communication step vanishes.

Sampled blocks (a unit delay, noise) and FMUs have no continuous-time model here and are
refused with the reason; sources are constants (their outputs depend on ``t`` alone).

An input ``block.port`` adds a perturbation to that signal: to an output (the signal every
block it feeds sees) or to an input port (what that block alone sees). An output is any
block output. Vector signals give one input or output per element, named ``block.port[i]``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.engine.block import ContinuousBlock, ExternalStateBlock
from cosim.engine.diagram import Diagram
from cosim.engine.master import Master
from cosim.engine.spec import SignalRef, parse_ref
from cosim.errors import CosimError

#: relative step of the central differences (x 1 where the value is below 1 in magnitude):
#: exact for linear blocks up to rounding (~1e-11 relative), O(step^2) ~ 1e-10 for smooth ones
FD_STEP = 1e-5


class LinearizationError(CosimError):
    """The diagram (or a requested signal) has no linear model here; the message says why."""


@dataclass
class Linearization:
    """The linear model and what it was taken about."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: list[str]
    outputs: list[str]
    states: list[str]
    t: float

    def system(self):
        """The model as a ``control.StateSpace``, its signals named ``block:port[i]``
        (python-control reserves ``.`` for its own subsystem names)."""
        import control

        def label(names: list[str]) -> list[str]:
            return [n.replace(".", ":", 1) for n in names]

        return control.ss(
            self.A, self.B, self.C, self.D, inputs=label(self.inputs),
            outputs=label(self.outputs), states=label(self.states) or None,
        )  # fmt: skip

    def frequency_response(self, freqs_hz: Sequence[float]) -> np.ndarray:
        """``G(j 2 pi f)``, shape (outputs, inputs, frequencies): ``C (jwI - A)^-1 B + D``."""
        n = self.A.shape[0]
        out = np.empty((self.C.shape[0], self.B.shape[1], len(freqs_hz)), dtype=complex)
        eye = np.eye(n)
        for k, f in enumerate(freqs_hz):
            s = 2j * math.pi * f
            if n:
                out[:, :, k] = self.C @ np.linalg.solve(s * eye - self.A, self.B) + self.D
            else:
                out[:, :, k] = self.D
        return out


def _refs(dg: Diagram, names: Sequence[str], what: str) -> list[tuple[str, str, int, str]]:
    """(block, 'out'|'in', port index, element) for each element of each named signal."""
    out = []
    for name in names:
        r = parse_ref(name) if isinstance(name, str) else None
        if r is None:
            raise LinearizationError(f"{what} {name!r} is not a signal: expected block.port")
        if r.block not in dg.nodes:
            raise LinearizationError(
                f"{what} {name!r}: no block '{r.block}'; blocks: {', '.join(dg.nodes)}"
            )
        node = dg.nodes[r.block]
        if r.port in node.out_sizes:
            kind, size, idx = "out", node.out_sizes[r.port], node.out_index[r.port]
        elif r.port in node.in_sizes and what == "input":
            kind, size, idx = "in", node.in_sizes[r.port], node.in_index[r.port]
        else:
            ports = list(node.out_sizes) + (list(node.in_sizes) if what == "input" else [])
            raise LinearizationError(
                f"{what} {name!r}: block '{r.block}' has no port '{r.port}'"
                + ("" if what == "input" else " among its outputs")
                + f"; ports: {', '.join(ports)}"
            )
        els = SignalRef(r.block, r.port, r.start, r.stop).indices(size)
        if max(els, default=0) >= size:
            raise LinearizationError(f"{what} {name!r}: '{r.port}' has {size} element(s)")
        out += [(r.block, kind, idx, e) for e in els]
    return out


def _jacobian(fn, v0: list[float], m: int) -> np.ndarray:
    """d fn / d v at ``v0`` (shape m x len(v0)), central differences."""
    J = np.zeros((m, len(v0)))
    for j, v in enumerate(v0):
        d = FD_STEP * max(1.0, abs(v))
        hi, lo = list(v0), list(v0)
        hi[j] = v + d
        lo[j] = v - d
        J[:, j] = (np.asarray(fn(hi), float) - np.asarray(fn(lo), float)) / (2.0 * d)
    return J


def _block_jacobians(blk, p, t: float, xb: list[float], ub: list[float], split, ny: int):
    """(A, B, C, D) of one block at (xb, ub), central differences."""

    def g(xv, uv):
        return [v for port in blk.output(t, list(xv), split(uv), p) for v in port]

    def f(xv, uv):
        return blk.derivative(t, list(xv), split(uv), p)

    Cb = _jacobian(lambda xv: g(xv, ub), xb, ny) if xb else np.zeros((ny, 0))
    Db = _jacobian(lambda uv: g(xb, uv), ub, ny) if ub else np.zeros((ny, 0))
    if not blk.has_state:
        return np.zeros((0, 0)), np.zeros((0, len(ub))), Cb, Db
    Ab = _jacobian(lambda xv: f(xv, ub), xb, len(xb))
    Bb = _jacobian(lambda uv: f(xb, uv), ub, len(xb)) if ub else np.zeros((len(xb), 0))
    return Ab, Bb, Cb, Db


def linearize(
    dg: Diagram,
    inputs: Sequence[str],
    outputs: Sequence[str],
    *,
    t: float | None = None,
    initial: Mapping[str, Mapping[str, Any]] | None = None,
) -> Linearization:
    """Linearize ``dg`` about the states at ``t`` (default: the solver's start) given by the
    blocks' initial states, overridden per block by ``initial`` (``{block: {state: value}}``,
    the scenario's ``initial:`` format). ``inputs``/``outputs``: signals ``block.port`` or
    ``block.port[i]``. Raises :class:`LinearizationError` with the reason where the diagram has
    no linear model."""
    sc = dg.scenario
    t = sc.solver.start if t is None else float(t)
    inputs = [inputs] if isinstance(inputs, str) else list(inputs)
    outputs = [outputs] if isinstance(outputs, str) else list(outputs)
    names = list(dg.nodes)
    for name in names:
        blk = dg.nodes[name].block
        if isinstance(blk, ExternalStateBlock):
            raise LinearizationError(
                f"block '{name}' is an FMU: its state lives in the FMU, so it has no linear "
                "model here; linearize the native twin of the diagram"
            )
        if blk.has_state and not isinstance(blk, ContinuousBlock):
            raise LinearizationError(
                f"block '{name}' ({blk.type_name}) is sampled: a linear continuous-time model "
                "has no place for it; remove it for the analysis (a noise block: connect "
                "around it)"
            )
    in_refs = _refs(dg, inputs, "input")
    out_refs = _refs(dg, outputs, "output")

    # the operating point: states, then one output pass (loops solved)
    x0: dict[str, list[float]] = {}
    for name in names:
        node = dg.nodes[name]
        if not node.block.has_state:
            continue
        given = (initial or {}).get(name, {})
        if not isinstance(given, Mapping):
            raise LinearizationError(
                f"operating point: block '{name}': expected {{state: value}}, got {given!r}"
            )
        if given:
            base = sc.blocks[name].initial if name in sc.blocks else {}
            try:
                xs = node.block.initial_state(node.params, {**base, **given})
                x0[name] = [float(v) for v in xs]
            except (ValueError, TypeError) as e:
                raise LinearizationError(f"operating point: block '{name}': {e}") from None
            if not all(map(math.isfinite, x0[name])):
                raise LinearizationError(f"operating point: block '{name}': states not finite")
        else:
            x0[name] = [float(v) for v in node.x0]
    for name in initial or {}:
        if name not in dg.nodes or not dg.nodes[name].block.has_state:
            raise LinearizationError(f"operating point: '{name}' is not a block with states")
    m = Master(dg)
    c = m.c
    for lp in c.loops:
        lp.history = []
    X = [x0.get(name, c.x0[b]) for b, name in enumerate(c.names)]
    try:
        m.output_pass(t, X)
    except CosimError as e:
        raise LinearizationError(f"the operating point at t={t:g} s: {e}") from None
    U = [list(map(list, c.U[b])) for b in range(len(names))]

    # index maps: states, inputs and outputs of every block, flattened
    x_ix: dict[tuple[int, int], int] = {}
    u_ix: dict[tuple[int, int, int], int] = {}
    y_ix: dict[tuple[int, int, int], int] = {}
    state_names: list[str] = []
    for b, name in enumerate(c.names):
        node = dg.nodes[name]
        blk = node.block
        if blk.has_state:
            layout = blk.state_layout(node.params)
            for s, start, n in layout:
                for j in range(n):
                    x_ix[(b, start + j)] = len(x_ix)
                    state_names.append(f"{name}.{s.name}[{j}]")
        for i, port in enumerate(blk.inputs):
            for j in range(node.in_sizes[port.name]):
                u_ix[(b, i, j)] = len(u_ix)
        for o, port in enumerate(blk.outputs):
            for k in range(node.out_sizes[port.name]):
                y_ix[(b, o, k)] = len(y_ix)
    nx, nu, ny = len(x_ix), len(u_ix), len(y_ix)
    A = np.zeros((nx, nx))
    B = np.zeros((nx, nu))
    C = np.zeros((ny, nx))
    D = np.zeros((ny, nu))
    for b, name in enumerate(c.names):
        node = dg.nodes[name]
        blk, p = node.block, node.params
        xb = list(X[b]) if blk.has_state else []
        sizes = [node.in_sizes[port.name] for port in blk.inputs]
        ub = [v for port_vals in U[b] for v in port_vals]

        def split(flat: list[float], sizes=sizes) -> list[tuple[float, ...]]:
            out, k = [], 0
            for n in sizes:
                out.append(tuple(flat[k : k + n]))
                k += n
            return out

        xs = [x_ix[(b, j)] for j in range(len(xb))]
        us = [u_ix[(b, i, j)] for i, n in enumerate(sizes) for j in range(n)]
        ys = [
            y_ix[(b, o, k)]
            for o, port in enumerate(blk.outputs)
            for k in range(node.out_sizes[port.name])
        ]
        exact = getattr(blk, "linearization", None)
        try:
            if exact is not None:
                Ab, Bb, Cb, Db = (np.asarray(M_, float) for M_ in exact(t, xb, split(ub), p))
            else:
                Ab, Bb, Cb, Db = _block_jacobians(blk, p, t, xb, ub, split, len(ys))
        except (ArithmeticError, ValueError) as e:
            raise LinearizationError(
                f"block '{name}' cannot be linearized at the operating point (t={t:g} s): "
                f"{type(e).__name__}: {e}"
            ) from None
        if xs:
            A[np.ix_(xs, xs)] = Ab
            if us:
                B[np.ix_(xs, us)] = Bb
        if ys and xs:
            C[np.ix_(ys, xs)] = Cb
        if ys and us:
            D[np.ix_(ys, us)] = Db
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(C))):
        raise LinearizationError("a block's Jacobian is not finite at the operating point")

    # the wiring: u = M y (+ what the inputs inject), delayed wires as direct
    M = np.zeros((nu, ny))
    bidx = {n: i for i, n in enumerate(c.names)}
    for w in dg.wires:
        s, d = bidx[w.src], bidx[w.dst]
        dst = w.dst_idx if w.dst_idx is not None else list(range(len(w.src_idx)))
        for k_src, j_dst in zip(w.src_idx, dst):
            M[u_ix[(d, w.dst_port, j_dst)], y_ix[(s, w.src_port, k_src)]] = 1.0
    nw = len(in_refs)
    Ey = np.zeros((ny, nw))  # injections into outputs
    Eu = np.zeros((nu, nw))  # injections into inputs
    for col, (blk_name, kind, port, el) in enumerate(in_refs):
        b = bidx[blk_name]
        if kind == "out":
            Ey[y_ix[(b, port, el)], col] = 1.0
        else:
            Eu[u_ix[(b, port, el)], col] = 1.0
    # y_tot = C x + D u + Ey w; u = M y_tot + Eu w
    I_MD = np.eye(nu) - M @ D
    if nu and np.linalg.cond(I_MD) > 1e12:
        raise LinearizationError(
            "the diagram's algebraic loops have no unique linear solution at the operating "
            "point (I - M D is singular)"
        )
    K = np.linalg.solve(I_MD, np.hstack([M @ C, M @ Ey + Eu])) if nu else np.zeros((0, nx + nw))
    Ku_x, Ku_w = K[:, :nx], K[:, nx:]
    A_cl = A + B @ Ku_x
    B_cl = B @ Ku_w
    Cy = C + D @ Ku_x
    Dy = D @ Ku_w + Ey
    S = np.zeros((len(out_refs), ny))
    for row, (blk_name, _, port, el) in enumerate(out_refs):
        S[row, y_ix[(bidx[blk_name], port, el)]] = 1.0
    names_of = lambda refs: [
        f"{blk_name}.{dg.nodes[blk_name].block.outputs[port].name}[{el}]"
        if kind == "out"
        else f"{blk_name}.{dg.nodes[blk_name].block.inputs[port].name}[{el}]"
        for blk_name, kind, port, el in refs
    ]
    return Linearization(
        A_cl, B_cl, S @ Cy, S @ Dy, names_of(in_refs), names_of(out_refs), state_names, t
    )
