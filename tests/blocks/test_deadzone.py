"""Dead-zone, eqs. (3)-(5)."""

from __future__ import annotations

import numpy as np
import pytest

from blocks.deadzone import DeadZone, deadzone, dz, dz_bound
from cosim.errors import CosimError
from cosim.testing import make_params, run_block


@pytest.mark.parametrize(
    "v, expected",
    [
        (20.0, 2.0 * (20.0 - 15.0)),  # right branch, m_r (v - b_r)
        (15.0, 0.0),  # on the right break-point
        (3.0, 0.0),  # inside the band
        (-9.9, 0.0),
        (-10.0, 0.0),  # on the left break-point
        (-30.0, 0.5 * (-30.0 + 10.0)),  # left branch, m_l (v - b_l)
    ],
)
def test_each_branch_of_eq3(v, expected):
    assert deadzone(v, 2.0, 0.5, 15.0, -10.0) == pytest.approx(expected, abs=1e-15)


def test_block_applies_eq3_per_joint():
    y = run_block(
        DeadZone(),
        inputs={"v": [20.0, -30.0]},
        m_r=[2.0, 1.0],
        m_l=[1.0, 0.5],
        b_r=[15.0, 5.0],
        b_l=[-15.0, -10.0],
    )
    assert y["tau"] == pytest.approx([10.0, -10.0])


def test_section5_defaults():
    y = run_block(DeadZone(), inputs={"v": [14.0, -16.0]})
    assert y["tau"] == pytest.approx([0.0, -1.0])


@pytest.mark.parametrize("m, b_r, b_l", [(1.0, 15.0, -15.0), (0.7, 3.0, -8.0), (2.0, 0.5, 0.0)])
def test_eq4_eq5_equal_eq3_for_equal_slopes(m, b_r, b_l):
    for v in np.linspace(-40.0, 40.0, 801):
        assert m * v + dz(v, m, b_r, b_l) == pytest.approx(
            deadzone(v, m, m, b_r, b_l), abs=1e-12
        )  # eq. (4)


@pytest.mark.parametrize("m, b_r, b_l", [(1.0, 15.0, -15.0), (0.7, 3.0, -8.0), (2.0, 9.0, -1.0)])
def test_dz_is_bounded_by_alpha(m, b_r, b_l):
    alpha = dz_bound(m, b_r, b_l)
    assert alpha == pytest.approx(m * max(b_r, -b_l))
    values = [abs(dz(v, m, b_r, b_l)) for v in np.linspace(-100.0, 100.0, 4001)]
    assert max(values) <= alpha + 1e-12
    assert max(values) == pytest.approx(alpha, rel=1e-3)  # the bound is tight


def test_feedthrough():
    block = DeadZone()
    assert block.feedthrough_of(block.outputs[0]) == ("v",)


@pytest.mark.parametrize(
    "given, pattern",
    [
        ({"b_l": [20.0, -15.0]}, r"left break-point must not exceed.*b_l\[0\] = 20"),
        ({"m_r": [1.0, 0.0]}, r"slopes must be positive.*m_r\[1\] = 0"),
        ({"m_l": -1.0}, r"'m_l'.*slopes must be positive"),
        ({"n": 3, "b_r": [1.0, 2.0]}, "expected 3 numbers"),
    ],
)
def test_parameter_validation(given, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(DeadZone(), **given)
