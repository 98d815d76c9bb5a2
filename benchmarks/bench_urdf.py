"""Speed of URDF robots in the compiled engine: a 7-DOF master-slave pair (run by hand; not a
test).

    .venv/bin/python benchmarks/bench_urdf.py [--stop 20]

The scenario is scenarios/urdf/base_7dof_pair.yaml (two 7-DOF arms, articulated-body forward
dynamics each, gravity compensation, a hand, a wall, a joint-space PD coupling) run for
``--stop`` s at its 1 ms step. The first run traces the blocks, generates C and builds it
with gcc (or finds the library in the cache); the next runs in the same process reuse the
kept program (cosim.compiled.reuse), so their ``sim_wall_s`` is the loop alone: the figure
printed is the best of three of those, with its ratio to real time.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

from cosim import api

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "urdf" / "base_7dof_pair.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=20.0, help="simulated time (s)")
    args = ap.parse_args()
    overrides = [f"solver.stop={args.stop}"]
    t0 = time.perf_counter()
    first = api.run(api.load(SCENARIO, overrides))
    first_wall = time.perf_counter() - t0
    assert first.run["status"] == "complete", first.run["error"]
    assert first.run["engine"] == "c", first.run.get("engine_note")
    loops = []
    for _ in range(3):
        res = api.run(api.load(SCENARIO, overrides))
        assert res.run["status"] == "complete" and res.run["engine"] == "c"
        loops.append(res.run["sim_wall_s"])
    loop = min(loops)
    steps = res.run["steps"]
    print(
        f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    print(f"first run (load, trace, generate C, gcc or cache, run): {first_wall:.2f} s wall")
    print(
        f"bench_urdf: 7-DOF master-slave pair, {args.stop:g} s at 1 ms ({steps} steps), "
        f"engine c: loop {loop:.3f} s = {args.stop / loop:.1f}x real time"
    )


if __name__ == "__main__":
    main()
