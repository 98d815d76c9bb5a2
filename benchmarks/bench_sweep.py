"""A seed sweep of the noisy paper scenario (scenarios/paper/proposed_noise.yaml, 20 s at
h = 1 ms) on 1 and 2 local workers and on a Dask LocalCluster (loopback, 2 worker
processes): total time, runs per second, C builds made, the time per run beyond the simulation
itself (sim_wall_s), the speed-up of 2 workers over 1, and the Dask path against the local one.

Run by hand: ``python benchmarks/bench_sweep.py [--seeds 100]``. Each configuration starts
with an empty compiled-run cache of its own, so the builds it makes are counted.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from cosim import sweep

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = str(ROOT / "scenarios" / "paper" / "proposed_noise.yaml")


def one(label: str, seeds: int, **kw) -> dict:
    from cosim.compiled import reuse

    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        os.environ["TELEOP_COSIM_CACHE"] = cache
        reuse._KEPT.clear()  # each configuration starts with nothing generated, in memory too
        specs = sweep.plan([SCENARIO], [], [], list(range(seeds)))
        t0 = time.perf_counter()
        res = sweep.execute(specs, Path(out), **kw)
        total = time.perf_counter() - t0
        rows = [json.loads(line) for line in (Path(out) / "runs.jsonl").read_text().splitlines()]
        builds = len(list((Path(cache) / "codegen").glob("run_*.so")))
    assert res.ran == seeds and all(r["status"] == "complete" for r in rows)
    work = sum(r["wall_s"] for r in rows)  # each run's own time, in its worker
    return {"label": label, "total": total, "rate": seeds / total, "builds": builds,
            "per_run": work / seeds}  # fmt: skip


def simulation_only(repeat: int = 5) -> float:
    """Seconds of the simulation itself in one run (the C loop, from a warm cache): the run's
    ``sim_wall_s`` less its code generation, the best of ``repeat``; what a run costs beyond
    it is the sweep's per-run overhead (loading, validating, generating, writing)."""
    from cosim import api
    from cosim.engine.master import Master

    best = float("inf")
    for seed in range(repeat):
        dg = api.validate(api.load(SCENARIO, [f"tau_h_sensor.seed={seed}"]))
        m = Master(dg)
        rr, _ = api.simulate(dg, master=m)
        best = min(best, rr.sim_wall_s - m.codegen_s)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=100)
    args = ap.parse_args()
    sim = simulation_only()
    results = [one("local, 1 worker", args.seeds, workers=1)]
    results.append(one("local, 2 workers", args.seeds, workers=2))
    try:
        from distributed import LocalCluster
    except ImportError:
        print("(Dask distributed not installed: no Dask row)")
    else:
        with LocalCluster(
            n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
        ) as cluster:
            results.append(
                one(
                    "Dask LocalCluster, 2 processes",
                    args.seeds,
                    scheduler=cluster.scheduler_address,
                )
            )
    base = results[0]["total"]
    print(f"{args.seeds} runs of proposed_noise.yaml (20 s, h = 1 ms)")
    print(f"the simulation itself: {sim:.3f} s per run (C loop, warm cache)")
    print(
        f"{'executor':<32} {'total s':>8} {'runs/s':>7} {'builds':>6} {'s/run':>6} "
        f"{'beyond sim':>10} {'speed-up':>8}"
    )
    for r in results:
        builds = "-" if r["label"].startswith("Dask") else str(r["builds"])  # workers' own cache
        print(
            f"{r['label']:<32} {r['total']:8.2f} {r['rate']:7.2f} {builds:>6} "
            f"{r['per_run']:6.3f} {r['per_run'] - sim:10.3f} {base / r['total']:8.2f}"
        )


if __name__ == "__main__":
    main()
