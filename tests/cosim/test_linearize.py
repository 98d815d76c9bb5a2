"""Linearization of wired diagrams against analytic state-space models and hand-derived
Jacobians."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from blocks.robot import ALPHA_PAPER, mass_matrix
from cosim import api
from cosim.analysis.linearize import LinearizationError
from tests.cosim.conftest import scenario

M, B, K = 1.0, 0.4, 2.0  # plant
KP, KD, TF = 6.0, 1.5, 0.05  # PD with filtered derivative

MSD_PD = f"""\
blocks:
  plant: {{type: mass_spring_damper, params: {{m: {M}, b: {B}, k: {K}}}, initial: {{q: 0.3}}}}
  pd: {{type: pd_controller, params: {{Kp: {KP}, Kd: {KD}, Tf: {TF}}}}}
  ref: {{type: expression, params: {{expr: "sin(t)"}}}}
connections: [ref.y -> pd.r, plant.q -> pd.q, pd.f -> plant.f]
solver: {{step: 0.01, stop: 1.0}}
"""


def msd_pd_analytic():
    """x = [q, qd, z]: e = r - q, f = Kp e + Kd (e - z)/Tf, Tf z' = e - z,
    m q'' = f - b qd - k q."""
    kf = KP + KD / TF
    A = [
        [0.0, 1.0, 0.0],
        [(-kf - K) / M, -B / M, -KD / TF / M],
        [-1.0 / TF, 0.0, -1.0 / TF],
    ]
    Bm = [[0.0], [kf / M], [1.0 / TF]]
    C = [[1.0, 0.0, 0.0], [-kf, 0.0, -KD / TF]]
    D = [[0.0], [kf]]
    return control.ss(A, Bm, C, D)


def freqresp(sys, freqs):
    return np.array([sys(2j * math.pi * f) for f in freqs])


def test_a_linear_diagram_gives_its_analytic_state_space_model():
    lin = api.linearize(scenario(MSD_PD), inputs=["ref.y"], outputs=["plant.q", "pd.f"])
    assert lin.inputs == ["ref.y[0]"] and lin.outputs == ["plant.q[0]", "pd.f[0]"]
    assert lin.states == ["plant.q[0]", "plant.qd[0]", "pd.z[0]"]
    want = msd_pd_analytic()
    for got, exp in ((lin.A, want.A), (lin.B, want.B), (lin.C, want.C), (lin.D, want.D)):
        assert np.allclose(got, exp, rtol=1e-9, atol=1e-9)
    freqs = np.logspace(-2, 2, 30)
    g = lin.frequency_response(freqs)
    assert np.allclose(np.moveaxis(g, 2, 0), freqresp(want, freqs), rtol=1e-9, atol=1e-12)
    sys = lin.system()  # python-control, with the signal names
    assert list(sys.input_labels) == ["ref:y[0]"] and sys.nstates == 3


def test_an_algebraic_loop_is_closed_exactly_and_a_delayed_wire_counts_as_direct():
    loop = """\
blocks:
  c: {type: constant, params: {value: 1.0}}
  s: {type: sum, params: {signs: "++"}}
  g: {type: gain, params: {k: 0.25}}
connections: [c.y -> s.u0, s.y -> g.u, DELAYED]
solver: {step: 1.0, stop: 5.0, loops: {mode: iterate}}
"""
    for wire in ("g.y -> s.u1", "{from: g.y, to: s.u1, delayed: true}"):
        lin = api.linearize(
            scenario(loop.replace("DELAYED", wire)), inputs=["c.y"], outputs=["s.y", "g.y"]
        )
        assert lin.A.shape == (0, 0)
        assert np.allclose(lin.D, [[1 / 0.75], [0.25 / 0.75]], rtol=1e-9, atol=0)


def test_an_input_port_takes_a_perturbation_that_one_block_alone_sees():
    text = MSD_PD.replace("plant.q -> pd.q", "plant.q -> pd.q, plant.q -> mon.u").replace(
        "blocks:\n", "blocks:\n  mon: {type: gain, params: {k: 1.0}}\n"
    )
    lin = api.linearize(scenario(text), inputs=["pd.q"], outputs=["pd.f", "mon.y"])
    # a measurement disturbance on pd.q: at DC, f = -Kp dq / (1 + Kp/k) (the loop), and mon
    # sees the plant's response to it
    g0 = lin.frequency_response([0.0])[:, 0, 0].real
    assert g0[0] == pytest.approx(-KP / (1 + KP / K), rel=1e-9)
    assert g0[1] == pytest.approx(g0[0] / K, rel=1e-9)


def robot_jacobian(q, qd, tau, alpha, b):
    """df/dx of M(q) q'' + C(q, qd) qd + b qd = tau (derived C), by hand."""
    g = 0.5 * alpha[1]
    d = q[0] - q[1]
    s, c = math.sin(d), math.cos(d)
    Mq = np.array(mass_matrix(q, alpha))
    Mi = np.linalg.inv(Mq)
    rhs = np.array(
        [tau[0] - g * c * qd[1] ** 2 - b[0] * qd[0], tau[1] + g * c * qd[0] ** 2 - b[1] * qd[1]]
    )
    dM_dq1 = np.array([[0.0, -g * c], [-g * c, 0.0]])  # dM/dq2 = -dM/dq1
    drhs_dq1 = np.array([g * s * qd[1] ** 2, -g * s * qd[0] ** 2])  # drhs/dq2 = -drhs/dq1
    dqdd_dq1 = -Mi @ dM_dq1 @ Mi @ rhs + Mi @ drhs_dq1
    dqdd_dq = np.column_stack([dqdd_dq1, -dqdd_dq1])
    drhs_dqd = -np.array([[b[0], 2 * g * c * qd[1]], [-2 * g * c * qd[0], b[1]]])
    A = np.zeros((4, 4))
    A[0:2, 2:4] = np.eye(2)
    A[2:4, 0:2] = dqdd_dq
    A[2:4, 2:4] = Mi @ drhs_dqd
    Bm = np.zeros((4, 2))
    Bm[2:4, :] = Mi
    return A, Bm


def test_the_nonlinear_robot_about_a_point_matches_the_hand_derived_jacobian():
    q, qd, tau, b = [0.7, -0.4], [1.3, -0.8], [0.05, -0.02], [0.01, 0.02]
    text = f"""\
blocks:
  tau: {{type: expression, params: {{expr: ["{tau[0]}", "{tau[1]}"]}}}}
  robot: {{type: robot2dof, params: {{b: {b}}}, initial: {{q: {q}, qd: {qd}}}}}
connections: [tau.y -> robot.tau]
solver: {{step: 0.001, stop: 0.1}}
"""
    lin = api.linearize(scenario(text), inputs=["tau.y"], outputs=["robot.q", "robot.qd"])
    A, Bm = robot_jacobian(q, qd, tau, ALPHA_PAPER, b)
    assert np.allclose(lin.A, A, rtol=1e-7, atol=1e-8)
    assert np.allclose(lin.B, Bm, rtol=1e-7, atol=1e-8)
    assert np.allclose(lin.C, np.eye(4), rtol=0, atol=1e-10) and not lin.D.any()


def test_the_operating_point_can_be_moved():
    text = """\
blocks:
  tau: {type: constant, params: {n: 2, value: [0, 0]}}
  robot: {type: robot2dof}
connections: [tau.y -> robot.tau]
solver: {step: 0.001, stop: 0.1}
"""
    q = [0.2, 1.1]
    lin = api.linearize(
        scenario(text), inputs=["tau.y"], outputs=["robot.qd"], initial={"robot": {"q": q}}
    )
    assert np.allclose(lin.B[2:4], np.linalg.inv(np.array(mass_matrix(q, ALPHA_PAPER))))


@pytest.mark.parametrize(
    "inputs, outputs, pattern",
    [
        (["nope.y"], ["plant.q"], "no block 'nope'"),
        (["ref.z"], ["plant.q"], "has no port 'z'"),
        (["ref.y"], ["pd.r"], "no port 'r' among its outputs"),
        (["ref.y[3]"], ["plant.q"], "has 1 element"),
        (["ref"], ["plant.q"], "is not a signal"),
    ],
)
def test_bad_signals_are_clear_errors(inputs, outputs, pattern):
    with pytest.raises(LinearizationError, match=pattern):
        api.linearize(scenario(MSD_PD), inputs=inputs, outputs=outputs)


def test_sampled_blocks_are_refused_with_the_reason():
    text = MSD_PD.replace("ref.y -> pd.r", "ref.y -> n.u, n.y -> pd.r").replace(
        "blocks:\n", "blocks:\n  n: {type: noise, params: {n: 1, sigma: [0.1]}}\n"
    )
    with pytest.raises(LinearizationError, match=r"block 'n' \(noise\) is sampled"):
        api.linearize(scenario(text), inputs=["ref.y"], outputs=["plant.q"])


STIFF_LOOP = """\
blocks:
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 0.4, k: 2.0}}
  s: {type: sum, params: {signs: "+-"}}
  stiff: {type: gain, params: {k: STIFF}}
  soft: {type: gain, params: {k: SOFT}}
  neg: {type: gain, params: {k: -1.0}}
connections: [plant.q -> s.u0, soft.y -> s.u1, s.y -> stiff.u, stiff.y -> soft.u,
              stiff.y -> neg.u, neg.y -> plant.f]
solver: {step: 0.001, stop: 1.0, loops: {mode: iterate}}
"""


def stiff_loop(K: float, eps: float):
    return scenario(STIFF_LOOP.replace("STIFF", repr(K)).replace("SOFT", repr(eps)))


@pytest.mark.parametrize("K", [1e3, 1e9, 1e13])
def test_a_stiff_but_well_posed_algebraic_loop_linearizes_exactly(K):
    """f = K (q - eps f), closed: f = K q / (1 + K eps), the plant m q'' = -f - b q' - k q. With
    K eps = 10 the loop is well posed for every K, but I - M D holds K and eps = 10 / K in
    one matrix (unscaled condition number ~K^2): the test for a singular loop must not see
    the scaling of a stiff gain. About rest (f = 0, so the central differences are exact)."""
    eps = 10.0 / K
    lin = api.linearize(stiff_loop(K, eps), inputs=[], outputs=["stiff.y"])
    kc = K / (1.0 + K * eps)
    assert np.allclose(lin.A, [[0.0, 1.0], [-2.0 - kc, -0.4]], rtol=1e-8, atol=0)
    assert np.allclose(lin.C, [[kc, 0.0]], rtol=1e-8, atol=0)


def test_a_singular_algebraic_loop_is_still_refused_whatever_its_scale():
    # K eps = -1: f = K q - f (K eps) has no unique solution (1 + K eps = 0), at any K
    for K in (2.0**4, 2.0**30):
        with pytest.raises(LinearizationError, match="no unique linear solution"):
            api.linearize(stiff_loop(K, -1.0 / K), inputs=[], outputs=["stiff.y"])


def test_equilibration_leaves_a_singular_matrix_singular_and_scales_out_diagonal_factors():
    from cosim.analysis.linearize import equilibrate, solve_equilibrated

    rng = np.random.default_rng(3)
    A = rng.normal(size=(5, 5))
    L, R = np.diag(10.0 ** rng.uniform(-8, 8, 5)), np.diag(10.0 ** rng.uniform(-8, 8, 5))
    bad = L @ A @ R  # cond ~1e30, yet as well posed as A
    r, c = equilibrate(bad)
    scaled = bad * r[:, None] * c[None, :]
    assert np.all(np.isin(np.log2(r), np.arange(-200, 201)))  # powers of 2: no rounding
    assert np.linalg.cond(scaled) < 10 * np.linalg.cond(A)
    B = rng.normal(size=(5, 2))
    exact = np.linalg.solve(R, np.linalg.solve(A, np.linalg.solve(L, B)))  # R^-1 A^-1 L^-1 B
    assert np.allclose(solve_equilibrated(bad, B), exact, rtol=1e-10, atol=0)
    sing = bad.copy()
    sing[4] = sing[0] * 1e6 + sing[1] * 3e-4  # rank 4
    with pytest.raises(np.linalg.LinAlgError):
        solve_equilibrated(sing, B)
