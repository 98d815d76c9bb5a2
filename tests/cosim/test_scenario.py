"""Scenario loading: extends, overrides, bounded and safe YAML, expressions."""

from __future__ import annotations

import math
import textwrap

import pytest

from cosim import api
from cosim.errors import ScenarioError
from cosim.scenario.expr import ExpressionError, checked, compile_expr
from cosim.scenario.yamlio import load_yaml_text

BASE = """\
blocks:
  ref: {type: expression, params: {expr: "sin(t)"}}
  g: {type: gain, params: {k: 2.0}}
  h: {type: gain, params: {k: 5.0}}
connections:
  - ref.y -> g.u
  - g.y -> h.u
solver: {step: 0.1, stop: 1.0}
metrics:
  m: {rmse: [g.y, ref.y]}
"""


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_extends_overrides_params_and_replaces_connection_by_destination(tmp_path):
    write(tmp_path, "base.yaml", BASE)
    child = write(
        tmp_path,
        "child.yaml",
        """\
extends: base.yaml
blocks:
  g: {params: {k: 3.0}}
  c: {type: constant, params: {value: 1.0}}
connections:
  - c.y -> h.u
""",
    )
    sc = api.load(child)
    assert sc.blocks["g"].params == {"k": 3.0}
    assert sc.blocks["g"].type == "gain"
    dests = {str(c.dst): str(c.src) for c in sc.connections}
    assert dests == {"g.u": "ref.y", "h.u": "c.y"}
    res = api.run(sc)
    assert res["h.y[0]"][3] == 5.0
    assert res["g.y[0]"][3] == pytest.approx(3 * math.sin(0.3))


def test_extends_null_deletes_and_connection_removal(tmp_path):
    write(tmp_path, "base.yaml", BASE)
    child = write(
        tmp_path,
        "child.yaml",
        """\
extends: base.yaml
blocks: {h: null}
connections:
  - {from: null, to: h.u}
metrics: {m: null}
""",
    )
    sc = api.load(child)
    assert "h" not in sc.blocks and len(sc.connections) == 1 and not sc.metrics
    api.validate(sc)


def test_error_lines_point_into_the_file_that_wrote_the_value(tmp_path):
    write(tmp_path, "base.yaml", BASE)
    child = write(
        tmp_path,
        "child.yaml",
        """\
extends: base.yaml

blocks:
  g: {params: {k: wrong}}
""",
    )
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.load(child))
    p = ei.value.problems[0]
    assert p.where.file.endswith("child.yaml") and p.where.line == 4


def test_extends_block_of_another_type_is_replaced_whole(tmp_path):
    write(tmp_path, "base.yaml", BASE)
    child = write(
        tmp_path,
        "child.yaml",
        """\
extends: base.yaml
blocks:
  h: {type: first_order, params: {T: 0.5}}
""",
    )
    sc = api.load(child)
    assert sc.blocks["h"].params == {"T": 0.5}  # no stale 'k' from the gain
    api.validate(sc)


def test_circular_extends(tmp_path):
    write(tmp_path, "a.yaml", "extends: b.yaml\n")
    write(tmp_path, "b.yaml", "extends: a.yaml\n")
    with pytest.raises(ScenarioError, match="circular extends"):
        api.load(tmp_path / "a.yaml")


def test_command_line_overrides(tmp_path):
    p = write(tmp_path, "s.yaml", BASE)
    sc = api.load(p, ["g.k=[4.0]", "solver.step=0.05", "ref.expr=cos(t)"])
    assert sc.blocks["g"].params["k"] == [4.0] and sc.solver.step == 0.05
    res = api.run(sc)
    assert res["g.y[0]"][0] == pytest.approx(4.0)
    with pytest.raises(ScenarioError, match=r"no block 'gg' \(did you mean g"):
        api.load(p, ["gg.k=1"])
    with pytest.raises(ScenarioError, match=r"expected NAME\.PARAM=VALUE"):
        api.load(p, ["k"])


def test_yaml_aliases_are_bounded():
    lines = ["a0: &a0 [1, 2]"] + [f"a{i}: &a{i} [*a{i - 1}, *a{i - 1}]" for i in range(1, 80)]
    with pytest.raises(ScenarioError, match="aliases"):
        load_yaml_text("\n".join(lines))


def test_yaml_size_is_bounded():
    with pytest.raises(ScenarioError, match="larger than"):
        load_yaml_text("a: " + "x" * 2_000_000)


def test_yaml_floats_in_exponent_notation():
    assert load_yaml_text("a: [1e-3, 2E5, -1.5e+2]") == {"a": [0.001, 200000.0, -150.0]}


@pytest.mark.parametrize(
    "text,t,value",
    [
        ("sin(0.1*t)", 3.0, math.sin(0.3)),
        ("2**3 + t % 2", 3.0, 9.0),
        ("1 if t > 1 else -1", 0.5, -1.0),
        ("max(t, pi) - e", 1.0, math.pi - math.e),
        ("-step(t - 2)", 2.0, -1.0),
    ],
)
def test_expressions(text, t, value):
    assert compile_expr(text)(t) == pytest.approx(value)


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os')",
        "t.real",
        "[1][0]",
        "lambda: 1",
        "open('x')",
        "x + 1",
        "2 ** 99999",
        "(1).__class__",
        "max()",
        "atan2(t)",
        "sin(t, 1)",
        "step(t, 1, 2, 3)",
    ],
)
def test_expressions_outside_the_allowed_set(text):
    with pytest.raises(ExpressionError):
        checked(compile_expr(text), text)(1.0)
