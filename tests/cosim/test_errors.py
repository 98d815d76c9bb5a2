"""Each validation error kind, from a small bad YAML: message by pattern, line included."""

from __future__ import annotations

import re

import pytest

from cosim import api
from cosim.errors import AlgebraicLoopError, ScenarioError
from tests.cosim.conftest import problems_of, scenario

GOOD_HEAD = """\
blocks:
  src: {type: constant, params: {n: 2, value: [1, 2]}}
  g: {type: gain, params: {n: 2, k: 3}}
"""

CASES = [
    # (name, yaml, kind, message pattern, line)
    (
        "unknown type",
        """\
blocks:
  src: {type: constnat}
solver: {step: 0.1, stop: 1}
""",
        "unknown-block-type",
        r"unknown type 'constnat'; did you mean 'constant'",
        2,
    ),
    (
        "unknown port",
        GOOD_HEAD
        + """\
connections:
  - src.y -> g.uu
solver: {step: 0.1, stop: 1}
""",
        "unknown-port",
        r"has no input 'uu'; its inputs: u\(2\)",
        5,
    ),
    (
        "output used as input",
        GOOD_HEAD
        + """\
connections:
  - src.y -> g.y
solver: {step: 0.1, stop: 1}
""",
        "unknown-port",
        r"'y' is an output of 'g'",
        5,
    ),
    (
        "unknown parameter",
        """\
blocks:
  g: {type: gain,
      params: {gian: 3}}
solver: {step: 0.1, stop: 1}
""",
        "parameter",
        r"unknown parameter 'gian'; gain has: n, k",
        3,
    ),
    (
        "ill-typed parameter",
        """\
blocks:
  g:
    type: gain
    params:
      n: 1
      k: fast
solver: {step: 0.1, stop: 1}
""",
        "parameter",
        r"parameter 'k': expected a number or a list of numbers, got 'fast'",
        6,
    ),
    (
        "size mismatch",
        """\
blocks:
  src: {type: constant, params: {n: 3}}
  g: {type: gain, params: {n: 2}}
connections:
  - src.y -> g.u
solver: {step: 0.1, stop: 1}
""",
        "size-mismatch",
        r"'src.y' has 3 element\(s\) and 'g.u' 2",
        5,
    ),
    (
        "driven twice",
        GOOD_HEAD
        + """\
  c2: {type: constant, params: {n: 2}}
connections:
  - src.y -> g.u
  - c2.y -> g.u
solver: {step: 0.1, stop: 1}
""",
        "driven-twice",
        r"input 'g.u\[0\]' is driven twice \(also by the connection at line 6\)",
        7,
    ),
    (
        "unconnected input",
        GOOD_HEAD
        + """\
solver: {step: 0.1, stop: 1}
""",
        "unconnected-input",
        r"input 'g.u' \(size 2\) .* not connected .* add a connection",
        3,
    ),
    (
        "index out of range",
        GOOD_HEAD
        + """\
connections:
  - src.y[2] -> g.u[0]
solver: {step: 0.1, stop: 1}
""",
        "index",
        r"index out of range, src.y has size 2",
        5,
    ),
    (
        "bad signal syntax",
        GOOD_HEAD
        + """\
connections:
  - {from: src, to: g.u}
solver: {step: 0.1, stop: 1}
""",
        "signal",
        r"'from' 'src' is not a signal",
        5,
    ),
    (
        "unknown block in connection",
        GOOD_HEAD
        + """\
connections:
  - sr.y -> g.u
solver: {step: 0.1, stop: 1}
""",
        "unknown-block",
        r"no block 'sr' \(did you mean src\?\)",
        5,
    ),
    (
        "bad solver",
        GOOD_HEAD
        + """\
connections: [src.y -> g.u]
solver:
  step: -1
  stop: 1
""",
        "solver",
        r"solver.step must be positive",
        6,
    ),
    (
        "not whole steps",
        GOOD_HEAD
        + """\
connections: [src.y -> g.u]
solver:
  step: 0.3
  stop: 1
""",
        "solver",
        r"not a whole number of steps",
        7,
    ),
    (
        "unknown top key",
        GOOD_HEAD
        + """\
connections: [src.y -> g.u]
solvr: {step: 0.1, stop: 1}
solver: {step: 0.1, stop: 1}
""",
        "unknown-key",
        r"unknown key 'solvr' in the scenario \(did you mean 'solver'\?\)",
        5,
    ),
    (
        "duplicate key",
        """\
blocks:
  g: {type: gain}
  g: {type: gain}
solver: {step: 0.1, stop: 1}
""",
        "duplicate-key",
        r"key 'g' appears twice \(first at line 2\)",
        3,
    ),
    (
        "bad metric",
        GOOD_HEAD
        + """\
connections: [src.y -> g.u]
solver: {step: 0.1, stop: 1}
metrics:
  m1: {rmse: [g.y, g.nope]}
""",
        "unknown-port",
        r"metric 'm1' 'g.nope': block 'g' has no output 'nope'",
        7,
    ),
    (
        "bad expression",
        """\
blocks:
  s: {type: expression, params: {expr: "__import__('os').system('x')"}}
solver: {step: 0.1, stop: 1}
""",
        "parameter",
        r"is not allowed in an expression",
        2,
    ),
    (
        "unknown state",
        """\
blocks:
  i: {type: integrator, initial: {y: 1}}
  c: {type: constant}
connections: [c.y -> i.u]
solver: {step: 0.1, stop: 1}
""",
        "initial",
        r"unknown state 'y'; states: x",
        2,
    ),
    (
        "yaml syntax",
        """\
blocks:
  g: {type: gain
solver: {step: 0.1, stop: 1}
""",
        "yaml",
        r"invalid YAML",
        3,
    ),
    (
        "unknown solver engine",
        """\
blocks:
  c: {type: constant}
solver:
  step: 0.1
  stop: 1
  engine: fast
""",
        "solver",
        r"solver.engine must be one of compiled, python, interpreted, got 'fast'",
        6,
    ),
    (
        "unknown solver algorithm",
        """\
blocks:
  c: {type: constant}
solver: {step: 0.1, stop: 1, algorithm: rk45}
""",
        "solver",
        r"solver.algorithm must be one of gauss-seidel, jacobi, got 'rk45'",
        3,
    ),
    (
        "python tag",
        """\
blocks: !!python/object/apply:os.system ["echo hi"]
solver: {step: 0.1, stop: 1}
""",
        "yaml",
        r"could not determine a constructor",
        1,
    ),
]


@pytest.mark.parametrize("name,text,kind,pattern,line", CASES, ids=[c[0] for c in CASES])
def test_error_kind(name, text, kind, pattern, line):
    probs = problems_of(text)
    match = [p for p in probs if p.kind == kind and re.search(pattern, p.message)]
    assert match, f"no {kind} matching {pattern!r} in: {[str(p) for p in probs]}"
    assert match[0].where.line == line
    assert match[0].where.file.endswith("test.yaml")
    assert f"test.yaml:{line}:" in str(match[0])


def test_all_errors_reported_at_once():
    probs = problems_of("""\
blocks:
  a: {type: nosuch}
  g: {type: gain, params: {k: x}}
  h: {type: gain, params: {n: 2}}
  c: {type: constant}
connections:
  - c.y -> h.u
solver: {step: 0.1, stop: 1}
""")
    kinds = {p.kind for p in probs}
    assert {"unknown-block-type", "parameter", "size-mismatch", "unconnected-input"} <= kinds


def test_algebraic_loop_reported_as_cycle_with_fix():
    text = """\
blocks:
  c: {type: constant, params: {value: 1}}
  s: {type: sum, params: {signs: "++"}}
  g: {type: gain, params: {k: 0.5}}
connections:
  - c.y -> s.u0
  - s.y -> g.u
  - g.y -> s.u1
solver: {step: 0.1, stop: 1}
"""
    with pytest.raises(AlgebraicLoopError) as ei:
        api.validate(scenario(text))
    msg = str(ei.value)
    assert re.search(r"s\.y is connected to g\.u, which is direct-feedthrough to g\.y", msg)
    assert re.search(r"g\.y is connected to s\.u1, which is direct-feedthrough to s\.y", msg)
    assert "delayed: true" in msg and "mode: iterate" in msg
    assert ei.value.problems[0].where.line in (7, 8)


def test_loop_through_feedthrough_free_output_is_not_a_loop():
    # plant.q has no feedthrough: plant -> pd -> plant is not an algebraic loop
    dg = api.validate(
        scenario("""\
blocks:
  plant: {type: mass_spring_damper}
  pd: {type: pd_controller}
connections: [plant.q -> pd.q, pd.f -> plant.f]
solver: {step: 0.1, stop: 1}
""")
    )
    assert dg.loops == []


def test_scenario_error_is_the_only_exception_type_for_bad_files(tmp_path):
    p = tmp_path / "x.yaml"
    p.write_text("- just\n- a list\n")
    with pytest.raises(ScenarioError, match="must be a mapping"):
        api.load(p)
    with pytest.raises(ScenarioError, match="not found"):
        api.load(tmp_path / "missing.yaml")


def test_structure_and_wiring_problems_reported_together():
    probs = problems_of("""\
blocks:
  g: {type: gain, params: {k: x}}
  c: {type: constant}
connections: [c.y -> g.uu]
solver: {step: -1, stop: 1}
""")
    kinds = {p.kind for p in probs}
    assert {"solver", "parameter", "unknown-port"} <= kinds


@pytest.mark.parametrize(
    "text,pattern",
    [
        (
            "blocks:\n  c: {type: constant, params: {n: 1000000000}}\nsolver: {step: 1, stop: 2}\n",
            r"parameter 'n': 1000000000 is out of range",
        ),
        (
            "blocks:\n  c: {type: constant}\nsolver: {step: 1.0e-300, stop: 1.0e300}\n",
            r"steps is too many",
        ),
    ],
)
def test_absurd_sizes_are_problems_not_crashes(text, pattern):
    probs = problems_of(text)
    assert any(re.search(pattern, p.message) for p in probs), [str(p) for p in probs]


def test_override_into_a_scalar_is_an_error():
    with pytest.raises(ScenarioError, match=r"'solver.step' is not a mapping"):
        scenario(
            "blocks:\n  c: {type: constant}\nsolver: {step: 1, stop: 2}\n",
            overrides=["solver.step.x=1"],
        )
