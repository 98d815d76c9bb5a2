"""udp_out / udp_in (blocks/udp.py) on loopback only, every socket with a timeout.

The datagram layout against numpy's structured dtype (an independent decoder); udp_in alone
on crafted datagrams (held values, age, sequence gaps, bad datagrams, stale policies); a
udp_out -> udp_in loopback inside a diagram is a pure delay, the same bit for bit as
unit_delay blocks under every engine, algorithm and coupling (one datagram per step, never
two); a peer echoing 2 u at 1 kHz in real time is seen within 3 steps in >= 95 % of them."""

from __future__ import annotations

import socket
import struct
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from blocks.udp import UdpIn, UdpOut, datagram_format, pack
from cosim import api
from cosim.errors import BlockRuntimeError, ScenarioError

LOOP = "127.0.0.1"


def free_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((LOOP, 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _load(text: str):
    return api.loads(textwrap.dedent(text), filename="udp.yaml")


@pytest.mark.parametrize("n", [1, 3])
def test_datagram_layout_is_little_endian_seq_time_values(n):
    dt = np.dtype([("seq", "<u8"), ("t", "<f8"), ("v", "<f8", (n,))])
    vals = [1.5 * (i + 1) for i in range(n)]
    raw = pack(2**40 + 3, 0.125, vals)
    assert len(raw) == 16 + 8 * n == datagram_format(n).size == dt.itemsize
    rec = np.frombuffer(raw, dtype=dt)[0]
    assert int(rec["seq"]) == 2**40 + 3 and rec["t"] == 0.125
    assert list(np.atleast_1d(rec["v"])) == vals


@pytest.fixture
def receiver():
    """A udp_in block of n = 2 set up on a free loopback port, and a socket sending to it."""
    blk = UdpIn()
    port = free_port()
    p, problems = blk.resolve_params({"n": 2, "port": port, "timeout": 0.0035})
    assert not problems
    blk.setup("dev", p, ".")
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.settimeout(1.0)
    send = lambda raw: tx.sendto(raw, (LOOP, port))
    yield blk, p, send
    tx.close()
    blk.terminate(None)


def _outs(blk, x, p):
    y, age, lost, bad, stamp = blk.output(0.0, x, (), p)
    return list(y), age[0], lost[0], bad[0], stamp[0]


def test_udp_in_newest_held_gaps_and_bad_datagrams(receiver):
    blk, p, send = receiver
    h = 0.001
    x = blk.initial_state(p, {})
    assert _outs(blk, x, p) == ([0.0, 0.0], 0.0, 0.0, 0.0, 0.0)
    send(pack(1, 0.0, [1.0, 2.0]))
    send(pack(2, 0.001, [3.0, 4.0]))  # two in one step: the newest wins
    x = blk.step(0.0, h, x, [], p)
    assert _outs(blk, x, p) == ([3.0, 4.0], 0.0, 0.0, 0.0, 0.001)
    x = blk.step(h, h, x, [], p)  # nothing new: held, one step older
    assert _outs(blk, x, p) == ([3.0, 4.0], 1.0, 0.0, 0.0, 0.001)
    send(pack(2, 9.0, [9.0, 9.0]))  # repeated
    send(pack(1, 9.0, [9.0, 9.0]))  # old
    send(pack(7, 9.0, [9.0, 9.0])[:-8])  # short
    send(pack(7, 9.0, [9.0, 9.0]) + b"\0" * 8)  # long
    send(pack(8, 9.0, [float("nan"), 1.0]))  # not finite
    send(pack(2**53, 9.0, [9.0, 9.0]))  # beyond a float's exact integers
    send(pack(6, 0.006, [5.0, 6.0]))  # 3, 4, 5 lost
    x = blk.step(2 * h, h, x, [], p)
    assert _outs(blk, x, p) == ([5.0, 6.0], 0.0, 3.0, 6.0, 0.006)


def _feed(blk, p, send, seqs, x, h=0.001):
    """Send datagrams ``seqs`` (values ``[s, -s]``), one step per datagram; the outputs after
    each step."""
    out = []
    for i, s in enumerate(seqs):
        send(pack(s, 0.001 * s, [float(s), -float(s)]))
        x = blk.step(i * h, h, x, [], p)
        out.append(_outs(blk, x, p))
    return x, out


def test_udp_in_stray_huge_sequence_number_does_not_lock_the_peer_out(receiver):
    """The reviewer's case: a stray datagram numbered 2^52 among the peer's 1, 2, 3, ...: it
    is more than max_gap ahead of the newest, so it is bad and dropped, and the peer's next
    datagram is taken (lost 0: nothing of the peer's was skipped)."""
    blk, p, send = receiver
    x = blk.initial_state(p, {})
    x, out = _feed(blk, p, send, [1, 2, 2**52, 3, 4], x)
    assert [o[0][0] for o in out] == [1.0, 2.0, 2.0, 3.0, 4.0]
    assert out[-1][2:4] == (0.0, 1.0)  # lost 0, bad 1
    x, out = _feed(blk, p, send, [4 + p.max_gap], x)  # a jump of exactly max_gap: taken
    assert out[-1][0][0] == 4.0 + p.max_gap and out[-1][2] == p.max_gap - 1


@pytest.mark.parametrize("first", [2**52, 10**9])
def test_udp_in_resynchronises_behind_a_stray_first_datagram(receiver, first):
    """A stray first datagram (nothing to jump from, so taken) and then the peer from 1:
    the first resync - 1 of the peer's are bad, the resync-th is the newest, y follows."""
    blk, p, send = receiver
    r = getattr(p, "resync", 10)  # the default
    x = blk.initial_state(p, {})
    x, out = _feed(blk, p, send, [first, *range(1, r + 3)], x)
    assert [o[0][0] for o in out[:r]] == [float(first)] * r  # held while the run grows
    assert [o[0][0] for o in out[r:]] == [float(r), float(r + 1), float(r + 2)]
    assert out[-1][0] == [r + 2.0, -(r + 2.0)] and out[-1][3] == r - 1  # bad: the run's first
    assert out[-1][2] == 0.0


def test_udp_in_picks_up_a_restarted_peer(receiver):
    """A peer at 500 restarts from 1 (with a gap at 4 inside the run): after resync datagrams
    in increasing order, all older than 500, the newest is the run's last; lost counts the gap
    inside the run; a single old or repeated datagram in between does not re-synchronise."""
    blk, p, send = receiver
    r = getattr(p, "resync", 10)  # the default
    x = blk.initial_state(p, {})
    x, out = _feed(blk, p, send, [498, 499, 500, 3, 500, 2], x)  # stray old ones: held
    assert out[-1][0][0] == 500.0 and out[-1][3] == 3.0
    restart = [1, 2, 3, *range(5, r + 2)]  # r datagrams, 4 missing
    x, out = _feed(blk, p, send, restart, x)
    assert [o[0][0] for o in out[:-1]] == [500.0] * (r - 1)
    assert out[-1][0][0] == float(r + 1) and out[-1][2] == 1.0  # the gap at 4
    assert out[-1][3] == 3.0 + (r - 1)
    x, out = _feed(blk, p, send, [r + 2, r + 3], x)  # and on from there
    assert out[-1][0][0] == float(r + 3) and out[-1][2] == 1.0


@pytest.mark.parametrize("stale,expect", [("hold", [5.0, 6.0]), ("zero", [0.0, 0.0])])
def test_udp_in_stale_policies(receiver, stale, expect):
    blk, p, send = receiver
    p = p.replace(stale=stale)
    h = 0.001
    x = blk.initial_state(p, {})
    send(pack(1, 0.0, [5.0, 6.0]))
    x = blk.step(0.0, h, x, [], p)
    for k in range(1, 4):  # age 1, 2, 3 steps: 3 ms <= timeout 3.5 ms, not stale
        x = blk.step(k * h, h, x, [], p)
        assert _outs(blk, x, p)[0] == [5.0, 6.0]
    x = blk.step(4 * h, h, x, [], p)  # age 4: 4 ms > 3.5 ms
    assert _outs(blk, x, p)[0] == expect and _outs(blk, x, p)[1] == 4.0
    send(pack(2, 0.0, [7.0, 8.0]))  # fresh again
    x = blk.step(5 * h, h, x, [], p)
    assert _outs(blk, x, p)[0] == [7.0, 8.0]


def test_udp_in_stale_error_names_block_and_port(receiver):
    blk, p, _ = receiver
    p = p.replace(stale="error")
    x = blk.initial_state(p, {})
    with pytest.raises(BlockRuntimeError, match=r"'dev'.*no datagram on port \d+ for 0.004 s"):
        for k in range(10):
            x = blk.step(k * 0.001, 0.001, x, [], p)


def test_udp_out_sends_one_numbered_datagram_per_step():
    port = free_port()
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind((LOOP, port))
    rx.settimeout(1.0)
    blk = UdpOut()
    p, problems = blk.resolve_params({"n": 2, "port": port})
    assert not problems
    blk.setup("out", p, ".")
    try:
        x = blk.initial_state(p, {})
        for k in range(3):
            x = blk.step(0.5 * k, 0.5, x, [[k, -k]], p)
        got = [struct.unpack("<Qddd", rx.recv(100)) for _ in range(3)]
    finally:
        blk.terminate(x)
        rx.close()
    assert got == [(1, 0.0, 0.0, 0.0), (2, 0.5, 1.0, -1.0), (3, 1.0, 2.0, -2.0)]
    assert blk.output(0.0, x, (), p) == ([3.0], [0.0])


LOOPBACK = """
blocks:
  ref:   {type: expression, params: {expr: "0.5*sin(2*t)"}}
  ctrl:  {type: pd_controller, params: {Kp: 40, Kd: 8, Tf: 0.01}}
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 0.5, k: 4.0}, initial: {q: 0.2}}
  LINK
connections:
  - ref.y -> ctrl.r
  - ctrl.f -> plant.f
  - plant.q -> WIRE_IN
  - WIRE_OUT -> ctrl.q EXTRA
solver: {step: 0.001, stop: 0.2, engine: ENGINE, algorithm: ALG, coupling: COUPLING}
"""


def _variant(link, wire_in, wire_out, engine, alg, coupling, extra=""):
    text = LOOPBACK.replace("LINK", link).replace("WIRE_IN", wire_in).replace(" EXTRA", extra)
    text = text.replace("WIRE_OUT", wire_out).replace("ENGINE", engine)
    return _load(text.replace("ALG", alg).replace("COUPLING", coupling))


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
@pytest.mark.parametrize("alg", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
def test_loopback_is_a_pure_delay_in_every_engine(engine, alg, coupling):
    """plant.q -> udp_out -> loopback -> udp_in -> ctrl.q is the same as the plant's position
    delayed by d whole steps (d = 1 where udp_out steps before udp_in, else 2: two unit
    delays), bit for bit: the datagrams carry the doubles unchanged and each step sends and
    reads exactly once (sent = k, no loss, no bad datagram)."""
    port = free_port()
    link = (
        f"tx: {{type: udp_out, params: {{port: {port}}}}}\n"
        f"  rx: {{type: udp_in, params: {{port: {port}, timeout: 1.0}}}}"
    )
    res = api.simulate(
        api.validate(_variant(link, "tx.u", "rx.y", engine, alg, coupling)), supervised=True
    )[1]
    assert res.run["status"] == "complete", res.run.get("error")
    if engine == "compiled":
        assert res.run["engine"] == "python" and "network I/O" in res.run["engine_note"]
    n = len(res.time)
    assert list(res["tx.sent[0]"]) == list(range(n))
    assert not res["rx.lost[0]"].any() and not res["rx.bad[0]"].any()
    stamp, t = res["rx.stamp[0]"], res.time
    d = round((t[-1] - stamp[-1]) / 0.001)
    assert d in (1, 2)
    if d == 1:
        ref_sc = _variant("d1: {type: unit_delay}", "d1.u", "d1.y", engine, alg, coupling)
    else:
        two = "d1: {type: unit_delay}\n  d2: {type: unit_delay}"
        ref_sc = _variant(two, "d1.u", "d2.y", engine, alg, coupling, "\n  - d1.y -> d2.u")
    ref = api.simulate(api.validate(ref_sc))[1]
    assert np.array_equal(res["plant.q[0]"], ref["plant.q[0]"])
    assert np.array_equal(res["rx.y[0]"][d:], res["plant.q[0]"][:-d])


def test_bad_port_is_a_scenario_problem():
    with pytest.raises(ScenarioError, match=r"block 'tx'.*UDP port in 1\.\.65535, got 70000"):
        api.validate(
            _load(
                """
                blocks:
                  src: {type: constant, params: {value: 1.0}}
                  tx: {type: udp_out, params: {port: 70000}}
                connections: [src.y -> tx.u]
                solver: {step: 0.001, stop: 0.01}
                """
            )
        )


def test_port_in_use_fails_the_run_with_a_clear_error():
    busy = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy.bind((LOOP, 0))
    port = busy.getsockname()[1]
    try:
        sc = _load(
            f"""
            blocks:
              rx: {{type: udp_in, params: {{port: {port}}}}}
            solver: {{step: 0.001, stop: 0.01, engine: interpreted}}
            """
        )
        res = api.simulate(api.validate(sc))[1]
    finally:
        busy.close()
    assert res.run["status"] == "failed"
    assert f"block 'rx' (udp_in): cannot listen on 127.0.0.1:{port}" in res.run["error"]
    assert "choose another params.port" in res.run["error"]


@pytest.mark.parametrize(
    "bind,advice",
    [("10.255.255.1", "params.bind '10.255.255.1' is not an address of this machine"),
     ("no-such-host.invalid", "is not an address of this machine")],
)  # fmt: skip
def test_bad_bind_address_gets_advice_about_the_address(bind, advice):
    """A bind address not of this machine: the advice names params.bind, not the port."""
    sc = _load(
        f"""
        blocks:
          rx: {{type: udp_in, params: {{port: {free_port()}, bind: "{bind}"}}}}
        solver: {{step: 0.001, stop: 0.01, engine: interpreted}}
        """
    )
    res = api.simulate(api.validate(sc))[1]
    assert res.run["status"] == "failed" and advice in res.run["error"]
    assert "choose another params.port" not in res.run["error"]


def test_bad_host_gets_advice_about_the_host():
    sc = _load(
        """
        blocks:
          src: {type: constant, params: {value: 1.0}}
          tx: {type: udp_out, params: {host: "no-such-host.invalid"}}
        connections: [src.y -> tx.u]
        solver: {step: 0.001, stop: 0.01, engine: interpreted}
        """
    )
    res = api.simulate(api.validate(sc))[1]
    assert res.run["status"] == "failed"
    assert "params.host 'no-such-host.invalid' is not a known host name" in res.run["error"]


def _echo(port_in: int, port_out: int, gain: float, stop: threading.Event) -> None:
    """A peer: each datagram back with its sequence number, time stamp and gain * values."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((LOOP, port_in))
    s.settimeout(0.05)
    try:
        while not stop.is_set():
            try:
                raw = s.recv(4096)
            except TimeoutError:
                continue
            n = (len(raw) - 16) // 8
            seq, t, *v = struct.unpack("<Qd" + "d" * n, raw)
            s.sendto(pack(seq, t, [gain * e for e in v]), (LOOP, port_out))
    finally:
        s.close()


def _echo_run(pa: int, pb: int, stop: float = 1.5):
    """u = (sin 7t, t) out to port ``pa``, y in from port ``pb``, 1 kHz in real time."""
    sc = _load(
        f"""
        blocks:
          src: {{type: expression, params: {{expr: ["sin(7*t)", "t"]}}}}
          tx: {{type: udp_out, params: {{n: 2, port: {pa}}}}}
          rx: {{type: udp_in, params: {{n: 2, port: {pb}, timeout: 0.5}}}}
        connections: [src.y -> tx.u]
        solver: {{step: 0.001, stop: {stop}, real_time: 1.0}}
        """
    )
    res = api.simulate(api.validate(sc))[1]
    assert res.run["status"] == "complete", res.run.get("error")
    return res


def _within_3_steps(res) -> float:
    """The fraction of steps k >= 3 where y(t_k) == 2 u(t_(k - lag)) for a lag of 0..3."""
    k = np.arange(len(res.time))
    u0, u1 = res["src.y[0]"], res["src.y[1]"]
    y0, y1 = res["rx.y[0]"], res["rx.y[1]"]
    seen = np.zeros(len(k), bool)
    for lag in range(4):  # y(t_k) == 2 u(t_(k - lag)), both elements, exactly
        ok = np.zeros(len(k), bool)
        ok[lag:] = (y0[lag:] == 2 * u0[: len(k) - lag]) & (y1[lag:] == 2 * u1[: len(k) - lag])
        seen |= ok
    return float(seen[3:].mean())


def test_echo_peer_seen_within_three_steps_at_1khz_real_time():
    """The issue's check: u = (sin 7t, t) to a peer that sends back 2 u; at 1 kHz in real time
    the doubled values are at udp_in's y within 3 steps of u in >= 95 % of the steps."""
    pa, pb = free_port(), free_port()
    stop = threading.Event()
    th = threading.Thread(target=_echo, args=(pa, pb, 2.0, stop), daemon=True)
    th.start()
    try:
        res = _echo_run(pa, pb)
    finally:
        stop.set()
        th.join(2.0)
    frac = _within_3_steps(res)
    assert frac >= 0.95, f"{frac:.3f} within 3 steps"
    assert res.run["real_time"]["steps"] == 1500


PEERS = Path(__file__).resolve().parents[2] / "examples" / "udp_peer"


@pytest.mark.slow
def test_c_echo_peer_seen_within_three_steps(tmp_path):
    """examples/udp_peer/echo.c, built with gcc, as the peer of the issue's check."""
    exe = tmp_path / "echo"
    subprocess.run(["gcc", "-O2", "-o", str(exe), str(PEERS / "echo.c")], check=True, timeout=60)
    pa, pb = free_port(), free_port()
    peer = subprocess.Popen([str(exe), str(pa), str(pb), "2", "2.5"], stdout=subprocess.PIPE)
    try:
        time.sleep(0.2)  # bound
        res = _echo_run(pa, pb)
        out = peer.communicate(timeout=10)[0].decode()
    finally:
        if peer.poll() is None:
            peer.kill()
    assert "1500 datagrams echoed, 0 bad" in out
    assert _within_3_steps(res) >= 0.95


@pytest.mark.slow
def test_bench_example_peer_device_and_simulated_slave(tmp_path):
    """examples/udp_peer: the peer (a simulated haptic device under an operator's hand)
    against slave.yaml, 2 s at 1 kHz in real time: every step the slave sees the device's
    newest position (no bad datagram, few lost), tracks it, and the peer receives the
    reflected force."""
    pa, pb = free_port(), free_port()
    peer = subprocess.Popen(
        [sys.executable, str(PEERS / "peer.py"), "--seconds", "30", "--idle", "0.5",
         "--send-port", str(pb), "--listen-port", str(pa)],
        stdout=subprocess.PIPE,
    )  # fmt: skip
    try:
        time.sleep(0.3)
        sets = [f"device.port={pb}", f"feedback.port={pa}",
                "solver.stop=2.0"]  # fmt: skip
        res = api.run(PEERS / "slave.yaml", overrides=sets, out_dir=tmp_path / "run", plots=False)
        out = peer.communicate(timeout=10)[0].decode()
    finally:
        if peer.poll() is None:
            peer.kill()
    assert res.run["status"] == "complete"
    assert res.run["real_time"]["steps"] == 2000
    assert not res["device.bad[0]"].any()
    q_m, q_s = res["device.y[0]"], res["slave.q[0]"]
    assert np.abs(q_m).max() > 0.01  # the operator moved the device
    assert np.sqrt(np.mean((q_m - q_s)[500:] ** 2)) < 0.2 * np.abs(q_m).max()  # tracked
    received = int(out.split("sent, ")[1].split(" force")[0])
    assert received >= 1500  # the reflected force reached the peer


def test_bench_example_scenario_validates():
    """examples/udp_peer/slave.yaml is a valid scenario (the slow test runs it with its peer)."""
    dg = api.validate(api.load(PEERS / "slave.yaml"))
    assert dg.scenario.solver.real_time == 1.0


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
def test_stale_error_in_a_diagram_fails_the_run_naming_the_block(engine):
    """No peer: udp_in with stale: error fails the run once age h > timeout (6 steps of 1 ms
    past 5 ms), with the rows before kept."""
    sc = _load(
        f"""
        blocks:
          rx: {{type: udp_in, params: {{port: {free_port()}, timeout: 0.0055, stale: error}}}}
        solver: {{step: 0.001, stop: 0.05, engine: {engine}}}
        """
    )
    res = api.simulate(api.validate(sc))[1]
    assert res.run["status"] == "failed" and res.run["error_type"] == "BlockRuntimeError"
    assert "block 'rx'" in res.run["error"] and "no datagram on port" in res.run["error"]
    assert res.run["steps"] == 5 and len(res.time) == 6  # t = 0 .. 5 ms recorded
