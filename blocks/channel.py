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
packet read, the loss chain's state, the held value, and a ring of ``buffer`` packets in
flight (index, send time, arrival time, value). More than ``buffer`` packets in flight is an
error that says so.
"""

from __future__ import annotations

from blocks.discrete import splitmix64, standard_normal
from cosim.engine.block import DiscreteBlock, Param, Params, Port, State
from cosim.engine.registry import register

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
        slot = 3 + p.n
        return (
            p.replace(
                passthrough=passthrough,
                slot=slot,
                n_state=HEAD + p.n + (0 if passthrough else p.buffer) * slot,
                seed_hash=p.seed & _MASK64,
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

    def traceable(self, p: Params) -> bool:
        """A direct connection traces; the packet ring (data-dependent indexing) is called."""
        return p.passthrough

    def default_initial(self, s, p):
        x = [0.0] * p.n_state
        x[1] = -1.0  # nothing read yet
        x[HEAD : HEAD + p.n] = list(p.initial)
        for i in range(0 if p.passthrough else p.buffer):  # empty: index -1, never arriving
            base = HEAD + p.n + i * p.slot
            x[base] = -1.0
            x[base + 2] = NEVER
        return x

    # -- the receiver ------------------------------------------------------------------------
    def _newest(self, t: float, x, p: Params) -> tuple[float, list[float]]:
        """(index, value) of the newest packet arrived by ``t``, or the held one."""
        n, slot, N = p.n, p.slot, p.buffer
        last = x[1]
        k_next = int(x[0])
        ring = HEAD + n
        tol = 1e-9 * max(1.0, abs(t))
        for k in range(k_next - 1, max(int(last), k_next - N - 1), -1):  # newest first
            base = ring + (k % N) * slot
            if x[base] == k and x[base + 2] <= t + tol:
                return float(k), list(x[base + 3 : base + 3 + n])
        return last, list(x[HEAD : HEAD + n])

    def _interpolated(self, t: float, x, p: Params) -> list[float]:
        """``u(t - delay)`` from the samples sent, linear between the two around it."""
        n, slot, N = p.n, p.slot, p.buffer
        k_next = int(x[0])
        ring = HEAD + n
        target = t - p.delay
        later = None
        for k in range(k_next - 1, max(-1, k_next - N - 1), -1):
            base = ring + (k % N) * slot
            if x[base] != k:
                break
            s = x[base + 1]
            vals = x[base + 3 : base + 3 + n]
            if s <= target + 1e-9 * max(1.0, abs(target)):
                if later is None:  # the newest sample is older than t - delay: hold it
                    return list(vals)
                s1, v1 = later
                w = (target - s) / (s1 - s)
                return [a + w * (b - a) for a, b in zip(vals, v1)]
            later = (s, vals)
        return list(x[HEAD : HEAD + n])  # t - delay before the first sample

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
        x = list(x)
        last, held = self._newest(t, x, p)  # what the receiver holds from now on
        x[1] = last
        x[HEAD : HEAD + n] = held
        k = int(x[0])
        d = max(0.0, u[1][0]) if p.delay_input else p.delay
        if p.jitter > 0.0:
            if p.jitter_distribution == "uniform":
                d += p.jitter * uniform(p.seed_hash, k, 3)
            else:
                d += p.jitter * abs(standard_normal(p.seed_hash, k, 0))
        lost = False
        if p.loss_model == "bernoulli":
            lost = uniform(p.seed_hash, k, 1) < p.loss
        elif p.loss_model == "gilbert_elliott":
            bad = x[2] != 0.0
            flip = uniform(p.seed_hash, k, 2) < (p.p_bg if bad else p.p_gb)
            bad = bad != flip
            x[2] = 1.0 if bad else 0.0
            lost = uniform(p.seed_hash, k, 1) < (p.loss_bad if bad else p.loss_good)
        base = HEAD + n + (k % N) * slot
        old = x[base]
        if old > last and x[base + 2] < NEVER:
            raise ValueError(
                f"more than {N} packets in flight (packet {int(old)} not yet arrived when "
                f"packet {k} is sent): raise the channel's buffer"
            )
        x[base] = float(k)
        x[base + 1] = t
        x[base + 2] = NEVER if lost else t + d
        x[base + 3 : base + 3 + n] = list(u[0])
        x[0] = float(k + 1)
        return x
