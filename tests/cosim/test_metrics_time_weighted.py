"""Metrics as integrals over time (``cosim/results/metrics.py``): analytic values at any
grid, convergence as the grid refines, windows, the sample form kept as ``weight: samples``,
intervals printed only where they say something, and the flagship's metrics against the
solver step."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.engine.spec import MetricSpec, parse_ref
from cosim.errors import ScenarioError
from cosim.results.metrics import compute_metrics, fraction_outside
from cosim.results.records import Results
from cosim.results.sweep_files import fmt_interval

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"


def results(t: np.ndarray, **signals: np.ndarray) -> Results:
    cols = ["time", *(f"{k}.y[0]" for k in signals)]
    return Results(cols, np.column_stack([t, *signals.values()]), {}, {})


def metric(kind: str, *names: str, **kw) -> MetricSpec:
    return MetricSpec("m", kind, [parse_ref(f"{n}.y[0]") for n in names], None, **kw)


def value(res: Results, kind: str, *names: str, **kw) -> float:
    return compute_metrics([metric(kind, *names, **kw)], res)["m"]


@pytest.mark.parametrize("h", [0.3, 0.1, 0.01, 0.001])
def test_the_rmse_of_a_sine_over_whole_periods_is_1_over_sqrt2_at_any_grid(h):
    """sin - 0 over 3 periods: 1/sqrt(2) within O(h^2), uniform grids and a jittered one."""
    n = round(6 * math.pi / h)
    t = np.linspace(0.0, 6 * math.pi, n + 1)
    got = value(results(t, a=np.sin(t), b=0 * t), "rmse", "a", "b")
    assert abs(got - 1 / math.sqrt(2)) <= 0.05 * h * h, (h, got)
    jitter = np.random.default_rng(1).uniform(-0.3, 0.3, n + 1) * h
    jitter[[0, -1]] = 0.0
    tj = t + jitter
    got = value(results(tj, a=np.sin(tj), b=0 * tj), "rmse", "a", "b")
    assert abs(got - 1 / math.sqrt(2)) <= 0.2 * h * h, (h, got)


def test_a_stiff_start_converges_at_second_order_or_better_and_the_sample_form_at_first():
    """exp(-t / 0.003) on [0, 1] (a start-up transient like the flagship's): RMSE
    sqrt(tau (1 - exp(-2 / tau)) / 2). Over time the error falls by at least 4 per halving
    of the grid; the sample mean (weight: samples) weighs the dense start by the sample
    count and errs at first order, by about 2 per halving."""
    tau = 0.003
    exact = math.sqrt(tau * (1 - math.exp(-2 / tau)) / 2)
    err_t, err_s = [], []
    for h in (0.002, 0.001, 0.0005, 0.00025):
        t = np.linspace(0.0, 1.0, round(1 / h) + 1)
        res = results(t, a=np.exp(-t / tau), b=0 * t)
        err_t.append(abs(value(res, "rmse", "a", "b") / exact - 1))
        err_s.append(abs(value(res, "rmse", "a", "b", weight="samples") / exact - 1))
    assert all(e1 <= e0 / 4 for e0, e1 in zip(err_t, err_t[1:])), err_t
    assert all(1.5 < e0 / e1 < 2.5 for e0, e1 in zip(err_s, err_s[1:])), err_s
    assert err_t[1] < 0.005 and err_s[1] > 0.05  # at h = tau / 3


def test_the_sample_form_is_the_mean_over_the_samples():
    t = np.array([0.0, 0.1, 0.2, 1.0, 3.0])
    a, b = np.array([1.0, -2.0, 3.0, 0.5, 4.0]), np.array([0.0, 1.0, 1.0, 0.0, 1.0])
    res = results(t, a=a, b=b)
    d = a - b
    assert value(res, "rmse", "a", "b", weight="samples") == pytest.approx(
        math.sqrt(np.mean(d * d)), rel=1e-15
    )
    assert value(res, "mean", "a", "b", weight="samples") == pytest.approx(np.mean(d))
    assert fraction_outside(t, d, -1.5, 1.5, weight="samples")[0] == pytest.approx(3 / 5)


def test_the_mean_of_a_ramp_and_of_a_sine_over_whole_periods():
    t = np.linspace(0.0, 2 * math.pi, 301)
    res = results(t, r=t, s=np.sin(t))
    assert value(res, "mean", "r") == pytest.approx(math.pi, rel=1e-12)
    assert value(res, "mean", "s") == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("h", [0.7, 0.3, 0.013])
def test_a_ramp_is_outside_a_band_for_its_exact_share_of_the_time_at_any_grid(h):
    """x = t on [0, 10] is above 3 for 7 s of the 10, wherever the samples fall: a crossing
    is placed where the chord crosses, exact for a linear signal."""
    t = np.append(np.arange(0.0, 10.0, h), 10.0)
    assert fraction_outside(t, t, -1.0, 3.0)[0] == pytest.approx(0.7, abs=1e-12)
    assert fraction_outside(t, 10.0 - t, 3.0, 100.0)[0] == pytest.approx(0.3, abs=1e-12)


def test_a_step_is_outside_for_its_share_of_the_time_within_one_interval():
    """A jump from 0 to 5 at 2.5 s, on [0, 10] sampled every h (2.5 falls between samples):
    outside [-1, 1] for 7.5 of the 10 s to within h / 10 (the crossing lies in the interval
    of the jump; the chord puts it a fifth of the way in)."""
    for h in (0.3, 0.07):
        t = np.append(np.arange(0.0, 10.0, h), 10.0)
        x = np.where(t < 2.5, 0.0, 5.0)
        assert abs(fraction_outside(t, x, -1.0, 1.0)[0] - 0.75) <= h / 10


def test_a_window_off_the_grid_is_over_exactly_its_part_of_the_run():
    """sin^2 over one whole period from an off-grid start averages 1/2; the interpolant is cut
    at the window's ends, so the part of an interval in the window counts, no more."""
    h = 0.01
    t = np.linspace(0.0, 10.0, 1001)
    res = results(t, s=np.sin(t), z=0 * t)
    t0 = math.pi / 2 + 0.005  # sin^2 = 1 there: a window trimmed to the grid would show it
    got = value(res, "rmse", "s", "z", window=(t0, t0 + 2 * math.pi))
    assert got == pytest.approx(1 / math.sqrt(2), abs=h**2)
    # fraction: sin > 0.5 on (pi/6, 5 pi/6) of [0, 2 pi]: 1/3, from an off-grid window
    frac = value(
        res, "fraction_outside", "s", band=(-2.0, 0.5), window=(0.0055, 0.0055 + 2 * math.pi)
    )
    assert frac == pytest.approx(1 / 3, abs=h**2)
    # past the record: nothing; t1 = inf: to the end
    assert compute_metrics([metric("rmse", "s", "z", window=(11.0, 12.0))], res) == {}
    assert value(res, "mean", "s", window=(2 * math.pi, math.inf)) == pytest.approx(
        (1 - math.cos(10.0)) / (10.0 - 2 * math.pi), abs=h**2
    )


SCENARIO = """\
blocks:
  s: {type: expression, params: {expr: "sin(6.283185307179586 * t)"}}
  z: {type: constant, params: {value: 0.0}}
solver: {step: 0.01, stop: 2.0}
metrics:
"""


def run_metrics(body: str) -> dict[str, float]:
    return api.run(api.loads(SCENARIO + textwrap.indent(body, "  "), filename="m.yaml")).metrics


def test_the_yaml_options_window_to_the_end_weight_and_mean():
    m = run_metrics(
        "time: {rmse: [s.y, z.y]}\n"
        "samples: {rmse: [s.y, z.y], weight: samples}\n"
        "late: {rmse: [s.y, z.y], window: [1.0, null]}\n"
        "avg: {mean: s.y, weight: time}\n"
        "avg_diff: {mean: [s.y, z.y]}\n"
    )
    assert m["time"] == pytest.approx(1 / math.sqrt(2), abs=1e-6)
    assert m["late"] == pytest.approx(1 / math.sqrt(2), abs=1e-6)
    n = 201  # samples, two of them the ends' zeros
    assert m["samples"] == pytest.approx(math.sqrt(0.5 * (n - 1) / n), rel=1e-3)  # both ends 0
    assert m["avg"] == pytest.approx(0.0, abs=1e-9) and m["avg_diff"] == m["avg"]


@pytest.mark.parametrize(
    "body, pattern",
    [
        ("{rmse: [s.y, z.y], weight: seconds}", r"'weight' must be time .* or samples"),
        ("{max: s.y, weight: samples}", r"'weight' is for rmse, mean and fraction_outside"),
        ("{rmse: [s.y, z.y], window: [null, 3]}", r"'window' must be \[t0, t1\]"),
        ("{rmse: [s.y, z.y], window: [3, 2]}", r"'window' must be \[t0, t1\]"),
    ],
)
def test_a_bad_weight_or_window_is_a_clear_error(body, pattern):
    with pytest.raises(ScenarioError, match=pattern) as e:
        run_metrics(f"bad: {body}\n")
    assert "metric 'bad'" in str(e.value) and "m.yaml:" in str(e.value)


def test_an_interval_is_printed_only_where_it_has_a_width():
    one = {"n": 1, "mean": 16.0, "std": math.nan, "ci95_low": math.nan, "ci95_high": math.nan}
    same = {"n": 100, "mean": 16.0, "std": 1e-7, "ci95_low": 16.0 - 2e-8, "ci95_high": 16.0 + 2e-8}
    wide = {"n": 100, "mean": 0.07425, "std": 1e-4, "ci95_low": 0.07424, "ci95_high": 0.07427}
    assert fmt_interval(one) == "16 (n=1)"
    assert fmt_interval(same) == "16"
    assert fmt_interval(wide) == "0.07425 [0.07424, 0.07427]"


def flagship_metrics(name: str, step: float, stop: float) -> dict[str, float]:
    over = [f"solver.step={step}", f"solver.stop={stop}"]
    res = api.run(api.load(PAPER / f"{name}.yaml", over))
    assert res.status == "complete"
    return res.metrics


def assert_steps_agree(stop: float, rel: float) -> None:
    for name in ("proposed", "conventional"):
        coarse = flagship_metrics(name, 0.001, stop)
        fine = flagship_metrics(name, 0.00025, stop)
        assert coarse.keys() == fine.keys() and len(coarse) >= 8
        off = {k: abs(coarse[k] / fine[k] - 1) for k in coarse}
        assert max(off.values()) <= rel, (name, off)


def test_the_flagship_metrics_agree_between_1_ms_and_0_25_ms():
    """Every metric of proposed.yaml and conventional.yaml (20 s, recorded every step) within
    0.5 % between h = 1 ms and 0.25 ms (the sample form: up to 11 %, the whole-run torque
    RMSEs; the trapezoid rule: 1.8 %). About 4 s with the compiled engine's cache warm."""
    assert_steps_agree(20.0, 0.005)
