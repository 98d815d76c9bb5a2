"""passivity_observer and passivity_controller: the energy of known power profiles (closed-form
sums), the controller's law by hand, an active element made passive and a passive one left
alone, the sample period, parameter checks, and every engine bit for bit."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from blocks.passivity import PassivityController, PassivityObserver
from cosim import api
from cosim.errors import CosimError
from cosim.testing import make_params, run_block
from tests.blocks.conftest import engines_agree
from tests.cosim.conftest import scenario

H = 0.01  # s, the communication step and the blocks' sample_time
W = 2.0  # rad/s


def sum_sin(K, phi):
    """``sum_{k=0}^{K} sin(k phi)`` in closed form."""
    return np.sin((K + 1) * phi / 2) * np.sin(K * phi / 2) / np.sin(phi / 2)


def sum_cos(K, phi):
    """``sum_{k=0}^{K} cos(k phi)`` in closed form."""
    return np.sin((K + 1) * phi / 2) * np.cos(K * phi / 2) / np.sin(phi / 2)


# -- the observer ----------------------------------------------------------------------------------

OBSERVED = f"""\
blocks:
  f: {{type: expression, params: {{expr: "3*sin({W}*t)"}}}}         # N
  v: {{type: expression, params: {{expr: "0.5*cos({W}*t)"}}}}       # m/s
  po: {{type: passivity_observer, params: {{sample_time: {H}}}}}
  po2: {{type: passivity_observer, params: {{ports: 2, sample_time: {H}}}}}
connections:
  - f.y -> po.f
  - v.y -> po.v
  - f.y -> po2.f1
  - v.y -> po2.v1
  - v.y -> po2.f2
  - v.y -> po2.v2
solver: {{step: {H}, stop: 5.0}}
"""


def test_observer_sums_the_power_including_the_sample_of_t_k():
    """``f v = 1.5 sin(W t) cos(W t) = 0.75 sin(2 W t)``: ``E(K) = 0.75 dT sum_{k<=K} sin(2 W k
    dT)``, the sample at ``t_K`` included."""
    res = api.run(scenario(OBSERVED))
    K = np.arange(len(res.time))
    want = 0.75 * H * sum_sin(K, 2 * W * H)
    np.testing.assert_allclose(res["po.E[0]"], want, rtol=0, atol=1e-13)
    assert np.max(np.abs(want[1:] - want[:-1])) > 1e-3  # one sample early or late would fail


def test_two_port_observer_adds_both_ports_powers():
    """``f1 v1 + f2 v2 = 0.75 sin(2 W t) + 0.25 cos^2(W t) = 0.75 sin(2 W t) + 0.125 (1 + cos(2 W
    t))``."""
    res = api.run(scenario(OBSERVED))
    K = np.arange(len(res.time))
    phi = 2 * W * H
    want = H * (0.75 * sum_sin(K, phi) + 0.125 * (K + 1) + 0.125 * sum_cos(K, phi))
    np.testing.assert_allclose(res["po2.E[0]"], want, rtol=0, atol=1e-13)


def test_observer_state_is_the_output_it_gave():
    """The update at ``t_k`` stores the ``E`` output at ``t_k``, bit for bit; channels apart."""
    blk = PassivityObserver()
    p = make_params(blk, n=2, sample_time=0.1)
    x = blk.initial_state(p, {})
    rng = np.random.default_rng(1)
    for k in range(20):
        u = [tuple(float(e) for e in rng.normal(0, 2, 2)) for _ in range(2)]
        (e,) = blk.output(k * 0.1, x, u, p)
        assert e == [x[i] + u[0][i] * u[1][i] * 0.1 for i in range(2)]
        x = blk.step(k * 0.1, 0.1, x, u, p)
        assert x == e


def test_energy_sign_damper_absorbs_and_negative_damper_produces():
    assert run_block(PassivityObserver(), inputs={"f": 2.0, "v": 1.0})["E"][0] > 0.0
    assert run_block(PassivityObserver(), inputs={"f": -2.0, "v": 1.0})["E"][0] < 0.0


def test_two_port_observer_has_four_inputs():
    blk = PassivityObserver()
    p = make_params(blk, ports=2)
    blk.configure("po", p, ".")
    assert [i.name for i in blk.inputs] == ["f1", "v1", "f2", "v2"]
    assert blk.feedthrough_of(blk.outputs[0]) == ("f1", "v1", "f2", "v2")


# -- the controller's law at one instant -----------------------------------------------------------


def law(E_prev, f, v, **params):
    params.setdefault("sample_time", 0.01)
    y = run_block(PassivityController(), x=[E_prev], inputs={"f": f, "v": v}, **params)
    return y["f_out"][0], y["alpha"][0], y["E"][0]


def test_controller_is_idle_while_the_energy_is_positive():
    # E_pre = 0.1 + (-3)(2)(0.01) = 0.04 >= 0: no damping
    assert law(0.1, -3.0, 2.0) == (-3.0, 0.0, pytest.approx(0.04, abs=1e-16))


def test_controller_dissipates_exactly_the_deficit():
    # E_pre = 0.01 - 0.06 = -0.05: alpha = 0.05 / (0.01 * 4) = 1.25, f_out = -3 + 2.5
    f_out, alpha, e = law(0.01, -3.0, 2.0)
    assert alpha == pytest.approx(1.25, rel=1e-14)
    assert f_out == pytest.approx(-0.5, rel=1e-14)
    assert e == pytest.approx(0.0, abs=1e-17)


def test_alpha_max_bounds_the_damper():
    f_out, alpha, e = law(0.01, -3.0, 2.0, alpha_max=1.0)
    assert (f_out, alpha) == (-1.0, 1.0)
    assert e == pytest.approx(-0.05 + 1.0 * 4 * 0.01, abs=1e-16)  # E < 0 remains


@pytest.mark.parametrize("v", [0.0, -0.0, 1e-170])  # v^2 dT = 0: zero, or underflowed
def test_no_damper_and_no_division_where_the_velocity_cannot_take_one(v):
    f_out, alpha, e = law(-1.0, 5.0, v)
    assert (f_out, alpha) == (5.0, 0.0)
    assert e == pytest.approx(-1.0, abs=1e-15)


def test_controller_channels_are_independent():
    y = run_block(
        PassivityController(),
        x=[0.01, 0.01],
        inputs={"f": [-3.0, 3.0], "v": [2.0, 2.0]},
        n=2,
        sample_time=0.01,
        alpha_max=[10.0, 0.0],
    )
    assert y["alpha"] == [pytest.approx(1.25), 0.0] and y["f_out"][1] == 3.0


# -- an active element made passive ---------------------------------------------------------------

C = 2.0  # N s/m


def element(K_spring: float, c: float, **pc) -> str:
    """A velocity source ``v`` drives an element ``f = K x + c v`` (``x`` the integral of v):
    ``c < 0`` is a negative damper, active. ``raw`` observes the element, ``pc`` controls it,
    ``po`` observes the controlled port (``f_out``, ``v``)."""
    extra = "".join(f", {k}: {val}" for k, val in pc.items())
    return f"""\
blocks:
  v: {{type: expression, params: {{expr: "0.5*sin(3*t) + 0.1*sin(7.3*t)"}}}}   # m/s
  x: {{type: integrator}}
  law: {{type: matrix_gain, params: {{K: [[{K_spring}, {c}]]}}}}      # f = K x + c v (N)
  raw: {{type: passivity_observer, params: {{sample_time: {H}}}}}
  pc: {{type: passivity_controller, params: {{sample_time: {H}{extra}}}}}
  po: {{type: passivity_observer, params: {{sample_time: {H}}}}}
connections:
  - v.y -> x.u
  - x.y -> law.u[0]
  - v.y -> law.u[1]
  - law.y -> raw.f
  - v.y -> raw.v
  - law.y -> pc.f
  - v.y -> pc.v
  - pc.f_out -> po.f
  - v.y -> po.v
solver: {{step: {H}, stop: 10.0}}
"""


def test_negative_damper_is_active_and_the_controller_cancels_it():
    res = api.run(scenario(element(0.0, -C)))
    v = res["v.y[0]"]
    scale = H * np.sum(v**2) * C  # the energy the element produces, J
    assert res["raw.E[0]"][-1] == pytest.approx(-scale, rel=1e-12)  # E = -c sum v^2 dT
    assert np.all(np.diff(res["raw.E[0]"]) <= 0.0)
    e, po = res["pc.E[0]"], res["po.E[0]"]
    assert np.all(np.abs(e) <= 1e-15 * scale)  # the deficit removed at every sample
    assert np.all(po >= -1e-13 * scale)  # the controlled port is passive (to rounding)
    moving = np.abs(v) > 1e-3
    np.testing.assert_allclose(res["pc.alpha[0]"][moving], C, rtol=1e-9)  # alpha = c
    assert np.all(np.abs(res["pc.f_out[0]"]) <= 1e-9)  # f + alpha v = -c v + c v


def test_controller_follows_its_law_on_a_partly_active_element():
    """A spring returning energy with a negative damper: the controller is idle while the
    observed energy stays positive and acts where it would go negative; ``alpha`` satisfies
    the law against the recorded ``E(k-1)``, ``f``, ``v``; ``E >= 0`` all along."""
    res = api.run(scenario(element(50.0, -1.0)))
    f, v = res["law.y[0]"], res["v.y[0]"]
    alpha, E, f_out = res["pc.alpha[0]"], res["pc.E[0]"], res["pc.f_out[0]"]
    E_prev = np.concatenate([[0.0], E[:-1]])
    E_pre = E_prev + f * v * H
    d = v * v * H
    want = np.where((E_pre < 0) & (d > 0), -E_pre / np.where(d > 0, d, 1.0), 0.0)
    np.testing.assert_allclose(alpha, want, rtol=1e-9, atol=1e-12)
    idle = alpha == 0.0
    assert idle.sum() > 100 and (~idle).sum() > 100  # both branches are taken
    np.testing.assert_array_equal(f_out[idle], f[idle])
    np.testing.assert_array_equal(E[idle], E_pre[idle])
    assert np.all(np.abs(E[~idle]) <= 1e-12)
    assert np.min(E) >= -1e-12 and np.min(res["raw.E[0]"]) < -0.1  # raw: active at times
    assert np.min(res["po.E[0]"]) >= -1e-9


def test_alpha_max_limits_the_damper_and_energy_goes_negative():
    """With ``alpha_max = 1.5 < c = 2`` the damper cancels 3/4 of the element's power: ``E``
    is 1/4 of the uncontrolled one."""
    res = api.run(scenario(element(0.0, -C, alpha_max=1.5)))
    alpha = res["pc.alpha[0]"]
    assert np.all(alpha <= 1.5) and np.all(alpha[np.abs(res["v.y[0]"]) > 1e-3] == 1.5)
    np.testing.assert_allclose(res["pc.E[0]"], 0.25 * res["raw.E[0]"], rtol=1e-9, atol=1e-15)


def test_passive_element_is_left_alone():
    res = api.run(scenario(element(0.0, C)))
    assert np.all(res["pc.alpha[0]"] == 0.0)
    np.testing.assert_array_equal(res["pc.f_out[0]"], res["law.y[0]"])
    np.testing.assert_array_equal(res["pc.E[0]"], res["raw.E[0]"])
    assert res["raw.E[0]"][-1] > 0.0


# -- the sample period -------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
@pytest.mark.parametrize("typ", ["passivity_observer", "passivity_controller"])
def test_a_sample_time_other_than_the_step_stops_the_run(typ, engine):
    text = OBSERVED.replace("passivity_observer", typ).replace("po2", "unused")
    text = text.replace(f"solver: {{step: {H}", f"solver: {{engine: {engine}, step: {H / 2}")
    text = "\n".join(line for line in text.splitlines() if "unused" not in line)
    res = api.run(scenario(text))
    assert res.status == "failed"
    assert re.search(r"sample_time = 0\.01 s differs .* solver\.step = 0\.005", res.run["error"])


@pytest.mark.parametrize(
    "cls, given, pattern",
    [
        (PassivityObserver, {"sample_time": 0.0}, r"sample_time.*dT > 0.*solver\.step"),
        (PassivityController, {"sample_time": -1.0}, r"sample_time.*dT > 0"),
        (PassivityObserver, {"ports": 3}, r"'ports': expected 1 or 2, got 3"),
        (PassivityController, {"alpha_max": -1.0}, r"alpha_max.*>= 0"),
        (PassivityController, {"alpha_max": "big"}, r"alpha_max.*null, for no limit"),
    ],
)
def test_bad_parameters_say_what_was_expected(cls, given, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(cls(), **given)


# -- every engine, both algorithms --------------------------------------------------------------


def test_passivity_blocks_give_the_same_bits_in_every_engine():
    engines_agree(OBSERVED.replace("stop: 5.0", "stop: 2.0"))
    engines_agree(element(50.0, -1.0, alpha_max=30.0).replace("stop: 10.0", "stop: 5.0"))


def test_law_sums_match_math():  # the closed forms used above
    assert sum_sin(5, 0.3) == pytest.approx(sum(math.sin(k * 0.3) for k in range(6)))
    assert sum_cos(5, 0.3) == pytest.approx(sum(math.cos(k * 0.3) for k in range(6)))


# -- tdpn_controller: the two-port form ----------------------------------------------------------


def test_tdpn_law_by_hand():
    from blocks.passivity import TDPNController

    blk = TDPNController()
    p = make_params(blk, sample_time=0.01)
    # input power: E_in grows, nothing to damp
    f_out, alpha, E_in, E_out = blk.output(0.0, [0.0, 0.0], [[2.0], [3.0], [0.0]], p)
    assert (f_out, alpha, E_in, E_out) == ([2.0], [0.0], [0.06], [0.0])
    # output power 0.06 J with only 0.02 J received: damp 0.04 J: alpha = 0.04 / (0.01 * 9)
    f_out, alpha, E_in, E_out = blk.output(0.0, [0.5, 0.0], [[-2.0], [3.0], [0.02]], p)
    assert alpha[0] == pytest.approx(0.04 / 0.09)
    assert E_out[0] == pytest.approx(0.02) and E_in[0] == 0.5
    assert f_out[0] == pytest.approx(-2.0 + alpha[0] * 3.0)
    assert f_out[0] * 3.0 * 0.01 == pytest.approx(-0.02)  # it gives out exactly what it got


def test_a_delayed_two_port_with_tdpn_at_both_ends_generates_no_energy():
    """Random forces and velocities at both ports (an active network in between), the input
    energies exchanged through 5-step delays: each port's output energy stays below what the
    other port put in a delay ago, so the two-port's net input never goes negative."""
    text = """\
blocks:
  fm: {type: expression, params: {expr: "3*sin(7*t) + 2*cos(13*t)"}}
  vm: {type: expression, params: {expr: "sin(5*t) - 0.7*cos(11*t)"}}
  fs: {type: expression, params: {expr: "-2*sin(9*t + 1)"}}
  vs: {type: expression, params: {expr: "cos(6*t) + 0.4*sin(17*t)"}}
  pm: {type: tdpn_controller, params: {sample_time: 0.01}}
  ps: {type: tdpn_controller, params: {sample_time: 0.01}}
  to_s: {type: channel, params: {delay: 0.05, buffer: 13}}
  to_m: {type: channel, params: {delay: 0.05, buffer: 13}}
  energy: {type: passivity_observer, params: {ports: 2, sample_time: 0.01}}
connections:
  - fm.y -> pm.f
  - vm.y -> pm.v
  - fs.y -> ps.f
  - vs.y -> ps.v
  - pm.E_in -> to_s.u
  - to_s.y -> ps.E_ref
  - ps.E_in -> to_m.u
  - to_m.y -> pm.E_ref
  - pm.f_out -> energy.f1
  - vm.y -> energy.v1
  - ps.f_out -> energy.f2
  - vs.y -> energy.v2
solver: {step: 0.01, stop: 20.0}
"""
    res = api.run(scenario(text))
    assert res.status == "complete"
    E = res["energy.E[0]"]
    assert E.min() > -1e-9  # the network with its controllers is passive
    for me, other in (("pm", "to_m"), ("ps", "to_s")):
        assert np.all(res[f"{me}.E_out[0]"] <= res[f"{other}.y[0]"] + 1e-12)
    assert res["pm.alpha[0]"].max() > 0 and res["ps.alpha[0]"].max() > 0  # both acted
