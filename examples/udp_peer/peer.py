"""A simulated haptic device and its operator, an external peer of a cosim run over UDP.

The device is a 1-DOF mass ``m_d qdd = f_h + f_fb`` (m_d = 0.2 kg) under the operator's hand,
a spring-damper pulling it toward a target ``x_h(t) = A sin(2 pi f t)`` (A = 0.05 m, f =
0.5 Hz): ``f_h = K_h (x_h - q) - B_h qd`` (K_h = 200 N/m, B_h = 5 N s/m), and the force fed
back by the slave, ``f_fb`` (N), the newest value received. The peer integrates its own
dynamics (RK4, the force held over a step) in real time at ``--rate`` Hz, paced to absolute
deadlines as ``solver.real_time`` paces the project's loop, and each step sends ``(q, qd)``.

Datagrams (blocks/udp.py): little endian ``struct '<Qd' + 'd' * n``: uint64 sequence number
(1, 2, ...), float64 time stamp (s), n float64 values. Sent: n = 2 (q m, qd m/s); received:
n = 1 (f_fb N). ``--echo GAIN`` instead sends every datagram back with its values times GAIN.

    python examples/udp_peer/peer.py &
    cosim run examples/udp_peer/slave.yaml --out runs/udp_bench
"""

from __future__ import annotations

import argparse
import math
import socket
import struct
import time

M_D, K_H, B_H, A, F = 0.2, 200.0, 5.0, 0.05, 0.5  # kg, N/m, N s/m, m, Hz


def derivative(t: float, x: tuple[float, float], f_fb: float) -> tuple[float, float]:
    q, qd = x
    f_h = K_H * (A * math.sin(2 * math.pi * F * t) - q) - B_H * qd  # the operator's hand
    return qd, (f_h + f_fb) / M_D  # m_d qdd = f_h + f_fb


def rk4(t: float, h: float, x: tuple[float, float], f: float) -> tuple[float, float]:
    k1 = derivative(t, x, f)
    k2 = derivative(t + h / 2, (x[0] + h / 2 * k1[0], x[1] + h / 2 * k1[1]), f)
    k3 = derivative(t + h / 2, (x[0] + h / 2 * k2[0], x[1] + h / 2 * k2[1]), f)
    k4 = derivative(t + h, (x[0] + h * k3[0], x[1] + h * k3[1]), f)
    return tuple(x[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(2))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--host", default="127.0.0.1", help="where the cosim run listens")
    ap.add_argument("--send-port", type=int, default=47102, help="the run's udp_in port")
    ap.add_argument("--listen-port", type=int, default=47101, help="this peer's port")
    ap.add_argument("--rate", type=float, default=1000.0, help="steps per second (Hz)")
    ap.add_argument("--seconds", type=float, default=60.0, help="the longest it runs (s)")
    ap.add_argument("--idle", type=float, default=1.0,
                    help="stop this long (s) after the last datagram received")  # fmt: skip
    ap.add_argument("--echo", type=float, default=None, metavar="GAIN",
                    help="echo every datagram back with its values times GAIN instead")  # fmt: skip
    a = ap.parse_args(argv)
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1" if a.host == "127.0.0.1" else "0.0.0.0", a.listen_port))
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    if a.echo is not None:
        return echo(rx, tx, a)
    rx.setblocking(False)
    h = 1.0 / a.rate
    x, f_fb, seq, last_in, got, heard = (0.0, 0.0), 0.0, 0, 0, 0, None
    w0 = time.monotonic()
    n_steps = round(a.seconds * a.rate)
    for k in range(n_steps):
        deadline = w0 + k * h  # absolute deadlines, as cosim.engine.realtime
        rest = deadline - time.monotonic() - 2e-4
        if rest > 0:
            time.sleep(rest)
        while time.monotonic() < deadline:
            pass
        while True:  # every pending datagram; the newest in order wins
            try:
                raw = rx.recv(4096)
            except BlockingIOError:
                break
            n = (len(raw) - 16) // 8
            if n < 1 or len(raw) != 16 + 8 * n:
                continue
            s, _, *v = struct.unpack("<Qd" + "d" * n, raw)
            heard = deadline
            if s > last_in and math.isfinite(v[0]):
                last_in, f_fb, got = s, v[0], got + 1
        if heard is not None and deadline - heard > a.idle:
            n_steps = k  # the run has ended
            break
        t = k * h
        seq += 1
        tx.sendto(struct.pack("<Qddd", seq, t, *x), (a.host, a.send_port))
        x = rk4(t, h, x, f_fb)
    print(f"peer: {n_steps} steps, {seq} sent, {got} force datagrams received, "
          f"q = {x[0]:.4f} m")  # fmt: skip
    rx.close()
    tx.close()
    return 0


def echo(rx: socket.socket, tx: socket.socket, a: argparse.Namespace) -> int:
    """``--echo GAIN``: every datagram back at once, its values times GAIN (blocking receive,
    so the answer leaves within the scheduler's wake-up latency)."""
    rx.settimeout(0.05)
    end, heard, echoed = time.monotonic() + a.seconds, None, 0
    while time.monotonic() < end and (heard is None or time.monotonic() - heard < a.idle):
        try:
            raw = rx.recv(4096)
        except TimeoutError:
            continue
        n = (len(raw) - 16) // 8
        if n < 0 or len(raw) != 16 + 8 * n:
            continue
        s, ts, *v = struct.unpack("<Qd" + "d" * n, raw)
        tx.sendto(struct.pack("<Qd" + "d" * n, s, ts, *[a.echo * e for e in v]),
                  (a.host, a.send_port))  # fmt: skip
        heard, echoed = time.monotonic(), echoed + 1
    print(f"peer: {echoed} datagrams echoed")
    rx.close()
    tx.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
