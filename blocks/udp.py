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
newest (old or repeated), more than ``max_gap`` above it (default 10^6: a stray datagram,
not the peer) or of 2^53 and more, or with a value that is not finite. Neither bad nor lost
data stops the run. Two guards keep one stray datagram from locking the peer out:

* a jump ahead by more than ``max_gap`` is dropped, not adopted (the first datagram of a run
  has no newest to jump from: any ``seq`` in 1..2^53-1 is taken);
* *re-synchronisation*: ``resync`` datagrams in a row (default 10) that are each older than
  the newest but in increasing order among themselves (a peer restarted from 1, or a real
  peer behind a stray first datagram) make the last of them the newest: ``y`` follows it,
  ``lost`` counts the gaps inside that run, and the ``resync - 1`` before it stay counted
  in ``bad``. A datagram taken in the ordinary way, or one not above the last of the run,
  ends the run, so a late or repeated datagram on a live link does not re-synchronise; only
  ``resync`` datagrams delivered in order but behind a newer one would (a reordering that
  long is taken for a restart: raise ``resync`` on such a network).

After ``timeout`` s of simulated time without a datagram (``age h > timeout``) the data is
stale and ``stale`` says what ``y`` is: ``hold`` the last values, ``zero`` zeros, ``error``
fail the run naming the block and port.

Sockets are opened in ``setup`` and closed in ``terminate`` (also after a failure). These
blocks run under every engine: the compiled engine calls their step as a Python method, so a
diagram with them runs as generated Python, not C (``run.json`` ``engine_note``). They are
meant for real-time runs (``solver.real_time``); without it the loop runs as fast as it
computes and a peer sees a burst.
"""

from __future__ import annotations

import errno
import math
import socket
import struct

from cosim.engine.block import DiscreteBlock, Param, Params, Port, State
from cosim.engine.registry import register
from cosim.engine.symbolic import TracingError
from cosim.errors import BlockRuntimeError, CosimError

HEADER = struct.Struct("<Qd")  # seq, time
MAX_SEQ = 2**53  # a sequence number a float state holds exactly
MAX_GAP = 1_000_000  # udp_in max_gap: sequence numbers a datagram may skip ahead
RESYNC = 10  # udp_in resync: older datagrams, in increasing order, that re-synchronise
MAX_DRAIN = 10_000  # datagrams read per step at most (a flood cannot stall the loop)
STALE = ("hold", "zero", "error")


def datagram_format(n: int) -> struct.Struct:
    """The datagram of ``n`` values: ``'<Qd' + 'd' * n`` (16 + 8 n bytes)."""
    return struct.Struct("<Qd" + "d" * n)


def pack(seq: int, t: float, values) -> bytes:
    """One datagram: sequence number ``seq``, time stamp ``t`` (s), the ``values``."""
    return datagram_format(len(values)).pack(seq, t, *values)


def _bind_advice(e: OSError, p: Params) -> str:
    """What to do about a failed ``bind`` to ``params.bind:params.port``, after its error."""
    if isinstance(e, socket.gaierror) or e.errno in (errno.EADDRNOTAVAIL, errno.EINVAL):
        return (
            f"params.bind {p.bind!r} is not an address of this machine: use 127.0.0.1, "
            "0.0.0.0 (every interface) or one of its interfaces' addresses"
        )
    if e.errno == errno.EACCES:
        return "ports below 1024 need privileges: choose params.port of 1024 or more"
    if e.errno == errno.EADDRINUSE:
        return "choose another params.port (or stop what uses it)"
    return "check params.bind and params.port"


def _send_advice(e: OSError, p: Params) -> str:
    """What to do about a peer address ``params.host:params.port`` that cannot be used."""
    if isinstance(e, socket.gaierror):
        return f"params.host {p.host!r} is not a known host name or IPv4 address"
    return "check params.host and params.port"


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

    def terminate(self, x) -> None:
        """Close the socket its ``setup`` opened (also after a failed run)."""
        sock = getattr(self, "sock", None)
        if sock is not None:
            sock.close()
            self.sock = None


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
                f"block '{name}' (udp_out): cannot send to {p.host}:{p.port}: {e}; "
                + _send_advice(e, p)
            ) from None
        self.sock.setblocking(False)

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
        Param(
            "max_gap",
            MAX_GAP,
            "sequence numbers a datagram may skip ahead of the newest; further: bad",
            "int",
            minimum=1,
        ),
        Param(
            "resync",
            RESYNC,
            "older datagrams in increasing order in a row that become the newest (a restart)",
            "int",
            minimum=2,
        ),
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
        State("run_seq", 1, 0.0, "the last of a run of older datagrams (0: no run)"),
        State("run", 1, 0.0, "older datagrams in increasing order in a row"),
        State("run_lost", 1, 0.0, "sequence numbers skipped inside that run"),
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
                f"block '{name}' (udp_in): cannot listen on {p.bind}:{p.port}: {e}; "
                + _bind_advice(e, p)
            ) from None
        self.sock.setblocking(False)

    def output(self, t, x, u, p):
        n = p.n
        return (x[:n], [x[2 * n + 2]], [x[2 * n + 3]], [x[2 * n + 4]], [x[2 * n + 1]])

    def update(self, t, x, u, p):
        n = p.n
        held = x[n : 2 * n]
        seq, stamp, age, lost, bad, run_seq, run, run_lost = x[2 * n :]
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
            if not 0 < s < MAX_SEQ or not all(map(math.isfinite, vals[1:])):
                bad += 1.0  # out of range or not finite
                continue
            if s <= seq:  # old or repeated: part of a run of them (a restarted peer)?
                if run > 0.0 and s > run_seq:
                    run, run_lost = run + 1.0, run_lost + (s - run_seq - 1)
                else:
                    run, run_lost = 1.0, 0.0
                run_seq = float(s)
                if run < p.resync:
                    bad += 1.0
                    continue
                lost += run_lost  # re-synchronised: the run's last is the newest
            elif seq > 0.0 and s > seq + p.max_gap:
                bad += 1.0  # a jump far ahead: a stray datagram, not adopted
                continue
            elif seq > 0.0 and s > seq + 1:
                lost += s - seq - 1  # a gap in the sequence
            seq, stamp, held = float(s), vals[1], list(vals[2:])
            run, run_seq, run_lost = 0.0, 0.0, 0.0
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
        return [*y, *held, seq, stamp, age, lost, bad, run_seq, run, run_lost]
