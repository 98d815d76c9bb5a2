"""A communication channel: a vector signal carried in packets from one side to the other,
with delay, jitter, packet loss and out-of-order arrival. One block per direction.

Packets are sent at the sample instants ``t_k`` (every communication step with
``sample_time: 0``, else every ``sample_time`` s), each carrying the input sampled then. Packet
``k`` arrives at ``a_k = t_k + d_k`` (or never, if lost), with

    d_k = delay + j_k          j_k: jitter, drawn per packet (uniform on [0, jitter], or
                               half-normal |N(0, jitter^2)|), 0 without jitter
    d_k = d(t_k) + j_k         with ``delay_input: true``, the input ``d`` (s)

The receiver outputs the newest packet (highest ``k``) among those arrived by ``t``, and holds
it until a newer one arrives: a lost packet holds the last value, and a packet that arrives
after a newer one (out of order) is dropped. Before the first arrival the output is
``initial``.

Arrivals are seen at the communication points: a packet that arrives between two of them is
seen from the next one (``fractional: hold``, the default), so a constant delay of D steps
gives exactly ``y[k] = u[k - D]`` and 2.5 steps act as 3. ``fractional: interpolate`` instead
reads the channel as a delay line (constant delay, no jitter or loss): ``y(t) = u(t - delay)``,
linear between the two samples around ``t - delay``, so a delay of 2.5 steps is ``(u[k-2] +
u[k-3]) / 2``. The shortest delay a sampled channel gives is one sample (a packet sent at
``t_k`` is read from ``t_(k+1)`` on); ``delay: 0`` without jitter, loss or an input delay is a
direct connection instead (``y = u``, with feedthrough).

Loss, per packet: ``bernoulli`` (each lost with probability ``loss``) or ``gilbert_elliott``
(a good/bad Markov chain per packet: good to bad with ``p_gb``, bad to good with ``p_bg``,
lost with probability ``loss_good`` / ``loss_bad`` in each state), from a counter-based
generator (``seed``, packet index): a seed gives the same pattern in every engine.

State (so the master can hold it, and every engine runs it): the next packet index, the last
packet read (kept only where packets can overtake each other: with jitter or an input delay),
the loss chain's state, the held value, and a shift register of the ``buffer`` packets sent
last, newest first, each its arrival time (``fractional: interpolate``: its send time) and its
value. More than ``buffer`` packets in flight is an error that says so.

The register, not a ring indexed by the packet number, so that the compiled engine traces the
channel (no indexing by a value): each step moves ``buffer`` slots and the receiver selects
among them, ``O(buffer)`` operations per step (``benchmarks/bench_delay.py`` measures them).
Without jitter or an input delay the arrival times grow with the packet index, so the newest
packet arrived is the first arrived slot and no read index is needed; with them a slot counts
only if its packet is newer than the last one read (out of order: dropped). Every slot is
compared and selected (``a if c else b``, one code path for floats and the tracer), oldest
first, so the newest arrived packet is the one kept.
"""

from __future__ import annotations

from typing import Any

from blocks.discrete import splitmix64, standard_normal
from cosim.engine.block import DiscreteBlock, Param, Params, Port, State
from cosim.engine.registry import register
from cosim.engine.symbolic import apply, select

_MASK64 = (1 << 64) - 1
_TWO_POW_M53 = 2.0**-53
HEAD = 3  # next index, last index read, loss-chain state
JITTER = ("uniform", "half_normal")
LOSS = ("none", "bernoulli", "gilbert_elliott")
FRACTIONAL = ("hold", "interpolate")
NEVER = 1e300  # s: the arrival time of a lost packet (a finite state, as the engine requires)


def uniform(seed: int, index: int, stream: int) -> float:
    """A uniform sample on [0, 1) determined by ``(seed, index, stream)``."""
    h = splitmix64(splitmix64(splitmix64(seed & _MASK64) ^ (index & _MASK64)) ^ stream)
    return (h >> 11) * _TWO_POW_M53


def packet_uniform(seed_hash: int, k: float, stream: int) -> float:
    """:func:`uniform` of packet ``k`` (a float counter): the draw the compiled engine calls
    (C: ``c_packet_uniform``, the same 64-bit integer operations)."""
    return uniform(seed_hash, int(k), stream)


def packet_normal(seed_hash: int, k: float, element: int) -> float:
    """:func:`blocks.discrete.standard_normal` of packet ``k`` (C: ``c_packet_normal``)."""
    return standard_normal(seed_hash, int(k), element)


def packets_in_flight(full: Any, old: float, buffer: float) -> float:
    """0.0, or (``full`` true: packet ``old`` leaves the register before it arrived) the
    error that the buffer is too small (C: ``c_in_flight``)."""
    if full:
        N = int(buffer)
        raise ValueError(
            f"more than {N} packets in flight (packet {int(old)} not yet arrived when "
            f"packet {int(old) + N} is sent): raise the channel's buffer"
        )
    return 0.0


def _larger(a: Any, b: Any) -> Any:
    """Python's ``max(a, b)`` (``a`` unless ``b > a``: its NaN and signed zeros), traced."""
    return select(b > a, b, a)


def _above(t: Any) -> Any:
    """``t + 1e-9 max(1, |t|)`` (s): the latest arrival time seen at ``t``."""
    return t + 1e-9 * _larger(1.0, abs(t))


@register("channel")
class Channel(DiscreteBlock):
    """A one-way packet channel: ``y(t)`` is the newest packet of ``u`` arrived by ``t`` (see
    the module's text for delay, jitter, loss and out-of-order packets)."""

    params = (
        Param("n", 1, "size of u and y", "int", minimum=1),
        Param("delay", 0.0, "constant delay (s)", minimum=0.0),
        Param("delay_input", False, "take the delay from the input d (s) per packet", "bool"),
        Param("jitter", 0.0, "jitter scale (s): uniform width or half-normal sigma", minimum=0.0),
        Param("jitter_distribution", "uniform", "uniform or half_normal", "choice", choices=JITTER),
        Param("loss_model", "none", "none, bernoulli or gilbert_elliott", "choice", choices=LOSS),
        Param("loss", 0.0, "bernoulli: probability a packet is lost", minimum=0.0),
        Param("p_gb", 0.0, "gilbert_elliott: good to bad, per packet", minimum=0.0),
        Param("p_bg", 1.0, "gilbert_elliott: bad to good, per packet", minimum=0.0),
        Param("loss_good", 0.0, "gilbert_elliott: loss in the good state", minimum=0.0),
        Param("loss_bad", 1.0, "gilbert_elliott: loss in the bad state", minimum=0.0),
        Param("seed", 0, "seed of the jitter and loss draws", "int"),
        Param("fractional", "hold", "hold or interpolate", "choice", choices=FRACTIONAL),
        Param("sample_time", 0.0, "packet period (s); 0 = every communication step", minimum=0.0),
        Param("buffer", 512, "packets in flight at most", "int", minimum=1),
        Param("initial", 0.0, "output before the first packet arrives", "vector", size="n"),
    )
    inputs = (Port("u", "n", "the signal sent"),)
    outputs = (Port("y", "n", "the signal received", feedthrough=()),)
    states = (State("x", "n_state", 0.0, "packet index, last read, loss state, held, ring"),)

    def check_params(self, p: Params) -> list[str]:
        out = [
            f"parameter '{name}': a probability, from 0 to 1, got {getattr(p, name)!r}"
            for name in ("loss", "p_gb", "p_bg", "loss_good", "loss_bad")
            if getattr(p, name) > 1.0
        ]
        if p.buffer > 100_000:
            out.append(f"parameter 'buffer': at most 100000 packets, got {p.buffer}")
        random = p.jitter > 0.0 or p.loss_model != "none" or p.delay_input
        if p.fractional == "interpolate" and random:
            out.append(
                "parameter 'fractional': interpolate reads a constant delay line: no jitter, "
                "loss or input delay (use hold)"
            )
        if p.fractional == "interpolate" and p.delay == 0.0:
            out.append("parameter 'fractional': interpolate needs a delay > 0")
        return out

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        passthrough = (
            p.delay == 0.0 and p.jitter == 0.0 and p.loss_model == "none" and not p.delay_input
        )
        slot = 1 + p.n  # arrival (interpolate: send) time, value
        return (
            p.replace(
                passthrough=passthrough,
                slot=slot,
                n_state=HEAD + p.n + (0 if passthrough else p.buffer) * slot,
                seed_hash=p.seed & _MASK64,
                # structure, not numbers: what the generated code branches on
                jittered=p.jitter > 0.0,
                monotone=not (p.jitter > 0.0 or p.delay_input),
            ),
            problems,
        )

    def configure(self, name, p, base_dir):
        ins = [Port("u", "n", "the signal sent")]
        if p.delay_input:
            ins.append(Port("d", 1, "delay of the packet sent now (s)"))
        self.inputs = tuple(ins)
        ft = ("u",) if p.passthrough else ()
        self.outputs = (Port("y", "n", "the signal received", feedthrough=ft),)
        return []

    def default_initial(self, s, p):
        x = [0.0] * p.n_state
        x[1] = -1.0  # nothing read yet
        x[HEAD : HEAD + p.n] = list(p.initial)
        for j in range(0 if p.passthrough else p.buffer):  # empty: never arriving
            x[HEAD + p.n + j * p.slot] = NEVER
        return x

    # -- the receiver ------------------------------------------------------------------------
    def _arrival(self, x, b: int, p: Params) -> Any:
        """The arrival time (s) of the packet in the slot at ``b``."""
        return x[b] + p.delay if p.fractional == "interpolate" else x[b]

    def _newest(self, t: Any, x, p: Params) -> tuple[Any, list[Any]]:
        """(index, value) of the newest packet arrived by ``t`` (s) and not older than the
        last one read, or (``x[1]``, the held value): every slot compared, oldest first, the
        newest arrived selected (one code path for floats and the tracer)."""
        n, slot, N = p.n, p.slot, p.buffer
        ring = HEAD + n
        seen = _above(t)
        last = x[1]
        held = list(x[HEAD : HEAD + n])
        for j in range(N - 1, -1, -1):
            b = ring + j * slot
            got = self._arrival(x, b, p) <= seen
            if not p.monotone:  # packets overtake each other: only one newer than the last
                idx = x[0] - float(j + 1)
                got = select(got, idx > last, got)
                last = select(got, idx, last)
            held = [select(got, v, w) for v, w in zip(x[b + 1 : b + 1 + n], held)]
        return last, held

    def _interpolated(self, t: Any, x, p: Params) -> list[Any]:
        """``u(t - delay)`` from the samples sent, linear between the two around it: the
        newest sample sent by ``t - delay`` and the one after it, selected oldest first, then
        one division."""
        n, slot, N = p.n, p.slot, p.buffer
        ring = HEAD + n
        target = t - p.delay
        seen = _above(target)
        held = list(x[HEAD : HEAD + n])  # t - delay before the first sample
        s, s1, lo, hi, pair = 0.0, 1.0, held, held, 0.0
        for j in range(N - 1, 0, -1):
            b = ring + j * slot
            got = x[b] <= seen
            s, s1 = select(got, x[b], s), select(got, x[b - slot], s1)
            lo = [select(got, v, w) for v, w in zip(x[b + 1 : b + 1 + n], lo)]
            hi = [select(got, v, w) for v, w in zip(x[b - slot + 1 : b - slot + 1 + n], hi)]
            pair = select(got, 1.0, pair)
        newest = x[ring] <= seen  # the newest sample is older than t - delay: hold it
        use = select(newest, 0.0, pair)
        w = (target - s) / select(use > 0.5, s1 - s, 1.0)
        mixed = [a + w * (c - a) for a, c in zip(lo, hi)]
        return [
            select(newest, v, select(use > 0.5, m, h))
            for v, m, h in zip(x[ring + 1 : ring + 1 + n], mixed, held)
        ]

    def output(self, t, x, u, p):
        if p.passthrough:
            return (list(u[0]),)
        if p.fractional == "interpolate":
            return (self._interpolated(t, x, p),)
        return (self._newest(t, x, p)[1],)

    # -- the sender --------------------------------------------------------------------------
    def update(self, t, x, u, p):
        if p.passthrough:
            return x
        n, slot, N = p.n, p.slot, p.buffer
        ring = HEAD + n
        last, held = self._newest(t, x, p)  # what the receiver holds from now on
        k = x[0]
        d = _larger(0.0, u[1][0]) if p.delay_input else p.delay
        if p.jittered:
            if p.jitter_distribution == "uniform":
                d = d + p.jitter * apply(packet_uniform, p.seed_hash, k, 3)
            else:
                d = d + p.jitter * abs(apply(packet_normal, p.seed_hash, k, 0))
        lost: Any = False
        bad = x[2]
        if p.loss_model == "bernoulli":
            lost = apply(packet_uniform, p.seed_hash, k, 1) < p.loss
        elif p.loss_model == "gilbert_elliott":
            now = select(x[2] > 0.0, 1.0, select(x[2] < 0.0, 1.0, 0.0))  # x[2] != 0 (finite)
            flip = apply(packet_uniform, p.seed_hash, k, 2) < select(now > 0.5, p.p_bg, p.p_gb)
            bad = select(flip, 1.0 - now, now)  # bad != flip
            lost = apply(packet_uniform, p.seed_hash, k, 1) < select(
                bad > 0.5, p.loss_bad, p.loss_good
            )
        # the packet leaving the register: an error if it has not arrived (and is not lost)
        b = ring + (N - 1) * slot
        a_old = self._arrival(x, b, p)
        if p.monotone:  # not arrived by t means not read
            late = a_old > _above(t)
        else:
            late = (k - float(N)) > last
        apply(packets_in_flight, select(late, a_old < NEVER, late), k - float(N), float(N))
        key = t if p.fractional == "interpolate" else select(lost, NEVER, t + d)  # send, arrival
        return [
            k + 1.0,
            last,
            bad,
            *held,
            key,
            *u[0],
            *x[ring : ring + (N - 1) * slot],
        ]
