"""The stability boundary of ``cosim stability`` confirmed by runs of the scenario on both
sides of it: just below, the contact oscillation dies out; just above, it grows (until the
unilateral wall lets go: a limit cycle, bounded, but no longer decaying)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.analysis import zwidth as zw
from cosim.analysis.stability import search
from cosim.cli import main

ROOT = Path(__file__).resolve().parents[2]
DELAY = ROOT / "scenarios" / "delay"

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


def chatter(make, k: float) -> tuple[float, float]:
    """The step-rate oscillation of the wall's force, ``max |f[k+1] - 2 f[k] + f[k-1]|`` (N;
    a motion slow against the step hardly has one), over 8..10 s, as a share of the same over
    2..4 s and of the mean force there, the chirp off. A mode of the step map near its RK4
    limit alternates almost every step: below the boundary it decays to rounding; above, it
    grows until an RK stage crosses the unilateral wall's clamp (at these stiffnesses the
    hand's push presses the wall by under a micron) and chatters there, not decaying."""
    dg = make({"wall.k": k, "excitation.amplitude": 0.0, "solver.stop": 10.0})
    rr, res = api.simulate(dg)
    assert rr.status == "complete"
    t, f = res.time, res["environment.y[0]"]
    d2 = np.abs(f[2:] - 2.0 * f[1:-1] + f[:-2])
    tm = t[1:-1]

    def peak(a: float, b: float) -> float:
        return float(d2[(tm >= a) & (tm < b)].max())

    late = peak(8.0, 10.0)
    return late / peak(2.0, 4.0), late / float(np.mean(f[(t >= 8.0) & (t < 10.0)]))


@pytest.mark.parametrize(
    "scenario, sets, lo, hi",
    [
        ("dfr_20ms.yaml", ["wall.b=0"], 500.0, 4000.0),  # an undamped wall at 20 ms
        ("dfr_100ms.yaml", [], 100.0, 2000.0),  # the shipped wall at 100 ms
    ],
)
def test_runs_decay_just_below_the_boundary_and_grow_just_above(scenario, sets, lo, hi):
    make = build(DELAY / scenario, sets)
    ev = zw.Evaluator(make)  # the default model: the engine's step map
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


@pytest.mark.parametrize(
    "scenario, sets",
    [
        ("delay/dfr_20ms.yaml", []),  # issue 22's check: the shipped 20 ms DFR along wall.k
        ("delay/dfr_0ms.yaml", []),
        ("architectures/dfr.yaml", []),
        # half the step: the boundary moves about 4x (RK4 on the contact mode: omega h)
        (
            "delay/dfr_20ms.yaml",
            [
                "solver.step=0.0005",
                "forward.buffer=40",
                "backward.buffer=40",
                "energy.sample_time=0.0005",
            ],
        ),
    ],
)
def test_the_shipped_walls_boundary_is_the_steps_and_runs_confirm_it(tmp_path, scenario, sets):
    """With the wall's 10 N s/m the continuous-time loop is stable at every stiffness of the
    default range; the engine's step map (RK4 of h on the stiff contact mode) is not, and
    ``cosim stability`` reports that boundary, read as the step's limit. Runs of the scenario
    (``--set wall.k``) confirm it on both sides."""
    out = tmp_path / "s"
    path = ROOT / "scenarios" / scenario
    argv = ["stability", str(path), "--param", "wall.k", "--out", str(out)]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 0
    doc = json.loads((out / "stability.json").read_text())
    k_star = doc["boundary"]["value"]
    assert doc["delay_model"] == "sampled" and isinstance(k_star, float)
    assert doc["continuous_boundary"]["value"] is None
    assert doc["continuous_boundary"]["holds"] == "everywhere"
    assert "a limit of the integration step" in doc["boundary"]["reading"]
    make = build(path, sets)
    below, above = chatter(make, 0.95 * k_star), chatter(make, 1.05 * k_star)
    assert below[0] < 1e-2 and below[1] < 1e-6  # decays to rounding
    assert above[1] > 0.1  # sustained, the size of the force itself (not decaying)
    assert above[1] > 1e6 * below[1]
