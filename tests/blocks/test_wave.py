"""wave_master, wave_slave: the transformation by hand, its inverse, the sign of the reflected
force with the slave blocked, the exact energy balance of a delayed wave channel, parameter
checks, and every engine bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks.wave import WaveMaster, WaveSlave
from cosim import api
from cosim.errors import CosimError
from cosim.testing import make_params, run_block
from tests.blocks.conftest import engines_agree
from tests.cosim.conftest import scenario

# -- the transformation at one instant ----------------------------------------------------------


def test_master_by_hand():
    # b = 2: sqrt(2b) = 2; F_m = 2 * 1.5 + 2 * 0.5 = 4, u = 2 * 1.5 + 0.5 = 3.5
    y = run_block(WaveMaster(), inputs={"v_m": 1.5, "w": 0.5}, b=2.0)
    assert y == {"f": [-4.0], "u": [3.5]}


def test_slave_by_hand():
    # b = 2: v_d = (2 * 3 - 1) / 2 = 2.5, w = sqrt(2/2) * 1 - 3 = -2
    y = run_block(WaveSlave(), inputs={"u": 3.0, "f_s": 1.0}, b=2.0)
    assert y == {"v_d": [2.5], "w": [-2.0]}


def _waves_back(u, w, b):
    """``F = sqrt(b/2) (u + w)``, ``v = (u - w) / sqrt(2b)``: the inverse transformation."""
    return math.sqrt(b / 2.0) * (u + w), (u - w) / math.sqrt(2.0 * b)


@pytest.mark.parametrize("b", [0.3, 2.0, 57.0])
def test_both_ends_are_the_one_transformation_inverted(b):
    """From the waves each end sends and receives, ``(F, v)`` come back: ``(F_m, v_m)`` at the
    master (``F_m = -f``), ``(f_s, v_d)`` at the slave; and ``F v = (u^2 - w^2) / 2``."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        v_m, w, u, f_s = (float(e) for e in rng.normal(0.0, 3.0, 4))
        m = run_block(WaveMaster(), inputs={"v_m": v_m, "w": w}, b=b)
        force, v = _waves_back(m["u"][0], w, b)
        assert force == pytest.approx(-m["f"][0], rel=1e-12, abs=1e-12)
        assert v == pytest.approx(v_m, rel=1e-12, abs=1e-12)
        assert -m["f"][0] * v_m == pytest.approx((m["u"][0] ** 2 - w**2) / 2, rel=1e-9, abs=1e-9)
        s = run_block(WaveSlave(), inputs={"u": u, "f_s": f_s}, b=b)
        force, v = _waves_back(u, s["w"][0], b)
        assert force == pytest.approx(f_s, rel=1e-12, abs=1e-12)
        assert v == pytest.approx(s["v_d"][0], rel=1e-12, abs=1e-12)
        assert f_s * s["v_d"][0] == pytest.approx((u**2 - s["w"][0] ** 2) / 2, rel=1e-9, abs=1e-9)


def test_channels_are_independent_each_with_its_impedance():
    y = run_block(WaveMaster(), inputs={"v_m": [1.0, 1.0], "w": [0.0, 0.0]}, n=2, b=[2.0, 8.0])
    assert y == {"f": [-2.0, -8.0], "u": [2.0, 4.0]}  # -b v_m, sqrt(2b) v_m


def test_outputs_have_feedthrough_from_both_inputs():
    for blk in (WaveMaster(), WaveSlave()):
        names = tuple(p.name for p in blk.inputs)
        assert all(blk.feedthrough_of(o) == names for o in blk.outputs)


@pytest.mark.parametrize("b", [0.0, -1.0, [1.0, 0.0]])
def test_impedance_must_be_positive(b):
    with pytest.raises(CosimError, match=r"parameter 'b': expected positive .*b\[\d\] = "):
        make_params(WaveSlave(), n=2, b=b)


# -- a delayed channel ----------------------------------------------------------------------------

H = 0.01
B = [2.0, 0.5]


def channel(D: int, stop: float = 3.0) -> str:
    """Random master velocities and slave forces (noise, two channels) through wave_master,
    ``D`` unit delays each way and wave_slave; ``po`` observes the two-port: ``F_m v_m``
    (``F_m = -f``) into it at the master, ``f_s v_d`` out of it at the slave."""
    delays = "".join(
        f"  {d}{j}: {{type: unit_delay, params: {{n: 2}}}}\n"
        for d in ("fwd", "bwd")
        for j in range(1, D + 1)
    )
    fwd = ["wm.u", *[f"fwd{j}.y" for j in range(1, D + 1)]]
    bwd = ["ws.w", *[f"bwd{j}.y" for j in range(1, D + 1)]]
    chain = "".join(
        f"  - {a} -> {b[:-2]}.u\n" for path in (fwd, bwd) for a, b in zip(path, path[1:])
    )
    return f"""\
blocks:
  zero: {{type: constant, params: {{n: 2, value: 0.0}}}}
  vm: {{type: noise, params: {{n: 2, sigma: [1.0, 0.3], seed: 1}}}}
  fs: {{type: noise, params: {{n: 2, sigma: [5.0, 2.0], seed: 2}}}}
  wm: {{type: wave_master, params: {{n: 2, b: {B}}}}}
  ws: {{type: wave_slave, params: {{n: 2, b: {B}}}}}
{delays}  F_m: {{type: gain, params: {{n: 2, k: -1.0}}}}
  minus_fs: {{type: gain, params: {{n: 2, k: -1.0}}}}
  po: {{type: passivity_observer, params: {{n: 2, ports: 2, sample_time: {H}}}}}
connections:
  - zero.y -> vm.u
  - zero.y -> fs.u
  - vm.y -> wm.v_m
  - bwd{D}.y -> wm.w
  - fwd{D}.y -> ws.u
  - fs.y -> ws.f_s
{chain}  - wm.f -> F_m.u
  - fs.y -> minus_fs.u
  - F_m.y -> po.f1
  - vm.y -> po.v1
  - minus_fs.y -> po.f2
  - ws.v_d -> po.v2
solver: {{step: {H}, stop: {stop}}}
"""


def _late(x, D):
    """``x`` ``D`` samples late, zeros before (what ``D`` unit delays with initial 0 give)."""
    return np.vstack([np.zeros((D, x.shape[1])), x[:-D]])


@pytest.mark.parametrize("D", [1, 4])
def test_delayed_channel_stores_exactly_the_energy_of_the_waves_in_flight(D):
    """``sum_k (F_m v_m - f_s v_d) dT = (dT/2) sum of u_m^2 + w_s^2 over the D samples of each
    wave sent and not yet received``: never negative, and exactly the delay line's energy."""
    res = api.run(scenario(channel(D)))
    assert res.status == "complete"
    u_m, w_m = res.signal("wm.u"), res.signal(f"bwd{D}.y")  # sent, received at the master
    u_s, w_s = res.signal(f"fwd{D}.y"), res.signal("ws.w")  # received, sent at the slave
    np.testing.assert_array_equal(u_s, _late(u_m, D))  # the channel: D samples each way
    np.testing.assert_array_equal(w_m, _late(w_s, D))
    F_m, v_m = -res.signal("wm.f"), res.signal("vm.y")
    f_s, v_d = res.signal("fs.y"), res.signal("ws.v_d")
    P_in = F_m * v_m - f_s * v_d  # W, per channel
    E_in = np.cumsum(P_in * H, axis=0)
    flight = u_m**2 + w_s**2  # sent at k, received at k + D
    E_stored = 0.5 * H * (np.cumsum(flight, axis=0) - _late(np.cumsum(flight, axis=0), D))
    scale = np.cumsum(np.abs(P_in) * H, axis=0) + 1e-300
    assert np.max(np.abs(E_in - E_stored) / scale) < 1e-12
    assert np.all(E_stored >= 0.0) and np.all(E_in >= -1e-12 * scale)
    assert np.max(np.abs(P_in)) > 1.0  # power does flow both ways through the ports
    assert np.min(P_in) < -1.0
    # the passivity observer on the two-port sees the same energy
    np.testing.assert_allclose(res.signal("po.E"), E_in, rtol=0, atol=1e-12 * scale.max())


def test_a_channel_without_the_right_delay_is_not_this_balance():
    """The balance above depends on the waves in flight: counted with one sample too few, it
    fails (the test can tell)."""
    D = 4
    res = api.run(scenario(channel(D)))
    u_m, w_s = res.signal("wm.u"), res.signal("ws.w")
    P_in = -res.signal("wm.f") * res.signal("vm.y") - res.signal("fs.y") * res.signal("ws.v_d")
    E_in = np.cumsum(P_in * H, axis=0)
    c = np.cumsum(u_m**2 + w_s**2, axis=0)
    wrong = 0.5 * H * (c - _late(c, D - 1))
    assert np.max(np.abs(E_in - wrong)) > 1e-3


BLOCKED = """\
description: >
  The operator pushes the master (1 N); the slave is blocked by a wall, a stiff spring with a
  damper matched to the channel (c = b: no wave comes back from it at once).
blocks:
  push: {type: constant, params: {value: 1.0}}             # N, the operator's force
  master_force: {type: sum, params: {signs: "++"}}         # f_h + f
  master: {type: mass_spring_damper, params: {m: 0.5, b: 20.0}}
  wm: {type: wave_master, params: {b: 5.0}}
  fwd: {type: unit_delay}
  fwd2: {type: unit_delay}
  bwd: {type: unit_delay}
  bwd2: {type: unit_delay}
  ws: {type: wave_slave, params: {b: 5.0}}
  x_s: {type: integrator}                                  # the slave follows v_d
  spring: {type: gain, params: {k: 2000.0}}                # N/m
  damper: {type: gain, params: {k: 5.0}}                   # N s/m
  wall: {type: sum, params: {signs: "++"}}                 # f_s = k x_s + c v_d (N)
connections:
  - push.y -> master_force.u0
  - wm.f -> master_force.u1
  - master_force.y -> master.f
  - master.qd -> wm.v_m
  - wm.u -> fwd.u
  - fwd.y -> fwd2.u
  - fwd2.y -> ws.u
  - wall.y -> ws.f_s
  - ws.v_d -> x_s.u
  - x_s.y -> spring.u
  - ws.v_d -> damper.u
  - spring.y -> wall.u0
  - damper.y -> wall.u1
  - ws.w -> bwd.u
  - bwd.y -> bwd2.u
  - bwd2.y -> wm.w
solver: {step: 0.001, stop: 4.0, loops: {mode: iterate}}   # f_s <-> v_d through the damper
"""


def test_with_the_slave_blocked_the_reflected_force_opposes_the_operator():
    """``f = -F_m`` added to the operator's push: the master comes to rest with ``f = -f_h``
    (the wall's force reflected against the push) and the slave's ``f_s = f_h``; meanwhile
    ``-b v_m`` in ``f`` damps the master (``f v_m <= 0`` is power taken from the master)."""
    res = api.run(scenario(BLOCKED))
    assert res.status == "complete"
    f, v_m, f_s = res["wm.f[0]"], res["master.qd[0]"], res["wall.y[0]"]
    assert f[-1] == pytest.approx(-1.0, abs=1e-6)
    assert f_s[-1] == pytest.approx(1.0, abs=1e-6)
    assert abs(v_m[-1]) < 1e-9 and abs(res["ws.v_d[0]"][-1]) < 1e-9
    assert np.all(f <= 1e-12)  # never pulls the master along the push
    assert res["master.q[0]"][-1] > 0.0  # it moved along the push, into the wall's spring


# -- every engine, both algorithms --------------------------------------------------------------


def test_wave_channel_gives_the_same_bits_in_every_engine():
    engines_agree(channel(3, stop=1.0))
    engines_agree(BLOCKED.replace("stop: 4.0", "stop: 0.5"))
