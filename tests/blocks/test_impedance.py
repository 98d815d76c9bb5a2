"""Operator/environment impedance blocks, checked against python-control's Z(s)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from blocks.impedance import (
    EnvironmentImpedance,
    Impedance,
    OperatorImpedance,
    admittance_ss,
    impedance_tf,
)
from cosim.errors import CosimError
from cosim.testing import make_params, run_block


def test_table1_defaults():
    po = make_params(OperatorImpedance())
    pe = make_params(EnvironmentImpedance())
    assert (po.role, po.m, po.b, po.k) == ("operator", (0.2, 0.2), (50.0, 50.0), (1000.0, 1000.0))
    assert (pe.role, pe.m, pe.b, pe.k) == (
        "environment",
        (0.1, 0.1),
        (20.0, 20.0),
        (1000.0, 1000.0),
    )


@pytest.mark.parametrize(
    "block, sign", [(OperatorImpedance(), -1.0), (EnvironmentImpedance(), 1.0)]
)
def test_static_response_is_the_dc_gain(block, sign):
    p = make_params(block)
    k_dc = control.dcgain(impedance_tf(p.m[0], p.b[0], p.k[0]))
    q, x_rest, tau_star = [0.5, 1.5], [0.1, -0.2], [0.3, -0.4]
    y = run_block(
        block, inputs={"q": q, "qd": 0.0, "qdd": 0.0, "tau_star": tau_star}, x_rest=x_rest
    )
    expected = [ts + sign * k_dc * (qi - xr) for ts, qi, xr in zip(tau_star, q, x_rest)]
    assert y["tau"] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("role, sign", [("operator", -1.0), ("environment", 1.0)])
@pytest.mark.parametrize("omega", [0.5, 7.0, 60.0, 300.0])
def test_frequency_response_matches_control(role, sign, omega):
    m, b, k = 0.2, 50.0, 1000.0
    resp = control.frequency_response(impedance_tf(m, b, k), [omega])
    mag, phase = float(np.squeeze(resp.magnitude)), float(np.squeeze(resp.phase))
    A = 0.01
    block = Impedance()
    for t in np.linspace(0.0, 2 * np.pi / omega, 9):
        q = A * np.sin(omega * t)
        qd = A * omega * np.cos(omega * t)
        qdd = -A * omega**2 * np.sin(omega * t)
        y = run_block(
            block,
            inputs={"q": [q, 0.0], "qd": [qd, 0.0], "qdd": [qdd, 0.0]},
            role=role,
            m=m,
            b=b,
            k=k,
        )
        # steady sinusoid: Z acting on A sin(wt) is A |Z(jw)| sin(wt + arg Z(jw))
        assert y["tau"][0] == pytest.approx(
            sign * A * mag * np.sin(omega * t + phase), rel=1e-9, abs=1e-12
        )
        assert y["tau"][1] == 0.0


def test_mass_term_none_drops_the_inertia_and_its_feedthrough():
    u = {"q": [0.1, 0.2], "qd": [0.3, -0.4], "qdd": [5.0, -7.0]}
    with_m = run_block(Impedance(), inputs=u)["tau"]
    without = run_block(Impedance(), inputs=u, mass_term="none")["tau"]
    assert np.subtract(with_m, without) == pytest.approx([-0.2 * 5.0, -0.2 * -7.0])
    block = Impedance()
    block.configure("h", make_params(block, mass_term="none"), ".")
    assert "qdd" not in block.feedthrough_of(block.outputs[0])
    block.configure("h", make_params(block), ".")
    assert "qdd" in block.feedthrough_of(block.outputs[0])


def test_admittance_is_the_inverse():
    Y = admittance_ss(0.1, 20.0, 1000.0)
    Z = impedance_tf(0.1, 20.0, 1000.0)
    w = [0.3, 3.0, 30.0, 300.0]
    prod = np.squeeze(control.frequency_response(Y, w).complex) * np.squeeze(
        control.frequency_response(Z, w).complex
    )
    np.testing.assert_allclose(prod, 1.0, rtol=1e-9)


@pytest.mark.parametrize(
    "given, pattern",
    [
        ({"k": -1.0}, r"non-negative.*k\[0\] = -1"),
        ({"role": "spring"}, "expected one of 'operator', 'environment'"),
        ({"mass_term": "yes"}, "expected one of 'acceleration', 'none'"),
    ],
)
def test_parameter_validation(given, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(Impedance(), **given)
