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
