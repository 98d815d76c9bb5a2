"""The Slotine-Li regressor of a URDF arm (blocks/urdf/regressor.py) against pinocchio's inverse
dynamics and torque regressor, the skew-symmetry of ``Mdot - 2C``, Christoffel's ``C``, and the
paper's own 2-DOF regressor (blocks/robot.py) under the change to the paper's coordinates."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from blocks.robot import ALPHA_PAPER, Y_mr
from blocks.urdf import regressor as R
from blocks.urdf.model import load_model
from tests.blocks.urdf_arms import pin_config, tree_arm

pin = pytest.importorskip("pinocchio")

ROOT = Path(__file__).resolve().parents[2]
PAPER_URDF = ROOT / "scenarios" / "robots" / "paper_2dof.urdf"
# pinocchio's dynamic parameters order the inertia xx, xy, yy, xz, yz, zz; ours xx, xy, xz, ...
PIN_ORDER = [0, 1, 2, 3, 4, 5, 7, 6, 8, 9]


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    path = tree_arm(tmp_path_factory.mktemp("urdf"))
    pm = pin.buildModelFromUrdf(str(path))
    return load_model(path), pm, pm.createData()


def states(n, k=4, seed=3):
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(4, n)) for _ in range(k)]


def test_parameters_and_regressor_equal_pinocchios(arm):
    model, pm, pd = arm
    cols = np.concatenate([np.array(PIN_ORDER) + 10 * i for i in range(model.n)])
    theta_pin = np.concatenate([pm.inertias[i].toDynamicParameters() for i in range(1, pm.njoints)])
    theta = np.array(R.model_parameters(model))
    assert np.allclose(theta, theta_pin[cols], rtol=0, atol=1e-14)
    for q, qd, qdd, _ in states(model.n):
        Y = np.array(R.regressor(model, q, qd, qd, qdd))  # qd_r = qd, qdd_r = qdd
        tau = pin.rnea(pm, pd, pin_config(pm, q), qd, qdd)
        assert np.allclose(Y @ theta, tau, rtol=0, atol=1e-12)
        assert np.allclose(R.regressor_times(model, q, qd, qd, qdd, theta), tau, rtol=0, atol=1e-12)
        Yp = pin.computeJointTorqueRegressor(pm, pd, pin_config(pm, q), qd, qdd)
        assert np.allclose(Y, Yp[:, cols], rtol=0, atol=1e-12)


@pytest.mark.parametrize("form", R.FORMS)
def test_the_three_ways_agree_with_a_reference_velocity(arm, form):
    model, _, _ = arm
    theta = np.array(R.model_parameters(model))
    for q, qd, qd_r, qdd_r in states(model.n, seed=5):
        Y = np.array(R.regressor(model, q, qd, qd_r, qdd_r, form=form))
        tau = R.regressor_times(model, q, qd, qd_r, qdd_r, theta, form=form)
        assert np.allclose(Y @ theta, tau, rtol=0, atol=1e-12)
        s = qd - 2.0 * qdd_r
        Yts = R.regressor_transpose_times(model, q, qd, qd_r, qdd_r, s, form=form)
        assert np.allclose(Y.T @ s, Yts, rtol=0, atol=1e-12)


def mass_matrix(pm, pd, q):
    M = pin.crba(pm, pd, pin_config(pm, q))
    return np.triu(M) + np.triu(M, 1).T


def coriolis(model, q, qd, form):
    """C(q, qd) implied by the reference-velocity form: column k is Y(q, qd, e_k, 0) theta - g."""
    theta = R.model_parameters(model)
    z = np.zeros(model.n)
    g = np.array(R.regressor_times(model, q, qd, z, z, theta, form=form))
    E = np.eye(model.n)
    cols = [np.array(R.regressor_times(model, q, qd, e, z, theta, form=form)) - g for e in E]
    return np.column_stack(cols)


def christoffel(pm, pd, q, qd, h=1e-6):
    """Christoffel C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k, dM numerically."""
    n = len(q)
    dM = [
        (mass_matrix(pm, pd, q + h * e) - mass_matrix(pm, pd, q - h * e)) / (2 * h)
        for e in np.eye(n)
    ]
    C = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            C[i, j] = sum(0.5 * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * qd[k] for k in range(n))
    return C


@pytest.mark.parametrize("form", R.FORMS)
def test_mdot_minus_2c_is_skew_and_christoffel_is_christoffels(arm, form):
    model, pm, pd = arm
    for q, qd, _, _ in states(model.n, k=3, seed=7):
        h = 1e-6
        Mdot = (mass_matrix(pm, pd, q + h * qd) - mass_matrix(pm, pd, q - h * qd)) / (2 * h)
        C = coriolis(model, q, qd, form)
        N = Mdot - 2.0 * C
        assert np.abs(N + N.T).max() < 1e-7 * max(1.0, np.abs(N).max())  # Property 2
        # C qd: the same centrifugal and Coriolis torques in both forms (pinocchio's)
        assert np.allclose(
            C @ qd,
            pin.nle(pm, pd, pin_config(pm, q), qd)
            - pin.computeGeneralizedGravity(pm, pd, pin_config(pm, q)),
            atol=1e-12,
        )
        gap = np.abs(C - christoffel(pm, pd, q, qd)).max()
        if form == "christoffel":
            assert gap < 1e-7
        else:  # skew too, but not Christoffel's C (the tree arm tells them apart)
            assert gap > 1e-3


def test_on_the_papers_arm_it_is_the_papers_regressor():
    """The URDF's joints are relative (q_rel = T q, T = [[1, 0], [-1, 1]]), the paper's angles
    absolute; torques map as tau = T^T tau_rel. Then T^T Y_urdf theta = Y_mr alpha and
    column by column: alpha1 <- I_zz of link 1 (and m of link 2, times l1^2), alpha2 <- m c_y of
    link 2 (times -2 l1), alpha3 <- I_zz of link 2."""
    model = load_model(PAPER_URDF)
    theta = np.array(R.model_parameters(model))
    l1 = model.bodies[1].origin[1][0]
    T = np.array([[1.0, 0.0], [-1.0, 1.0]])
    for q, qd, qd_r, qdd_r in states(2, k=4, seed=11):
        Yu = np.array(R.regressor(model, T @ q, T @ qd, T @ qd_r, T @ qdd_r))
        TY = T.T @ Yu
        Yp = np.array(Y_mr(q, qd, qd_r, qdd_r, "derived"))
        assert np.allclose(TY @ theta, Yp @ np.array(ALPHA_PAPER), rtol=0, atol=1e-12)
        assert np.allclose(TY[:, 9], Yp[:, 0], atol=1e-13)  # I_zz,1 -> alpha1
        assert np.allclose(TY[:, 10], l1**2 * Yp[:, 0], atol=1e-13)  # m_2 -> l1^2 alpha1
        assert np.allclose(TY[:, 12], -2.0 * l1 * Yp[:, 1], atol=1e-13)  # m c_y,2 -> alpha2
        assert np.allclose(TY[:, 19], Yp[:, 2], atol=1e-13)  # I_zz,2 -> alpha3


def test_it_agrees_with_the_robots_own_reference_dynamics(arm):
    """Y theta with a reference velocity equals blocks/urdf/dynamics.rnea_reference (the
    robot block's own Slotine-Li form, written apart from the regressor)."""
    from blocks.urdf.dynamics import rnea_reference

    model, _, _ = arm
    theta = R.model_parameters(model)
    for q, qd, qd_r, qdd_r in states(model.n, seed=13):
        Y = np.array(R.regressor(model, q, qd, qd_r, qdd_r))
        ref = rnea_reference(model, list(q), list(qd), list(qd_r), list(qdd_r))
        assert np.allclose(Y @ theta, ref, rtol=0, atol=1e-12)
