"""The ``fmu`` block's ``output_derivatives`` option with the C test FMUs
data/fmi_types/derivs2.c (FMI 2, fmi2GetRealOutputDerivatives, orders 1 and 2) and
derivs3.c (FMI 3 arrays, fmi3GetOutputDerivatives, order 1): a damped mass x' = v,
v' = tau - b v, the derivative ports against the analytic derivatives of its solution, the
derivative taken with the input set at the communication point (feedthrough: all inputs),
and the refusals (no derivatives, an order not offered, a non-float output, bad names)."""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from cosim import api
from cosim.errors import ScenarioError
from cosim.fmi.block import FMUBlock
from tests.cosim.fmi_test_fmus import build_test_fmu

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmi_derivs")
    for name in ("derivs2", "derivs3", "types2"):
        build_test_fmu(d, name)
    return d


def scenario(fmu: str, tau: list[str], params: str, engine: str = "interpreted") -> str:
    return (
        "blocks:\n"
        f"  src: {{type: expression, params: {{expr: [{', '.join(map(repr, tau))}]}}}}\n"
        f"  plant: {{type: fmu, params: {{path: {fmu}, {params}}}}}\n"
        "connections: [src.y -> plant.tau]\n"
        f"solver: {{step: 0.01, stop: 2.0, engine: {engine}}}\n"
    )


def run(folder, text):
    return api.run(api.loads(text, base_dir=str(folder), filename="t.yaml"))


def problems(folder, text) -> str:
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(text, base_dir=str(folder), filename="t.yaml"))
    return "\n".join(p.message for p in ei.value.problems)


def analytic(t, tau, b):
    """x, v, dv/dt, d2v/dt2 of x' = v, v' = tau - b v from rest, tau constant."""
    e = np.exp(-b * t)
    v = tau / b * (1 - e)
    x = tau / b * t - tau / b**2 * (1 - e)
    return x, v, tau * e, -b * tau * e


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
def test_fmi2_output_derivatives_equal_the_analytic_derivatives(folder, engine):
    od = "output_derivatives: {xd: x, vd: v, xdd: [x, 2], vdd: [v, 2]}"
    res = run(folder, scenario("derivs2.fmu", ["1.5"], od, engine))
    assert res.status == "complete", res.run["error"]
    x, v, a, j = analytic(res.time, 1.5, 2.0)
    got = {p: res.signal(f"plant.{p}")[:, 0] for p in ("x", "v", "xd", "vd", "xdd", "vdd")}
    for name, want in (("x", x), ("v", v), ("xd", v), ("vd", a), ("xdd", a), ("vdd", j)):
        assert np.allclose(got[name], want, rtol=1e-12, atol=1e-14), name
    assert np.ptp(got["vd"]) > 1.0  # it really changes: 1.5 at t=0 down to 1.5 e^-4


def test_the_derivative_is_taken_with_the_input_set_at_the_communication_point(folder):
    res = run(folder, scenario("derivs2.fmu", ["sin(3*t)"], "output_derivatives: {vd: v}"))
    assert res.status == "complete", res.run["error"]
    tau = res.signal("src.y")[:, 0]
    v = res.signal("plant.v")[:, 0]
    assert np.array_equal(res.signal("plant.vd")[:, 0], tau - 2.0 * v)  # tau(t_k), not t_k-1
    blk = FMUBlock()
    p, bad = blk.resolve_params({"path": "derivs2.fmu", "output_derivatives": {"vd": "v"}})
    assert bad == [] and blk.configure("plant", p, str(folder)) == []
    ports = {o.name: o for o in blk.outputs}
    assert ports["vd"].feedthrough is None  # all inputs: the safe default
    assert ports["v"].feedthrough == () and ports["vd"].size == 1


def test_a_derivative_port_feedthrough_can_be_given(folder):
    text = scenario("derivs2.fmu", ["1"], "output_derivatives: {xd: x}, feedthrough: {xd: []}")
    res = run(folder, text)
    assert res.status == "complete", res.run["error"]
    assert np.array_equal(res.signal("plant.xd"), res.signal("plant.v"))  # dx/dt = v


def test_fmi3_array_output_derivatives_in_one_call(folder):
    od = "output_derivatives: {xd: x, vd: v}"
    res = run(folder, scenario("derivs3.fmu", ["1", "-0.5"], od))
    assert res.status == "complete", res.run["error"]
    for i, (tau, b) in enumerate(((1.0, 2.0), (-0.5, 0.5))):  # b: the FMU's start "2 0.5"
        x, v, a, _ = analytic(res.time, tau, b)
        assert np.allclose(res.signal("plant.x")[:, i], x, rtol=1e-12, atol=1e-14)
        assert np.allclose(res.signal("plant.xd")[:, i], v, rtol=1e-12, atol=1e-14)
        assert np.allclose(res.signal("plant.vd")[:, i], a, rtol=1e-12, atol=1e-14)
    assert res.signal("plant.vd").shape == (len(res.time), 2)


@pytest.mark.parametrize(
    "fmu,option,pattern",
    [
        (
            "types2",
            "{yd: y_real}",
            r"'yd' asks for derivative order 1 of 'y_real', but the FMU "
            r"offers no output derivatives \(maxOutputDerivativeOrder is 0",
        ),
        (
            "derivs3",
            "{vdd: [v, 2]}",
            r"order 2 of 'v', but the FMU offers them up to order 1 "
            r"only",
        ),
        ("derivs2", "{xddd: [x, 3]}", r"offers them up to order 2 only"),
        (
            "derivs2",
            "{sd: steps}",
            r"'steps' has the variable 'steps' of type Integer; FMI gives "
            r"derivatives of float",
        ),
        (
            "derivs2",
            "{qd: q}",
            r"'qd' is the derivative of 'q', which is not an output port of "
            r"the FMU; outputs: x, v, steps",
        ),
        ("derivs2", "{v: x}", r"the port name 'v' is taken by a port of the FMU"),
        ("derivs2", "{xd: [x, 0]}", r"'xd' expects an output port name or \[output port, order"),
        ("derivs2", "[x]", r"parameter 'output_derivatives': expected a mapping"),
    ],
)
def test_derivatives_the_fmu_does_not_offer_are_refused(folder, fmu, option, pattern):
    tau = "tau" if fmu != "types2" else "u_real"
    text = scenario(f"{fmu}.fmu", ["1"], f"output_derivatives: {option}").replace(
        "plant.tau", f"plant.{tau}"
    )
    msg = problems(folder, text)
    assert re.search(pattern, msg), msg
