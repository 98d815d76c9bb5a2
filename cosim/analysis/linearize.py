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

solved once (a singular ``I - M D`` is an algebraic loop without a unique solution). Singular
means singular up to the scaling of its rows and columns: the test is on the condition number
of ``I - M D`` equilibrated (:func:`equilibrate`), so that a stiff gain (a wall of 1e7 N/m
feeding a force into a loop of unit gains) is not taken for a near-singularity, and the solve
goes through the same scaling. A delayed connection counts as direct: in continuous time a
delay of one communication step vanishes.

**Delays.** A ``channel`` block (``blocks/channel.py``) with a constant ``delay`` T > 0, no
jitter, no loss and no input delay is the delay ``y(s) = exp(-s T) u(s)``: the model is the
diagram with that channel *cut* (its outputs become inputs of the cut system, its inputs
outputs) and the loop closed in the frequency domain. With ``fractional: hold`` a packet is
read at the first communication point at or after its arrival, so the delay is ``ceil(T / h)
h`` (h the solver step; the same T where T is a whole number of steps); ``interpolate`` reads
``u(t - T)`` itself. ``delay_model: zoh`` multiplies each delay by the hold of the packets,
``(1 - exp(-s h_p)) / (s h_p)`` (h_p the channel's packet period: its ``sample_time`` or the
step): the simulated channel's output is held between communication points, which adds
``h_p / 2`` to its delay in phase (``w h_p / 2`` rad, a share ``h_p / (2 T)`` of the delay's
own phase lag: where the delay matters, so does this, in that proportion) and a gain
``|sinc(w h_p / 2)|`` that matters only near the packet rate; ``exact`` (the default) is the
continuous delay alone.
A channel with delay 0 (and no jitter, loss or input delay) is a direct connection. Any other
channel (jitter, loss, an input delay) is random or time-varying and is refused with the
reason. With the cut inputs and outputs ``d`` (channels' outputs) and ``c`` (their inputs),

    z = G_zw w + G_zd y_d,  u_c = G_cw w + G_cd y_d,  y_d = E u_c,  E = diag(exp(-s T_i))
    z = [G_zw + G_zd (I - E G_cd)^-1 E G_cw] w                       (frequency_response)

Sampled blocks (a unit delay, noise, a passivity observer or controller) and FMUs have no
continuous-time model here. Those no requested output depends on (metrics-only blocks such
as a passivity observer) are dropped, with a note in :attr:`Linearization.notes`; the others
are refused with the reason (a passivity controller is time-varying and nonlinear: estimate
from a run instead). Sources are constants (their outputs depend on ``t`` alone).

An input ``block.port`` adds a perturbation to that signal: to an output (the signal every
block it feeds sees) or to an input port (what that block alone sees). An output is any
block output. Vector signals give one input or output per element, named ``block.port[i]``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from blocks.channel import HEAD as CHANNEL_HEAD
from blocks.channel import Channel
from cosim.engine import rates
from cosim.engine.block import ContinuousBlock, ExternalStateBlock
from cosim.engine.diagram import Diagram
from cosim.engine.master import Master
from cosim.engine.spec import SignalRef, parse_ref
from cosim.errors import CosimError

#: relative step of the central differences (x 1 where the value is below 1 in magnitude):
#: exact for linear blocks up to rounding (~1e-11 relative), O(step^2) ~ 1e-10 for smooth ones
FD_STEP = 1e-5


DELAY_MODELS = ("exact", "zoh")


class LinearizationError(CosimError):
    """The diagram (or a requested signal) has no linear model here; the message says why."""


#: a matrix whose condition number, rows and columns equilibrated, exceeds this is singular
SINGULAR_COND = 1e12


def equilibrate(
    A: np.ndarray, sweeps: int = 500, tol: float = 1e-3
) -> tuple[np.ndarray, np.ndarray]:
    """Row and column scalings ``r``, ``c`` (positive powers of 2) that bring ``|diag(r) A
    diag(c)|`` near doubly stochastic (every row and column summing to 1): the Sinkhorn-Knopp
    iteration (Sinkhorn and Knopp 1967) on ``|A|``, rows then columns divided by their sums,
    until the row sums are within ``tol`` of 1 or after ``sweeps`` (a zero row or column
    keeps its scale). The scaled matrix's condition number does not see how the rows and
    columns of A were scaled to begin with (a wall's 1e7 N/m in one entry of a loop of unit
    gains is not a near-singularity; the max-magnitude scaling leaves small pivots there),
    while a singular A stays singular: the scaling is a product of invertible diagonals."""
    S = np.abs(np.asarray(A, float))
    r, c = np.ones(S.shape[0]), np.ones(S.shape[1])
    for _ in range(sweeps):
        rs = S @ c
        r = np.where(rs > 0, 1.0 / np.where(rs > 0, rs, 1.0), 1.0)
        cs = S.T @ r
        c = np.where(cs > 0, 1.0 / np.where(cs > 0, cs, 1.0), 1.0)
        rows = r * (S @ c)
        if np.all((rs == 0) | (np.abs(rows - 1.0) <= tol)):
            break
    return np.exp2(np.round(np.log2(r))), np.exp2(np.round(np.log2(c)))


def solve_equilibrated(A: np.ndarray, B: np.ndarray, max_cond: float = SINGULAR_COND):
    """``A^-1 B`` through the equilibrated ``As = diag(r) A diag(c)`` (:func:`equilibrate`):
    ``A^-1 = diag(c) As^-1 diag(r)``. Raises ``numpy.linalg.LinAlgError`` where ``cond(As) >
    max_cond``: singular up to the scaling of its rows and columns. The scalings are powers
    of 2, so they add no rounding."""
    r, c = equilibrate(A)
    As = A * r[:, None] * c[None, :]
    if not np.all(np.isfinite(As)) or np.linalg.cond(As) > max_cond:
        raise np.linalg.LinAlgError("singular up to row and column scaling")
    return c[:, None] * np.linalg.solve(As, r[:, None] * B)


@dataclass(frozen=True)
class DelayLink:
    """A delayed channel cut out of the model: ``block``, its delay ``T`` (s, as the channel
    applies it), its ``n`` elements and its packet period ``h`` (s, for ``delay_model: zoh``)."""

    block: str
    T: float
    n: int
    h: float = 0.0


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
    #: the delayed channels cut out of ``A, B, C, D``: after the requested inputs come their
    #: outputs (``'<block>.y[i]'``), after the requested outputs their inputs (``.u[i]``)
    delays: list[DelayLink] = field(default_factory=list)
    delay_model: str = "exact"
    #: what was left out of the model and why (sampled blocks no output depends on)
    notes: list[str] = field(default_factory=list)
    #: how the engine steps the diagram (``solver.coupling`` resolved, and the RK4 substeps
    #: per communication step under ``monolithic``): what the engine's step map needs
    coupling: str = "monolithic"
    substeps: int = 1

    @property
    def n_delayed(self) -> int:
        """Elements carried by the delayed channels (m)."""
        return sum(d.n for d in self.delays)

    @property
    def n_in(self) -> int:
        """The requested inputs (the columns of B and D before the channels' outputs)."""
        return len(self.inputs) - self.n_delayed

    @property
    def n_out(self) -> int:
        """The requested outputs (the rows of C and D before the channels' inputs)."""
        return len(self.outputs) - self.n_delayed

    def system(self):
        """The model as a ``control.StateSpace``, its signals named ``block:port[i]``
        (python-control reserves ``.`` for its own subsystem names). Refused with delays:
        ``exp(-s T)`` has no finite state space (use :meth:`frequency_response`, or a Pade
        approximation of the cut system's loop, its order stated)."""
        import control

        if self.delays:
            raise LinearizationError(
                "the model has delays ("
                + ", ".join(f"'{d.block}' {d.T:g} s" for d in self.delays)
                + "): exp(-s T) has no finite state space; use frequency_response(), or "
                "close the cut system (A, B, C, D with the channels' signals) with a Pade "
                "approximation of stated order"
            )

        def label(names: list[str]) -> list[str]:
            return [n.replace(".", ":", 1) for n in names]

        return control.ss(
            self.A, self.B, self.C, self.D, inputs=label(self.inputs),
            outputs=label(self.outputs), states=label(self.states) or None,
        )  # fmt: skip

    def cut_response(self, freqs_hz: Sequence[float]) -> np.ndarray:
        """The cut system's ``C (jwI - A)^-1 B + D``, shape (frequencies, all outputs, all
        inputs): without delays, the model's response."""
        n = self.A.shape[0]
        out = np.empty((len(freqs_hz), self.C.shape[0], self.B.shape[1]), dtype=complex)
        eye = np.eye(n)
        for k, f in enumerate(freqs_hz):
            s = 2j * math.pi * f
            if n:
                out[k] = self.C @ np.linalg.solve(s * eye - self.A, self.B) + self.D
            else:
                out[k] = self.D
        return out

    def delay_factors(self, freqs_hz: Sequence[float]) -> np.ndarray:
        """``E``: the diagonal of the delays, ``exp(-jw T)`` per channel element (times the
        hold ``(1 - exp(-jw h)) / (jw h)`` with ``delay_model: zoh``), shape (frequencies, m)."""
        w = 2 * math.pi * np.asarray(freqs_hz, float)[:, None]
        T = np.array([d.T for d in self.delays for _ in range(d.n)], float)[None, :]
        E = np.exp(-1j * w * T)
        if self.delay_model == "zoh":
            h = np.array([d.h for d in self.delays for _ in range(d.n)], float)[None, :]
            x = w * h
            with np.errstate(invalid="ignore", divide="ignore"):
                hold = np.where(x > 0, (1 - np.exp(-1j * x)) / (1j * np.where(x > 0, x, 1)), 1)
            E = E * hold
        return E

    def delay_loop(self, freqs_hz: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """What a Nyquist test of the delay loop needs: ``G_dd`` (frequencies, m, m), the cut
        system's response from the channels' outputs to their inputs, and ``E`` (frequencies,
        m), the delays' diagonal factors; the loop is closed by ``y_d = E u_c``, its return
        difference ``det(I - E G_dd)``."""
        G = self.cut_response(freqs_hz)
        return G[:, self.n_out :, self.n_in :], self.delay_factors(freqs_hz)

    def frequency_response(self, freqs_hz: Sequence[float]) -> np.ndarray:
        """``G(j 2 pi f)`` between the requested signals, shape (outputs, inputs,
        frequencies): ``C (jwI - A)^-1 B + D``, with delays closed exactly,
        ``G_zw + G_zd (I - E G_cd)^-1 E G_cw``."""
        G = self.cut_response(freqs_hz)
        if self.delays:
            p, q = self.n_out, self.n_in
            E = self.delay_factors(freqs_hz)
            m = E.shape[1]
            EG = E[:, :, None] * G[:, p:, :q]  # E G_cw
            loop = np.eye(m)[None] - E[:, :, None] * G[:, p:, q:]  # I - E G_cd
            G = G[:, :p, :q] + G[:, :p, q:] @ np.linalg.solve(loop, EG)
        return np.moveaxis(G, 0, 2)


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


def _channel_delay(name: str, blk: Channel, p, h: float) -> DelayLink | None:
    """The channel as a delay (None: delay 0, a direct connection), or refused."""
    random = [
        why
        for cond, why in (
            (p.jitter > 0.0, f"jitter {p.jitter:g} s"),
            (p.loss_model != "none", f"packet loss ({p.loss_model})"),
            (p.delay_input, "a delay from its input d"),
        )
        if cond
    ]
    if random:
        raise LinearizationError(
            f"block '{name}' (channel) has {' and '.join(random)}: a random or time-varying "
            "delay has no linear time-invariant model; set it to a constant delay for the "
            "analysis, or estimate from a run (cosim transparency --simulate)"
        )
    if p.passthrough:
        return None
    T = float(p.delay)
    if p.fractional == "hold":  # read at the first communication point after arrival
        T = math.ceil(T / h - 1e-9) * h
    return DelayLink(name, T, int(p.n), float(p.sample_time) or h)


def _reaching(dg: Diagram, targets: set[str]) -> set[str]:
    """The blocks with a wire path to any of ``targets`` (the targets included)."""
    feeds: dict[str, set[str]] = {}
    for w in dg.wires:
        feeds.setdefault(w.dst, set()).add(w.src)
    seen, todo = set(targets), list(targets)
    while todo:
        for src in feeds.get(todo.pop(), ()):
            if src not in seen:
                seen.add(src)
                todo.append(src)
    return seen


def _classify(dg: Diagram, in_refs, out_refs) -> tuple[dict[str, str], list[DelayLink], list[str]]:
    """Each block's part in the model: 'model' (continuous or static), 'direct' (a channel
    of delay 0), 'cut' (a delayed channel), 'drop' (sampled, no requested output depends
    on it); with the delays and the notes. Refuses FMUs and sampled blocks in the loop."""
    h = dg.scenario.solver.step
    needed = _reaching(dg, {r[0] for r in out_refs})
    kinds: dict[str, str] = {}
    delays: list[DelayLink] = []
    notes: list[str] = []
    own_rate = rates.sampled(dg)
    for name, node in dg.nodes.items():
        blk = node.block
        if name in own_rate and name in needed:
            n, ts = own_rate[name]
            raise LinearizationError(
                f"block '{name}' ({blk.type_name}) runs at its own sample_time {ts:g} s "
                f"({n} steps) with a zero-order hold on its outputs: a sampled-data loop has "
                "no continuous-time linear model here (the hold is not a delay to "
                "approximate silently); remove its sample_time for the analysis, or estimate "
                "from a run (cosim transparency --simulate)"
            )
        if isinstance(blk, ExternalStateBlock):
            raise LinearizationError(
                f"block '{name}' is an FMU: its state lives in the FMU, so it has no linear "
                "model here; linearize the native twin of the diagram"
            )
        if isinstance(blk, Channel):
            link = _channel_delay(name, blk, node.params, h)
            kinds[name] = "direct" if link is None else "cut"
            if link is not None:
                delays.append(link)
            continue
        if not blk.has_state or isinstance(blk, ContinuousBlock):
            kinds[name] = "model"
            continue
        if name not in needed:
            kinds[name] = "drop"
            notes.append(
                f"block '{name}' ({blk.type_name}) is sampled and no output analysed depends "
                "on it: left out"
            )
            continue
        raise LinearizationError(
            f"block '{name}' ({blk.type_name}) is sampled and in the loop of the signals "
            "analysed: a sampled block (time-varying, and nonlinear where it switches, as a "
            "passivity controller's damper does) has no place in a linear continuous-time "
            "model; estimate from a run instead (cosim transparency --simulate), or remove it "
            "for the analysis (a noise block: connect around it)"
        )
    for blk_name, *_ in in_refs:
        if kinds[blk_name] == "drop":
            raise LinearizationError(
                f"input at block '{blk_name}': no output analysed depends on it "
                "(a sampled block left out of the model)"
            )
    return kinds, delays, notes


def linearize(
    dg: Diagram,
    inputs: Sequence[str],
    outputs: Sequence[str],
    *,
    t: float | None = None,
    initial: Mapping[str, Mapping[str, Any]] | None = None,
    delay_model: str = "exact",
) -> Linearization:
    """Linearize ``dg`` about the states at ``t`` (default: the solver's start) given by the
    blocks' initial states, overridden per block by ``initial`` (``{block: {state: value}}``,
    the scenario's ``initial:`` format). ``inputs``/``outputs``: signals ``block.port`` or
    ``block.port[i]``. Delayed channels are cut (:attr:`Linearization.delays`; at the
    operating point their outputs equal their inputs, a steady state of the delay);
    ``delay_model``: ``exact`` or ``zoh`` (see the module's text). Raises
    :class:`LinearizationError` with the reason where the diagram has no linear model."""
    if delay_model not in DELAY_MODELS:
        raise LinearizationError(
            f"delay_model {delay_model!r}: expected one of {', '.join(DELAY_MODELS)}"
        )
    sc = dg.scenario
    t = sc.solver.start if t is None else float(t)
    inputs = [inputs] if isinstance(inputs, str) else list(inputs)
    outputs = [outputs] if isinstance(outputs, str) else list(outputs)
    names = list(dg.nodes)
    in_refs = _refs(dg, inputs, "input")
    out_refs = _refs(dg, outputs, "output")
    kinds, delays, notes = _classify(dg, in_refs, out_refs)
    modelled = lambda name: kinds[name] == "model" and dg.nodes[name].block.has_state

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
    X = [list(x0.get(name, c.x0[b])) for b, name in enumerate(c.names)]
    cut_ix = [c.names.index(d.block) for d in delays]
    try:
        # a delayed channel's output is its held value: hold its input (a steady state of
        # the delay), one pass per channel on a path at most
        for _ in range(len(cut_ix) + 1):
            m.output_pass(t, X)
            moved = False
            for b in cut_ix:
                n = len(c.U[b][0])
                if X[b][CHANNEL_HEAD : CHANNEL_HEAD + n] != list(c.U[b][0]):
                    X[b][CHANNEL_HEAD : CHANNEL_HEAD + n] = list(c.U[b][0])
                    moved = True
            if not moved:
                break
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
        if modelled(name):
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
        if kinds[name] in ("cut", "drop"):  # outputs: injected (cut) or constant (dropped)
            continue
        if kinds[name] == "direct":  # y = u
            for j in range(node.in_sizes["u"]):
                D[y_ix[(b, 0, j)], u_ix[(b, 0, j)]] = 1.0
            continue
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
    # the cut channels: their outputs are inputs of the cut system, their inputs outputs
    cut_y = [y_ix[(bidx[dl.block], 0, j)] for dl in delays for j in range(dl.n)]
    cut_u = [u_ix[(bidx[dl.block], 0, j)] for dl in delays for j in range(dl.n)]
    nw = len(in_refs) + len(cut_y)
    Ey = np.zeros((ny, nw))  # injections into outputs
    Eu = np.zeros((nu, nw))  # injections into inputs
    for col, (blk_name, kind, port, el) in enumerate(in_refs):
        b = bidx[blk_name]
        if kind == "out":
            Ey[y_ix[(b, port, el)], col] = 1.0
        else:
            Eu[u_ix[(b, port, el)], col] = 1.0
    for k, row in enumerate(cut_y):
        Ey[row, len(in_refs) + k] = 1.0
    # y_tot = C x + D u + Ey w; u = M y_tot + Eu w
    I_MD = np.eye(nu) - M @ D
    rhs = np.hstack([M @ C, M @ Ey + Eu])
    if nu:
        try:
            K = solve_equilibrated(I_MD, rhs)
        except np.linalg.LinAlgError:
            raise LinearizationError(
                "the diagram's algebraic loops have no unique linear solution at the "
                "operating point (I - M D is singular: its condition number, rows and columns "
                f"equilibrated, exceeds {SINGULAR_COND:g})"
            ) from None
    else:
        K = np.zeros((0, nx + nw))
    Ku_x, Ku_w = K[:, :nx], K[:, nx:]
    A_cl = A + B @ Ku_x
    B_cl = B @ Ku_w
    Cy = C + D @ Ku_x
    Dy = D @ Ku_w + Ey
    S = np.zeros((len(out_refs), ny))
    for row, (blk_name, _, port, el) in enumerate(out_refs):
        S[row, y_ix[(bidx[blk_name], port, el)]] = 1.0
    C_out = np.vstack([S @ Cy, Ku_x[cut_u]]) if cut_u else S @ Cy
    D_out = np.vstack([S @ Dy, Ku_w[cut_u]]) if cut_u else S @ Dy
    names_of = lambda refs: [
        f"{blk_name}.{dg.nodes[blk_name].block.outputs[port].name}[{el}]"
        if kind == "out"
        else f"{blk_name}.{dg.nodes[blk_name].block.inputs[port].name}[{el}]"
        for blk_name, kind, port, el in refs
    ]
    in_names = names_of(in_refs) + [f"{dl.block}.y[{j}]" for dl in delays for j in range(dl.n)]
    out_names = names_of(out_refs) + [f"{dl.block}.u[{j}]" for dl in delays for j in range(dl.n)]
    return Linearization(
        A_cl, B_cl, C_out, D_out, in_names, out_names, state_names, t, delays, delay_model,
        notes, m.coupling, m.mono.substeps if m.mono is not None else 1,
    )  # fmt: skip
