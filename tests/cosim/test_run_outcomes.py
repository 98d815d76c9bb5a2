"""``steps`` and ``t_end`` mean the same in every engine and every outcome: ``steps`` steps were
completed (their states are valid) and ``t_end = start + steps h``; the last recorded row is
at ``t_end``, or one step before it when the output pass at ``t_end`` is where the run failed."""

from __future__ import annotations

import pytest

import tests.cosim.test_master  # noqa: F401  (registers the test_buggy blocks)
from cosim import api
from tests.cosim.conftest import scenario

H = 0.01
OUTCOMES = {
    "complete": "s: {type: expression, params: {expr: 'sin(t)'}}\n  p: {type: integrator}\n"
    "connections: [s.y -> p.u]",
    # a state overflows in the step from 0.13 s
    "nonfinite state": "s: {type: expression, params: {expr: '1e300*t*t*1e10'}}\n"
    "  p: {type: integrator}\nconnections: [s.y -> p.u]",
    # an output overflows in the output pass (the state is finite)
    "nonfinite output": "i: {type: integrator, initial: {x: 1.0}}\n"
    "  g: {type: gain, params: {k: 1.0e5}}\nconnections: [i.y -> g.u, g.y -> i.u]",
    "expression error": "s: {type: expression, params: {expr: 'log(0.3 - t)'}}\n"
    "  p: {type: integrator}\nconnections: [s.y -> p.u]",
    "output bug": "s: {type: expression, params: {expr: 't'}}\n  b: {type: test_buggy}\n"
    "  p: {type: integrator}\nconnections: [s.y -> b.u, b.y -> p.u]",
    "step bug": "s: {type: expression, params: {expr: 't'}}\n  b: {type: test_buggy_step}\n"
    "connections: [s.y -> b.u]",
    "loop diverges": "c: {type: constant, params: {value: 1.0}}\n"
    "  s: {type: sum, params: {signs: '++'}}\n  g: {type: gain, params: {k: 2.0}}\n"
    "  i: {type: integrator}\n"
    "connections: [c.y -> s.u0, s.y -> g.u, g.y -> s.u1, s.y -> i.u]",
}


def _run(body: str, engine: str, algorithm: str, record_every: int):
    loops = "{mode: iterate, method: fixed_point, max_iterations: 20}"
    text = (
        f"blocks:\n  {body}\nsolver: {{step: {H}, stop: 2.0, engine: {engine}, "
        f"algorithm: {algorithm}, record_every: {record_every}, loops: {loops}}}\n"
    )
    return api.run(scenario(text))


@pytest.mark.parametrize("record_every", [1, 3])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("outcome", list(OUTCOMES))
def test_steps_and_t_end_agree_in_every_engine_and_outcome(outcome, algorithm, record_every):
    seen = {}
    for engine in ("compiled", "python", "interpreted"):
        res = _run(OUTCOMES[outcome], engine, algorithm, record_every)
        r = res.run
        assert (r["status"] == "complete") == (outcome == "complete"), r["error"]
        assert r["t_end"] == 0.0 + r["steps"] * H  # computed as the engines compute t
        if not len(res.time):  # failed in the output pass of the start point
            assert r["steps"] == 0
        last = float(res.time[-1]) if len(res.time) else -H
        if record_every == 1:
            assert last in (r["t_end"], 0.0 + (r["steps"] - 1) * H)
        else:
            assert r["t_end"] - (record_every + 1) * H < last <= r["t_end"]
        seen[engine] = (r["steps"], r["t_end"], len(res.time), r["error"])
    assert seen["compiled"][:3] == seen["python"][:3] == seen["interpreted"][:3], seen
