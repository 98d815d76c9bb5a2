"""Events of Model Exchange FMUs located inside the step (cosim/engine/events.py,
cosim/fmi/me_events.py): a bouncing ball at a 10 ms step against its analytic solution
(piecewise parabolas, restitution e) and fmpy's CVode, FMI 2 and FMI 3, every engine and
both couplings; time events at their time under monolithic too; a model without continuous
states (data/me_events/stairs.c: y = 2 u, a counter of time events, a staircase) run and
compared with fmpy.simulate_fmu."""

from __future__ import annotations

import math
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from tests.cosim.fmi_test_fmus import build_fmu

DATA = Path(__file__).parent / "data"
G, E, H0, STOP = 9.81, 0.7, 1.0, 2.5  # the pure bouncing ball: ball.c with no gravity switch
ENGINES = ("interpreted", "python", "compiled")
COUPLINGS = ("monolithic", "cosimulation")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    """ball.fmu (FMI 2), ball3.fmu (FMI 3) and stairs.fmu (FMI 2, no states)."""
    d = tmp_path_factory.mktemp("me_events")
    build_fmu(d, DATA / "model_exchange", "ball", 2)
    build_fmu(d, DATA / "model_exchange", "ball3", 3)
    build_fmu(d, DATA / "me_events", "stairs", 2)
    return d


def run(text: str, base_dir: Path, coupling: str, engine: str, step: float, stop: float):
    text = textwrap.dedent(text) + (
        f"solver: {{step: {step!r}, stop: {stop!r}, coupling: {coupling}, engine: {engine}}}\n"
    )
    res = api.run(api.loads(text, filename="t.yaml", base_dir=str(base_dir)))
    assert res.status == "complete", res.run.get("error")
    return res


#: the ball of ball.c / ball3.c with its gravity switch past the end: h'' = -G, v := -E v
PURE = f"g1: {G}, g2: {G}, t_switch: 100.0, e: {E}"


def bouncing(base_dir: Path, fmu: str, coupling: str, engine: str, step=0.01, stop=STOP):
    return run(
        f"""
        blocks:
          ball: {{type: fmu_model_exchange, params: {{path: {fmu}, parameters: {{{PURE}}}}}}}
        connections: []
        """,
        base_dir,
        coupling,
        engine,
        step,
        stop,
    )


def analytic(ts: np.ndarray) -> tuple[np.ndarray, list[float]]:
    """h(t) of the ball dropped from H0 at rest (parabolas, v := -E v at each bounce), and
    its bounce times up to STOP."""
    bounces, t0, v0 = [], math.sqrt(2 * H0 / G), 0.0
    v0 = E * G * t0  # speed just after the first bounce
    bounces.append(t0)
    while True:
        t0 = t0 + 2 * v0 / G
        if t0 > STOP:
            break
        bounces.append(t0)
        v0 *= E
    out = []
    for t in ts:
        prior = [b for b in bounces if b <= t]
        if not prior:
            out.append(H0 - 0.5 * G * t * t)
            continue
        k = len(prior)  # bounces so far; the speed after the k-th
        v = E**k * G * bounces[0]
        dt = t - prior[-1]
        out.append(v * dt - 0.5 * G * dt * dt)
    return np.array(out), bounces


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("coupling", COUPLINGS)
@pytest.mark.parametrize("fmu", ["ball.fmu", "ball3.fmu"])
def test_bouncing_ball_at_10_ms_is_the_analytic_one(fmus, fmu, coupling, engine):
    """At h = 10 ms every bounce is located inside its step (to 1e-12 s): h(t) is the
    analytic one to 1e-9 m over 2.5 s (the old end-of-step handling: 0.1 m and bounces
    lost), the bounce count exact."""
    res = bouncing(fmus, fmu, coupling, engine)
    want, bounces = analytic(res.time)
    assert len(bounces) >= 10
    err = np.max(np.abs(res["ball.h[0]"] - want))
    assert err < 1e-9, err
    assert res["ball.bounces[0]"][-1] == len(bounces)


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_bouncing_ball_engines_bit_identical_fmi2_and_fmi3(fmus, coupling):
    """Every engine, FMI 2 and FMI 3: one run bit for bit, the analytic one at 10 ms."""
    runs = [bouncing(fmus, f, coupling, e) for f in ("ball.fmu", "ball3.fmu") for e in ENGINES]
    a = runs[0].data
    assert np.max(np.abs(runs[0]["ball.h[0]"] - analytic(runs[0].time)[0])) < 1e-9
    for r in runs[1:]:
        assert np.array_equal(r.data.view(np.int64), a.view(np.int64))


def test_bouncing_ball_against_fmpy_cvode(fmus):
    """fmpy.simulate_fmu (Model Exchange, CVode at rtol 1e-10, its own root finding) as the
    referee, FMI 2 and FMI 3: within 1e-6 m at every communication point."""
    import fmpy

    for fmu in ("ball.fmu", "ball3.fmu"):
        ref = fmpy.simulate_fmu(
            str(fmus / fmu),
            fmi_type="ModelExchange",
            solver="CVode",
            relative_tolerance=1e-10,
            stop_time=STOP,
            output_interval=0.01,
            start_values={"g1": G, "g2": G, "t_switch": 100.0, "e": E},
            output=["h"],
        )
        res = bouncing(fmus, fmu, "monolithic", "interpreted")
        # fmpy records an event's instant twice (before and after): compare off them
        t, n = np.unique(ref["time"], return_counts=True)
        grid = t[n == 1]
        want = np.interp(grid, ref["time"], ref["h"])
        got = np.interp(grid, res.time, res["ball.h[0]"])
        assert len(grid) > 200 and np.max(np.abs(got - want)) < 1e-6


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("coupling", ["monolithic"])  # cosimulation: test_model_exchange.py
def test_time_event_at_its_time_under_monolithic(fmus, coupling, engine):
    """ball.c's gravity switch at t = 0.25 s, inside the step [0.24, 0.26]: handled at its
    time under monolithic too, so the flight is the exact piecewise parabola (at the
    step's end, the old monolithic handling, it is 1e-3 m off)."""
    res = run(
        """
        blocks:
          ball: {type: fmu_model_exchange, params: {path: ball.fmu, parameters: {t_switch: 0.25}}}
        connections: []
        """,
        fmus,
        coupling,
        engine,
        0.02,
        0.46,
    )
    t, h = res.time, res["ball.h[0]"]
    g1, g2, ts = 9.81, 6.0, 0.25
    hs, vs = 1 - 0.5 * g1 * ts * ts, -g1 * ts
    want = np.where(t <= ts, 1 - 0.5 * g1 * t * t, hs + vs * (t - ts) - 0.5 * g2 * (t - ts) ** 2)
    assert res["ball.bounces[0]"][-1] == 0.0 and np.all(want > 0)  # lands at 0.472 s
    np.testing.assert_allclose(h, want, rtol=0, atol=1e-12)


def stairs(fmus: Path, coupling: str, engine: str, step=0.01, stop=1.0):
    return run(
        """
        blocks:
          drive: {type: expression, params: {expr: ["sin(3.0 * t)"]}}
          st: {type: fmu_model_exchange, params: {path: stairs.fmu, parameters: {period: 0.125}}}
        connections: [drive.y -> st.u]
        """,
        fmus,
        coupling,
        engine,
        step,
        stop,
    )


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("coupling", COUPLINGS)
def test_a_model_without_states_runs(fmus, coupling, engine):
    """No continuous states (once refused): y = 2 u, the time events counted at their
    times (every 0.125 s, off the 10 ms grid), the staircase 0.5 count."""
    res = stairs(fmus, coupling, engine)
    t = res.time
    np.testing.assert_allclose(res["st.y[0]"], 2 * np.sin(3.0 * t), rtol=0, atol=1e-15)
    count = np.floor(t / 0.125 + 1e-9)
    np.testing.assert_array_equal(res["st.count[0]"], count)
    np.testing.assert_array_equal(res["st.stairs[0]"], 0.5 * count)


def test_a_model_without_states_against_fmpy(fmus):
    import fmpy

    ref = fmpy.simulate_fmu(
        str(fmus / "stairs.fmu"),
        fmi_type="ModelExchange",
        stop_time=1.0,
        output_interval=0.01,
        start_values={"period": 0.125},
        output=["count", "stairs"],
    )
    res = stairs(fmus, "monolithic", "interpreted")
    for name in ("count", "stairs"):
        got = np.interp(ref["time"], res.time, res[f"st.{name}[0]"])
        # fmpy records the value before and after an event at its time: compare off them
        off = np.abs(ref["time"] / 0.125 - np.round(ref["time"] / 0.125)) > 1e-6
        np.testing.assert_array_equal(got[off], ref[name][off])


def test_illinois_locates_the_root_of_a_quadratic():
    """The locator on its own: z = 1 - t^2 (state x = t), the event at t = 1 located to
    1e-12 s, the handler's state taken on."""
    from cosim.engine import events

    seen = []

    def handle(t, x, kind, which):
        seen.append((t, kind, which))
        return [x[0], 1.0]  # a flag: the event happened

    x = events.located_step(
        0.0,
        2.0,
        [0.0, 0.0],
        [1.0],
        lambda ts, xs, hs: [xs[0] + hs, xs[1]],
        lambda t, x: [1.0 - x[0] * x[0]] if x[1] == 0.0 else [-1.0],
        lambda: None,
        handle,
    )
    assert x == [2.0, 1.0] and len(seen) == 1
    t, kind, which = seen[0]
    assert kind == "state" and which == [0] and 1.0 <= t < 1.0 + 1e-12


def test_a_chattering_model_is_a_clear_error():
    from cosim.engine import events

    with pytest.raises(events.EventError, match="Zeno"):
        events.located_step(
            0.0,
            1.0,
            [0.0],
            [1.0],
            lambda ts, xs, hs: [xs[0] + hs],
            lambda t, x: [0.5 - x[0]],
            lambda: None,
            lambda t, x, kind, which: [x[0] - 1e-3],  # set back: it crosses again 1 ms on
        )
