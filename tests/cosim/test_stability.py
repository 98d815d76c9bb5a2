"""The closed-loop stability test with exact delays (Nyquist on the return difference) and the
boundary search, against closed forms, hand derivations and independent code (python-control's
poles, Pade approximations closed by python-control, scipy's root finder)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control
import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

from cosim import api
from cosim.analysis import zwidth as zw
from cosim.analysis.stability import DelayLoop, rk4_step, sampled_verdict, search, verdict
from cosim.cli import main

ROOT = Path(__file__).resolve().parents[2]
DELAY = ROOT / "scenarios" / "delay"


def first_order(a: float, k: float, T: float) -> DelayLoop:
    """x' = -a x - k x(t - T): the cut system x' = -a x - k y, u = x, y = exp(-sT) u."""
    return DelayLoop([[-a]], [[-k]], [[1.0]], [[0.0]], [T])


def test_the_first_order_delay_equation_loses_stability_at_its_closed_form_delay():
    # s + a + k exp(-sT) = 0 crosses the axis at w = sqrt(k^2 - a^2), cos(wT) = -a/k
    a, k = 1.0, 5.0
    T_star = math.acos(-a / k) / math.sqrt(k * k - a * a)
    b = search(lambda T: verdict(first_order(a, k, T)).stable, "T", 1e-3, 10.0)
    assert b.value == pytest.approx(T_star, rel=1e-5)
    assert [(below, above) for _, below, above in b.changes] == [(True, False)]
    assert verdict(first_order(a, k, 1.02 * T_star)).unstable_roots == 2  # one pair
    # k < a: stable for every delay (|k exp(-sT)| < |s + a| on the right half-plane)
    none = search(lambda T: verdict(first_order(2.0, 1.5, T)).stable, "T", 1e-3, 10.0)
    assert none.value is None and none.changes == [] and none.range == (1e-3, 10.0)


def msd_pd(T: float, Kp: float = 40.0, Kd: float = 4.0) -> DelayLoop:
    """m x'' + c x' + k x = -(Kp x + Kd x')(t - T), m 1 kg, c 0.5 N s/m, k 2 N/m."""
    A = [[0.0, 1.0], [-2.0, -0.5]]
    return DelayLoop(A, [[0.0], [-1.0]], [[Kp, Kd]], [[0.0]], [T])


def delay_margin(Kp: float = 40.0, Kd: float = 4.0) -> float:
    """The smallest delay at which L = (Kp + Kd s) / (s^2 + 0.5 s + 2) (stable, |L(inf)| = 0)
    has a crossing of |L| = 1 with phase -180 deg: min over crossings of (pi + arg L) / w."""
    w = np.linspace(1e-3, 200.0, 2_000_001)
    L = (Kp + 1j * w * Kd) / (-(w**2) + 0.5j * w + 2.0)
    cross = np.nonzero(np.diff(np.sign(np.abs(L) - 1.0)))[0]
    return min((math.pi + float(np.angle(L[i]))) % (2 * math.pi) / w[i] for i in cross)


def pade_poles(loop: DelayLoop, order: int = 10) -> np.ndarray:
    """The loop closed with a Pade approximation of each delay, by python-control."""
    P = [control.ss(control.tf(*control.pade(T, order))) for T in loop.T]
    E = P[0]
    for p in P[1:]:
        E = control.append(E, p)
    cl = control.feedback(control.ss(loop.A, loop.B, loop.C, loop.D), E, sign=+1)
    return np.linalg.eigvals(cl.A)


def test_a_pd_through_a_delay_against_the_delay_margin_pade_and_a_root_finder():
    T_star = delay_margin()
    b = search(lambda T: verdict(msd_pd(T)).stable, "T", 1e-3, 1.0, rel_tol=1e-7)
    assert b.value == pytest.approx(T_star, rel=1e-4)  # the reference's grid: dw 1e-4 rad/s
    for T in (0.5 * T_star, 0.9 * T_star, 1.1 * T_star, 3 * T_star):
        v = verdict(msd_pd(T))
        poles = pade_poles(msd_pd(T))
        assert v.unstable_roots == int(np.sum(poles.real > 1e-9)), T
    # a root of the quasi-polynomial itself right of the axis, just above the margin
    T = 1.1 * T_star
    s0 = max(pade_poles(msd_pd(T)), key=lambda p: p.real)

    def q(v):
        s = v[0] + 1j * v[1]
        r = s * s + 0.5 * s + 2.0 + (40.0 + 4.0 * s) * np.exp(-s * T)
        return [r.real, r.imag]

    root = fsolve(q, [s0.real, s0.imag], xtol=1e-13)
    assert abs(complex(*q(root))) < 1e-8 and root[0] > 0


def test_without_delays_the_verdict_counts_python_controls_poles():
    rng = np.random.default_rng(7)
    for _ in range(12):
        n, m = 4, 2
        A = rng.normal(size=(n, n)) - 0.5 * np.eye(n)
        B, C = rng.normal(size=(n, m)), rng.normal(size=(m, n))
        D = 0.3 * rng.normal(size=(m, m))
        loop = DelayLoop(A, B, C, D, [0.0, 0.0])
        cl = control.feedback(control.ss(A, B, C, D), control.ss([], [], [], np.eye(m)), sign=+1)
        want = int(np.sum(control.poles(cl).real > 1e-9))
        v = verdict(loop)
        assert v.method == "eigenvalues" and v.unstable_roots == want
        # a tiny delay changes nothing where the loop's high-frequency gain is below 1
        if np.linalg.norm(D, 2) < 0.9:
            assert verdict(DelayLoop(A, B, C, D, [1e-6, 2e-6])).unstable_roots == want


def test_an_open_loop_unstable_cut_system_is_counted():
    # x' = x - k x(t - T): unstable for every T when k < 1; for k > 1 stable below
    # T* = arccos(1/k) / sqrt(k^2 - 1) (the first-order formula with a = -1)
    k = 2.0
    T_star = math.acos(1.0 / k) / math.sqrt(k * k - 1.0)
    assert verdict(first_order(-1.0, k, 0.5 * T_star)).stable
    v = verdict(first_order(-1.0, k, 1.5 * T_star))
    assert v.open_loop_unstable == 1 and not v.stable
    assert not verdict(first_order(-1.0, 0.5, 0.1)).stable


@pytest.mark.parametrize("d, stable", [(0.5, True), (-0.8, True), (1.5, None), (1.0, None)])
def test_a_neutral_loop_is_decided_only_where_its_difference_equation_is_stable(d, stable):
    # x'(t) - d x'(t - T) = -x(t): u = x' = -x + d y, y = u(t - T); |d| < 1: stable for all T
    for T in (0.01, 0.3, 2.0):
        v = verdict(DelayLoop([[-1.0]], [[d]], [[-1.0]], [[d]], [T]))
        assert v.stable is stable
        if stable is None:
            assert "neutral" in v.note and "spectral radius" in v.note


def test_the_hold_of_a_sampled_channel_acts_as_half_a_step_more_delay():
    # for h << T the hold (1 - exp(-sh)) / (sh) ~ exp(-sh/2): the boundary moves by h/2
    a, k, h = 1.0, 5.0, 1e-3
    T_star = math.acos(-a / k) / math.sqrt(k * k - a * a)

    def held(T):
        return DelayLoop([[-a]], [[-k]], [[1.0]], [[0.0]], [T], [h])

    b = search(lambda T: verdict(held(T)).stable, "T", 0.1, 1.0)
    assert b.value == pytest.approx(T_star - h / 2, rel=1e-4)


def test_the_engines_step_map_is_rk4_and_has_its_stability_limit():
    # x'' = -w^2 x under RK4: |R(i y)|^2 = 1 - y^6 / 72 + y^8 / 576, stable for y = w h < 2 sqrt 2
    h = 1e-3
    A, Bm = np.array([[0.0, 1.0], [-4.0, -0.1]]), np.array([[0.0], [1.0]])
    Phi, Gam = rk4_step(A, Bm, h)
    f = lambda t, x: A @ x + Bm[:, 0] * 0.7  # y = 0.7 held
    x = np.array([0.3, -0.2])
    k1 = f(0, x)
    k2 = f(0, x + h / 2 * k1)
    k3 = f(0, x + h / 2 * k2)
    k4 = f(0, x + h * k3)
    assert np.allclose(Phi @ x + Gam[:, 0] * 0.7, x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    for y, stable in ((2.80, True), (2.86, False)):
        w = y / h
        loop = DelayLoop([[0.0, 1.0], [-w * w, 0.0]], np.zeros((2, 0)), np.zeros((0, 2)),
                         np.zeros((0, 0)), np.zeros(0))  # fmt: skip
        assert sampled_verdict(loop, h, sigma=0.0).stable is stable
        assert verdict(loop, sigma=1e-9).stable  # the continuous loop: an undamped oscillator


def test_the_held_delay_model_is_close_to_the_engines_step_map():
    """The 20 ms DFR with an undamped wall: the held continuous model's boundary along k and
    the step map's (RK4, the channels as shift registers of 10 steps) agree to 0.5 %; the
    continuous delay alone is off by about a tenth."""
    h = 1e-3

    def boundary(test) -> float:
        return search(test, "k", 1000.0, 3000.0, points=5, rel_tol=1e-5).value

    held = boundary(lambda k: verdict(dfr_by_hand(k, 0.0, 0.01, 0.01, h)).stable)
    stepped = boundary(lambda k: sampled_verdict(dfr_by_hand(k, 0.0, 0.01, 0.01, h), h).stable)
    exact = boundary(lambda k: verdict(dfr_by_hand(k, 0.0, 0.01, 0.01)).stable)
    assert held == pytest.approx(stepped, rel=5e-3)
    assert exact > 1.05 * stepped


def test_the_step_maps_stiffness_limit_is_rk4s_on_the_contact_mode_and_moves_with_h():
    """The DFR at 20 ms with the shipped wall (10 N s/m): the continuous loop is stable at
    every stiffness, the engine's step map is not. Its boundary is RK4's stability limit on
    the slave's contact mode alone, ``|R(h lambda)| = 1`` with ``R(z) = 1 + z + z^2/2 + z^3/6
    + z^4/24`` and ``m_s lambda^2 + c lambda + K_s + k = 0`` (within a fraction of a percent:
    the delayed master barely moves at that frequency), so halving h moves it about 4x."""
    ms, Ks, c = 0.5, 400.0, 40.0 + 2.0 + 10.0  # slave mass, PD stiffness, B_s + b_s + b

    def rk4_limit(h: float) -> float:
        def gain(k: float) -> float:
            lam = (-c + 1j * math.sqrt(4 * ms * (Ks + k) - c * c)) / (2 * ms)
            z = h * lam
            return abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) - 1.0

        return brentq(gain, 1e4, 1e10)

    found = {}
    for h in (1e-3, 5e-4):
        k_rk4 = rk4_limit(h)
        step = lambda k, h=h: sampled_verdict(dfr_by_hand(k, 10.0, 0.01, 0.01, h), h).stable
        b = search(step, "k", k_rk4 / 1.3, 1.3 * k_rk4, points=3, rel_tol=1e-6)
        assert b.value == pytest.approx(k_rk4, rel=5e-3)
        assert [(lo, hi) for _, lo, hi in b.changes] == [(True, False)]
        for k in (0.5 * b.value, 2.0 * b.value):  # the continuous loop: stable on both sides
            assert verdict(dfr_by_hand(k, 10.0, 0.01, 0.01, h)).stable
        found[h] = b.value
    assert found[5e-4] / found[1e-3] == pytest.approx(4.0, rel=0.02)


def test_substeps_split_the_rk4_step_with_the_packet_held():
    """x' = A x + B y, y[k] = u[k - 1], u = x_1: the step map built column by column from a
    hand-written RK4 (four substeps of h/4, y held over the step, a one-sample register) has
    the spectral radius that ``sampled_verdict(..., substeps=4)`` reports. One RK4 step of h
    on the 3000 rad/s mode (omega h = 3 > 2 sqrt 2) is unstable, four substeps are not."""
    h = 1e-3
    A, Bm = np.array([[0.0, 1.0], [-9e6, -50.0]]), np.array([0.0, 1.0])

    def step(z: np.ndarray) -> np.ndarray:
        x, y = z[:2].copy(), z[2]  # y: the register's sample, held over the step
        f = lambda x: A @ x + Bm * y
        dt = h / 4
        for _ in range(4):
            k1 = f(x)
            k2 = f(x + dt / 2 * k1)
            k3 = f(x + dt / 2 * k2)
            k4 = f(x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return np.array([x[0], x[1], z[0]])  # the register takes u[k] = x_1[k]

    M = np.column_stack([step(e) for e in np.eye(3)])
    rho = float(np.max(np.abs(np.linalg.eigvals(M))))
    loop = DelayLoop(A, Bm[:, None], [[1.0, 0.0]], [[0.0]], [h], [h])
    v = sampled_verdict(loop, h, substeps=4)
    assert v.radius == pytest.approx(rho, rel=1e-12) and v.stable and rho < 1.0
    assert sampled_verdict(loop, h).stable is False


def test_the_search_bisects_every_change_and_reports_the_first_in_its_direction():
    window = lambda v: not (2.0 < v < 30.0)  # unstable on (2, 30)
    up = search(window, "p", 0.1, 100.0)
    assert up.value == pytest.approx(2.0, rel=2e-6)
    assert [round(v, 4) for v, _, _ in up.changes] == [2.0, 30.0]
    down = search(window, "p", 0.1, 100.0, direction="down")
    assert down.value == pytest.approx(30.0, rel=2e-6)
    # a range from 0 is scanned and bisected linearly
    lin = search(lambda v: v < 0.37, "p", 0.0, 1.0)
    assert lin.value == pytest.approx(0.37, abs=1e-6) and lin.scan[0][0] == 0.0
    # undecided values are skipped, not taken for unstable
    skip = search(lambda v: None if v > 50 else True, "p", 1.0, 100.0)
    assert skip.value is None and "undecided" in skip.note


def dfr_by_hand(k: float, b: float, T1: float, T2: float, h: float = 0.0) -> DelayLoop:
    """The 1-DOF DFR of scenarios/delay (base.yaml, dfr.yaml) derived by hand about a point in
    contact, x = [x_m, v_m, x_s, v_s], the delayed signals y = [x_m', v_m', f_e']:
    (m_m + m_h) a_m = -K_h x_m - (b_m + B_h) v_m - f_e(t - T2)
    m_s a_s = K_s (x_m(t - T1) - x_s) + B_s (v_m(t - T1) - v_s) - b_s v_s - f_e,
    f_e = k x_s + b v_s; ``h``: each channel's packet hold (s), 0 for none."""
    mm, mh, bm, Kh, Bh = 0.5, 0.3, 2.0, 300.0, 15.0
    ms, bs, Ks, Bs = 0.5, 2.0, 400.0, 40.0
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1, :2] = [-Kh / (mm + mh), -(bm + Bh) / (mm + mh)]
    A[3, 2:] = [-(Ks + k) / ms, -(Bs + bs + b) / ms]
    B = np.zeros((4, 3))
    B[1, 2] = -1.0 / (mm + mh)
    B[3, :2] = [Ks / ms, Bs / ms]
    C = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, k, b]])
    return DelayLoop(A, B, C, np.zeros((3, 3)), [T1, T1, T2], [h, h, h])


def test_dfr_by_hand_has_the_boundary_the_scenario_gives():
    """An undamped wall (b = 0) at 20 ms: unstable between about 2 and 5.5 kN/m (the slave's
    contact mode meets the delayed reflection near 8 Hz); the scenario's linearization, its
    channels cut, gives the same boundary as the hand derivation, and Pade agrees on both
    sides."""
    by_hand = search(lambda k: verdict(dfr_by_hand(k, 0.0, 0.01, 0.01)).stable, "k", 500.0,
                     20000.0)  # fmt: skip
    assert [(lo, hi) for _, lo, hi in by_hand.changes] == [(True, False), (False, True)]
    k_star = by_hand.value
    assert 1500.0 < k_star < 2500.0
    for f, want in ((0.98, 0), (1.02, 2)):
        assert int(np.sum(pade_poles(dfr_by_hand(f * k_star, 0.0, 0.01, 0.01)).real > 0)) == want

    def scenario_stable(k: float) -> bool | None:
        dg = api.validate(api.load(DELAY / "dfr_20ms.yaml", [f"wall.k={k!r}", "wall.b=0"]))
        return zw.evaluate(dg, delay_model="exact", twoport=False).stable

    assert scenario_stable(0.99 * k_star) and not scenario_stable(1.01 * k_star)
    b = search(scenario_stable, "wall.k", 0.97 * k_star, 1.03 * k_star, points=3, rel_tol=1e-5)
    assert b.value == pytest.approx(k_star, rel=2e-5)


def test_cosim_stability_writes_the_boundary(tmp_path, capsys):
    out = tmp_path / "s"
    argv = ["stability", str(DELAY / "dfr_100ms.yaml"), "--param", "wall.k", "--range",
            "300:600", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads((out / "stability.json").read_text())
    k_star = doc["boundary"]["value"]
    assert doc["boundary"]["param"] == "wall.k" and doc["boundary"]["range"] == [300.0, 600.0]
    assert doc["delay_model"] == "sampled" and doc["boundary"]["holds"] == "partly"
    # the default model is the engine's step map (h = 1 ms); the continuous-time loop, each
    # packet held over the step, beside it
    h = 1e-3
    stepped = search(lambda k: sampled_verdict(dfr_by_hand(k, 10.0, 0.05, 0.05, h), h).stable,
                     "k", 300.0, 600.0)  # fmt: skip
    held = search(lambda k: verdict(dfr_by_hand(k, 10.0, 0.05, 0.05, h)).stable, "k", 300.0,
                  600.0)  # fmt: skip
    assert k_star == pytest.approx(stepped.value, rel=2e-5)
    cont = doc["continuous_boundary"]
    assert cont["model"] == "zoh" and cont["value"] == pytest.approx(held.value, rel=2e-5)
    assert "the loop's own limit" in doc["boundary"]["reading"]  # the two agree: the delay's
    assert doc["nominal"]["stable"] is False  # the shipped 3000 N/m: the 100 ms limit cycle
    assert "passivity_boundary" in doc and "criterion" in doc["passivity_boundary"]
    assert "wall.k" in capsys.readouterr().out


def test_without_a_step_map_the_default_falls_back_to_the_held_model(tmp_path, capsys):
    """Under the co-simulation coupling the engine's step map is not the monolithic RK4 one:
    the default decides on the held continuous model and says so; asked for by name, the
    step map is a clear refusal."""
    base = ["stability", str(DELAY / "dfr_20ms.yaml"), "--param", "wall.k", "--range",
            "1000:1500", "--set", "solver.coupling=cosimulation"]  # fmt: skip
    assert main([*base, "--out", str(tmp_path / "a")]) == 0
    doc = json.loads((tmp_path / "a" / "stability.json").read_text())
    assert doc["delay_model"] == "zoh" and "cosimulation" in doc["delay_model_note"]
    assert "continuous_boundary" not in doc
    assert "decided on zoh" in capsys.readouterr().out
    assert main([*base, "--delay-model", "sampled", "--out", str(tmp_path / "b")]) == 1
    err = capsys.readouterr().err
    assert "no linear model to test" in err and "monolithic coupling's step map" in err


@pytest.mark.parametrize(
    "extra, code, pattern",
    [
        (["--param", "wall.kk"], 1, "has no parameter 'kk'"),
        (["--param", "nope.k"], 1, "expected BLOCK.PARAM with a block"),
        (["--param", "wall.model"], 1, "not a number"),
        (["--param", "wall.k", "--range", "5:1"], 2, ""),
        (["--zwidth", "0:10,0:5"], 2, ""),
        ([], 1, "give --param"),
    ],
)
def test_bad_requests_are_clear_errors(tmp_path, capsys, extra, code, pattern):
    argv = ["stability", str(DELAY / "dfr_0ms.yaml"), *extra, "--out", str(tmp_path / "o")]
    with pytest.raises(SystemExit) if code == 2 else _nothing():
        assert main(argv) == code
    assert pattern in capsys.readouterr().err


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_zwidth_marks_each_wall_and_draws_the_region(tmp_path):
    out = tmp_path / "z"
    argv = ["stability", str(DELAY / "dfr_20ms.yaml"), "--zwidth", "2000:3000,0:10",
            "--zwidth-points", "2x2", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    z = json.loads((out / "stability.json").read_text())["zwidth"]
    assert z["params"] == ["wall.k", "wall.b"] and z["B"] == [0.0, 10.0]
    # an undamped wall is inside the 20 ms window of instability, the shipped damping is not
    assert z["stable"] == [[False, False], [True, True]]
    for row, srow in zip(z["passive"], z["stable"]):
        assert all(not p or s for p, s in zip(row, srow))  # passive only where stable
    assert (out / "zwidth.png").read_bytes()[:4] == b"\x89PNG"


def test_a_loop_the_model_refuses_is_a_clear_error(tmp_path, capsys):
    # the passivity controller is sampled and in the loop: no linear model
    argv = ["stability", str(DELAY / "pc_20ms.yaml"), "--param", "wall.k", "--out",
            str(tmp_path / "o")]  # fmt: skip
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "no linear model to test" in err and "sampled" in err


def test_an_undecided_bisection_is_never_a_boundary():
    """The change from stable to unstable lies at 0.37, but the test can decide only on the
    scan grid: the bracket the scan found is reported as undecided, with the reason, and no
    boundary (the bracket's middle is not a change the test saw)."""
    grid = {float(v) for v in np.linspace(0.0, 1.0, 41)}
    b = search(lambda v: (v < 0.37) if v in grid else None, "p", 0.0, 1.0,
               reason=lambda v: "no model here")  # fmt: skip
    assert b.value is None and b.changes == []
    ((lo, hi, below, above, _),) = b.undecided
    assert (lo, hi) == pytest.approx((0.35, 0.375)) and (below, above) == (True, False)
    assert "between 0.35 and 0.375" in b.note and "no model here" in b.note
    assert b.as_dict()["undecided_brackets"][0]["reason"] == "no model here"
    # a decided change after an undecided first one is not the first change either
    two = search(lambda v: (v < 0.37 or v > 0.8) if v in grid or v > 0.5 else None, "p",
                 0.0, 1.0, direction="down")  # fmt: skip
    assert two.value == pytest.approx(0.8, abs=1e-6)  # down: the last change, decided


@pytest.mark.slow
def test_a_delay_searched_off_the_step_grid_is_decided_on_the_held_model(tmp_path, capsys):
    """The delays searched (interpolated off whole steps): the step map cannot be built at the
    bisection's values, so the whole search is decided on the held model, said so; the
    boundary is the hand-derived 1-DOF DFR's (dfr_by_hand, b = 10 N s/m, each packet held
    over h), not the bracket's middle."""
    argv = ["stability", str(DELAY / "dfr_20ms.yaml"), "--param",
            "forward.delay,backward.delay", "--range", "0.005:0.02",
            "--set", "forward.fractional=interpolate",
            "--set", "backward.fractional=interpolate"]  # fmt: skip
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    doc = json.loads((tmp_path / "a" / "stability.json").read_text())
    h = 1e-3
    ref = search(lambda T: verdict(dfr_by_hand(3000.0, 10.0, T, T, h)).stable, "T", 0.005,
                 0.02).value  # fmt: skip
    assert doc["boundary"]["model"] == "zoh" and "whole search" in doc["boundary"]["model_note"]
    assert doc["boundary"]["value"] == pytest.approx(ref, rel=1e-4)
    assert "search: zoh" in capsys.readouterr().out


def test_the_zwidth_ticks_are_the_grid_values():
    """Each cell of zwidth.png is centred on a tick of its own (K, B): the scenario's wall at
    B = 10 sits on a row, not between two."""
    import matplotlib.pyplot as plt

    K, B = np.geomspace(100.0, 1e5, 7), np.linspace(0.0, 40.0, 9)
    ones = np.ones((len(B), len(K)))
    fig = zw.figure([zw.ZWidth("x", ("wall.k", "wall.b"), K, B, ones, ones, (3000.0, 10.0))])
    try:
        ax = fig.axes[0]
        assert np.allclose(ax.get_yticks(), B) and np.allclose(ax.get_xticks(), K)
        assert 10.0 in ax.get_yticks()
    finally:
        plt.close(fig)


@pytest.mark.slow
def test_a_stability_batch_goes_on_past_a_refusal(tmp_path, capsys):
    argv = ["stability", str(DELAY / "pc_100ms.yaml"), str(DELAY / "dfr_20ms.yaml"), "--param",
            "wall.k", "--range", "1000:1500", "--out", str(tmp_path / "s")]  # fmt: skip
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert f"refused: {DELAY / 'pc_100ms.yaml'}: {DELAY / 'pc_20ms.yaml'}:" in err
    doc = json.loads((tmp_path / "s" / "stability.json").read_text())
    assert set(doc["scenarios"]) == {"dfr_20ms"}
