"""Device I/O over UDP: ``udp_out`` sends a vector each communication step, ``udp_in``
receives one.

The datagram (little endian, ``struct`` format ``'<Qd' + 'd' * n``, ``16 + 8 n`` bytes)::

    offset 0   uint64   seq     sequence number, 1, 2, 3, ... (0 is never sent)
    offset 8   float64  time    the sender's time stamp (s; udp_out: the simulated t_k)
    offset 16  float64  value[0] ... value[n-1]

Both blocks are sampled blocks with side effects: the I/O happens in their sampled update,
once per communication step, never in ``output`` (which the engine may call several times a
step: RK4 stages of ``coupling: monolithic``, algebraic-loop iterations). At point ``t_k`` the
master's output pass sees the values received up to the step before; then, in the step
phase, ``udp_out`` sends ``u(t_k)`` stamped ``t_k`` and ``udp_in`` drains every datagram that
has arrived (non-blocking). Under ``gauss-seidel`` and ``jacobi`` alike the sampled blocks
step first, on the inputs of ``t_k``. So a peer that answers a datagram before the next
step's deadline is seen two communication points after the value it answers (a loopback echo
at 1 kHz in real time: lag 2 steps).

``udp_in`` keeps the newest datagram (the highest sequence number): ``y`` its values, held
until a newer one comes, ``stamp`` its time stamp (s), ``age`` the steps since it arrived (0:
it arrived during the last step; counted from the start before the first), ``lost`` the
sequence numbers skipped (a gap from ``seq`` to ``seq' > seq + 1`` loses ``seq' - seq - 1``)
and ``bad`` the datagrams dropped: of the wrong size, with a sequence number not above the
newest (old or repeated) or of 2^53 and more, or with a value that is not finite. Neither
bad nor lost data stops the run. After ``timeout`` s of simulated time without a datagram
(``age h > timeout``) the data is stale and ``stale`` says what ``y`` is: ``hold`` the last
values, ``zero`` zeros, ``error`` fail the run naming the block and port.

Sockets are opened in ``setup`` and closed in ``terminate`` (also after a failure). These
blocks run under every engine: the compiled engine calls their step as a Python method, so a
diagram with them runs as generated Python, not C (``run.json`` ``engine_note``). They are
meant for real-time runs (``solver.real_time``); without it the loop runs as fast as it
computes and a peer sees a burst.
"""

from __future__ import annotations

import math
import socket
import struct

from cosim.engine.block import DiscreteBlock, Param, Params, Port, State
from cosim.engine.registry import register
from cosim.engine.symbolic import TracingError
from cosim.errors import BlockRuntimeError, CosimError

HEADER = struct.Struct("<Qd")  # seq, time
MAX_SEQ = 2**53  # a sequence number a float state holds exactly
MAX_DRAIN = 10_000  # datagrams read per step at most (a flood cannot stall the loop)
STALE = ("hold", "zero", "error")


def datagram_format(n: int) -> struct.Struct:
    """The datagram of ``n`` values: ``'<Qd' + 'd' * n`` (16 + 8 n bytes)."""
    return struct.Struct("<Qd" + "d" * n)


def pack(seq: int, t: float, values) -> bytes:
    """One datagram: sequence number ``seq``, time stamp ``t`` (s), the ``values``."""
    return datagram_format(len(values)).pack(seq, t, *values)


def _check_port(p: Params, what: str) -> list[str]:
    if not 1 <= p.port <= 65535:
        return [f"parameter 'port': {what} needs a UDP port in 1..65535, got {p.port}"]
    return []


class _SampledIO(DiscreteBlock):
    """A sampled block whose update does I/O: one update per communication step, called
    (never traced) by the compiled engine."""

    def check_params(self, p: Params) -> list[str]:
        if p.sample_time != 0.0:
            return [
                f"parameter 'sample_time': {self.type_name} exchanges once per communication "
                f"step; use 0 (got {p.sample_time:g} s)"
            ]
        return []

    python_only = (
        "does network I/O in its step, which the generated Python calls once per step "
        "(C would need the sockets in C)"
    )

    #: s: the communication step, as the last step was called with (udp_in's age unit)
    _h = 0.0

    def step(self, t, h, x, u, p):
        self._h = h
        return self.update(t, x, u, p)  # once per communication step

    def traced_step(self, t, h, x, u, p):
        raise TracingError(f"{self.type_name} does network I/O in Python")


@register("udp_out")
class UdpOut(_SampledIO):
    """Sends ``u`` to ``host:port`` once per communication step, as the datagram ``(seq,
    t_k, u(t_k))`` (module docstring); ``sent`` is the last sequence number used before
    ``t_k``, ``errors`` counts the sends the network refused (the run goes on; the peer sees
    the gap as lost)."""

    params = (
        Param("n", 1, "values per datagram", "int", minimum=1),
        Param("host", "127.0.0.1", "the peer's address", "str"),
        Param("port", 47101, "the peer's UDP port (1..65535; examples/udp_peer's)", "int"),
        Param("sample_time", 0.0, "must be 0: every communication step", minimum=0.0),
    )
    inputs = (Port("u", "n", "the values sent"),)
    outputs = (
        Port(
            "sent", 1, "the last sequence number used (datagrams sent or refused)", feedthrough=()
        ),
        Port("errors", 1, "sends refused by the network", feedthrough=()),
    )
    states = (State("sent", 1, 0.0), State("errors", 1, 0.0))

    def check_params(self, p: Params) -> list[str]:
        return super().check_params(p) + _check_port(p, "udp_out")

    def setup(self, name: str, p: Params, base_dir: str) -> None:
        self.name = name
        self.fmt = datagram_format(p.n)
        try:
            self.addr = socket.getaddrinfo(p.host, p.port, socket.AF_INET, socket.SOCK_DGRAM)[0][4]
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        except OSError as e:
            raise CosimError(
                f"block '{name}' (udp_out): cannot send to {p.host}:{p.port}: {e}; check "
                "params.host and params.port"
            ) from None
        self.sock.setblocking(False)

    def terminate(self, x) -> None:
        sock = getattr(self, "sock", None)
        if sock is not None:
            sock.close()
            self.sock = None

    def output(self, t, x, u, p):
        return ([x[0]], [x[1]])

    def update(self, t, x, u, p):
        seq = int(x[0]) + 1
        try:
            self.sock.sendto(self.fmt.pack(seq, t, *u[0]), self.addr)
        except OSError:  # ECONNREFUSED after an ICMP error, a full buffer: counted
            return [float(seq), x[1] + 1.0]
        return [float(seq), x[1]]


@register("udp_in")
class UdpIn(_SampledIO):
    """Receives the newest datagram of ``n`` values on ``bind:port`` each communication step
    (module docstring): ``y`` held, ``stamp`` (s), ``age`` (steps), ``lost`` and ``bad``
    (counts)."""

    params = (
        Param("n", 1, "values per datagram", "int", minimum=1),
        Param("port", 47102, "the UDP port listened on (1..65535; examples/udp_peer's)", "int"),
        Param("bind", "127.0.0.1", "the address listened on (0.0.0.0: every interface)", "str"),
        Param("timeout", 0.1, "s of simulated time without a datagram before y is stale"),
        Param("stale", "hold", "y once stale: hold | zero | error", "choice", choices=STALE),
        Param("initial", 0.0, "y before the first datagram", "vector", size="n"),
        Param("sample_time", 0.0, "must be 0: every communication step", minimum=0.0),
    )
    outputs = (
        Port("y", "n", "the newest values received (held)", feedthrough=()),
        Port("age", 1, "steps since the newest datagram arrived", feedthrough=()),
        Port("lost", 1, "sequence numbers skipped", feedthrough=()),
        Port("bad", 1, "datagrams dropped (size, order, non-finite)", feedthrough=()),
        Port("stamp", 1, "the newest datagram's time stamp (s)", feedthrough=()),
    )
    states = (
        State("y", "n", 0.0, "the newest values"),
        State("held", "n", 0.0, "the newest values as received (y before a stale policy)"),
        State("seq", 1, 0.0, "the newest sequence number (0: none yet)"),
        State("stamp", 1, 0.0, "its time stamp (s)"),
        State("age", 1, 0.0, "steps since it arrived"),
        State("lost", 1, 0.0, "sequence numbers skipped"),
        State("bad", 1, 0.0, "datagrams dropped"),
    )

    def check_params(self, p: Params) -> list[str]:
        out = super().check_params(p) + _check_port(p, "udp_in")
        if not p.timeout > 0.0:
            out.append(f"parameter 'timeout': must be a positive number of s, got {p.timeout}")
        return out

    def default_initial(self, s, p):
        return p.initial if s.name in ("y", "held") else s.default

    def setup(self, name: str, p: Params, base_dir: str) -> None:
        self.name = name
        self.size = datagram_format(p.n).size
        self.fmt = datagram_format(p.n)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((p.bind, p.port))
        except OSError as e:
            self.sock.close()
            self.sock = None
            raise CosimError(
                f"block '{name}' (udp_in): cannot listen on {p.bind}:{p.port}: {e}; choose "
                "another params.port (or stop what uses it)"
            ) from None
        self.sock.setblocking(False)

    def terminate(self, x) -> None:
        sock = getattr(self, "sock", None)
        if sock is not None:
            sock.close()
            self.sock = None

    def output(self, t, x, u, p):
        n = p.n
        return (x[:n], [x[2 * n + 2]], [x[2 * n + 3]], [x[2 * n + 4]], [x[2 * n + 1]])

    def update(self, t, x, u, p):
        n = p.n
        held = x[n : 2 * n]
        seq, stamp, age, lost, bad = x[2 * n :]
        fresh = False
        size, unpack, recv = self.size, self.fmt.unpack, self.sock.recv
        for _ in range(MAX_DRAIN):  # every datagram pending, oldest first
            try:
                data = recv(size + 1)  # one byte more: a longer datagram is seen as such
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # an ICMP error queued on the socket: nothing to read
                continue
            if len(data) != size:
                bad += 1.0
                continue
            vals = unpack(data)
            s = vals[0]
            if not seq < s < MAX_SEQ or not all(map(math.isfinite, vals[1:])):
                bad += 1.0  # old, repeated, out of range or not finite
                continue
            if seq > 0.0 and s > seq + 1:
                lost += s - seq - 1  # a gap in the sequence
            seq, stamp, held = float(s), vals[1], list(vals[2:])
            fresh = True
        age = 0.0 if fresh else age + 1.0  # as seen at the next point, t + h
        y = held
        if age * self._h > p.timeout:  # stale
            if p.stale == "zero":
                y = [0.0] * n
            elif p.stale == "error":
                raise BlockRuntimeError(
                    self.name,
                    "step",
                    t,
                    f"udp_in: no datagram on port {p.port} for {age * self._h:.6g} s "
                    f"(params.timeout {p.timeout:g} s, stale: error); is the peer running?",
                )
        return [*y, *held, seq, stamp, age, lost, bad]
