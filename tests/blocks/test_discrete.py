"""Unit delay and counter-based Gaussian noise."""

from __future__ import annotations

import numpy as np
import pytest

from blocks.discrete import Noise, UnitDelay, noise_values, splitmix64, standard_normal
from cosim.errors import CosimError
from cosim.testing import make_params


def run(block, params, u_of_k, steps, h):
    """Engine order per communication point: read outputs, then step. Returns outputs, states."""
    p = make_params(block, **params)
    x = block.initial_state(p, {})
    ys, xs = [], [x]
    for k in range(steps):
        u = [u_of_k(k)]
        ys.append(block.output(k * h, x, u, p)[0])
        x = block.step(k * h, h, x, u, p)
        xs.append(x)
    return ys, xs


def test_splitmix64_reference_values():
    # first outputs of the splitmix64 generator seeded with 0 (Vigna's reference sequence)
    assert splitmix64(0) == 0xE220A8397B1DCDAF
    assert splitmix64(0x9E3779B97F4A7C15) == 0x6E789E6AA1B965F4


def test_unit_delay_every_step():
    u = [[float(k), -float(k)] for k in range(10)]
    ys, _ = run(UnitDelay(), {"n": 2, "initial": [7.0, 8.0]}, lambda k: u[k], 10, 0.1)
    assert ys[0] == [7.0, 8.0]
    assert ys[1:] == u[:-1]  # y[k] = u[k-1]


def test_unit_delay_with_slower_sample_time_holds():
    ys, _ = run(UnitDelay(), {"sample_time": 0.3}, lambda k: [float(k)], 10, 0.1)
    # samples at t = 0, 0.3, 0.6, 0.9 (k = 0, 3, 6, 9), each seen from the next point on
    assert [y[0] for y in ys] == [0.0, 0.0, 0.0, 0.0, 3.0, 3.0, 3.0, 6.0, 6.0, 6.0]


def test_unit_delay_has_no_feedthrough():
    b = UnitDelay()
    assert b.feedthrough_of(b.outputs[0]) == ()


def test_standard_normal_statistics():
    N = 40000
    z = np.array([standard_normal(12345, k, 0) for k in range(N)])
    assert abs(z.mean()) < 4.0 / np.sqrt(N)
    assert abs(z.std() - 1.0) < 4.0 * np.sqrt(0.5 / N)
    p1 = 0.6826894921  # P(|z| < 1)
    assert abs(np.mean(np.abs(z) < 1.0) - p1) < 4.0 * np.sqrt(p1 * (1 - p1) / N)
    p2 = 0.0455002639  # P(|z| > 2)
    assert abs(np.mean(np.abs(z) > 2.0) - p2) < 4.0 * np.sqrt(p2 * (1 - p2) / N)
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 4.0 / np.sqrt(N)  # successive samples


def test_noise_block_mean_std_and_independent_elements():
    N = 5000
    sigma, mean = [0.5, 2.0], [1.0, -3.0]
    ys, _ = run(
        Noise(), {"sigma": sigma, "mean": mean, "seed": 7}, lambda k: [10.0, 20.0], N, 0.001
    )
    w = np.array(ys) - [10.0, 20.0]
    for i in range(2):
        assert abs(w[:, i].mean() - mean[i]) < 4.0 * sigma[i] / np.sqrt(N)
        assert abs(w[:, i].std() / sigma[i] - 1.0) < 4.0 * np.sqrt(0.5 / N)
    assert abs(np.corrcoef(w[:, 0], w[:, 1])[0, 1]) < 4.0 / np.sqrt(N)


def test_noise_reproducible_and_seed_dependent():
    def series(seed):
        ys, _ = run(Noise(), {"seed": seed}, lambda k: [0.0, 0.0], 50, 0.01)
        return np.array(ys)

    np.testing.assert_array_equal(series(3), series(3))
    assert not np.allclose(series(3), series(4))


def test_noise_held_between_samples():
    ts, h = 0.01, 0.001
    ys, xs = run(Noise(), {"sample_time": ts, "seed": 1}, lambda k: [0.0, 0.0], 101, h)
    w = np.array(ys)
    blocks = w[1:].reshape(-1, 10, 2)  # sample at t = j ts is seen on steps j*10+1 .. j*10+10
    assert np.all(blocks == blocks[:, :1, :])  # held within each sample period
    assert np.all(np.diff(blocks[:, 0, 0]) != 0.0)  # and redrawn every period
    # the state carries the index of the sample it holds
    assert [x[-1] for x in xs[1::10]] == [float(j) for j in range(11)]


def test_noise_step_is_pure_for_rollback():
    block = Noise()
    p = make_params(block, sample_time=0.002)
    x = block.initial_state(p, {})
    u = [[0.0, 0.0]]
    a = block.step(0.004, 0.001, list(x), u, p)
    b = block.step(0.004, 0.001, list(x), u, p)
    assert a == b
    # the value for a sample depends on its index only, not on the history
    c = block.step(0.004, 0.001, block.step(0.0, 0.004, x, u, p), u, p)
    assert a == c


@pytest.mark.parametrize(
    "given, pattern",
    [
        ({"sigma": [-1.0, 1.0]}, r"sigma.*non-negative.*sigma\[0\] = -1"),
        ({"sample_time": -0.1}, "at least 0"),
        ({"seed": 1.5}, "expected an integer"),
    ],
)
def test_noise_parameter_validation(given, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(Noise(), **given)


@pytest.mark.parametrize("seed", [0, 1, 2, -5, 2**63 + 7])
def test_noise_values_is_standard_normal_per_element(seed):
    """The inlined hot path draws exactly standard_normal(seed, k, element)."""
    h = splitmix64(seed & (2**64 - 1))
    for k in (-1, 0, 1, 17, 10**6):
        got = noise_values(h, float(k), (0.5, -1.0, 0.0), (0.1, 2.0, 1.0))
        want = [
            mu + sg * standard_normal(seed, k, i)
            for i, (mu, sg) in enumerate([(0.5, 0.1), (-1.0, 2.0), (0.0, 1.0)])
        ]
        assert got == want
