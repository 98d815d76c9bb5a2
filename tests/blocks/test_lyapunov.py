"""The Lyapunov function candidate of eq. (27)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks.lyapunov import Lyapunov, lyapunov_terms
from cosim.testing import run_block

ALPHA = np.array([0.06256, 0.00289, 0.04194])


def M_np(q, th):
    m12 = -0.5 * th[1] * math.sin(q[0] - q[1])
    return np.array([[th[0], m12], [m12, th[2]]])


SIG = {
    "s_m": np.array([0.3, -0.2]),
    "q_m": np.array([0.5, 1.5]),
    "theta_hat_m": np.array([0.03128, 0.001445, 0.02097]),
    "s_eps": np.array([0.0, 0.15]),
    "q_s": np.array([1.0, 1.0]),
    "theta_hat_s": np.array([0.06, 0.003, 0.04]),
    "phi_hat": np.array([2.0]),
}
P = {
    "m": 0.8,
    "Gamma_m": [0.1, 0.2, 0.3],
    "Gamma_s": [10.0, 5.0, 1.0],
    "eta": 5.0,
    "C2": 2.0,
    "C3": 1.5,
}


def hand():
    m = P["m"]
    dth_m = SIG["theta_hat_m"] - ALPHA
    dth_s = SIG["theta_hat_s"] - ALPHA / m
    dphi = SIG["phi_hat"][0] - 1 / m
    V_m = (
        0.5
        * P["C3"]
        / P["C2"]
        * (
            SIG["s_m"] @ M_np(SIG["q_m"], ALPHA) @ SIG["s_m"]
            + dth_m @ np.diag(1 / np.array(P["Gamma_m"])) @ dth_m
        )
    )
    V_s = 0.5 * (
        SIG["s_eps"] @ M_np(SIG["q_s"], ALPHA) @ SIG["s_eps"] / m
        + dth_s @ np.diag(1 / np.array(P["Gamma_s"])) @ dth_s
        + dphi**2 / P["eta"]
    )
    return V_m, V_s


def test_block_against_hand_computation():
    y = run_block(Lyapunov(), inputs=SIG, **P)
    V_m, V_s = hand()
    assert y["V_m"][0] == pytest.approx(V_m, rel=1e-12)
    assert y["V_s"][0] == pytest.approx(V_s, rel=1e-12)
    assert y["V"][0] == pytest.approx(V_m + V_s, rel=1e-12)


def test_zero_at_the_true_parameters_and_zero_errors():
    m = 0.8
    V_m, V_s = lyapunov_terms(
        s_m=(0.0, 0.0),
        q_m=(0.3, 0.1),
        theta_hat_m=ALPHA,
        s_eps=(0.0, 0.0),
        q_s=(0.2, 0.9),
        theta_hat_s=ALPHA / m,
        phi_hat=1 / m,
        m=m,
    )
    assert V_m == pytest.approx(0.0, abs=1e-18) and V_s == pytest.approx(0.0, abs=1e-18)


def test_positive_away_from_the_equilibrium():
    rng = np.random.default_rng(5)
    for _ in range(50):
        V_m, V_s = lyapunov_terms(
            s_m=rng.normal(size=2),
            q_m=rng.normal(size=2),
            theta_hat_m=ALPHA + rng.normal(scale=0.01, size=3),
            s_eps=rng.normal(size=2),
            q_s=rng.normal(size=2),
            theta_hat_s=ALPHA + rng.normal(scale=0.01, size=3),
            phi_hat=rng.normal(),
        )
        assert V_m > 0.0 and V_s > 0.0
