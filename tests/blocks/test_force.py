"""Force channels C2/C3, local force feedback C5/C6, saturation."""

from __future__ import annotations

import pytest

from blocks.force import ForceChannel, LocalForceFeedback, Saturation
from cosim.errors import CosimError
from cosim.testing import make_params, run_block


def test_force_channel_is_c_times_the_force_error():
    y = run_block(ForceChannel(), inputs={"tau_h": [1.0, -2.0], "tau_e": [0.25, 3.0]}, C=[2.0, 0.5])
    assert y["y"] == pytest.approx([2.0 * 0.75, 0.5 * -5.0])


def test_force_channel_default_c_is_table2():
    y = run_block(ForceChannel(), inputs={"tau_h": [1.0, 1.0], "tau_e": [0.0, 2.0]})
    assert y["y"] == [1.0, -1.0]


def test_local_force_feedback_signs_of_eqs_11_19():
    tau_h = [0.4, -0.6]
    # eq. (11): the master law carries -tau_h (C6 = -1)
    assert run_block(LocalForceFeedback(), inputs={"tau": tau_h}, gain=-1.0)["y"] == [-0.4, 0.6]
    # eq. (19): the slave law carries +tau_e (C5 = +1)
    assert run_block(LocalForceFeedback(), inputs={"tau": tau_h})["y"] == tau_h


@pytest.mark.parametrize("u, expected", [([-5.0, 0.5], [-2.0, 0.5]), ([3.0, 9.0], [1.0, 4.0])])
def test_saturation_clamps(u, expected):
    y = run_block(Saturation(), inputs={"u": u}, lo=[-2.0, -1.0], hi=[1.0, 4.0])
    assert y["y"] == expected


def test_saturation_rejects_crossed_limits():
    with pytest.raises(CosimError, match=r"lower limit above upper limit.*lo\[1\] = 5"):
        make_params(Saturation(), lo=[0.0, 5.0], hi=[1.0, 4.0])


def test_feedthrough():
    for block, ft in [
        (ForceChannel(), ("tau_h", "tau_e")),
        (LocalForceFeedback(), ("tau",)),
        (Saturation(), ("u",)),
    ]:
        assert block.feedthrough_of(block.outputs[0]) == ft
