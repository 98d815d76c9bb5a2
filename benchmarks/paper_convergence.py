"""The paper's metrics against the step, under both couplings (run by hand; not a test).

    python benchmarks/paper_convergence.py [SCENARIO...] [--stop 20] [--markdown]

For each scenario (default: scenarios/paper/proposed.yaml and conventional.yaml) and each
``solver.coupling`` (monolithic, cosimulation), runs h = 4, 2, 1, 0.5, 0.25 ms and prints each
metric's relative error against a monolithic run at h = 0.125 ms. Every run records on the
same 4 ms grid (``record_every = 4 ms / h``), so that the metrics, which are sums over the
recorded samples, measure the same thing at every step: on a grid that refines with h, an
RMSE over samples carries an O(h) quadrature term of its own (the end points' weight), which
the last column shows (the metric at h = 1 ms recorded every step, against the reference on
its own 4 ms grid). The table of docs/paper-notes.md, section 16, is this script's output.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cosim import api

ROOT = Path(__file__).resolve().parent.parent
STEPS = (4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4)
REFERENCE = 1.25e-4
GRID = 4e-3  # s: the recording grid of every run


def metrics(path: Path, h: float, coupling: str, stop: float, every: int | None = None):
    every = round(GRID / h) if every is None else every
    res = api.run(
        api.load(
            path,
            [
                f"solver.step={h}",
                f"solver.coupling={coupling}",
                f"solver.stop={stop}",
                f"solver.record_every={every}",
            ],
        )
    )
    if res.status != "complete":
        return None, res.run["error"]
    return {k: v for k, v in res.metrics.items() if k.startswith("rmse")}, None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path)
    ap.add_argument("--stop", type=float, default=20.0)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    paths = args.scenarios or [
        ROOT / "scenarios/paper/proposed.yaml",
        ROOT / "scenarios/paper/conventional.yaml",
    ]
    for path in (p.resolve() for p in paths):
        ref, err = metrics(path, REFERENCE, "monolithic", args.stop)
        if ref is None:
            print(f"{path.name}: the reference run failed: {err}")
            continue
        names = sorted(ref)
        own, _ = metrics(path, 1e-3, "monolithic", args.stop, every=1)
        print(f"\n{path.relative_to(ROOT)}, {args.stop:g} s; reference (h = 0.125 ms):")
        print("  " + ", ".join(f"{n} {ref[n]:.6g}" for n in names))
        head = ["coupling", "h (ms)", *names]
        if args.markdown:
            print("| " + " | ".join(head) + " |")
            print("|" + "---|" * len(head))
        else:
            print("  ".join(f"{c:>14}" for c in head))
        for coupling in ("monolithic", "cosimulation"):
            for h in STEPS:
                m, err = metrics(path, h, coupling, args.stop)
                cells = [coupling, f"{h * 1e3:g}"]
                if m is None:
                    cells += [f"failed: {err[:40]}"] + [""] * (len(names) - 1)
                else:
                    cells += [f"{abs(m[n] - ref[n]) / abs(ref[n]):.1e}" for n in names]
                if args.markdown:
                    print("| " + " | ".join(cells) + " |")
                else:
                    print("  ".join(f"{c:>14}" for c in cells))
        if own is not None:
            rel = {n: abs(own[n] - ref[n]) / abs(ref[n]) for n in names}
            print(
                "  h = 1 ms recorded every step (the scenario's own grid) against the "
                "reference's 4 ms grid: " + ", ".join(f"{n} {rel[n]:.1e}" for n in names)
            )


if __name__ == "__main__":
    main()
