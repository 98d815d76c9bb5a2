"""The paper scenario through the engine next to hand-written loops (run by hand; not a test).

    python benchmarks/bench_paper.py [--repeat 3] [--profile N]

Wall time of the 20 s run of the paper's noisy scenario at h = 1 ms (``paper_noise.yaml``
here: ``scenarios/paper/proposed_noise.yaml`` resolved and pinned, so that the benchmark keeps
its model when the paper scenarios change their reading) under both values of
``solver.coupling``, each through every backend of the engine (``rr.sim_wall_s``: the simulation
loop, code generation and, for C, the build included): the interpreter, the generated Python,
C built in an empty cache and C from the cache; and through the hand-written loop of that
coupling (:mod:`paper_hand_written`): :func:`~paper_hand_written.hand_written` for
``cosimulation`` (the Gauss-Seidel algorithm), :func:`~paper_hand_written.hand_written_monolithic`
for ``monolithic`` (one RK4 of the joined blocks, the diagram evaluated at every stage). All
rows are measured in one run, each the best of ``--repeat``.

Each hand-written loop implements the same equations with the same numerical method as the
engine, operation for operation, so the two agree bit for bit: the printed metrics, recorded
trajectories and loop statistics are the proof. The three engines' recorded samples are
compared bit for bit too. Target: the compiled engine (C, built or cached) at or below the
hand-written loop in both couplings.
"""

from __future__ import annotations

import argparse
import cProfile
import math
import os
import platform
import pstats
import tempfile

import numpy as np
from paper_hand_written import SCENARIO, _check_scenario, hand_written, hand_written_monolithic

from cosim import api
from cosim.engine.master import Master

METRICS = ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2")
COUPLINGS = (
    ("cosimulation", hand_written),
    ("monolithic", hand_written_monolithic),
)
ROWS = (
    ("interpreted", "interpreted"),
    ("python", "generated Python"),
    ("c, built", "C, built (empty cache)"),
    ("c, cached", "C, from the cache"),
)
SIGNALS = [
    "master.q[0]",
    "master.q[1]",
    "slave.q[0]",
    "slave.q[1]",
    "operator.tau[0]",
    "operator.tau[1]",
    "environment.tau[0]",
    "environment.tau[1]",
]  # the columns of the hand-written loops' rows, after the time


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    d = (a - b).reshape(-1, 1)
    return float(np.sqrt(np.mean(d * d, axis=0))[0])


def _profile(dg, rows: int) -> None:
    """One engine run under cProfile: the top functions by own time."""
    pr = cProfile.Profile()
    pr.enable()
    api.simulate(dg)
    pr.disable()
    print(
        f"\ncProfile of one engine run ({dg.scenario.solver.coupling}; profiled, so slower), "
        f"top {rows} by tottime:"
    )
    pstats.Stats(pr).strip_dirs().sort_stats("tottime").print_stats(rows)


def _measure(dg, coupling: str, hand_fn, repeat: int) -> dict:
    """Every engine and the hand-written loop of ``coupling``, best of ``repeat``; the
    comparisons of their results."""
    dg.scenario.solver.coupling = coupling

    def engine_run(engine: str):
        dg.scenario.solver.engine = engine
        m = Master(dg)
        rr, res = api.simulate(dg, master=m)
        if rr.status != "complete":
            raise SystemExit(f"engine run failed ({coupling}, {engine}): {rr.error}")
        if rr.coupling != coupling:
            raise SystemExit(f"the run used coupling {rr.coupling}, not {coupling}")
        return m, rr, res

    walls: dict[str, float] = {}
    codegen: dict[str, float] = {}
    data: dict[str, np.ndarray] = {}
    for label in ("interpreted", "python"):
        for _ in range(repeat):
            m, rr, res = engine_run(label)
            walls[label] = min(walls.get(label, math.inf), rr.sim_wall_s)
            codegen[label] = m.codegen_s
        data[label] = np.frombuffer(rr.data)
    # C: built in an empty cache (gcc included), then from the cache
    old = os.environ.get("TELEOP_COSIM_CACHE")
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as d:
            os.environ["TELEOP_COSIM_CACHE"] = d
            m, rr, res = engine_run("compiled")
            if m.engine_used != "c":
                raise SystemExit(f"the compiled engine did not run C: {m.engine_note}")
            walls["c, built"] = min(walls.get("c, built", math.inf), rr.sim_wall_s)
            codegen["c, built"] = m.codegen_s
    if old is None:
        os.environ.pop("TELEOP_COSIM_CACHE")
    else:
        os.environ["TELEOP_COSIM_CACHE"] = old
    engine_run("compiled")  # fill the cache
    for _ in range(repeat):
        m, rr, res = engine_run("compiled")
        walls["c, cached"] = min(walls.get("c, cached", math.inf), rr.sim_wall_s)
        codegen["c, cached"] = m.codegen_s
    data["c"] = np.frombuffer(rr.data)
    hand = math.inf
    for _ in range(repeat):
        wall, rows, n_eval, n_jac = hand_fn()
        hand = min(hand, wall)
    engines_agree = all(
        np.array_equal(data["c"].view(np.int64), d.view(np.int64)) for d in data.values()
    )

    H = np.array(rows)
    hm = {
        "rmse_q1": _rmse(H[:, 1], H[:, 3]),
        "rmse_q2": _rmse(H[:, 2], H[:, 4]),
        "rmse_tau1": _rmse(H[:, 5], H[:, 7]),
        "rmse_tau2": _rmse(H[:, 6], H[:, 8]),
    }
    em = {k: res.metrics[k] for k in METRICS}
    E = np.column_stack([res.time] + [res.signal(n).ravel() for n in SIGNALS])
    same = E.shape == H.shape
    traj = (
        float(np.max(np.abs(E - H) / np.maximum(1.0, np.abs(E)), initial=0.0)) if same else math.inf
    )
    stats = rr.loop_stats[0]
    return {
        "walls": walls,
        "codegen": codegen,
        "hand": hand,
        "engines_agree": engines_agree,
        "engine_metrics": em,
        "hand_metrics": hm,
        "traj": traj,
        "identical": same and bool(np.array_equal(E.view(np.int64), H.view(np.int64))),
        "engine_loop": (stats["evaluations"], stats["jacobians"]),
        "hand_loop": (n_eval, n_jac),
    }


def _report(coupling: str, hand_name: str, r: dict) -> bool:
    """Print one coupling's table and checks; returns whether the target is met."""
    walls, codegen, hand = r["walls"], r["codegen"], r["hand"]
    print(f"\ncoupling: {coupling} (hand-written loop: {hand_name})")
    print(f"{'':32s} {'wall s':>7s} {'/ hand':>7s} {'code generation s':>18s}")
    for label, name in ROWS:
        print(
            f"engine: {name:24s} {walls[label]:7.3f} {walls[label] / hand:7.2f} "
            f"{codegen[label]:18.3f}"
        )
    print(f"{'hand-written loop':32s} {hand:7.3f} {1.0:7.2f}")
    print(f"the three engines' recorded samples bit-identical: {r['engines_agree']}")
    (ee, ej), (he, hj) = r["engine_loop"], r["hand_loop"]
    print(f"loop evaluations, Jacobians: engine {ee}, {ej}; hand {he}, {hj}")
    print(f"{'metric':<11} {'engine':>22} {'hand-written':>22} {'rel. difference':>16}")
    worst = 0.0
    em, hm = r["engine_metrics"], r["hand_metrics"]
    for k in METRICS:
        rel = abs(em[k] - hm[k]) / abs(em[k])
        worst = max(worst, rel)
        print(f"{k:<11} {em[k]:>22.16g} {hm[k]:>22.16g} {rel:>16.3g}")
    print(
        f"metrics: max relative difference {worst:.3g}; recorded q, tau: max difference "
        f"{r['traj']:.3g} (relative to max(1, |engine|))"
    )
    bits = r["identical"] and worst == 0.0 and r["engine_loop"] == r["hand_loop"]
    print(f"recorded samples bit-identical: {r['identical']}; metrics, loop statistics: {bits}")
    met = max(walls["c, built"], walls["c, cached"]) <= hand
    print(f"compiled engine (C, built and cached) at or below the hand-written loop: {met}")
    return met


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--profile",
        type=int,
        default=0,
        metavar="N",
        help="also profile one engine run per coupling and print its top N functions",
    )
    args = ap.parse_args()
    sc = api.load(SCENARIO)
    dg = api.validate(sc)
    _check_scenario(dg)

    results = {c: _measure(dg, c, fn, args.repeat) for c, fn in COUPLINGS}
    print(
        f"\n{SCENARIO.name}, 20 s at h = 1 ms, best of {args.repeat} "
        f"(python {platform.python_version()}, {platform.machine()})"
    )
    met = [_report(c, fn.__name__, results[c]) for c, fn in COUPLINGS]
    print(f"\ntarget (C at or below the hand-written loop in both couplings): {all(met)}")
    if args.profile:
        for c, _ in COUPLINGS:
            dg.scenario.solver.coupling = c
            dg.scenario.solver.engine = "compiled"
            _profile(dg, args.profile)


if __name__ == "__main__":
    main()
