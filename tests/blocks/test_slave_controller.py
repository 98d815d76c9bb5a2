"""Adaptive slave controller, eqs. (14)-(22): hand-computed values, eq. (15), the gain
condition after eq. (20), and V_s of eq. (27) in closed loop with a dead-zone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks.deadzone import deadzone, dz_bound
from blocks.robot import Robot2DOF
from blocks.slave_controller import (
    LAMBDA_S_PAPER,
    LAMBDA_TS_PAPER,
    AdaptiveSlaveController,
    lambda_s_for,
    stability_condition,
)
from cosim.engine.block import rk4
from cosim.errors import CosimError
from cosim.testing import inputs_for, make_params, run_block

ALPHA = np.array([0.06256, 0.00289, 0.04194])


def M_np(q, th):
    m12 = -0.5 * th[1] * math.sin(q[0] - q[1])
    return np.array([[th[0], m12], [m12, th[2]]])


def C_np(q, qd, th):
    g, c = 0.5 * th[1], math.cos(q[0] - q[1])
    return np.array([[0.0, g * c * qd[1]], [-g * c * qd[0], 0.0]])


def columns(fn):
    """The regressor of a map linear in theta, column by column."""
    E = np.eye(3)
    return np.column_stack([fn(E[j]) for j in range(3)])


STATE = {
    "q_s": np.array([1.0, 0.9]),
    "qd_s": np.array([0.38, -0.5]),
    "q_m": np.array([1.02, 0.95]),
    "qd_m": np.array([0.35, 0.2]),
    "qdd_m": np.array([1.5, -2.5]),
    "tau_h": np.array([0.7, -0.3]),
    "tau_e": np.array([0.2, 0.4]),
}
PARAMS = {
    "K_s": [10.0, 4.0],
    "K_s_star": [3.0, 7.0],
    "Gamma_s": [10.0, 5.0, 2.0],
    "C3": 0.6,
    "eta": 5.0,
    "eps": 0.1,
}
THETA_S, PHI = np.array([0.07, 0.003, 0.05]), 1.7


def hand(E_s_term="printed"):
    S = STATE
    eps = PARAMS["eps"]
    K, Ks, G = map(np.array, (PARAMS["K_s"], PARAMS["K_s_star"], PARAMS["Gamma_s"]))
    dq, dqd = S["q_s"] - S["q_m"], S["qd_s"] - S["qd_m"]
    s_s = np.array([dq[0] + dq[1] + dqd[0], dq[0] + dq[1] + dqd[1]])  # Lambda_ts as printed
    E_s = S["qdd_m"] - np.array([dqd[0] + dqd[1]] * 2)  # Lambda_s as printed
    sat = np.clip(s_s / eps, -1.0, 1.0)
    s_eps = s_s - eps * sat
    if E_s_term == "printed":
        v = -K * s_s + PHI * E_s + C_np(S["q_s"], S["qd_s"], THETA_S) @ S["qd_s"] - Ks * sat
        Yr = columns(lambda th: C_np(S["q_s"], S["qd_s"], th) @ S["qd_s"])
        dphi = -PARAMS["eta"] * E_s @ s_eps
    else:
        v = (
            -K * s_s
            + M_np(S["q_s"], THETA_S) @ E_s
            + C_np(S["q_s"], S["qd_s"], THETA_S) @ S["qd_s"]
            - Ks * sat
        )
        Yr = columns(
            lambda th: M_np(S["q_s"], th) @ E_s + C_np(S["q_s"], S["qd_s"], th) @ S["qd_s"]
        )
        dphi = 0.0
    tau_ff = S["tau_e"] + PARAMS["C3"] * (S["tau_h"] - S["tau_e"])
    return dict(v=v, tau_ff=tau_ff, s_s=s_s, s_eps=s_eps, E_s=E_s, d=[*(-G * (Yr.T @ s_eps)), dphi])


def test_state_exercises_both_sides_of_the_boundary_layer():
    s_s = hand()["s_s"]
    assert abs(s_s[0]) < PARAMS["eps"] < abs(s_s[1])


@pytest.mark.parametrize("E_s_term", ["printed", "regressor"])
def test_outputs_and_adaptation_against_hand_computation(E_s_term):
    block = AdaptiveSlaveController()
    x = [*THETA_S, PHI]
    y = run_block(block, x=x, inputs=STATE, E_s_term=E_s_term, **PARAMS)
    ref = hand(E_s_term)
    for name in ("v", "tau_ff", "s_s", "s_eps", "E_s"):
        np.testing.assert_allclose(y[name], ref[name], rtol=1e-12, atol=1e-15, err_msg=name)
    assert y["s_eps"][0] == 0.0  # exactly zero inside the boundary layer
    np.testing.assert_allclose(y["theta_hat_s"], THETA_S)
    assert y["phi_hat"] == [PHI]
    p = make_params(block, E_s_term=E_s_term, **PARAMS)
    d = block.derivative(0.0, x, inputs_for(block, p, STATE), p)
    np.testing.assert_allclose(d, ref["d"], rtol=1e-12, atol=1e-15)


def test_eq15_holds_along_a_trajectory_for_the_printed_pair():
    """d/dt s_s = Lambda_s dx_s + qdd_s - qdd_m, i.e. d/dt s_s = qdd_s - E_s (eq. 15)."""
    block = AdaptiveSlaveController()

    def sig(t):
        q_s = np.array([math.sin(t), math.cos(1.3 * t)])
        qd_s = np.array([math.cos(t), -1.3 * math.sin(1.3 * t)])
        qdd_s = np.array([-math.sin(t), -1.69 * math.cos(1.3 * t)])
        q_m = np.array([0.5 * t * t, math.sin(2 * t)])
        qd_m = np.array([t, 2 * math.cos(2 * t)])
        qdd_m = np.array([1.0, -4 * math.sin(2 * t)])
        return dict(q_s=q_s, qd_s=qd_s, q_m=q_m, qd_m=qd_m, qdd_m=qdd_m), qdd_s

    h = 1e-5
    for t in (0.3, 1.1, 2.7):
        ds = (
            np.array(run_block(block, inputs=sig(t + h)[0])["s_s"])
            - np.array(run_block(block, inputs=sig(t - h)[0])["s_s"])
        ) / (2 * h)
        u, qdd_s = sig(t)
        np.testing.assert_allclose(ds, qdd_s - run_block(block, inputs=u)["E_s"], atol=1e-8)


def test_lambda_s_for_gives_the_printed_pair():
    assert lambda_s_for(LAMBDA_TS_PAPER) == LAMBDA_S_PAPER


def test_printed_lambda_ts_leaves_the_antisymmetric_position_error_free():
    # Lambda_ts = [A, I] with A = [[1, 1], [1, 1]] singular: dq = [d, -d], dqd = 0 gives s_s = 0
    d = 0.4
    y = run_block(
        AdaptiveSlaveController(),
        inputs={
            "q_s": [1.0 + d, 1.0 - d],
            "qd_s": [0.2, 0.2],
            "q_m": [1.0, 1.0],
            "qd_m": [0.2, 0.2],
            "qdd_m": [0.0, 0.0],
        },
    )
    assert y["s_s"] == pytest.approx([0.0, 0.0], abs=1e-15)


def test_initial_estimates():
    block = AdaptiveSlaveController()
    p = make_params(block)
    x = block.initial_state(p, {})
    # theta_hat_s(0) = theta_hat_s*(0) / m_hat(0), phi_hat(0) = 1 / m_hat(0), m_hat(0) = 0.5
    np.testing.assert_allclose(x, [0.03128 / 0.5, 0.001445 / 0.5, 0.02097 / 0.5, 2.0])
    p = make_params(block, theta_s0_mode="as_printed", m_hat0=0.25)
    np.testing.assert_allclose(block.initial_state(p, {}), [0.03128, 0.001445, 0.02097, 4.0])


def test_table2_defaults():
    p = make_params(AdaptiveSlaveController())
    assert (p.K_s, p.K_s_star, p.Gamma_s, p.C3, p.eta, p.eps) == (
        (10.0, 10.0),
        (10.0, 10.0),
        (10.0, 10.0, 10.0),
        1.0,
        5.0,
        0.1,
    )


def test_feedthrough():
    block = AdaptiveSlaveController()
    ft = {o.name: set(block.feedthrough_of(o)) for o in block.outputs}
    motion = {"q_s", "qd_s", "q_m", "qd_m"}
    assert ft["v"] == ft["E_s"] == motion | {"qdd_m"}
    assert ft["tau_ff"] == {"tau_h", "tau_e"}
    assert ft["s_s"] == ft["s_eps"] == motion
    assert ft["theta_hat_s"] == ft["phi_hat"] == set()


@pytest.mark.parametrize(
    "K_s_star, holds, margin",
    [(10.0, False, 10 * 0.1 + 10 - 15), (101.0, True, 10 * 0.1 + 101 - 15)],
)
def test_stability_condition_with_table2_and_section5_dead_zone(K_s_star, holds, margin):
    alpha = dz_bound(1.0, 15.0, -15.0)
    chk = stability_condition([10.0, 10.0], [K_s_star] * 2, 0.1, alpha, beta=0.0, m=1.0)
    assert chk.holds is holds
    assert chk.margin == pytest.approx(margin)


def test_stability_condition_with_a_full_matrix():
    # eig([[3, 1], [1, 3]]) = {2, 4}; K_s eps = 0.5 I: eig_min = 2.5; rhs = 2/0.5 + 1/(2*0.5)
    chk = stability_condition(5.0, [[3.0, 1.0], [1.0, 3.0]], 0.1, alpha=2.0, beta=1.0, m=0.5)
    assert chk.lhs == pytest.approx(2.5) and chk.rhs == pytest.approx(5.0)
    assert not chk.holds


@pytest.mark.parametrize(
    "given, pattern",
    [
        ({"Lambda_s": [[0, 0, 1, 0], [0, 0, 0, 1]]}, r"Lambda_s.*eq\. \(15\) needs"),
        ({"Lambda_ts": [[1, 0, 2, 0], [0, 1, 0, 1]]}, "right half .* must be the identity"),
        ({"Lambda_ts": [[1, 0], [0, 1]]}, r"expected a 2 x 4 matrix"),
        ({"Lambda_ts": [[1, 0], [0, 1]], "check_lambda": False}, r"expected a 2 x 4 matrix"),
        ({"eps": 0.0}, "at least"),
        ({"theta_s0_mode": "divide"}, "expected one of 'divide_by_m_hat', 'as_printed'"),
        ({"m_hat0": 0.0}, "at least"),
    ],
)
def test_parameter_validation(given, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(AdaptiveSlaveController(), **given)


def test_inconsistent_pair_allowed_when_check_is_off():
    blk = AdaptiveSlaveController()
    bad = [[0, 0, 1, 0], [0, 0, 0, 1]]
    with pytest.raises(CosimError, match="Lambda_s"):
        make_params(blk, Lambda_s=bad)
    p = make_params(blk, Lambda_s=bad, check_lambda=False)
    assert [list(r) for r in p.Lambda_s] == bad  # taken as given


# -- closed loop: slave robot behind the Section 5 dead-zone, master motion prescribed --------


def master_motion(t):
    q = np.array([0.5 + 0.5 * math.sin(t), 1.5 + 0.3 * math.cos(2 * t)])
    qd = np.array([0.5 * math.cos(t), -0.6 * math.sin(2 * t)])
    qdd = np.array([-0.5 * math.sin(t), -1.2 * math.cos(2 * t)])
    return q, qd, qdd


def V_s_history(K_s_star, T=0.3, h=2e-4):
    """V_s of eq. (27) (m = 1, so theta_s = theta_s*) along a run with E_s_term 'regressor'."""
    robot, ctrl = Robot2DOF(), AdaptiveSlaveController()
    pr = make_params(robot, ext_sign=-1.0)
    pc = make_params(ctrl, E_s_term="regressor", K_s_star=K_s_star)

    def parts(t, z):
        q_m, qd_m, qdd_m = master_motion(t)
        u_c = [z[0:2], z[2:4], q_m, qd_m, qdd_m, (0.0, 0.0), (0.0, 0.0)]
        v, tau_ff, _, s_eps, _, _, _ = ctrl.output(t, z[4:8], u_c, pc)
        tau_s = [deadzone(vi, 1.0, 1.0, 15.0, -15.0) + f for vi, f in zip(v, tau_ff)]  # (19)
        return u_c, [tau_s, (0.0, 0.0)], s_eps

    def f(t, z, u, p):
        u_c, u_r, _ = parts(t, z)
        return robot.derivative(t, z[0:4], u_r, pr) + ctrl.derivative(t, z[4:8], u_c, pc)

    def V_s(t, z):
        s_eps = np.array(parts(t, z)[2])
        dth = np.array(z[4:7]) - ALPHA
        return 0.5 * (s_eps @ M_np(z[0:2], ALPHA) @ s_eps + np.sum(dth**2 / 10.0))

    z = [1.0, 1.0, 0.0, 0.0, *ctrl.initial_state(pc, {})]
    Vs = [V_s(0.0, z)]
    for k in range(round(T / h)):
        z = rk4(f, k * h, h, z, None, None, 1)
        Vs.append(V_s((k + 1) * h, z))
    return np.array(Vs)


def test_V_s_non_increasing_when_the_gain_condition_holds():
    Vs = V_s_history(101.0)
    assert Vs[0] > 1e-3
    assert np.all(np.diff(Vs) <= 1e-12 * Vs[0])
    assert Vs[-1] < 1e-3 * Vs[0]


def test_V_s_can_increase_when_the_gain_condition_fails():
    Vs = V_s_history(10.0)  # eig_min(K_s eps + K_s*) = 11 < alpha/m = 15
    assert np.diff(Vs).max() > 1e-7 * Vs[0]
