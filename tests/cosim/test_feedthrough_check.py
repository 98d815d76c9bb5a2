"""Declared feedthrough checked against the traced code (cosim/engine/dependencies.py, the
check in cosim/engine/diagram.py): an output that reads an input its Port leaves out is
refused at build time, naming block, output and input; a wider declaration is kept and noted;
a block whose output does not trace keeps its declaration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim import api
from cosim.cli import main
from cosim.engine.block import (
    SUBSTEPS,
    ContinuousBlock,
    Param,
    Params,
    Port,
    State,
    StaticBlock,
)
from cosim.engine.registry import register
from cosim.engine.symbolic import apply, select
from cosim.errors import ScenarioError
from tests.cosim.conftest import scenario


@register("test_ft_liar")
class Liar(StaticBlock):
    """Issue 19's case: ``y`` reads ``u`` but declares no feedthrough."""

    params = (Param("g", 0.5, "gain (1)"),)
    inputs = (Port("u", 1),)
    outputs = (Port("y", 1, feedthrough=()),)

    def output(self, t, x, u, p):
        return ([p.g * u[0][0]],)


@register("test_ft_honest")
class Honest(Liar):
    outputs = (Port("y", 1, feedthrough=("u",)),)


@register("test_ft_typo")
class Typo(Liar):
    """Declares feedthrough from ``tau``, which is no input: the real input ``u`` is left out."""

    outputs = (Port("y", 1, feedthrough=("tau",)),)

    def traceable(self, p):
        return False  # the name is checked even where the code is not traced


@register("test_ft_wide")
class Wide(StaticBlock):
    """Declares every input (the default); ``y`` reads ``a`` only."""

    inputs = (Port("a", 1), Port("b", 1, default=0.0))
    outputs = (Port("y", 1),)

    def output(self, t, x, u, p):
        return ([3.0 * u[0][0]],)


@register("test_ft_vector")
class Vector(StaticBlock):
    """``y[0] = a[0] + a[1]``, ``y[1] = b[n-1]``: only the last element reads ``b``."""

    params = (Param("n", 2, "size", "int", minimum=1),)
    inputs = (Port("a", "n"), Port("b", "n"))
    outputs = (Port("y", 2, feedthrough=("a",)),)

    def output(self, t, x, u, p):
        a, b = u
        return ([a[0] + a[-1], b[-1] * 1.0],)


@register("test_ft_sign")
class Sign(StaticBlock):
    """Reads ``u`` only through a ``select`` condition (``y`` = +-1)."""

    inputs = (Port("u", 1),)
    outputs = (Port("y", 1, feedthrough=()),)

    def output(self, t, x, u, p):
        return ([select(u[0][0] > 0.0, 1.0, -1.0)],)


def _cube(v: float) -> float:
    return v * v * v


@register("test_ft_applied")
class Applied(StaticBlock):
    """Reads ``u`` only through an ``apply`` call."""

    inputs = (Port("u", 1),)
    outputs = (Port("y", 1, feedthrough=()),)

    def output(self, t, x, u, p):
        return ([apply(_cube, u[0][0])],)


@register("test_ft_state")
class StateOnly(ContinuousBlock):
    """``dx/dt = u``; ``y = x`` if positive else 0 (a select on the state), no feedthrough;
    ``z = x + u`` declared with every input; ``w = x`` declared with every input."""

    params = (SUBSTEPS,)
    inputs = (Port("u", 1),)
    outputs = (Port("y", 1, feedthrough=()), Port("z", 1), Port("w", 1))
    states = (State("x", 1, 1.0),)

    def output(self, t, x, u, p):
        return ([select(x[0] > 0.0, x[0], 0.0)], [x[0] + u[0][0]], [x[0]])

    def derivative(self, t, x, u, p):
        return [u[0][0]]


@register("test_ft_branching")
class Branching(StaticBlock):
    """Branches on its input in Python: not traced, so its (wrong) declaration is kept."""

    inputs = (Port("u", 1),)
    outputs = (Port("y", 1, feedthrough=()),)

    def output(self, t, x, u, p):
        return ([u[0][0] if u[0][0] > 0.0 else 0.0],)


@register("test_ft_opaque")
class Opaque(Liar):
    """Traces, but says it is not to be traced: its (wrong) declaration is kept."""

    def traceable(self, p: Params) -> bool:
        return False


def _soft(v: float) -> float:
    return math.tanh(v)  # math on a traced value cannot trace: the block is probed


@register("test_ft_math")
class MathLiar(Liar):
    """Reads ``u`` through ``math.tanh`` in a helper: not traced, declares no feedthrough."""

    def output(self, t, x, u, p):
        return ([p.g * _soft(u[0][0])],)


@register("test_ft_math_honest")
class MathHonest(MathLiar):
    outputs = (Port("y", 1, feedthrough=("u",)),)


@register("test_ft_far")
class Far(Liar):
    """Reads ``u`` only beyond 1e6 (no probe goes there): its lie cannot be seen."""

    def output(self, t, x, u, p):
        return ([u[0][0] if u[0][0] > 1e6 else 0.0],)


@register("test_ft_mode")
class Mode(StaticBlock):
    """Which input ``y`` reads depends on a parameter; declares ``v`` only."""

    params = (Param("mode", "v", "input read", "choice", choices=("u", "v")),)
    inputs = (Port("u", 1, default=0.0), Port("v", 1, default=0.0))
    outputs = (Port("y", 1, feedthrough=("v",)),)

    def output(self, t, x, u, p):
        return ([2.0 * (u[0][0] if p.mode == "u" else u[1][0])],)


def chain(block: str, params: str = "{}") -> str:
    """A source into ``b`` into an integrator: no loop, nothing else to complain about."""
    return f"""\
blocks:
  s: {{type: expression, params: {{expr: "sin(t)"}}}}
  b: {{type: {block}, params: {params}}}
  i: {{type: integrator}}
connections: [s.y -> b.u, b.y -> i.u]
solver: {{step: 0.01, stop: 0.1}}
"""


# a real algebraic loop m qdd + b qd + k q = f, f = g qdd (through b): (m - g) qdd = -b qd - k q
LOOP = """\
blocks:
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 0.4, k: 2.0}, initial: {q: 1.0}}
  b: {type: BLOCK, params: {g: 0.5}}
connections: [plant.qdd -> b.u, b.y -> plant.f]
solver: {step: 0.01, stop: 1.0, loops: {mode: iterate}}
record: [plant.q]
"""


def feedthrough_problems(text: str, **kw) -> list:
    """The problems of a scenario refused for its feedthrough declarations alone (it would
    otherwise validate)."""
    with pytest.raises(ScenarioError) as ei:
        api.validate(scenario(text, **kw))
    assert ei.value.kinds == ["feedthrough"] * len(ei.value.problems), str(ei.value)
    return ei.value.problems


def test_a_lying_declaration_is_refused_naming_block_output_input_and_fix():
    (pr,) = feedthrough_problems(chain("test_ft_liar"))
    msg = pr.message
    assert "block 'b' (test_ft_liar)" in msg
    assert "output 'y' depends directly on input 'u'" in msg
    assert "feedthrough=()" in msg
    assert "Port('y', ..., feedthrough=('u',))" in msg and "ALL_INPUTS" in msg
    assert f"{Liar.__module__}.Liar" in msg
    assert pr.where.file == "test.yaml" and pr.where.line == 3  # the block's line


def test_a_feedthrough_naming_no_input_is_refused_traced_or_not():
    (pr,) = feedthrough_problems(chain("test_ft_typo"))
    assert "output 'y' declares feedthrough from 'tau'" in pr.message
    assert "not an input of the block (its inputs: 'u')" in pr.message


def test_the_refusal_is_one_line_of_the_scenario_error_not_a_traceback(capsys, tmp_path):
    f = tmp_path / "liar.yaml"
    f.write_text(chain("test_ft_liar"))
    assert main(["validate", str(f)]) != 0
    err = capsys.readouterr().err
    assert "feedthrough: block 'b' (test_ft_liar): output 'y'" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_a_lie_that_hides_a_real_loop_is_refused_under_both_couplings(coupling):
    """Without the check this diagram validates (no loop seen) and runs: the output pass
    then computes b.y from a stale plant.qdd."""
    over = [f"solver.coupling={coupling}"]
    (pr,) = feedthrough_problems(LOOP.replace("BLOCK", "test_ft_liar"), overrides=over)
    assert "block 'b'" in pr.message and "input 'u'" in pr.message


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_the_honest_block_closes_the_loop_and_runs_right_under_both_couplings(coupling):
    sc = scenario(
        LOOP.replace("BLOCK", "test_ft_honest"), overrides=[f"solver.coupling={coupling}"]
    )
    dg = api.validate(sc)
    assert dg.loops and dg.notes == []
    res = api.run(sc)
    assert res.status == "complete"
    # the same plant with mass m - g = 0.5 and no loop
    ref = api.run(
        scenario(
            """\
blocks:
  plant: {type: mass_spring_damper, params: {m: 0.5, b: 0.4, k: 2.0}, initial: {q: 1.0}}
  zero: {type: constant, params: {value: 0.0}}
connections: [zero.y -> plant.f]
solver: {step: 0.01, stop: 1.0}
record: [plant.q]
""",
            overrides=[f"solver.coupling={coupling}"],
        )
    )
    tol = 1e-7 if coupling == "monolithic" else 0.05  # cosimulation holds the loop's f
    assert np.allclose(res["plant.q[0]"], ref["plant.q[0]"], atol=tol)


def test_an_honest_declaration_passes_without_a_note():
    dg = api.validate(scenario(chain("test_ft_honest")))
    assert dg.notes == []


def test_a_wider_declaration_is_kept_and_noted():
    text = chain("test_ft_wide").replace("s.y -> b.u,", "s.y -> b.a, s.y -> b.b,")
    dg = api.validate(scenario(text))
    (note,) = dg.notes
    assert note.startswith("test.yaml:3: note: block 'b' (test_ft_wide): output 'y'")
    assert "does not read input 'b'" in note and "feedthrough=('a',)" in note
    # kept as declared: b.b still counts as a path to y
    assert any(dg.nodes["b"].block.inputs[w.dst_port].name == "b" for w in dg.wires)


def test_cosim_validate_prints_the_notes(capsys, tmp_path):
    f = tmp_path / "wide.yaml"
    f.write_text(chain("test_ft_wide").replace("s.y -> b.u,", "s.y -> b.a, s.y -> b.b,"))
    assert main(["validate", str(f)]) == 0
    out = capsys.readouterr().out
    assert "valid (3 blocks" in out and "note: block 'b' (test_ft_wide)" in out


def test_outputs_of_the_state_alone_and_declared_wider_notes_only_the_wider():
    dg = api.validate(scenario(chain("test_ft_state")))
    assert len(dg.notes) == 1 and "output 'w'" in dg.notes[0] and "input 'u'" in dg.notes[0]


@pytest.mark.parametrize("n", [1, 3])
def test_each_element_of_a_vector_port_is_checked(n):
    text = f"""\
blocks:
  s: {{type: constant, params: {{n: 3, value: [1.0, 2.0, 3.0]}}}}
  b: {{type: test_ft_vector, params: {{n: {n}}}}}
  i: {{type: integrator, params: {{n: 2}}}}
connections: ["s.y[0:{n}] -> b.a", "s.y[0:{n}] -> b.b", b.y -> i.u]
solver: {{step: 0.01, stop: 0.1}}
"""
    (pr,) = feedthrough_problems(text)
    assert "output 'y' depends directly on input 'b'" in pr.message
    assert "y[1] reads 'b'" in pr.message and "y[0]" not in pr.message
    assert "feedthrough=('a', 'b')" in pr.message


@pytest.mark.parametrize("block", ["test_ft_sign", "test_ft_applied"])
def test_an_input_read_only_through_select_or_apply_is_a_dependency(block):
    (pr,) = feedthrough_problems(chain(block))
    assert f"({block}): output 'y' depends directly on input 'u'" in pr.message


@pytest.mark.parametrize("block", ["test_ft_branching", "test_ft_opaque", "test_ft_math"])
def test_a_block_that_does_not_trace_is_probed_and_a_lie_refused(block):
    """Not traced (a branch on the input, traceable false, math.tanh on the input): its output
    evaluated with the input moved changes, so the declaration without 'u' is refused."""
    (pr,) = feedthrough_problems(chain(block))
    assert f"({block}): output 'y' changes when input 'u' changes" in pr.message
    assert "the code does not trace" in pr.message and "feedthrough=('u',)" in pr.message


def test_an_honest_untraced_block_passes_and_a_hidden_dependency_keeps_its_declaration():
    """A probe proves a dependency, never its absence: a block that reads its input only far
    outside the probed values keeps its (wrong) declaration, and an honest one is no note."""
    for block in ("test_ft_math_honest", "test_ft_far"):
        dg = api.validate(scenario(chain(block)))
        assert dg.notes == [] and not dg.loops


def test_the_probe_catches_a_lie_that_hides_a_real_loop():
    """Issue 19's review: an untraced block (math.tanh in a helper) declaring no feedthrough
    closed plant.qdd -> b.u -> plant.f unnoticed and ran to a wrong q(1)."""
    (pr,) = feedthrough_problems(LOOP.replace("BLOCK", "test_ft_math"))
    assert "block 'b' (test_ft_math): output 'y' changes when input 'u' changes" in pr.message


def test_the_trace_is_of_the_instance_parameters():
    text = """\
blocks:
  s: {type: constant, params: {value: 1.0}}
  reads_v: {type: test_ft_mode, params: {mode: v}}
  reads_u: {type: test_ft_mode, params: {mode: u}}
connections: [s.y -> reads_v.u, s.y -> reads_v.v, s.y -> reads_u.u, s.y -> reads_u.v]
solver: {step: 0.01, stop: 0.1}
"""
    (pr,) = feedthrough_problems(text)
    assert "block 'reads_u'" in pr.message and "input 'u'" in pr.message


def test_a_term_a_zero_parameter_switches_off_is_no_dependency():
    """``0.0 * u`` is 0 whatever a finite u (Drake's symbolic form drops it): the impedance's
    ``mass_term: none``; another value of the same parameter is traced again."""
    dg = api.validate(scenario(chain("test_ft_liar", "{g: 0.0}")))
    assert dg.notes == []
    (pr,) = feedthrough_problems(chain("test_ft_liar", "{g: 2.0}"))
    assert "block 'b'" in pr.message


def test_dependencies_per_element_without_a_diagram():
    from cosim.engine.dependencies import output_dependencies

    b = Vector()
    p, _ = b.resolve_params({"n": 3})
    assert output_dependencies(b, p, [3, 3], 0) == (
        (frozenset({(0, 0), (0, 2)}), frozenset({(1, 2)})),
    )
    s = StateOnly()
    p, _ = s.resolve_params({})
    assert output_dependencies(s, p, [1], 1) == (
        (frozenset(),),
        (frozenset({(0, 0)}),),
        (frozenset(),),
    )
    assert output_dependencies(Branching(), Params({}), [1], 0) is None


def test_copies_of_a_block_are_traced_once(monkeypatch):
    from cosim.engine import dependencies

    calls = []
    monkeypatch.setattr(dependencies, "_cache", {})
    monkeypatch.setattr(Honest, "output", lambda self, t, x, u, p: calls.append(1) or ([u[0][0]],))
    text = """\
blocks:
  s: {type: constant, params: {value: 1.0}}
  b1: {type: test_ft_honest}
  b2: {type: test_ft_honest}
  b3: {type: test_ft_honest, params: {g: 3.0}}
connections: [s.y -> b1.u, s.y -> b2.u, s.y -> b3.u]
solver: {step: 0.01, stop: 0.1}
"""
    api.validate(scenario(text))
    api.validate(scenario(text))
    assert len(calls) == 2  # g 0.5 and g 3.0, each once


@register("test_ft_bad_configure")
class BadConfigure(Honest):
    """A user's block whose configure has the wrong signature."""

    def configure(self, name, p):  # the engine passes base_dir too
        return []


@register("test_ft_none_configure")
class NoneConfigure(Honest):
    def configure(self, name, p, base_dir):
        return None  # must be a list of messages


@pytest.mark.parametrize(
    ("block", "words"),
    [("test_ft_bad_configure", "TypeError"), ("test_ft_none_configure", "TypeError")],
)
def test_a_configure_with_a_bug_is_a_clear_error_not_a_traceback(block, words, capsys, tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(chain(block))
    assert main(["validate", str(f)]) == 1
    err = capsys.readouterr().err
    assert f"block 'b' ({block}): tests.cosim.test_feedthrough_check." in err
    assert ".configure failed: " + words in err and "Traceback" not in err
