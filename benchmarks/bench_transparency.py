"""Linearize the paper's 2-DOF proposed scheme (scenarios/paper/printed/proposed.yaml: both
robots, the adaptive controllers, the dead-zone, the force channels, the algebraic loop through the
accelerations) and compute Z_t, Z_e and the hybrid matrix over 200 frequencies.

Run by hand: ``python benchmarks/bench_transparency.py [--repeat 5]``. Target: under 1 s.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from cosim import api
from cosim.analysis import transparency as tr
from cosim.engine.spec import TransparencySpec, parse_ref

ROOT = Path(__file__).resolve().parents[1]


def spec() -> TransparencySpec:
    refs = lambda *names: [parse_ref(n) for n in names]
    return TransparencySpec(
        excitation=refs("tau_h_star.y"),
        environment_excitation=refs("tau_e_star.y"),
        f_h=refs("operator.tau"),
        v_m=refs("master.qd"),
        f_e=refs("environment.tau"),
        v_s=refs("slave.qd"),
        band=(0.1, 100.0),
        points=200,
        initial={"master": {"q": [0.3, 0.2]}, "slave": {"q": [0.3, 0.2]}},
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    best = {}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        sc = api.load(ROOT / "scenarios" / "paper" / "printed" / "proposed.yaml")
        dg = api.validate(sc)
        t1 = time.perf_counter()
        sc.transparency = spec()
        r = tr.analyse(dg, "proposed")
        t2 = time.perf_counter()
        for k, v in (("load and validate", t1 - t0), ("linearize + 200 frequencies", t2 - t1)):
            best[k] = min(best.get(k, v), v)
    n = r.Zt.shape[1]
    print(f"paper 2-DOF diagram: {len(dg.nodes)} blocks, Z_t {n}x{n}, H {2 * n}x{2 * n}, "
          f"{len(r.freqs)} frequencies, best of {args.repeat}")  # fmt: skip
    for k, v in best.items():
        print(f"  {k:<30} {v:.3f} s")
    print(f"  transparency_log10_rms: {[round(r.metrics[k], 3) for k in sorted(r.metrics)]}")


if __name__ == "__main__":
    main()
