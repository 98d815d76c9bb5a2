"""The packet channel: exact delays in steps, fractional delays, loss rates against binomial
bounds, bursts, jitter without out-of-order values, a delay from an input, in every engine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim import api
from cosim.errors import ScenarioError
from tests.cosim.conftest import scenario
from tests.cosim.test_codegen import run_both, same_bits

H = 0.01


def run(params: str, *, src: str = "sin(3*t) + t", stop: float = 1.0, extra: str = "", **kw):
    text = f"""\
blocks:
  s: {{type: expression, params: {{expr: "{src}"}}}}
  ch: {{type: channel, params: {{{params}}}}}
  mon: {{type: gain}}
{extra}connections: [s.y -> ch.u, s.y -> mon.u]
solver: {{step: {H}, stop: {stop}}}
"""
    res = api.run(scenario(text, **kw))
    assert res.status == "complete", res.run["error"]
    return res["mon.y[0]"], res["ch.y[0]"], res


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("steps", [1, 3, 7])
def test_a_constant_delay_is_exactly_that_many_steps_in_every_engine(algorithm, steps):
    text = f"""\
blocks:
  s: {{type: expression, params: {{expr: "sin(3*t) + t"}}}}
  ch: {{type: channel, params: {{delay: {steps * H}, initial: [-4.0], buffer: 1500}}}}
  mon: {{type: gain}}
  plant: {{type: integrator}}
connections: [s.y -> ch.u, s.y -> mon.u, ch.y -> plant.u]
solver: {{step: {H}, stop: 1.0, algorithm: {algorithm}}}
"""
    runs = run_both(scenario(text), ("interpreted", "python", "compiled"))
    ref = np.frombuffer(runs["interpreted"][1].data)
    for engine in ("python", "compiled"):
        assert same_bits(ref, np.frombuffer(runs[engine][1].data)), engine
    # the packet register (3000 states) is traced: the run is C
    assert runs["compiled"][0].engine_used == "c", runs["compiled"][0].engine_note
    res = api.run(scenario(text))
    u, y = res["mon.y[0]"], res["ch.y[0]"]
    assert np.array_equal(y[steps:], u[:-steps]) and np.all(y[:steps] == -4.0)


def test_zero_delay_is_a_direct_connection():
    u, y, _ = run("delay: 0.0")
    assert np.array_equal(y, u)


def test_a_fractional_delay_holds_or_interpolates():
    u, y, _ = run("delay: 0.025")  # 2.5 steps: seen at the next communication point, 3
    assert np.array_equal(y[3:], u[:-3])
    u, y, _ = run("delay: 0.025, fractional: interpolate")
    assert np.allclose(y[3:], 0.5 * (u[1:-2] + u[:-3]), rtol=0, atol=1e-12)
    u, y, _ = run("delay: 0.0225, fractional: interpolate")  # 2.25 steps
    assert np.allclose(y[3:], 0.75 * u[1:-2] + 0.25 * u[:-3], rtol=0, atol=1e-12)


def test_packets_every_sample_time():
    _, y, res = run("delay: 0.02, sample_time: 0.05", src="t")
    t = res.time
    # the packet sent at 0.05 k arrives at 0.05 k + 0.02: y(t) = 0.05 floor((t - 0.02) / 0.05)
    want = np.where(t >= 0.02 - 1e-9, 0.05 * np.floor((t - 0.02) / 0.05 + 1e-9), 0.0)
    assert np.allclose(y, want, atol=1e-12)


@pytest.mark.parametrize("p", [0.05, 0.3])
def test_bernoulli_loss_matches_its_probability_and_holds_the_last_value(p):
    n = 8000
    u, y, _ = run(
        f"delay: {H}, buffer: 8, loss_model: bernoulli, loss: {p}, seed: 11", src="t", stop=n * H
    )
    # input t: a received packet shows u of one step before; a lost one repeats the last value
    fresh = np.isclose(y[1:], u[:-1], rtol=0, atol=1e-9)
    lost = 1.0 - fresh.mean()
    sigma = math.sqrt(p * (1 - p) / n)
    assert abs(lost - p) < 4 * sigma, (lost, p)
    held = ~fresh
    assert np.array_equal(y[1:][held], y[:-1][held])  # a loss holds the last value
    again = run(
        f"delay: {H}, buffer: 8, loss_model: bernoulli, loss: {p}, seed: 11", src="t", stop=n * H
    )
    other = run(
        f"delay: {H}, buffer: 8, loss_model: bernoulli, loss: {p}, seed: 12", src="t", stop=n * H
    )
    assert np.array_equal(again[1], y) and not np.array_equal(other[1], y)


def test_gilbert_elliott_losses_come_in_bursts():
    n, p_gb, p_bg = 20000, 0.02, 0.25
    params = (
        f"delay: {H}, buffer: 8, loss_model: gilbert_elliott, p_gb: {p_gb}, p_bg: {p_bg}, seed: 3"
    )
    u, y, _ = run(params, src="t", stop=n * H)
    lost = ~np.isclose(y[1:], u[:-1], rtol=0, atol=1e-9)
    rate = p_gb / (p_gb + p_bg)  # stationary share of the bad state (all lost there)
    assert abs(lost.mean() - rate) < 0.02
    edges = np.flatnonzero(np.diff(np.concatenate([[0], lost.astype(int), [0]])))
    bursts = edges[1::2] - edges[::2]
    assert abs(bursts.mean() - 1 / p_bg) < 0.5  # geometric bursts, mean 1 / p_bg


def test_jitter_never_delivers_out_of_order_or_early():
    _, y, res = run(
        "delay: 0.02, jitter: 0.05, jitter_distribution: half_normal, seed: 5", src="t", stop=10.0
    )
    t = res.time
    assert np.all(np.diff(y) >= 0.0)  # a newer packet is never replaced by an older one
    got = y > 0.0  # from the first arrival on: nothing arrives before the base delay
    assert np.all(y[got] <= t[got] - 0.02 + 1e-9)
    assert np.mean(y[1:] == y[:-1]) > 0.1  # and jitter makes the receiver hold


def test_a_delay_from_an_input():
    extra = '  d: {type: expression, params: {expr: "0.02 if t < 0.5 else 0.05"}}\n'
    text = f"""\
blocks:
  s: {{type: expression, params: {{expr: "t"}}}}
  ch: {{type: channel, params: {{delay_input: true}}}}
  mon: {{type: gain}}
{extra}connections: [s.y -> ch.u, s.y -> mon.u, d.y -> ch.d]
solver: {{step: {H}, stop: 1.0}}
"""
    res = api.run(scenario(text))
    t, y = res.time, res["ch.y[0]"]
    early = (t > 0.1) & (t < 0.5)
    assert np.allclose(y[early], t[early] - 0.02, atol=1e-9)
    late = t > 0.6  # the delay grows: the receiver holds until the slower packets arrive
    assert np.allclose(y[late], t[late] - 0.05, atol=1e-9)


def test_too_many_packets_in_flight_is_a_clear_error():
    text = f"""\
blocks:
  s: {{type: expression, params: {{expr: "t"}}}}
  ch: {{type: channel, params: {{delay: 0.5, buffer: 10}}}}
connections: [s.y -> ch.u]
solver: {{step: {H}, stop: 1.0}}
"""
    res = api.run(scenario(text))
    assert res.status == "failed"
    assert "block 'ch'" in res.run["error"] and "raise the channel's buffer" in res.run["error"]


@pytest.mark.parametrize(
    "params, pattern",
    [
        ("delay: 0.02, jitter: 0.01, fractional: interpolate", "interpolate reads a constant"),
        ("delay: 0.0, fractional: interpolate", "interpolate needs a delay"),
        ("loss_model: bernoulli, loss: 1.5", "'loss': a probability"),
    ],
)
def test_bad_parameters_are_refused(params, pattern):
    with pytest.raises(ScenarioError, match=pattern):
        api.validate(
            scenario(f"""\
blocks:
  s: {{type: constant}}
  ch: {{type: channel, params: {{{params}}}}}
connections: [s.y -> ch.u]
solver: {{step: {H}, stop: 1.0}}
""")
        )
