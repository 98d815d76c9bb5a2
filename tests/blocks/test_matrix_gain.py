"""matrix_gain: ``y = K u`` against numpy, its sizes and checks, and every engine bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from blocks.linear import MatrixGain
from cosim import api
from cosim.errors import CosimError, ScenarioError
from cosim.testing import make_params, run_block
from tests.blocks.conftest import engines_agree
from tests.cosim.conftest import scenario

K = [[1.0, -2.0, 0.5], [3.0, 0.25, -4.0]]


def test_y_is_K_u_as_numpy_computes_it():
    rng = np.random.default_rng(3)
    for _ in range(20):
        u = rng.normal(size=3)
        y = run_block(MatrixGain(), inputs={"u": list(u)}, K=K)["y"]
        assert np.allclose(y, np.array(K) @ u, rtol=1e-14, atol=1e-14)


def test_sizes_come_from_K():
    p = make_params(MatrixGain(), K=K)
    blk = MatrixGain()
    assert [blk.port_size(pt, p) for pt in (*blk.inputs, *blk.outputs)] == [3, 2]


def test_a_row_vector_sums_the_inputs_with_weights():
    y = run_block(MatrixGain(), inputs={"u": [1.0, 2.0, 3.0]}, K=[[1.0, 10.0, 100.0]])["y"]
    assert y == [321.0]


@pytest.mark.parametrize(
    "value, pattern",
    [
        ([1.0, 2.0], r"parameter 'K': expected a list of rows"),
        (2.0, r"parameter 'K': expected a list of rows"),
        ([], r"parameter 'K': expected a matrix with at least one row and one column"),
        ([[]], r"at least one row and one column .* got 1 x 0"),
        ([[1.0, 2.0], [3.0]], r"parameter 'K': rows of unequal length"),
    ],
)
def test_bad_K_says_what_was_expected(value, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(MatrixGain(), K=value)


def test_wiring_is_checked_against_the_columns_of_K():
    text = """\
blocks:
  src: {type: constant, params: {n: 2, value: 1.0}}
  K: {type: matrix_gain, params: {K: [[1, 2, 3]]}}
connections: [src.y -> K.u]
solver: {step: 0.1, stop: 1.0}
"""
    with pytest.raises(ScenarioError, match=r"'src.y' has 2 element\(s\) and 'K.u' 3"):
        api.validate(scenario(text))


def test_matrix_gain_gives_the_same_bits_in_every_engine():
    engines_agree(f"""\
blocks:
  src: {{type: expression, params: {{expr: ["sin(t)", "cos(2*t)", "t"]}}}}
  K: {{type: matrix_gain, params: {{K: {K}}}}}
  i: {{type: integrator, params: {{n: 2}}}}
  back: {{type: matrix_gain, params: {{K: [[0.5, -1.0]]}}}}
connections: [src.y -> K.u, K.y -> i.u, i.y -> back.u]
solver: {{step: 0.01, stop: 1.0}}
""")
