"""Adaptive master controller, eqs. (8), (11), (12): hand-computed values and the Lyapunov
identity of the master subsystem in closed loop with the robot block."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks.master_controller import THETA_HAT0, AdaptiveMasterController
from blocks.robot import Robot2DOF
from cosim.engine.block import rk4
from cosim.errors import CosimError
from cosim.testing import inputs_for, make_params, run_block


def M_np(q, th):
    m12 = -0.5 * th[1] * math.sin(q[0] - q[1])
    return np.array([[th[0], m12], [m12, th[2]]])


def C_np(q, qd, th, variant="derived"):
    g = 0.5 * th[1]
    if variant == "derived":
        c = math.cos(q[0] - q[1])
        return np.array([[0.0, g * c * qd[1]], [-g * c * qd[0], 0.0]])
    s = math.sin(q[0] - q[1])
    return np.array([[0.0, g * s * qd[1]], [g * s * qd[0], 0.0]])


def regressor_np(q, qd, qd_r, qdd_r, variant="derived"):
    """Columns j: M(e_j) qdd_r + C(q, qd; e_j) qd_r (the dynamics are linear in theta)."""
    E = np.eye(3)
    return np.column_stack(
        [M_np(q, E[j]) @ qdd_r + C_np(q, qd, E[j], variant) @ qd_r for j in range(3)]
    )


STATE = {
    "q_m": np.array([0.5, 1.5]),
    "qd_m": np.array([0.2, -0.7]),
    "q_s": np.array([1.0, 1.0]),
    "qd_s": np.array([-0.3, 0.4]),
    "qdd_s": np.array([1.1, -0.6]),
    "tau_h": np.array([0.8, -0.1]),
    "tau_e": np.array([0.25, 0.5]),
    "qdd_m": np.array([-2.0, 3.0]),
}
PARAMS = {"K_m": [0.5, 2.0], "Gamma_m": [0.1, 0.2, 0.3], "Lambda_m": [1.5, 0.7], "C2": 0.8}
THETA = np.array([0.05, 0.004, 0.03])


def hand(variant="derived"):
    S = STATE
    K, G, L, C2 = (
        np.array(PARAMS["K_m"]),
        np.array(PARAMS["Gamma_m"]),
        np.array(PARAMS["Lambda_m"]),
        PARAMS["C2"],
    )
    dq_m = S["q_m"] - S["q_s"]  # (8)
    qd_mr = S["qd_s"] - L * dq_m
    qdd_mr = S["qdd_s"] - L * (S["qd_m"] - S["qd_s"])
    s_m = S["qd_m"] - qd_mr
    tau_m = (
        -K * s_m
        + M_np(S["q_m"], THETA) @ qdd_mr
        + C_np(S["q_m"], S["qd_m"], THETA, variant) @ qd_mr
        + C2 * (S["tau_h"] - S["tau_e"])
        - S["tau_h"]
    )  # (11)
    Ymr = regressor_np(S["q_m"], S["qd_m"], qd_mr, qdd_mr, variant)
    Ym = regressor_np(S["q_m"], S["qd_m"], S["qd_m"], S["qdd_m"], variant)
    return s_m, tau_m, -G * (Ymr.T @ s_m), -G * (Ym.T @ s_m)


@pytest.mark.parametrize("coriolis", ["derived", "printed"])
def test_outputs_against_hand_computation(coriolis):
    y = run_block(
        AdaptiveMasterController(), x=list(THETA), inputs=STATE, coriolis=coriolis, **PARAMS
    )
    s_m, tau_m, _, _ = hand(coriolis)
    np.testing.assert_allclose(y["s_m"], s_m, rtol=1e-12)
    np.testing.assert_allclose(y["tau_m"], tau_m, rtol=1e-12)
    np.testing.assert_allclose(y["theta_hat_m"], THETA)


@pytest.mark.parametrize("regressor", ["Y_mr", "Y_m"])
@pytest.mark.parametrize("coriolis", ["derived", "printed"])
def test_adaptation_law_against_hand_computation(regressor, coriolis):
    block = AdaptiveMasterController()
    p = make_params(block, adaptation_regressor=regressor, coriolis=coriolis, **PARAMS)
    d = block.derivative(0.0, list(THETA), inputs_for(block, p, STATE), p)
    _, _, d_mr, d_m = hand(coriolis)
    np.testing.assert_allclose(d, d_mr if regressor == "Y_mr" else d_m, rtol=1e-12)


def test_qdd_m_only_feeds_the_printed_adaptation():
    block = AdaptiveMasterController()
    assert "qdd_m" not in block.feedthrough_of(block.outputs[0])
    other = {**STATE, "qdd_m": np.array([9.0, 9.0])}
    assert run_block(block, inputs=STATE) == run_block(block, inputs=other)
    for regressor, changes in [("Y_mr", False), ("Y_m", True)]:
        p = make_params(block, adaptation_regressor=regressor)
        d1 = block.derivative(0.0, list(THETA), inputs_for(block, p, STATE), p)
        d2 = block.derivative(0.0, list(THETA), inputs_for(block, p, other), p)
        assert (d1 != d2) is changes


def test_table2_defaults_and_initial_estimate():
    block = AdaptiveMasterController()
    p = make_params(block)
    assert (p.K_m, p.Gamma_m, p.Lambda_m, p.C2) == ((0.01, 0.01), (0.1,) * 3, (1.0, 1.0), 1.0)
    assert p.adaptation_regressor == "Y_mr" and p.coriolis == "derived"
    assert block.initial_state(p, {}) == [0.03128, 0.001445, 0.02097] == list(THETA_HAT0)


def test_parameter_validation():
    with pytest.raises(CosimError, match="expected one of 'Y_mr', 'Y_m'"):
        make_params(AdaptiveMasterController(), adaptation_regressor="Y")


# -- closed loop: master robot + controller, slave motion prescribed --------------------------

ALPHA = (0.06256, 0.00289, 0.04194)


def slave_motion(t):
    q = np.array([1.0 + 0.5 * math.sin(t), 1.0 + 0.3 * math.cos(2 * t)])
    qd = np.array([0.5 * math.cos(t), -0.6 * math.sin(2 * t)])
    qdd = np.array([-0.5 * math.sin(t), -1.2 * math.cos(2 * t)])
    return q, qd, qdd


def closed_loop(coriolis, regressor, T=2.0, h=0.002, K=(0.01, 0.01)):
    """Integrate [q_m, qd_m, theta_hat_m, W], W = int s_m^T K_m s_m dt, all by RK4; return
    the residual V_m(t) - V_m(0) + W(t) along the run, and W(T)."""
    robot, ctrl = Robot2DOF(), AdaptiveMasterController()
    K = np.array(K)
    pr = make_params(robot, coriolis=coriolis)
    pc = make_params(
        ctrl,
        coriolis=coriolis,
        adaptation_regressor=regressor,
        K_m=list(K),
        Gamma_m=[0.5, 0.5, 0.5],
    )
    tau_h = tau_e = (0.3, -0.2)  # equal: C2 (tau_h - tau_e) = 0, and -tau_h must cancel

    def f(t, z, u, p):
        q_s, qd_s, qdd_s = slave_motion(t)
        u_c = [z[0:2], z[2:4], q_s, qd_s, qdd_s, tau_h, tau_e, (0.0, 0.0)]
        tau_m, s_m, _, _ = ctrl.output(t, z[4:7], u_c, pc)
        u_r = [tau_m, tau_h]  # master: M qdd + C qd = tau_m + tau_h (eq. 1)
        u_c[7] = robot.output(t, z[0:4], u_r, pr)[2]  # qdd_m, for the printed Y_m
        s = np.array(s_m)
        return [
            *robot.derivative(t, z[0:4], u_r, pr),
            *ctrl.derivative(t, z[4:7], u_c, pc),
            float(s @ (K * s)),
        ]

    def V(t, z):
        q_s, qd_s, _ = slave_motion(t)
        s_m = np.array(z[2:4]) - (qd_s - (np.array(z[0:2]) - q_s))  # (8), Lambda_m = I
        dth = np.array(z[4:7]) - ALPHA
        return 0.5 * s_m @ M_np(z[0:2], ALPHA) @ s_m + 0.5 * np.sum(dth**2 / 0.5)

    z = [0.5, 1.5, 0.0, 0.0, *THETA_HAT0, 0.0]
    V0 = V(0.0, z)
    residual = []
    for k in range(round(T / h)):
        z = rk4(f, k * h, h, z, None, None, 1)
        residual.append(V((k + 1) * h, z) - V0 + z[7])
    return np.array(residual), z[7]


def test_lyapunov_identity_holds_with_y_mr_and_derived_c():
    res, work = closed_loop("derived", "Y_mr")  # Table 2's K_m = 0.01 I
    assert work > 1e-3
    assert np.abs(res).max() < 1e-8 * work  # dV/dt = -s_m^T K_m s_m exactly


@pytest.mark.parametrize("coriolis, regressor", [("printed", "Y_mr"), ("derived", "Y_m")])
def test_lyapunov_identity_fails_for_printed_choices(coriolis, regressor):
    res, work = closed_loop(coriolis, regressor)
    assert np.abs(res).max() > 1e-2 * work


def test_tau_pos_plus_force_channels_is_tau_m():
    """Fig. 2 wiring: tau_pos + C2 (tau_h - tau_e) + C6 tau_h (C6 = -1) rebuilds (11)."""
    from blocks.master_controller import AdaptiveMasterController
    from cosim.testing import run_block

    rng = np.random.default_rng(7)
    ins = {n: rng.normal(size=2) for n in ("q_m", "qd_m", "q_s", "qd_s", "qdd_s", "tau_h", "tau_e")}
    out = run_block(AdaptiveMasterController(), inputs=ins, C2=0.7, x=[0.05, 0.002, 0.03])
    rebuilt = np.array(out["tau_pos"]) + 0.7 * (ins["tau_h"] - ins["tau_e"]) - ins["tau_h"]
    assert np.allclose(rebuilt, out["tau_m"], rtol=0, atol=1e-15)
    assert not np.allclose(out["tau_pos"], out["tau_m"])
