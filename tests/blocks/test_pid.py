"""pid: the control law by hand, the derivative filter, integral action, saturation and
back-calculation anti-windup, parameter checks, and every engine bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from blocks.linear import PID
from cosim import api
from cosim.errors import CosimError
from cosim.testing import make_params, run_block
from tests.blocks.conftest import engines_agree
from tests.cosim.conftest import scenario

# -- the law at one instant ---------------------------------------------------------------------

R, Y = 2.0, 0.5  # e = 1.5
XI, XD = 0.7, 0.2  # integral and derivative-filter states


def u_of(**params) -> float:
    return run_block(PID(), x=[XI, XD], inputs={"r": R, "y": Y}, **params)["u"][0]


def test_proportional_part():
    assert u_of(Kp=3.0) == pytest.approx(3.0 * 1.5, rel=1e-15)


def test_integral_part():
    assert u_of(Kp=0.0, Ki=2.0) == pytest.approx(2.0 * 0.7, rel=1e-15)


def test_derivative_part_is_the_filtered_derivative():
    """``Kd (e - x_d) / Tf`` = ``Kd s / (Tf s + 1)`` applied to e."""
    assert u_of(Kp=0.0, Kd=0.5, Tf=0.1) == pytest.approx(0.5 * (1.5 - 0.2) / 0.1, rel=1e-14)


def test_the_parts_add():
    want = 3.0 * 1.5 + 2.0 * 0.7 + 0.5 * (1.5 - 0.2) / 0.1
    assert u_of(Kp=3.0, Ki=2.0, Kd=0.5, Tf=0.1) == pytest.approx(want, rel=1e-14)


def test_reference_defaults_to_zero():
    y = run_block(PID(), x=[0.0, 0.0], inputs={"y": 0.25}, Kp=4.0)
    assert y["u"] == [-1.0]


@pytest.mark.parametrize(
    "limits, want",
    [({"u_max": 1.0}, 1.0), ({"u_min": 7.0}, 7.0), ({"u_min": -1.0, "u_max": 10.0}, 4.5)],
)
def test_output_is_saturated(limits, want):
    assert u_of(Kp=3.0, **limits) == want  # v = 4.5


def test_state_derivatives_with_and_without_anti_windup():
    """``dx_i/dt = e + Kaw (u - v)``, ``dx_d/dt = (e - x_d) / Tf``; unlimited: ``dx_i = e``."""
    blk = PID()
    u = [(R,), (Y,)]
    p = make_params(blk, Kp=3.0, Tf=0.1)
    assert blk.derivative(0.0, [XI, XD], u, p) == pytest.approx([1.5, (1.5 - 0.2) / 0.1])
    p = make_params(blk, Kp=3.0, Tf=0.1, u_max=1.0, Kaw=2.0)
    v = 3.0 * 1.5
    assert blk.derivative(0.0, [XI, XD], u, p) == pytest.approx(
        [1.5 + 2.0 * (1.0 - v), (1.5 - 0.2) / 0.1]
    )


def test_vector_channels_are_independent():
    y = run_block(
        PID(),
        x=[1.0, -1.0, 0.0, 0.0],
        inputs={"r": [1.0, 2.0], "y": [0.0, 0.0]},
        n=2,
        Kp=[1.0, 10.0],
        Ki=[0.5, 0.0],
        u_max=[5.0, 5.0],
    )
    assert y["u"] == [1.0 + 0.5, 5.0] and y["integral"] == [1.0, -1.0]


# -- in a loop ----------------------------------------------------------------------------------

LOOP = """\
blocks:
  ref: {type: constant, params: {value: REF}}
  pid: {type: pid, params: PARAMS}
  plant: {type: first_order, params: {T: 0.5}}
connections: [ref.y -> pid.r, plant.y -> pid.y, pid.u -> plant.u]
solver: {step: 0.001, stop: STOP}
"""


def run_loop(params: str, ref=1.0, stop=20.0, **kw):
    text = LOOP.replace("REF", str(ref)).replace("PARAMS", params).replace("STOP", str(stop))
    return api.run(scenario(text, **kw))


def test_integral_action_removes_the_steady_state_error():
    """A step through ``1 / (0.5 s + 1)``: PI settles at zero error; P alone leaves the
    analytic ``1 / (1 + Kp)``."""
    pi = run_loop("{Kp: 2.0, Ki: 3.0}")
    assert abs(1.0 - pi["plant.y[0]"][-1]) < 1e-9
    p_only = run_loop("{Kp: 2.0}")
    assert 1.0 - p_only["plant.y[0]"][-1] == pytest.approx(1.0 / 3.0, abs=1e-9)


def test_anti_windup_keeps_the_integral_bounded_when_the_reference_is_out_of_reach():
    """r = 2 with u <= 1 and a unit plant gain: y -> 1, e -> 1 for ever. Without anti-windup
    the integral grows as t; with it, ``dx_i/dt = 0`` where ``v = u_max + e / Kaw``, i.e.
    ``x_i = (u_max + e / Kaw - Kp e) / Ki``."""
    Kp, Ki, Kaw, u_max = 0.5, 2.0, 4.0, 1.0
    base = f"{{Kp: {Kp}, Ki: {Ki}, u_min: -1.0, u_max: {u_max}"
    wound = run_loop(base + "}", ref=2.0)
    held = run_loop(base + f", Kaw: {Kaw}}}", ref=2.0)
    xi_ss = (u_max + 1.0 / Kaw - Kp * 1.0) / Ki
    assert held["pid.integral[0]"][-1] == pytest.approx(xi_ss, abs=1e-9)
    w = wound["pid.integral[0]"]
    T = wound.time
    assert w[-1] > 15.0 and w[-1] - w[T.size // 2] == pytest.approx(10.0, abs=1e-3)  # ~ t
    assert np.max(np.abs(held["pid.u[0]"])) <= u_max


def test_anti_windup_cuts_the_overshoot_after_saturation():
    """A reachable step (u = 0.8 at rest) with gains that saturate the start: the wound-up
    integral overshoots, the back-calculated one much less."""
    base = "{Kp: 4.0, Ki: 8.0, u_min: 0.0, u_max: 1.0"
    wound = run_loop(base + "}", ref=0.8, stop=10.0)
    held = run_loop(base + ", Kaw: 5.0}", ref=0.8, stop=10.0)
    over_w = np.max(wound["plant.y[0]"]) - 0.8
    over_h = np.max(held["plant.y[0]"]) - 0.8
    assert over_w > 0.05 and over_h < 0.5 * over_w, (over_w, over_h)
    for res in (wound, held):
        assert abs(res["plant.y[0]"][-1] - 0.8) < 1e-6  # both settle: integral action


def test_derivative_of_a_ramp_tends_to_its_slope():
    """``s / (Tf s + 1)`` of ``e = t``: ``1 - exp(-t / Tf)``. The ramp is held over each step
    (jacobi), a staircase h/2 behind on average: the error is O(h / Tf)."""
    h, Tf = 1e-4, 0.05
    text = f"""\
        blocks:
          ramp: {{type: expression, params: {{expr: "t"}}}}
          zero: {{type: constant, params: {{value: 0.0}}}}
          pid: {{type: pid, params: {{Kp: 0.0, Kd: 1.0, Tf: {Tf}}}}}
        connections: [ramp.y -> pid.r, zero.y -> pid.y]
        solver: {{step: {h}, stop: 0.5, algorithm: jacobi}}
        """
    res = api.run(scenario(text))
    want = 1.0 - np.exp(-res.time / Tf)
    assert np.max(np.abs(res["pid.u[0]"] - want)) < h / Tf


# -- parameter checks ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "params, pattern",
    [
        ({"Tf": 0.0}, r"parameter 'Tf': expected positive values, got Tf\[0\] = 0"),
        ({"Kaw": -1.0}, r"parameter 'Kaw': expected non-negative values, got Kaw\[0\] = -1"),
        (
            {"u_min": 2.0, "u_max": 1.0},
            r"'u_min', 'u_max': expected u_min < u_max, got u_min\[0\] = 2 >= u_max\[0\] = 1",
        ),
        ({"u_max": "big"}, r"parameter 'u_max': expected a number .* \(omit it, or null, for no"),
        ({"u_max": [1.0, 2.0]}, r"parameter 'u_max': expected 1 numbers, got 2"),
    ],
)
def test_bad_parameters_say_what_was_expected(params, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(PID(), **params)


# -- every engine, both algorithms --------------------------------------------------------------


def test_pid_gives_the_same_bits_in_every_engine():
    engines_agree("""\
blocks:
  ref: {type: expression, params: {expr: ["1.5*sin(t)", "0.5"]}}
  pid: {type: pid, params: {n: 2, Kp: [4.0, 1.0], Ki: [8.0, 2.0], Kd: [0.1, 0.0],
                            Tf: [0.02, 0.01], u_min: [-1.0, -0.2], u_max: [1.0, 0.2],
                            Kaw: [5.0, 0.0], substeps: 2}}
  free: {type: pid, params: {n: 2, Kp: 2.0, Ki: 1.0, Kd: 0.05}}
  plant: {type: first_order, params: {n: 2, T: 0.3}}
connections:
  - ref.y -> pid.r
  - plant.y -> pid.y
  - pid.u -> plant.u
  - plant.y -> free.y
solver: {step: 0.01, stop: 3.0}
""")
