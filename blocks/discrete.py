"""Sampled blocks: a unit delay ``z^-1`` and Gaussian measurement noise.

Both follow the engine's order at a communication point (read outputs, then step): a sample
taken at instant ``t_k`` is seen from the next communication point on. With ``sample_time``
equal to the communication step, ``unit_delay`` outputs at ``t_k`` the input of ``t_(k-1)``.

``noise`` is pure: each value is a function of ``(seed, sample index, element)`` only (a
counter-based generator: splitmix64 hashing, then Box-Muller), so a run is reproducible and a
step rolled back and redone draws the same values. The paper (Section 5) adds "Gaussian
distributed noise in the force measurements" without giving its variance or rate.
"""

from __future__ import annotations

import math

from cosim.engine.block import DiscreteBlock, Param, Params, Port, State
from cosim.engine.registry import register
from cosim.engine.symbolic import apply

_MASK64 = (1 << 64) - 1
_TWO_POW_M53 = 2.0**-53
_TWO_PI = 2.0 * math.pi


def splitmix64(x: int) -> int:
    """One splitmix64 output for input ``x`` (a 64-bit integer), as a pure function."""
    z = (x + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def standard_normal(seed: int, index: int, element: int) -> float:
    """A N(0, 1) sample determined by ``(seed, index, element)`` (Box-Muller on two hashes)."""
    return _normal(splitmix64(splitmix64(seed & _MASK64) ^ (index & _MASK64)), element)


def _normal(index_hash: int, element: int) -> float:
    """:func:`standard_normal` from the hash of its seed and index."""
    h = splitmix64(index_hash ^ (element & _MASK64))
    u1 = ((h >> 11) + 1) * _TWO_POW_M53  # uniform on (0, 1]
    u2 = (splitmix64(h) >> 11) * _TWO_POW_M53  # uniform on [0, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)  # Box-Muller


@register("unit_delay")
class UnitDelay(DiscreteBlock):
    """``y[k] = u[k-1]``: holds the input sampled at the previous sample instant.

    ``y`` has no feedthrough, so a unit delay breaks an algebraic loop.
    """

    params = (
        Param("n", 1, "size", "int", minimum=1),
        Param("sample_time", 0.0, "sample period (s); 0 = every communication step", minimum=0.0),
        Param("initial", 0.0, "output before the first sample (units of u)", "vector", size="n"),
    )
    inputs = (Port("u", "n"),)
    outputs = (Port("y", "n", "the held previous sample", feedthrough=()),)
    states = (State("x", "n", 0.0, "held sample (units of u)"),)

    def default_initial(self, s, p):
        return p.initial

    def output(self, t, x, u, p):
        return (x,)

    def update(self, t, x, u, p):
        return list(u[0])  # x <- u at the sample instant


@register("noise")
class Noise(DiscreteBlock):
    """``y = u + w`` with ``w ~ N(mean, sigma^2)`` per element, redrawn every ``sample_time``
    and held in between; ``y`` has feedthrough from ``u``.

    State: the held ``w`` (units of u) and the index of the sample it came from. The sample
    at instant ``k * sample_time`` has index ``k`` (with ``sample_time`` 0: one index per
    communication step); the value held before the first sample has index -1.
    """

    params = (
        Param("n", 2, "size", "int", minimum=1),
        Param(
            "sigma",
            0.1,
            "standard deviation (units of u, e.g. N m); the paper gives none",
            "vector",
            size="n",
        ),
        Param("mean", 0.0, "mean (units of u)", "vector", size="n"),
        Param("seed", 0, "seed of the counter-based generator", "int"),
        Param("sample_time", 0.0, "sample period (s); 0 = every communication step", minimum=0.0),
    )
    inputs = (Port("u", "n", "the clean signal"),)
    outputs = (Port("y", "n", "u + w", feedthrough=("u",)),)
    states = (
        State("w", "n", 0.0, "held noise values (units of u)"),
        State("k", 1, -1.0, "index of the held sample"),
    )

    def check_params(self, p: Params) -> list[str]:
        bad = [f"sigma[{i}] = {v:g}" for i, v in enumerate(p.sigma) if v < 0.0]
        return ["parameter 'sigma': must be non-negative, got " + ", ".join(bad)] if bad else []

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        return p.replace(seed_hash=splitmix64(p.seed & _MASK64)), problems

    def key_params(self, p: Params) -> dict:
        """The seed enters the code as its hash, a run-time number: not structure."""
        return {k: v for k, v in p.as_dict().items() if k != "seed"}

    def _sample(self, k: int, p: Params) -> list[float]:
        return noise_values(p.seed_hash, k, p.mean, p.sigma)

    def default_initial(self, s, p):
        return self._sample(-1, p) if s.name == "w" else -1.0

    def output(self, t, x, u, p):
        return ([v + w for v, w in zip(u[0], x)],)  # y = u + w

    def update(self, t, x, u, p):
        k = apply(sample_index, t, p.sample_time, x[-1])  # sample index of instant t
        return [*apply(noise_values, p.seed_hash, k, p.mean, p.sigma, n=p.n), k]


def sample_index(t: float, ts: float, k_last: float) -> float:
    """Index (as a float) of the sample at instant ``t`` (s): ``t / ts`` rounded, or the one
    after ``k_last`` when ``ts`` is 0 (one sample per communication step)."""
    return float(round(t / ts) if ts > 0.0 else int(k_last) + 1)


def noise_values(seed_hash: int, k: float, mean, sigma) -> list[float]:
    """``mean + sigma * N(0, 1)`` per element for sample ``k`` (units of the signal), the
    normal deviates :func:`standard_normal` ``(seed, k, element)`` with ``seed_hash =
    splitmix64(seed)``.

    The hot path of noisy runs: :func:`splitmix64` and :func:`_normal` inlined (the same
    integer and float operations; ``tests/blocks/test_discrete.py`` compares them)."""
    M = _MASK64
    z = ((seed_hash ^ (int(k) & M)) + 0x9E3779B97F4A7C15) & M
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
    hk = z ^ (z >> 31)  # the index hash, shared by the elements
    out = []
    for i, (mu, sg) in enumerate(zip(mean, sigma)):
        z = ((hk ^ i) + 0x9E3779B97F4A7C15) & M
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
        h = z ^ (z >> 31)
        z = (h + 0x9E3779B97F4A7C15) & M
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
        u1 = ((h >> 11) + 1) * _TWO_POW_M53  # uniform on (0, 1]
        u2 = ((z ^ (z >> 31)) >> 11) * _TWO_POW_M53  # uniform on [0, 1)
        w = math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)  # Box-Muller
        out.append(mu + sg * w)  # w = mean + sigma * N(0, 1)
    return out
