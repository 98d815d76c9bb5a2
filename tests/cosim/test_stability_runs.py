"""The stability boundary of ``cosim stability`` confirmed by runs of the scenario on both
sides of it: just below, the contact oscillation dies out; just above, it grows (until the
unilateral wall lets go: a limit cycle, bounded, but no longer decaying)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.analysis import zwidth as zw
from cosim.analysis.stability import search

DELAY = Path(__file__).resolve().parents[2] / "scenarios" / "delay"

pytestmark = pytest.mark.slow


def build(path: Path, sets: list[str]):
    def make(values: dict[str, float]):
        return api.validate(api.load(path, sets + [f"{k}={v!r}" for k, v in values.items()]))

    return make


def growth(make, k: float) -> float:
    """Peak-to-peak of x_s over 8..10 s over that of 3..5 s, the chirp off (the contact's own
    transient excites the loop's modes; the hand has settled by 3 s)."""
    dg = make({"wall.k": k, "excitation.amplitude": 0.0, "solver.stop": 10.0})
    rr, res = api.simulate(dg)
    assert rr.status == "complete"
    t, xs = res.time, res["slave.q[0]"]

    def p2p(a: float, b: float) -> float:
        w = (t >= a) & (t < b)
        return float(xs[w].max() - xs[w].min())

    return p2p(8.0, 10.0) / p2p(3.0, 5.0)


@pytest.mark.parametrize(
    "scenario, sets, lo, hi",
    [
        ("dfr_20ms.yaml", ["wall.b=0"], 500.0, 4000.0),  # an undamped wall at 20 ms
        ("dfr_100ms.yaml", [], 100.0, 2000.0),  # the shipped wall at 100 ms
    ],
)
def test_runs_decay_just_below_the_boundary_and_grow_just_above(scenario, sets, lo, hi):
    make = build(DELAY / scenario, sets)
    ev = zw.Evaluator(make, delay_model="zoh")  # the engine holds each packet over the step
    b = search(lambda k: ev({"wall.k": k}).stable, "wall.k", lo, hi)
    assert b.value is not None
    assert growth(make, 0.95 * b.value) < 0.6
    assert growth(make, 1.05 * b.value) > 1.0


def test_the_runs_follow_the_held_model_not_the_continuous_delay():
    """At 20 ms and an undamped wall the hold's h/2 moves the boundary by 11 %: 0.95 of the
    continuous-delay boundary is already above the held one, and the run there grows."""
    make = build(DELAY / "dfr_20ms.yaml", ["wall.b=0"])
    exact = zw.Evaluator(make, delay_model="exact")
    held = zw.Evaluator(make, delay_model="zoh")
    k_exact = search(lambda k: exact({"wall.k": k}).stable, "wall.k", 500.0, 4000.0).value
    k_held = search(lambda k: held({"wall.k": k}).stable, "wall.k", 500.0, 4000.0).value
    assert k_held < 0.95 * k_exact
    assert growth(make, 0.95 * k_exact) > 1.0
    assert np.isfinite(k_held)
