"""Master overhead per block-step, and steps per second (run by hand; not a test).

    python benchmarks/bench_engine.py [--steps N]

Diagrams of N trivial blocks: a chain of static gains (``static``) and a chain of integrators
(``integrator``, one RK4 substep each), recording only the last block. Figures per block-step
(wall time / (blocks x steps)): the blocks' own calls made straight in a loop (same calls, no
master); the interpreter (``solver.engine: interpreted``) and its overhead over those calls;
the generated Python (``python``) and C (``compiled``, the library from the cache: best of 3),
whose ``sim_wall_s`` include generating the code.
"""

from __future__ import annotations

import argparse
import platform
import time

from cosim import api


def chain(kind: str, n: int, steps: int, algorithm: str) -> str:
    lines = ["blocks:", "  b0: {type: constant, params: {value: 1.0}}"]
    conns = []
    for i in range(1, n):
        if kind == "static":
            lines.append(f"  b{i}: {{type: gain, params: {{k: 0.999}}}}")
        else:
            lines.append(f"  b{i}: {{type: integrator}}")
        conns.append(f"  - b{i - 1}.y -> b{i}.u")
    return "\n".join(
        [
            *lines,
            "connections:",
            *conns,
            f"solver: {{step: 0.001, stop: {steps * 0.001}, algorithm: {algorithm}}}",
            f"record: [b{n - 1}.y]",
            "",
        ]
    )


ENGINES = ("interpreted", "python", "compiled")


def measure(kind: str, n: int, steps: int, algorithm: str, repeat: int = 3):
    """({engine: wall s}, wall s of the blocks' own calls alone) for one diagram."""
    from cosim.engine.master import Master

    best = dict.fromkeys(ENGINES, float("inf"))
    own = float("inf")
    dg = api.validate(api.loads(chain(kind, n, steps, algorithm)))
    nodes = list(dg.nodes.values())
    for _ in range(repeat):
        for engine in ENGINES:
            dg.scenario.solver.engine = engine
            m = Master(dg)
            rr, _ = api.simulate(dg, master=m)
            assert rr.status == "complete", rr.error
            want = {"interpreted": "interpreted", "python": "python", "compiled": "c"}[engine]
            assert m.engine_used == want, m.engine_note
            best[engine] = min(best[engine], rr.sim_wall_s)
        own = min(own, own_calls(nodes, steps, algorithm))
    return best, own


def own_calls(nodes, steps: int, algorithm: str) -> float:
    """The same block calls as the master makes, straight in a loop, no routing."""
    calls = []
    for nd in nodes:
        b, p, x = nd.block, nd.params, nd.x0
        u = [(1.0,) * nd.in_sizes[port.name] for port in b.inputs]
        calls.append((b.output, b.step if b.has_state else None, x, u, p))
    reeval = algorithm == "gauss-seidel"
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * 0.001
        for out, _, x, u, p in calls:
            out(t, x, u, p)
        for out, step, x, u, p in calls:
            if step is not None:
                step(t, 0.001, x, u, p)
                if reeval:
                    out(t, x, u, p)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args()
    print(
        f"python {platform.python_version()} on {platform.machine()}, {args.steps} steps, best of 3"
    )
    print(
        f"{'diagram':<12} {'blocks':>6} {'algorithm':<13} {'blocks own':>11} "
        f"{'interpreted':>12} {'overhead':>9} {'python':>8} {'c':>8} {'c steps/s':>10}"
    )
    for kind in ("static", "integrator"):
        for n in (10, 100):
            for alg in ("gauss-seidel", "jacobi"):
                steps = args.steps if n == 10 else args.steps // 10
                wall, own = measure(kind, n, steps, alg)
                per = 1e6 / (n * steps)
                print(
                    f"{kind:<12} {n:>6} {alg:<13} {own * per:>11.2f} "
                    f"{wall['interpreted'] * per:>12.2f} {(wall['interpreted'] - own) * per:>9.2f} "
                    f"{wall['python'] * per:>8.2f} {wall['compiled'] * per:>8.3f} "
                    f"{steps / wall['compiled']:>10.0f}"
                )


if __name__ == "__main__":
    main()
