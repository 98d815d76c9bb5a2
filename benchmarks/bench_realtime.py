"""Real-time pacing at 1 kHz (run by hand; not a test): misses, lateness, an echo's lag.

    python benchmarks/bench_realtime.py [--seconds 10] [--factor 1.0]

1. The demo mass-spring-damper under PD control (scenarios/demo/msd_pd.yaml, h = 1 ms) run
   with ``solver.real_time`` for ``--seconds`` s of simulated time in the Python loops (the
   interpreter, ``solver.engine: interpreted``; ``python``: the generated Python) and the C
   loop (``compiled``: ``clock_nanosleep`` to each deadline less 50 us, then a spin), each
   with ``solver.real_time_priority: normal`` and ``auto`` (SCHED_FIFO where the system
   allows it). From ``run.json`` ``real_time`` (cosim/engine/realtime.py): the deadlines
   checked, the misses (a step still running at its deadline), the worst, 99th-percentile
   and mean lateness over all steps (0 for a step on time), the worst wake-up past a
   deadline of a step on time, and the loop's wall time.
2. The issue's echo check for ``--seconds`` s: ``udp_out`` sends ``u = (sin 7t, t)`` to a
   peer process (``examples/udp_peer/peer.py --echo 2``) that sends ``2 u`` back to
   ``udp_in``; the fraction of the steps at which ``y`` holds ``2 u`` of at most 3 steps
   before, and the lags seen, under both priorities.

The machine's load (its 1-minute load average, printed before and after) shows in the misses:
the figures are this run's.
"""

from __future__ import annotations

import argparse
import os
import platform
import socket
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from cosim import api

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def table(head: list[str], rows: list[list[str]]) -> None:
    w = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    print("| " + " | ".join(h.ljust(n) for h, n in zip(head, w)) + " |")
    print("|" + "|".join("-" * (n + 2) for n in w) + "|")
    for r in rows:
        print("| " + " | ".join(c.rjust(n) for c, n in zip(r, w)) + " |")


def pacing(seconds: float, factor: float) -> None:
    rows = []
    for engine in ("interpreted", "python", "compiled"):
        for prio in ("normal", "auto"):
            res = api.run(
                ROOT / "scenarios" / "demo" / "msd_pd.yaml",
                overrides=[
                    f"solver.stop={seconds}",
                    f"solver.real_time={factor}",
                    f"solver.engine={engine}",
                    f"solver.real_time_priority={prio}",
                ],
            )
            rt = res.run["real_time"]
            name = f"{engine} ({res.run['engine']})" if engine == "compiled" else engine
            rows.append(
                [
                    name,
                    rt["scheduler"],
                    str(rt["steps"]),
                    str(rt["misses"]),
                    f"{1e3 * rt['late_max_s']:.3f}",
                    f"{1e3 * rt['late_p99_s']:.3f}",
                    f"{1e6 * rt['late_mean_s']:.1f}",
                    f"{1e6 * rt['wake_max_s']:.0f}",
                    f"{rt['loop_time_s']:.3f}",
                ]
            )
    head = ["engine", "scheduler", "steps", "misses", "late max ms", "late p99 ms"]
    table([*head, "late mean us", "wake max us", "loop s"], rows)


def echo(seconds: float) -> None:
    rows = []
    for prio in ("normal", "auto"):
        pa, pb = free_port(), free_port()
        peer = subprocess.Popen(
            [sys.executable, str(ROOT / "examples" / "udp_peer" / "peer.py"), "--echo", "2",
             "--listen-port", str(pa), "--send-port", str(pb), "--idle", "0.5",
             "--seconds", str(seconds + 30)],
            stdout=subprocess.DEVNULL,
        )  # fmt: skip
        time.sleep(0.3)
        try:
            sc = api.loads(
                "blocks:\n"
                "  src: {type: expression, params: {expr: ['sin(7*t)', 't']}}\n"
                f"  tx: {{type: udp_out, params: {{n: 2, port: {pa}}}}}\n"
                f"  rx: {{type: udp_in, params: {{n: 2, port: {pb}, timeout: 1.0}}}}\n"
                "connections: [src.y -> tx.u]\n"
                f"solver: {{step: 0.001, stop: {seconds}, real_time: 1.0, "
                f"real_time_priority: {prio}}}\n"
            )
            res = api.simulate(api.validate(sc))[1]
        finally:
            peer.wait(timeout=30)
        u0, u1, y0, y1 = (res[c] for c in ("src.y[0]", "src.y[1]", "rx.y[0]", "rx.y[1]"))
        n = len(u0)
        lag = np.full(n, -1)
        for d in range(n):  # the smallest lag at which y is 2 u of d steps before
            if not (lag < 0).any():
                break
            ok = np.zeros(n, bool)
            ok[d:] = (y0[d:] == 2 * u0[: n - d]) & (y1[d:] == 2 * u1[: n - d])
            lag[(lag < 0) & ok] = d
            if d > 50:
                break
        seen = lag[3:]
        hist = Counter(int(v) for v in seen)
        top = ", ".join(f"{k}: {v}" for k, v in sorted(hist.items())[:6])
        frac = float(((seen >= 0) & (seen <= 3)).mean())
        rt = res.run["real_time"]
        rows.append([rt["scheduler"], f"{100 * frac:.2f}", str(rt["misses"]), top])
    table(["scheduler", "% within 3 steps", "misses", "steps at lag (lag: steps)"], rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated s per run")
    ap.add_argument("--factor", type=float, default=1.0, help="solver.real_time")
    a = ap.parse_args()
    print(
        f"1/h = 1 kHz, {a.seconds:g} s a run; {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, load average {os.getloadavg()[0]:.2f} before"
    )
    print()
    pacing(a.seconds, a.factor)
    print()
    echo(a.seconds)
    print()
    print(f"load average {os.getloadavg()[0]:.2f} after (1 min; the machine's other work)")


if __name__ == "__main__":
    main()
