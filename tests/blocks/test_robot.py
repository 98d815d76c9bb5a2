"""The 2-DOF robot block and its regressors, checked against independent numpy formulas."""

from __future__ import annotations

import numpy as np
import pytest

from blocks.robot import (
    ALPHA_PAPER,
    Robot2DOF,
    Y,
    Y_mr,
    Y_s,
    coriolis_matrix,
    kinetic_energy,
    mass_matrix,
)
from cosim.errors import CosimError
from cosim.testing import make_params, run_block, simulate_block

RNG = np.random.default_rng(20240501)
STATES = [RNG.uniform(-3.0, 3.0, size=8) for _ in range(20)]


def M_np(q, alpha):
    """M(q) typed in from Section 5."""
    a1, a2, a3 = alpha
    m12 = -0.5 * a2 * np.sin(q[0] - q[1])
    return np.array([[a1, m12], [m12, a3]])


def C_printed_np(q, qd, alpha):
    """C(q, qd) typed in from Section 5 as printed."""
    g = 0.5 * alpha[1] * np.sin(q[0] - q[1])
    return np.array([[0.0, g * qd[1]], [g * qd[0], 0.0]])


def C_christoffel_np(q, qd, alpha, h=1e-6):
    """C from the Christoffel symbols of M, with dM/dq by central differences."""
    dM = np.zeros((2, 2, 2))  # dM[i, j, k] = d M_ij / d q_k
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        dM[:, :, k] = (M_np(q + e, alpha) - M_np(q - e, alpha)) / (2 * h)
    C = np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            C[i, j] = sum(0.5 * (dM[i, j, k] + dM[i, k, j] - dM[j, k, i]) * qd[k] for k in range(2))
    return C


def C_np(q, qd, alpha, variant):
    return C_christoffel_np(q, qd, alpha) if variant == "derived" else C_printed_np(q, qd, alpha)


def Mdot_np(q, qd, alpha, h=1e-6):
    return (M_np(q + h * qd, alpha) - M_np(q - h * qd, alpha)) / (2 * h)


@pytest.mark.parametrize("state", STATES[:5])
def test_mass_matrix_matches_section5(state):
    q = state[:2]
    np.testing.assert_allclose(mass_matrix(q, ALPHA_PAPER), M_np(q, ALPHA_PAPER), rtol=1e-15)


@pytest.mark.parametrize("variant", ["derived", "printed"])
@pytest.mark.parametrize("state", STATES)
def test_coriolis_matrix_matches_reference(variant, state):
    q, qd = state[:2], state[2:4]
    np.testing.assert_allclose(
        coriolis_matrix(q, qd, ALPHA_PAPER, variant), C_np(q, qd, ALPHA_PAPER, variant), atol=1e-9
    )


@pytest.mark.parametrize("variant", ["derived", "printed"])
@pytest.mark.parametrize("state", STATES)
def test_regressor_identities(variant, state):
    q, qd, qdd, qd_r = state[:2], state[2:4], state[4:6], state[6:8]
    qdd_r = RNG.uniform(-3, 3, size=2)
    theta = RNG.uniform(0.01, 0.1, size=3)  # any theta: the identities are linear in it
    M, C = M_np(q, theta), C_np(q, qd, theta, variant)
    np.testing.assert_allclose(
        np.array(Y(q, qd, qdd, variant)) @ theta, M @ qdd + C @ qd, atol=1e-9
    )
    np.testing.assert_allclose(
        np.array(Y_mr(q, qd, qd_r, qdd_r, variant)) @ theta, M @ qdd_r + C @ qd_r, atol=1e-9
    )
    np.testing.assert_allclose(np.array(Y_s(q, qd, variant)) @ theta, C @ qd, atol=1e-9)


@pytest.mark.parametrize("state", STATES[:3])
def test_printed_regressors_are_the_appendix_ones(state):
    q, qd, qdd, qd_r = state[:2], state[2:4], state[4:6], state[6:8]
    qdd_r = state[4:6][::-1]
    s = np.sin(q[0] - q[1])
    Ym = [
        [qdd[0], -0.5 * s * (qdd[1] - qd[1] ** 2), 0],
        [0, -0.5 * s * (qdd[0] - qd[0] ** 2), qdd[1]],
    ]  # Appendix Y_m
    Ymr = [
        [qdd_r[0], 0.5 * s * (qd[1] * qd_r[1] - qdd_r[1]), 0],
        [0, 0.5 * s * (qd[0] * qd_r[0] - qdd_r[0]), qdd_r[1]],
    ]  # Appendix Y_mr
    Ys = [[0, 0.5 * s * qd[1] ** 2, 0], [0, 0.5 * s * qd[0] ** 2, 0]]  # Appendix Y_s
    np.testing.assert_allclose(Y(q, qd, qdd, "printed"), Ym, atol=1e-14)
    np.testing.assert_allclose(Y_mr(q, qd, qd_r, qdd_r, "printed"), Ymr, atol=1e-14)
    np.testing.assert_allclose(Y_s(q, qd, "printed"), Ys, atol=1e-14)


@pytest.mark.parametrize("state", STATES)
def test_mdot_minus_2c_skew_for_derived_c(state):
    q, qd = state[:2], state[2:4]
    N = Mdot_np(q, qd, ALPHA_PAPER) - 2 * np.array(coriolis_matrix(q, qd, ALPHA_PAPER))
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-9)


def test_mdot_minus_2c_not_skew_for_printed_c():
    worst = 0.0
    for state in STATES:
        q, qd = state[:2], state[2:4]
        N = Mdot_np(q, qd, ALPHA_PAPER) - 2 * np.array(
            coriolis_matrix(q, qd, ALPHA_PAPER, "printed")
        )
        worst = max(worst, np.abs(N + N.T).max())
    assert worst > 1e-3  # Property 2 fails for the printed C


def test_unknown_coriolis_variant_rejected():
    with pytest.raises(ValueError, match="coriolis variant"):
        coriolis_matrix((0, 0), (0, 0), ALPHA_PAPER, "transposed")


X0 = [0.5, 1.5, 3.0, -2.0]


def energy_drift(h, coriolis, T=2.0):
    xs = simulate_block(
        Robot2DOF(), h=h, steps=round(T / h), x0=X0, inputs={"tau": 0.0}, coriolis=coriolis
    )
    E = [kinetic_energy(x[:2], x[2:], ALPHA_PAPER) for x in xs]
    return max(abs(e - E[0]) for e in E), E[0]


def test_energy_conserved_with_derived_c_to_fourth_order():
    e1, E0 = energy_drift(0.02, "derived")
    e2, _ = energy_drift(0.01, "derived")
    assert e1 < 1e-8 * E0
    assert 12.0 < e1 / e2 < 22.0  # RK4: error ~ h^4, ratio 16


def test_energy_drifts_with_printed_c():
    e_printed, E0 = energy_drift(0.01, "printed")
    e_derived, _ = energy_drift(0.01, "derived")
    assert e_printed > 1e-2 * E0  # not a step-size effect:
    assert e_printed > 1e6 * e_derived
    assert abs(energy_drift(0.005, "printed")[0] - e_printed) < 1e-3 * e_printed


def test_friction_dissipates_energy():
    b = [0.05, 0.02]
    h = 0.01
    xs = simulate_block(Robot2DOF(), h=h, steps=200, x0=X0, inputs={"tau": 0.0}, b=b)
    E = np.array([kinetic_energy(x[:2], x[2:], ALPHA_PAPER) for x in xs])
    assert np.all(np.diff(E) < 0)
    # dE/dt = -sum b qd^2: the loss equals the dissipated work (trapezoid rule)
    qd = np.array([x[2:] for x in xs])
    P = (np.array(b) * qd**2).sum(axis=1)
    work = h * (P.sum() - 0.5 * (P[0] + P[-1]))
    assert E[0] - E[-1] == pytest.approx(work, rel=1e-4)


@pytest.mark.parametrize("coriolis", ["derived", "printed"])
@pytest.mark.parametrize("ext_sign", [1.0, -1.0])
def test_qdd_output_solves_the_dynamics(coriolis, ext_sign):
    q, qd = np.array([0.3, -1.1]), np.array([2.0, 0.7])
    tau, tau_ext, b = np.array([0.4, -0.2]), np.array([0.1, 0.3]), np.array([0.01, 0.03])
    y = run_block(
        Robot2DOF(),
        x=[*q, *qd],
        inputs={"tau": tau, "tau_ext": tau_ext},
        coriolis=coriolis,
        ext_sign=ext_sign,
        b=list(b),
    )
    M, C = M_np(q, ALPHA_PAPER), C_np(q, qd, ALPHA_PAPER, coriolis)
    expected = np.linalg.solve(M, tau + ext_sign * tau_ext - C @ qd - b * qd)  # eqs. (1)/(2)
    np.testing.assert_allclose(y["qdd"], expected, rtol=1e-9, atol=1e-12)
    assert y["q"] == list(q) and y["qd"] == list(qd)


def test_feedthrough_declared_per_output():
    block = Robot2DOF()
    ft = {o.name: block.feedthrough_of(o) for o in block.outputs}
    assert ft == {"q": (), "qd": (), "qdd": ("tau", "tau_ext")}
    x = [0.3, -1.1, 2.0, 0.7]
    a = run_block(block, x=x, inputs={"tau": [0.0, 0.0]})
    b = run_block(block, x=x, inputs={"tau": [1.0, 0.0]})
    assert a["q"] == b["q"] and a["qd"] == b["qd"] and a["qdd"] != b["qdd"]


def test_slave_sign_balances_equal_torques():
    # eq. (2): tau_s - tau_e; equal torques and rest give no acceleration
    y = run_block(
        Robot2DOF(),
        x=[0.2, 0.9, 0.0, 0.0],
        inputs={"tau": [0.5, -0.3], "tau_ext": [0.5, -0.3]},
        ext_sign=-1.0,
    )
    assert y["qdd"] == pytest.approx([0.0, 0.0], abs=1e-15)


@pytest.mark.parametrize(
    "given, pattern",
    [
        ({"alpha1": 0.0}, "must be positive"),
        ({"alpha1": 0.001, "alpha3": 0.001, "alpha2": 0.01}, "singular"),
        ({"coriolis": "transposed"}, "expected one of 'derived', 'printed'"),
        ({"substeps": 0}, "at least 1"),
        ({"b": [0.1, 0.2, 0.3]}, "expected 2 numbers"),
    ],
)
def test_parameter_validation(given, pattern):
    with pytest.raises(CosimError, match=pattern):
        make_params(Robot2DOF(), **given)
