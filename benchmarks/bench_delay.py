"""A delayed teleoperator in C against the same one without delay (run by hand; not a test).

    python benchmarks/bench_delay.py [--repeat N] [--sweep]

``scenarios/delay/dfr_100ms.yaml`` (50 steps each way, the channels' shift registers of 58
packets) against ``dfr_0ms.yaml`` (direct connections): the same diagram, step and 12 s of
run, so the same work but for the channels. Warm cache: each is built once (at -O0 and at
-O2, the build times printed) and then run ``--repeat`` times alternately, side by side, in
one process; the figure is the median wall time of ``api.simulate`` (the C loop and the
Python around it: recording, the program kept for the structure), and their ratio.

``--sweep`` also times ``cosim sweep scenarios/paper/proposed_noise.yaml --seeds 0:100
--workers 2`` from a cold cache (a new ``TELEOP_COSIM_CACHE``), the issue's target (8 s): the
flagship with its force sensors' noise (``proposed.yaml`` has no noise block to seed).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAIR = ("scenarios/delay/dfr_0ms.yaml", "scenarios/delay/dfr_100ms.yaml")
FLAGSHIP = "scenarios/paper/proposed.yaml"
NOISY = "scenarios/paper/proposed_noise.yaml"


def _master(path: str):
    from cosim import api
    from cosim.engine.master import Master

    return Master(api.validate(api.load(ROOT / path)))


def build_times(path: str) -> dict[str, float]:
    """gcc seconds of the scenario's C at -O0 and -O2 (a fresh build each, no cache hit)."""
    from cosim.compiled import c_runner

    m = _master(path)
    m._compile()
    src = m.compiled.c.tr.source
    out = {}
    for opt in ("-O0", "-O2"):
        with tempfile.TemporaryDirectory() as d:
            old = os.environ.get("TELEOP_COSIM_CACHE")
            os.environ["TELEOP_COSIM_CACHE"] = d
            try:
                _, out[opt] = c_runner.build(src, opt)
            finally:
                if old is None:
                    del os.environ["TELEOP_COSIM_CACHE"]
                else:
                    os.environ["TELEOP_COSIM_CACHE"] = old
    out["lines"] = src.count("\n")
    return out


def timed(path: str) -> tuple[float, str]:
    from cosim import api

    m = _master(path)
    t0 = time.perf_counter()
    rr, _ = api.simulate(m.dg, master=m)
    wall = time.perf_counter() - t0
    assert rr.status == "complete", rr.error
    return wall, m.engine_used


def side_by_side(repeat: int, opt: str) -> dict[str, list[float]]:
    """Wall seconds per run of each of PAIR, alternately, with the C built at ``opt``."""
    from cosim.compiled import reuse

    os.environ["TELEOP_COSIM_COPT"] = opt
    reuse._KEPT.clear()  # build (or load) at ``opt``, then keep it for the structure
    times: dict[str, list[float]] = {p: [] for p in PAIR}
    for p in PAIR:
        _, engine = timed(p)  # the build, not timed
        assert engine == "c", (p, engine)
    for _ in range(repeat):
        for p in PAIR:
            times[p].append(timed(p)[0])
    del os.environ["TELEOP_COSIM_COPT"]
    return times


def sweep_cold() -> float:
    with tempfile.TemporaryDirectory() as d, tempfile.TemporaryDirectory() as out:
        env = {**os.environ, "TELEOP_COSIM_CACHE": d}
        env.pop("TELEOP_COSIM_COPT", None)
        cosim = str(Path(sys.executable).with_name("cosim"))
        cmd = [cosim, "sweep", NOISY, "--seeds", "0:100", "--workers", "2", "--out", out]
        t0 = time.perf_counter()
        r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"the sweep failed: {r.stderr[-2000:]}")
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--sweep", action="store_true", help="also the cold 100-seed sweep")
    ap.add_argument("--sweep-only", action="store_true", help="only the cold sweep")
    a = ap.parse_args()
    if a.sweep_only:
        print(f"cold sweep of {NOISY}, 100 seeds, 2 workers: {sweep_cold():.1f} s (target 8)")
        return
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    for p in (*PAIR, FLAGSHIP):
        b = build_times(p)
        print(f"gcc {p}: {b['lines']} lines of C, -O0 {b['-O0']:.2f} s, -O2 {b['-O2']:.2f} s")
    for opt in ("-O0", "-O2"):
        times = side_by_side(a.repeat, opt)
        med = {p: statistics.median(v) for p, v in times.items()}
        for p in PAIR:
            print(f"{opt} {p}: median {med[p] * 1e3:.1f} ms of {a.repeat} runs (C, warm cache)")
        print(f"{opt} ratio dfr_100ms / dfr_0ms: {med[PAIR[1]] / med[PAIR[0]]:.2f} (target 1.3)")
    if a.sweep:
        print(f"cold sweep of {NOISY}, 100 seeds, 2 workers: {sweep_cold():.1f} s (target 8)")


if __name__ == "__main__":
    main()
