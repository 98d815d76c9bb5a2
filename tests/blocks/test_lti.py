"""transfer_function and state_space: against python-control's responses and closed-form
solutions, their parameter checks, their feedthrough, and the three engines bit for bit.

Under ``coupling: cosimulation`` the engine holds each block's input over a communication step
(zero-order hold) and integrates with RK4. Against the ZOH discretization of the same system
(exact for a held input) only RK4's error is left: O(h^4) globally, about
``t (|lambda| h)^4 / 120`` for the fastest pole ``lambda``; at h = 1 ms and |lambda| <= 4 that
is below 1e-10, so 1e-9 is the tolerance.
The input held over ``[t_k, t_k + h]`` is the source's ``u(t_k)`` under ``jacobi`` and, under
``gauss-seidel``, ``u(t_k + h)`` (the source advances first and the block sees its fresh
output). Against the continuous response of a varying input the hold itself differs by about
``h/2 max|u'| |G|``. Under ``coupling: monolithic`` (the default for native blocks) the block
sees the input along the step: its response is the continuous one, to RK4's error.
"""

from __future__ import annotations

import math
import re

import control
import numpy as np
import pytest

from blocks.lti import StateSpace, TransferFunction, as_control, realize
from cosim import api
from cosim.errors import AlgebraicLoopError, ScenarioError
from cosim.testing import make_params
from tests.blocks.conftest import engines_agree
from tests.cosim.conftest import scenario

H = 1e-3
RK4_TOL = 1e-9  # see the module docstring


def run_tf(num, den, expr: str, stop: float, **kw):
    """A transfer function driven by ``expr`` (expressions of t, one per input)."""
    text = f"""\
        blocks:
          src: {{type: expression, params: {{expr: {expr}}}}}
          G: {{type: transfer_function, params: {{num: {num}, den: {den}}}}}
        connections: [src.y -> G.u]
        solver: {{step: {H}, stop: {stop}}}
        """
    return api.run(scenario(text, **kw))


def zoh_response(G, T, U):
    """python-control's response of ``G`` (a SISO transfer function) to ``U`` held over each
    step (the engine's input)."""
    return control.forced_response(control.c2d(G, H, "zoh"), T, U).outputs


# -- transfer_function against python-control ---------------------------------------------------


def test_siso_step_response_is_python_controls():
    num, den = [1.0, 2.0], [1.0, 0.8, 4.0]  # (s + 2) / (s^2 + 0.8 s + 4): underdamped
    res = run_tf(num, den, "1.0", 6.0)
    T = res.time
    ref = control.forced_response(control.tf(num, den), T, np.ones_like(T)).outputs
    assert np.max(np.abs(res["G.y[0]"] - ref)) < RK4_TOL


@pytest.mark.parametrize("algorithm, held", [("jacobi", 0.0), ("gauss-seidel", H)])
def test_siso_sine_response_is_python_controls(algorithm, held):
    num, den = [1.0, 2.0], [1.0, 0.8, 4.0]
    cosim = "solver.coupling=cosimulation"
    res = run_tf(
        num, den, '"sin(3*t) + 0.5"', 6.0, overrides=[f"solver.algorithm={algorithm}", cosim]
    )
    T = res.time
    G = control.tf(num, den)
    U_held = np.sin(3.0 * (T + held)) + 0.5  # what the block holds over [t_k, t_k + h]
    assert np.max(np.abs(res["G.y[0]"] - zoh_response(G, T, U_held))) < RK4_TOL
    # the continuous response interpolates u linearly: |u'| <= 3, |G(3j)| = 0.65, and the
    # transient gain below 2: the hold of h/2 (or h/2 ahead) costs at most 3 h/2 * 2
    smooth = control.forced_response(G, T, np.sin(3.0 * T) + 0.5).outputs
    assert np.max(np.abs(res["G.y[0]"] - smooth)) < 3.0 * H / 2 * 2.0


def test_siso_sine_response_under_monolithic_coupling_is_the_continuous_one():
    """The input followed along the step: python-control's continuous response (its input
    interpolated linearly) on a grid 20 times finer, whose interpolation error (h'^2/8
    max|u''| |G|, about 3e-8) and RK4's leave well below 1e-6; the held input of
    cosimulation is off by about 1e-3 (``test_siso_sine_response_is_python_controls``)."""
    num, den = [1.0, 2.0], [1.0, 0.8, 4.0]
    res = run_tf(num, den, '"sin(3*t) + 0.5"', 6.0, overrides=["solver.coupling=monolithic"])
    assert res.run["coupling"] == "monolithic"
    fine = np.linspace(0.0, 6.0, 20 * 6000 + 1)
    ref = control.forced_response(control.tf(num, den), fine, np.sin(3.0 * fine) + 0.5).outputs
    assert np.max(np.abs(res["G.y[0]"] - ref[::20])) < 1e-6


# G_00 = 1/(s+2), G_01 = (s+1)/(s+3) (biproper: D != 0), G_10 = (2s+1)/(s^2+s+1), G_11 = 1/(s+4)
MIMO_NUM = [[[1], [1, 1]], [[2, 1], [1]]]
MIMO_DEN = [[[1, 2], [1, 3]], [[1, 1, 1], [1, 4]]]


def test_mimo_response_is_the_sum_of_python_controls_siso_responses():
    """``y_i = sum_j G_ij u_j``, each ``G_ij`` simulated alone by python-control."""
    expr = '["sin(2*t)", "1 + 0.5*cos(t)"]'
    cosim = ["solver.algorithm=jacobi", "solver.coupling=cosimulation"]
    res = run_tf(MIMO_NUM, MIMO_DEN, expr, 5.0, overrides=cosim)
    T = res.time
    U = [np.sin(2.0 * T), 1.0 + 0.5 * np.cos(T)]
    for i in range(2):
        ref = sum(
            zoh_response(control.tf(MIMO_NUM[i][j], MIMO_DEN[i][j]), T, U[j]) for j in range(2)
        )
        assert np.max(np.abs(res[f"G.y[{i}]"] - ref)) < RK4_TOL, i


def test_mimo_realization_has_every_elements_frequency_response():
    """The stacked realization's ``C (jw I - A)^-1 B + D`` is ``G_ij(jw)`` element by element."""
    p = make_params(TransferFunction(), num=MIMO_NUM, den=MIMO_DEN)
    assert (p.n_u, p.n_y, p.n_x) == (2, 2, 5)  # 1 + 1 + 2 + 1 states
    sys = as_control(p)
    for w in (0.0, 0.3, 2.0, 40.0):
        got = sys(1j * w)
        for i in range(2):
            for j in range(2):
                want = np.polyval(MIMO_NUM[i][j], 1j * w) / np.polyval(MIMO_DEN[i][j], 1j * w)
                assert got[i, j] == pytest.approx(want, rel=1e-12, abs=1e-14), (w, i, j)


@pytest.mark.parametrize(
    "num, den",
    [([1.0], [1.0, 1.0]), ([2.0, 6.0], [1.0, 4.0, 8.0]), ([3.0, 1.0], [2.0, 4.0]), ([5.0], [2.0])],
)
def test_steady_state_gain_is_num0_over_den0(num, den):
    """A unit step settles at G(0) = num(0) / den(0) (the slowest pole here is -1: after 25 s
    its transient is below 1e-10)."""
    res = run_tf(num, den, "1.0", 25.0)
    assert res["G.y[0]"][-1] == pytest.approx(num[-1] / den[-1], abs=1e-9)
    assert num[-1] / den[-1] == pytest.approx(control.dcgain(control.tf(num, den)))


def test_initial_state_decays_with_the_pole():
    """Zero input from x(0): a first-order ``y(t) = y(0) e^(-a t)`` in any realization."""
    res = run_tf([2.0], [1.0, 0.5], "0.0", 4.0, overrides=["G.initial.x=[1.0]"])
    y, T = res["G.y[0]"], res.time
    assert y[0] != 0.0
    assert np.max(np.abs(y - y[0] * np.exp(-0.5 * T))) < RK4_TOL


# -- transfer_function parameter checks ---------------------------------------------------------

TF_TEXT = """\
blocks:
  src: {type: constant, params: {n: NU, value: 1.0}}
  G: {type: transfer_function, params: {num: NUM, den: DEN}}
connections: [src.y -> G.u]
solver: {step: 0.01, stop: 0.1}
"""


def tf_problems(num, den, nu=1) -> str:
    text = TF_TEXT.replace("NUM", str(num)).replace("DEN", str(den)).replace("NU", str(nu))
    with pytest.raises(ScenarioError) as ei:
        api.validate(scenario(text))
    return str(ei.value)


@pytest.mark.parametrize(
    "num, den, nu, pattern",
    [
        ([1, 0, 0], [1, 1], 1, r"num': improper transfer function \(numerator degree 2 > "),
        ([1, 1], [1], 1, r"improper transfer function \(numerator degree 1 > denominator "),
        (
            [[[1], [1, 0, 0]]],
            [[[1, 1], [1, 1]]],
            2,
            r"num' element \[0\]\[1\]: improper",
        ),
        ([1], [0, 0], 1, r"den': the denominator is zero"),
        ([1], [], 1, r"den': expected at least one coefficient"),
        ([[1, 2]], [1, 1], 1, r"num\[0\]\[0\] is 1, not a list of coefficients"),
        ([[[1]], [[1], [1]]], [1, 1], 1, r"same number of inputs, got rows of 1, 2"),
        ([[[1], [1]]], [1, 1], 2, r"same shape \[outputs\]\[inputs\], got num 1 x 2 and den 1"),
        ("s", [1, 1], 1, r"num': expected a list of coefficients, highest power of s first"),
    ],
)
def test_bad_transfer_functions_are_refused_with_what_was_expected(num, den, nu, pattern):
    assert re.search(pattern, tf_problems(num, den, nu))


def test_improper_tf_is_a_scenario_error():
    text = TF_TEXT.replace("NUM", "[1, 0]").replace("DEN", "[2]").replace("NU", "1")
    with pytest.raises(ScenarioError, match=r"improper transfer function.*add poles"):
        api.validate(scenario(text))


def test_the_wiring_is_checked_with_the_sizes_of_a_bad_tf():
    """A 1 x 2 table with an improper element still declares 2 inputs: wiring a 3-vector to it
    is reported beside the improper element."""
    msg = tf_problems([[[1], [1, 0, 0]]], [[[1, 1], [1, 1]]], nu=3)
    assert "improper" in msg and "'src.y' has 3 element(s) and 'G.u' 2" in msg


# -- feedthrough --------------------------------------------------------------------------------

LOOP = """\
blocks:
  ref: {type: constant, params: {value: 1.0}}
  e: {type: sum, params: {signs: "+-"}}
  G: BLOCK
connections: [ref.y -> e.u0, G.y -> e.u1, e.y -> G.u]
solver: {step: 0.001, stop: 3.0}
"""


@pytest.mark.parametrize(
    "block",
    [
        "{type: transfer_function, params: {num: [1, 2], den: [1, 1]}}",  # (s+2)/(s+1)
        "{type: state_space, params: {A: [[-1]], B: [[1]], C: [[1]], D: [[1]]}}",
    ],
)
def test_a_biproper_block_in_feedback_is_an_algebraic_loop(block):
    with pytest.raises(AlgebraicLoopError, match=r"algebraic loop: .*G\.y"):
        api.validate(scenario(LOOP.replace("BLOCK", block)))


@pytest.mark.parametrize(
    "block",
    [
        "{type: transfer_function, params: {num: [4], den: [1, 1]}}",
        "{type: state_space, params: {A: [[-1]], B: [[1]], C: [[4]], D: [[0]]}}",
    ],
)
def test_a_strictly_proper_block_in_feedback_is_no_loop(block):
    """4/(s+1) in unity feedback: the closed loop 4/(s+5) settles at 0.8."""
    res = api.run(scenario(LOOP.replace("BLOCK", block)))
    assert res.status == "complete"
    assert res["G.y[0]"][-1] == pytest.approx(0.8, abs=1e-6)


def test_biproper_loop_solved_by_iteration_is_the_closed_loop():
    """(s+2)/(s+1) in unity feedback, iterated: y = G/(1+G) r = (s+2)/(2s+3), y(0) = 1/2,
    y(inf) = 2/3 (pole -1.5: after 12 s within 1e-8)."""
    text = LOOP.replace("BLOCK", "{type: transfer_function, params: {num: [1, 2], den: [1, 1]}}")
    res = api.run(scenario(text, overrides=["solver.loops.mode=iterate", "solver.stop=12"]))
    y = res["G.y[0]"]
    assert y[0] == pytest.approx(0.5, abs=1e-9)
    assert y[-1] == pytest.approx(2.0 / 3.0, abs=1e-7)


# -- state_space --------------------------------------------------------------------------------


def test_harmonic_oscillator_is_cos_and_sin():
    """``x'' = -w^2 x`` from x(0) = 1: ``x = cos w t``, ``x' = -w sin w t``."""
    w = 3.0
    text = f"""\
        blocks:
          zero: {{type: constant, params: {{value: 0.0}}}}
          osc:
            type: state_space
            params: {{A: [[0, 1], [{-w * w}, 0]], B: [[0], [1]], C: [[1, 0], [0, 1]]}}
            initial: {{x: [1.0, 0.0]}}
        connections: [zero.y -> osc.u]
        solver: {{step: {H}, stop: 5.0}}
        """
    res = api.run(scenario(text))
    T = res.time
    assert np.max(np.abs(res["osc.y[0]"] - np.cos(w * T))) < RK4_TOL
    assert np.max(np.abs(res["osc.y[1]"] + w * np.sin(w * T))) < RK4_TOL


def test_first_order_step_with_feedthrough():
    """``x' = -a x + b u``, ``y = c x + d u``, u = 1: ``y = c b/a (1 - e^-at) + d``."""
    a, b, c, d = 2.0, 4.0, 0.5, 1.0
    text = f"""\
        blocks:
          one: {{type: constant, params: {{value: 1.0}}}}
          sys: {{type: state_space, params: {{A: [[{-a}]], B: [[{b}]], C: [[{c}]], D: [[{d}]]}}}}
        connections: [one.y -> sys.u]
        solver: {{step: {H}, stop: 3.0}}
        """
    res = api.run(scenario(text))
    T = res.time
    want = c * b / a * (1.0 - np.exp(-a * T)) + d
    assert np.max(np.abs(res["sys.y[0]"] - want)) < RK4_TOL


@pytest.mark.parametrize(
    "given, pattern",
    [
        ({"A": [[1, 2]]}, r"parameter 'A': expected a square matrix .* got 1 x 2"),
        ({"A": []}, r"parameter 'A': expected a square matrix .* got 0 x 0"),
        (
            {"A": [[0, 1], [-1, 0]], "B": [[1]], "C": [[1, 0]]},
            r"parameter 'B': expected 2 rows .* A is 2 x 2.* got 1 x 1",
        ),
        (
            {"A": [[0, 1], [-1, 0]], "B": [[0], [1]], "C": [[1]]},
            r"parameter 'C': expected 2 columns .* got 1 x 1",
        ),
        (
            {"A": [[0, 1], [-1, 0]], "B": [[0], [1]], "C": [[1, 0]], "D": [[1, 1]]},
            r"parameter 'D': expected 1 x 1 \(outputs of C x inputs of B\), got 1 x 2",
        ),
        ({"B": [[]]}, r"parameter 'B': expected 1 rows .* at least one column .* got 1 x 0"),
        ({"A": [[1, 2], [3]]}, r"parameter 'A': rows of unequal length"),
    ],
)
def test_state_space_size_mismatch_names_the_matrix(given, pattern):
    _, problems = StateSpace().resolve_params(given)
    assert len(problems) == 1 and re.search(pattern, problems[0]), problems


def test_state_space_size_error_in_a_scenario():
    text = """\
blocks:
  one: {type: constant, params: {value: 1.0}}
  sys: {type: state_space, params: {A: [[-1, 0], [0, -2]], B: [[1], [1]], C: [[1, 1, 1]]}}
connections: [one.y -> sys.u]
solver: {step: 0.01, stop: 0.1}
"""
    with pytest.raises(ScenarioError, match=r"test.yaml:3: .*parameter 'C': expected 2 columns"):
        api.validate(scenario(text))


def test_sizes_and_as_control_of_a_state_space_block():
    A, B, C = [[0, 1], [-2, -3]], [[0, 1, 0], [1, 0, 1]], [[1, 0]]
    p = make_params(StateSpace(), A=A, B=B, C=C)
    assert (p.n_x, p.n_u, p.n_y, p.has_D) == (2, 3, 1, False)
    sys = as_control(p)
    assert np.array_equal(sys.A, A) and np.array_equal(sys.B, B) and np.array_equal(sys.C, C)
    assert np.array_equal(sys.D, np.zeros((1, 3)))


def test_siso_realization_is_python_controls():
    A, B, C, D = realize([[(1.0, 2.0)]], [[(1.0, 3.0, 2.0)]])
    ref = control.ss(control.tf([1, 2], [1, 3, 2]))
    for got, want in ((A, ref.A), (B, ref.B), (C, ref.C), (D, ref.D)):
        assert np.array_equal(np.array(got), want)


# -- every engine, both algorithms --------------------------------------------------------------


def test_lti_blocks_give_the_same_bits_in_every_engine():
    engines_agree(f"""\
blocks:
  src: {{type: expression, params: {{expr: ["sin(2*t)", "cos(3*t) - 0.2"]}}}}
  G: {{type: transfer_function, params: {{num: {MIMO_NUM}, den: {MIMO_DEN}}},
       initial: {{x: [0.1, 0.2, 0.3, 0.4, 0.5]}}}}
  H: {{type: transfer_function, params: {{num: [3, 1], den: [2, 4], substeps: 3}}}}
  S: {{type: state_space, params: {{A: [[0, 1], [-4, -0.4]], B: [[0], [1]],
                                     C: [[1, 0], [0, 1]], D: [[0], [0.5]]}}}}
  K: {{type: transfer_function, params: {{num: [2], den: [1]}}}}
connections:
  - src.y -> G.u
  - {{from: "G.y[0]", to: H.u}}
  - H.y -> S.u
  - {{from: "S.y[1]", to: K.u}}
solver: {{step: 0.01, stop: 2.0}}
""")


def test_a_constant_tf_has_no_state():
    p = make_params(TransferFunction(), num=[2.0], den=[4.0])
    assert (p.n_x, p.D, p.has_D) == (0, ((0.5,),), True)
    assert math.isclose(as_control(p).D[0, 0], 0.5)
