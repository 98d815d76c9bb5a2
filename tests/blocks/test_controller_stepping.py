"""The controllers declare ``derivative_of_inputs_only``: their exact one-evaluation step must
equal RK4 over the same held inputs, which holds only if the claim is true."""

from __future__ import annotations

import numpy as np
import pytest

from blocks.conventional_controller import ConventionalSlaveController
from blocks.master_controller import AdaptiveMasterController
from blocks.slave_controller import AdaptiveSlaveController
from cosim.engine.block import rk4
from cosim.testing import make_params


@pytest.mark.parametrize(
    "cls", [AdaptiveMasterController, AdaptiveSlaveController, ConventionalSlaveController]
)
def test_exact_step_equals_rk4(cls):
    blk = cls()
    assert blk.derivative_of_inputs_only
    p = make_params(blk)
    rng = np.random.default_rng(3)
    x = [float(v) for v in blk.initial_state(p, {})]
    x = [v + 0.01 * float(rng.normal()) for v in x]
    u = [tuple(float(v) for v in rng.normal(size=2)) for _ in blk.inputs]
    h = 0.01
    exact = blk.step(0.3, h, x, u, p)
    ref = rk4(blk.derivative, 0.3, h, x, u, p, 3)
    assert np.allclose(exact, ref, rtol=1e-13, atol=1e-15)
    assert not np.allclose(exact, x)  # it moved
