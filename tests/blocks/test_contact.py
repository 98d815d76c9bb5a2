"""contact: the wall's force by hand (spring-damper and Hunt-Crossley, both sides, never
pulling), its sign against environment_impedance, masses and a robot hitting it, and every
engine bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks.contact import Contact
from blocks.impedance import EnvironmentImpedance
from cosim import api
from cosim.errors import CosimError
from cosim.testing import make_params, run_block
from tests.blocks.conftest import engines_agree
from tests.cosim.conftest import scenario


def wall(q, qd=0.0, **params):
    y = run_block(Contact(), inputs={"q": q, "qd": qd}, **params)
    return y["f"][0], y["tau"][0], y["in_contact"][0]


# -- the force at one instant -------------------------------------------------------------------


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize("q, qd", [(0.05, 3.0), (0.1, -2.0), (-1.0, 0.0)])
def test_no_force_out_of_contact(side, q, qd):
    """``d = side (q - x_wall) <= 0``: nothing, however fast the robot moves (d = 0 too)."""
    x_wall = 0.1 * side
    assert wall(side * q, side * qd, x_wall=x_wall, side=side, k=1e3, b=20.0) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_spring_damper_in_contact(side):
    """d = 0.02, d_dot = 0.5: F = k d + b d_dot = 1000 0.02 + 20 0.5 = 30, on the robot
    ``-side F`` (away from the wall), ``tau = side F``."""
    f, tau, touching = wall(side * 0.12, side * 0.5, x_wall=side * 0.1, side=side, k=1e3, b=20.0)
    assert f == pytest.approx(-side * 30.0, rel=1e-13)
    assert tau == -f and touching == 1.0


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_hunt_crossley_in_contact(side):
    """``F = k d^n + lambda d^n d_dot``: d = 0.01, n = 1.5, d_dot = 0.3."""
    k, lam, n, d, d_dot = 1e5, 3e4, 1.5, 0.01, 0.3
    want = k * d**n + lam * d**n * d_dot
    f, tau, touching = wall(
        side * (0.2 + d),
        side * d_dot,
        x_wall=side * 0.2,
        side=side,
        model="hunt_crossley",
        k=k,
        lam=lam,
        exponent=n,
    )
    assert f == pytest.approx(-side * want, rel=1e-12) and tau == -f and touching == 1.0
    assert want == pytest.approx(109.0 * 0.01**1.5 / 0.001, rel=1e-12)  # 0.001 (1e5 + 9e3)


def test_hunt_crossley_is_continuous_at_first_touch():
    """Its damping vanishes with d; the spring-damper's force jumps to b d_dot."""
    hc = wall(1e-12, 1.0, model="hunt_crossley", k=1e5, lam=3e4)[1]
    sd = wall(1e-12, 1.0, k=1e5, b=300.0)[1]
    assert 0.0 < hc < 1e-9 and sd == pytest.approx(300.0, rel=1e-6)


@pytest.mark.parametrize(
    "model, params, d_dot",
    [
        ("spring_damper", {"k": 1e3, "b": 20.0}, -2.0),  # k d + b d_dot = 10 - 40 < 0
        ("hunt_crossley", {"k": 1e5, "lam": 3e4}, -4.0),  # d_dot < -k / lambda
    ],
)
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_never_pulling(model, params, d_dot, side):
    """Leaving faster than the wall relaxes: the force is 0, not a pull, still in contact."""
    f, tau, touching = wall(side * 0.01, side * d_dot, side=side, model=model, **params)
    assert (f, tau, touching) == (0.0, 0.0, 1.0)
    slow = wall(side * 0.01, side * d_dot / 100.0, side=side, model=model, **params)
    assert slow[1] * side > 0.0  # leaving slowly it still pushes


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_tau_is_environment_impedances_tau_in_contact(side):
    """In contact, ``tau`` is what environment_impedance (x_rest = x_wall, no mass term)
    gives: the contact block replaces it wired as it is (``-> slave.tau_ext``, ext_sign -1)."""
    k, b, x_wall = 1000.0, 20.0, 0.3 * side
    for pen, rate in ((0.01, 0.2), (0.05, -0.1), (0.002, 0.0)):
        q, qd = x_wall + side * pen, side * rate
        tau = wall(q, qd, x_wall=x_wall, side=side, k=k, b=b)[1]
        imp = run_block(
            EnvironmentImpedance(),
            inputs={"q": q, "qd": qd},
            n=1,
            k=k,
            b=b,
            m=0.0,
            x_rest=x_wall,
            mass_term="none",
        )["tau"][0]
        assert tau == pytest.approx(imp, rel=1e-13), (pen, rate)


@pytest.mark.parametrize(
    "params, pattern",
    [
        ({"side": 0.5}, r"parameter 'side': expected \+1 or -1, got side\[0\] = 0.5"),
        ({"k": -1.0}, r"parameter 'k': expected non-negative values .* k\[0\] = -1"),
        ({"n": 2, "b": [1.0, -2.0]}, r"parameter 'b': .* b\[1\] = -2"),
        ({"lam": -3.0}, r"parameter 'lam': expected non-negative"),
        ({"exponent": 0.5}, r"parameter 'exponent': must be at least 1.0"),
        ({"model": "hertz"}, r"parameter 'model': expected one of 'spring_damper', 'hunt"),
    ],
)
def test_bad_parameters_say_what_was_expected(params, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(Contact(), **params)


# -- a mass hitting the wall --------------------------------------------------------------------

BOUNCE = """\
blocks:
  mass: {type: mass_spring_damper, params: {m: 1.0}, initial: {q: 0.0, qd: V0}}
  wall: {type: contact, params: {x_wall: XW, side: SIDE, k: 1.0e5, b: B}}
connections: [mass.q -> wall.q, mass.qd -> wall.qd, wall.f -> mass.f]
solver: {step: 1.0e-5, stop: 0.04}
"""


def bounce(side: float, b: float = 0.0):
    text = (
        BOUNCE.replace("V0", str(side * 1.0))
        .replace("XW", str(side * 0.01))
        .replace("SIDE", str(side))
        .replace("B", str(b))
    )
    return api.run(scenario(text))


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_an_elastic_wall_sends_the_mass_back(side):
    """m = 1, v0 = 1 onto k = 1e5, b = 0: it stays in contact half a period ``pi sqrt(m/k)``,
    penetrates ``v0 sqrt(m/k)`` (3.2 mm) and leaves at -v0. The force is held over each
    step (h = 10 us, omega h = 3e-3): energy is kept within a fraction of a percent."""
    res = bounce(side)
    q, qd, touching = res["mass.q[0]"], res["mass.qd[0]"], res["wall.in_contact[0]"]
    d = side * (q - side * 0.01)
    assert np.max(d) == pytest.approx(math.sqrt(1.0 / 1e5), rel=5e-3)
    assert qd[-1] == pytest.approx(-side * 1.0, rel=5e-3)
    assert np.sum(touching) * 1e-5 == pytest.approx(math.pi * math.sqrt(1.0 / 1e5), rel=5e-3)
    assert side * q[-1] < 0.01 and touching[-1] == 0.0  # out again, moving away


def test_a_damped_wall_returns_less_speed():
    v_out = -bounce(1.0, b=100.0)["mass.qd[0]"][-1]
    assert 0.3 < v_out < 0.9


def test_a_pushed_mass_rests_at_the_penetration_F_over_k():
    """10 N pushes m = 1 onto k = 1e5 (damped by b): at rest d = F / k = 0.1 mm."""
    text = """\
blocks:
  push: {type: constant, params: {value: 10.0}}
  total: {type: sum}
  mass: {type: mass_spring_damper, params: {m: 1.0}}
  wall: {type: contact, params: {x_wall: 0.01, k: 1.0e5, b: 500.0}}
connections: [push.y -> total.u0, wall.f -> total.u1, total.y -> mass.f, mass.q -> wall.q,
              mass.qd -> wall.qd]
solver: {step: 1.0e-5, stop: 0.3}
"""
    res = api.run(scenario(text))
    assert res["mass.q[0]"][-1] - 0.01 == pytest.approx(10.0 / 1e5, rel=1e-6)
    assert res["wall.f[0]"][-1] == pytest.approx(-10.0, rel=1e-6)
    assert res["wall.in_contact[0]"][-1] == 1.0
    assert np.max(res["mass.q[0]"]) - 0.01 < 2e-3  # a stiff wall: millimetres at most


ROBOT = """\
blocks:
  tau_s: {type: constant, params: {n: 2, value: 0.0}}
  slave: {type: robot2dof, params: {ext_sign: -1.0}, initial: {qd: [0.5, -0.5]}}
  wall: {type: contact, params: {n: 2, x_wall: [0.05, -0.05], side: [1, -1], k: 2000.0}}
connections: [tau_s.y -> slave.tau, slave.q -> wall.q, slave.qd -> wall.qd,
              wall.PORT -> slave.tau_ext]
solver: {step: 1.0e-4, stop: 0.6}
"""


def test_tau_drives_the_slave_as_environment_tau_e():
    """The slave (eq. 2, ``- tau_e``) moving into walls on both joints comes back out with
    ``contact.tau`` in place of ``environment.tau``; wired with ``f`` instead (the other sign)
    the wall would pull it in."""

    def penetration(res):
        q = res.signal("slave.q")
        return np.max(q[:, 0] - 0.05), np.max(-0.05 - q[:, 1])

    res = api.run(scenario(ROBOT.replace("PORT", "tau")))
    assert max(penetration(res)) < 0.005  # k = 2000 N m/rad: a few mrad
    qd = res.signal("slave.qd")
    assert qd[-1, 0] < 0.0 < qd[-1, 1]  # both sent back
    wrong = api.run(scenario(ROBOT.replace("PORT", "f")))
    assert min(penetration(wrong)) > 1.0  # pulled through the walls


# -- every engine, both algorithms --------------------------------------------------------------


@pytest.mark.parametrize(
    "model, c",
    [
        ("{model: spring_damper, b: 30.0}", True),
        # d^n is a power: C has Python's ** (with its errors), so this runs in C too
        ("{model: hunt_crossley, lam: 2.0e4, exponent: 1.5}", True),
    ],
)
def test_contact_gives_the_same_bits_in_every_engine(model, c):
    params = model.replace("{", "{n: 2, x_wall: [0.01, -0.01], side: [1, -1], k: 1.0e5, ")
    engines_agree(
        f"""\
blocks:
  mass: {{type: mass_spring_damper, params: {{m: 1.0}}, initial: {{q: 0.0, qd: 1.0}}}}
  mass2: {{type: mass_spring_damper, params: {{m: 2.0}}, initial: {{q: 0.0, qd: -1.0}}}}
  wall: {{type: contact, params: {params}}}
connections:
  - {{from: mass.q, to: "wall.q[0]"}}
  - {{from: mass2.q, to: "wall.q[1]"}}
  - {{from: mass.qd, to: "wall.qd[0]"}}
  - {{from: mass2.qd, to: "wall.qd[1]"}}
  - {{from: "wall.f[0]", to: mass.f}}
  - {{from: "wall.f[1]", to: mass2.f}}
solver: {{step: 1.0e-4, stop: 0.05}}
""",
        c=c,
    )


@pytest.mark.parametrize("model", ["spring_damper", "hunt_crossley"])
def test_a_nan_position_is_passed_on_not_taken_for_no_contact(model):
    from blocks.contact import wall_force

    assert math.isnan(wall_force(math.nan, 0.0, 1000.0, 10.0, 5.0, 1.5, model))
    assert math.isnan(wall_force(math.inf, 0.0, 1000.0, 10.0, 5.0, 1.5, "hunt_crossley"))
    assert wall_force(-0.01, 0.0, 1000.0, 10.0, 5.0, 1.5, model) == 0.0


# -- locate_contact: the onset and release as state events --------------------------------------

FALL = """\
blocks:
  g: {type: constant, params: {value: -9.81}}
  total: {type: sum}
  mass: {type: mass_spring_damper, params: {m: 1.0}, initial: {q: 0.05, qd: 0.0}}
  wall: {type: contact, params: {x_wall: 0.0, side: -1, k: 1.0e3, b: 10.0LOC}}
connections: [g.y -> total.u0, wall.f -> total.u1, total.y -> mass.f, mass.q -> wall.q,
              mass.qd -> wall.qd]
solver: {step: H, stop: 0.5}
"""


def fall(h: float, loc: str = ""):
    return api.run(scenario(FALL.replace("H", repr(h)).replace("LOC", loc)))


def peak_penetration(res) -> float:
    """The deepest ``-q`` between the samples: a cubic Hermite through ``q`` and ``qd`` at
    each step (the samples alone miss the peak by up to ``a h^2 / 8``)."""
    t, q, v = res.time, res["mass.q[0]"], res["mass.qd[0]"]
    s = np.linspace(0.0, 1.0, 201)
    h00, h10, h01, h11 = (
        2 * s**3 - 3 * s**2 + 1,
        s**3 - 2 * s**2 + s,
        -2 * s**3 + 3 * s**2,
        s**3 - s**2,
    )
    deepest = 0.0
    for k in np.nonzero(q[:-1] < 0.0)[0]:
        dt = t[k + 1] - t[k]
        qs = h00 * q[k] + h10 * dt * v[k] + h01 * q[k + 1] + h11 * dt * v[k + 1]
        deepest = max(deepest, float(np.max(-qs)))
    return deepest


def test_locate_contact_false_changes_nothing_bit_for_bit():
    """The default (off) and ``locate_contact: false`` are the static block of before: same
    bits, and the diagram still compiles (no indicators declared)."""
    default, off = fall(1e-3), fall(1e-3, ", locate_contact: false")
    for name in ("mass.q[0]", "mass.qd[0]", "wall.f[0]", "wall.in_contact[0]"):
        assert np.array_equal(default[name], off[name]), name
    p = make_params(Contact(), locate_contact=False)
    assert Contact().zero_crossing_count(p) == 0
    blk = Contact()
    assert blk.configure("wall", p, ".") == [] and type(blk) is Contact and not blk.has_state


def test_locate_contact_declares_min_of_penetration_and_push():
    from blocks.contact import LocatingContact

    blk = Contact()
    p = make_params(blk, n=2, x_wall=[0.1, -0.1], side=[1, -1], k=1e3, b=20.0,
                    locate_contact=True)  # fmt: skip
    blk.configure("wall", p, ".")
    assert isinstance(blk, LocatingContact) and blk.zero_crossing_count(p) == 2
    assert blk.initial_state(p, {}) == [] and blk.step(0.0, 0.01, [], ([0.0] * 2,) * 2, p) == []
    z = blk.zero_crossings(0.0, [], ([0.12, -0.09], [0.5, 2.0]), p)
    assert z[0] == pytest.approx(0.02) and z[1] == pytest.approx(-10.0 - 40.0)  # min(d, push)
    z = blk.zero_crossings(0.0, [], ([0.12, -0.12], [-2.0, 0.0]), p)
    assert z[0] == pytest.approx(1e3 * 0.02 - 40.0) and z[1] == pytest.approx(0.02)  # let go
    assert blk.on_event(0.0, [], ([0.1] * 2, [0.0] * 2), p, "state") == []


def test_locating_the_contact_brings_a_coarse_step_closer_to_a_fine_one():
    """A mass falling 5 cm onto a damped wall (k = 1e3, b = 10, bounces off, lands again): at
    h = 10 ms, with the onset and release located, the end position and the peak penetration
    are closer to h = 0.1 ms (located) than without."""
    ref = fall(1e-4, ", locate_contact: true")
    plain, located = fall(1e-2), fall(1e-2, ", locate_contact: true")
    q_ref, pen_ref = ref["mass.q[0]"][-1], peak_penetration(ref)
    err_q = [abs(r["mass.q[0]"][-1] - q_ref) for r in (plain, located)]
    err_pen = [abs(peak_penetration(r) - pen_ref) for r in (plain, located)]
    print(f"q(end) ref {q_ref:.9g}: errors plain {err_q[0]:.3g}, located {err_q[1]:.3g}")
    print(f"peak ref {pen_ref:.9g}: errors plain {err_pen[0]:.3g}, located {err_pen[1]:.3g}")
    assert err_q[1] < err_q[0] and err_pen[1] < err_pen[0]
    assert np.max(located["wall.in_contact[0]"]) == 1.0
