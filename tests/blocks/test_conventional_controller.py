"""Conventional adaptive slave controller: both variants against hand computation, the
proposed_frozen variant against the proposed block, and the Slotine-Li Lyapunov identity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks.conventional_controller import ConventionalSlaveController
from blocks.robot import Robot2DOF
from blocks.slave_controller import AdaptiveSlaveController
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


STATE = {
    "q_s": np.array([1.0, 0.9]),
    "qd_s": np.array([0.38, -0.5]),
    "q_m": np.array([1.2, 0.5]),
    "qd_m": np.array([0.1, 0.2]),
    "qdd_m": np.array([1.5, -2.5]),
    "tau_h": np.array([0.7, -0.3]),
    "tau_e": np.array([0.2, 0.4]),
}
THETA = np.array([0.05, 0.004, 0.03])
PARAMS = {"K": [10.0, 3.0], "Gamma": [10.0, 5.0, 2.0], "Lambda": [1.5, 0.5], "C3": 0.6}


def test_slotine_li_against_hand_computation():
    S = STATE
    K, G, L = (np.array(PARAMS[k]) for k in ("K", "Gamma", "Lambda"))
    dq = S["q_s"] - S["q_m"]
    qd_sr = S["qd_m"] - L * dq
    qdd_sr = S["qdd_m"] - L * (S["qd_s"] - S["qd_m"])
    s = S["qd_s"] - qd_sr
    v = -K * s + M_np(S["q_s"], THETA) @ qdd_sr + C_np(S["q_s"], S["qd_s"], THETA) @ qd_sr
    E = np.eye(3)
    Y_sr = np.column_stack(
        [M_np(S["q_s"], E[j]) @ qdd_sr + C_np(S["q_s"], S["qd_s"], E[j]) @ qd_sr for j in range(3)]
    )
    block = ConventionalSlaveController()
    y = run_block(block, x=list(THETA), inputs=S, **PARAMS)
    np.testing.assert_allclose(y["s"], s, rtol=1e-12)
    np.testing.assert_allclose(y["v"], v, rtol=1e-12)
    np.testing.assert_allclose(y["tau_ff"], S["tau_e"] + 0.6 * (S["tau_h"] - S["tau_e"]))
    p = make_params(block, **PARAMS)
    d = block.derivative(0.0, list(THETA), inputs_for(block, p, S), p)
    np.testing.assert_allclose(d, -G * (Y_sr.T @ s), rtol=1e-12)


def test_proposed_frozen_is_the_proposed_law_with_phi_1_and_no_robust_term():
    conv, prop = ConventionalSlaveController(), AdaptiveSlaveController()
    common = {"C3": 0.6, "eps": 0.1}
    pc = make_params(
        conv, variant="proposed_frozen", K=[10.0, 3.0], Gamma=[10.0, 5.0, 2.0], **common
    )
    pp = make_params(prop, K_s=[10.0, 3.0], Gamma_s=[10.0, 5.0, 2.0], K_s_star=0.0, **common)
    yc = conv.output(0.0, list(THETA), inputs_for(conv, pc, STATE), pc)
    yp = prop.output(0.0, [*THETA, 1.0], inputs_for(prop, pp, STATE), pp)
    np.testing.assert_allclose(yc[0], yp[0], rtol=1e-14)  # v
    np.testing.assert_allclose(yc[2], yp[2], rtol=1e-14)  # s = s_s
    dc = conv.derivative(0.0, list(THETA), inputs_for(conv, pc, STATE), pc)
    dp = prop.derivative(0.0, [*THETA, 1.0], inputs_for(prop, pp, STATE), pp)
    np.testing.assert_allclose(dc, dp[:3], rtol=1e-14)


def test_defaults():
    block = ConventionalSlaveController()
    p = make_params(block)
    assert (p.variant, p.K, p.Gamma, p.Lambda, p.C3) == (
        "slotine_li",
        (10.0, 10.0),
        (10.0,) * 3,
        (1.0, 1.0),
        1.0,
    )
    assert block.initial_state(p, {}) == [0.03128, 0.001445, 0.02097]


@pytest.mark.parametrize(
    "given, pattern",
    [
        ({"variant": "pd"}, "expected one of 'slotine_li', 'proposed_frozen'"),
        (
            {"variant": "proposed_frozen", "Lambda_s": [[0, 0, 1, 0], [0, 0, 0, 1]]},
            r"eq\. \(15\) needs",
        ),
    ],
)
def test_parameter_validation(given, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(ConventionalSlaveController(), **given)


def test_lambda_pair_ignored_by_slotine_li():
    make_params(ConventionalSlaveController(), Lambda_s=[[0, 0, 1, 0], [0, 0, 0, 1]])


def test_slotine_li_lyapunov_identity_without_dead_zone():
    """Slave alone, no dead-zone: V = 1/2 s^T M_s s + 1/2 dtheta^T Gamma^-1 dtheta has
    dV/dt = -s^T K s; tau_e enters the plant (eq. 2) and is cancelled by tau_ff."""
    robot, ctrl = Robot2DOF(), ConventionalSlaveController()
    K, Gam = np.array([10.0, 10.0]), 10.0
    pr = make_params(robot, ext_sign=-1.0)
    pc = make_params(ctrl)
    tau = (0.3, -0.2)  # tau_h = tau_e: the C3 channel is zero

    def master(t):
        return (
            np.array([0.5 + 0.5 * math.sin(t), 1.5]),
            np.array([0.5 * math.cos(t), 0.0]),
            np.array([-0.5 * math.sin(t), 0.0]),
        )

    def f(t, z, u, p):
        u_c = [z[0:2], z[2:4], *master(t), tau, tau]
        v, tau_ff, s, _ = ctrl.output(t, z[4:7], u_c, pc)
        u_r = [[a + b for a, b in zip(v, tau_ff)], tau]  # tau_s = v + tau_ff, no dead-zone
        s = np.array(s)
        return [
            *robot.derivative(t, z[0:4], u_r, pr),
            *ctrl.derivative(t, z[4:7], u_c, pc),
            float(s @ (K * s)),
        ]

    def V(t, z):
        q_m, qd_m, _ = master(t)
        s = np.array(z[2:4]) - qd_m + (np.array(z[0:2]) - q_m)  # Lambda = I
        dth = np.array(z[4:7]) - ALPHA
        return 0.5 * s @ M_np(z[0:2], ALPHA) @ s + 0.5 * np.sum(dth**2) / Gam

    h = 2.5e-4
    z = [1.0, 1.0, 0.0, 0.0, *ctrl.initial_state(pc, {}), 0.0]
    V0, res = V(0.0, z), []
    for k in range(2000):
        z = rk4(f, k * h, h, z, None, None, 1)
        res.append(V((k + 1) * h, z) - V0 + z[7])
    assert z[7] > 1e-3
    assert np.abs(res).max() < 1e-6 * z[7]  # RK4 error only (it shrinks as h^4)
