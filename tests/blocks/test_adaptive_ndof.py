"""The n-DOF adaptive laws (blocks/adaptive_ndof.py): the paper's scenarios reproduced bit for
bit with ``robot: paper2dof``; on a URDF arm the master's Lyapunov function of eq. (13)
(``V = 1/2 s_m^T M s_m + 1/2 dtheta^T Gamma^-1 dtheta``) does not increase and falls as
``-s_m^T K_m s_m``; every engine and master algorithm gives the same bits; bad input is named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.engine.master import Master
from cosim.errors import ScenarioError
from tests.blocks.conftest import engines_agree
from tests.cosim.conftest import scenario
from tests.cosim.test_codegen import same_bits

ROOT = Path(__file__).resolve().parents[2]
HAPTIC = ROOT / "scenarios" / "robots" / "haptic_3dof.urdf"


def run(sc, engine):
    dg = api.validate(sc)
    dg.scenario.solver.engine = engine
    rr, _ = api.simulate(dg, master=Master(dg))
    assert rr.status == "complete", rr.error
    return np.frombuffer(rr.data)


@pytest.mark.parametrize("name", ["printed/proposed.yaml", "proposed.yaml"])
@pytest.mark.parametrize(
    "engine", ["interpreted", pytest.param("compiled", marks=pytest.mark.slow)]
)
def test_paper2dof_is_the_paper_blocks_bit_for_bit(name, engine):
    path = ROOT / "scenarios" / "paper" / name
    ref = run(api.load(path, ["solver.stop=0.05"]), engine)
    sc = api.load(path, ["solver.stop=0.05"])
    sc.blocks["master_ctrl"].type = "adaptive_master_ndof"
    sc.blocks["slave_ctrl"].type = "adaptive_slave_ndof"
    got = run(sc, engine)
    assert same_bits(ref, got)
    assert np.abs(ref).max() > 0.1  # the run moved


MASTER = """
blocks:
  arm:
    type: urdf_robot
    params: {{urdf: {urdf}}}
    initial: {{q: [0.4, 0.2, 0.6], qd: [0.5, -0.3, 0.2]}}
  ctrl:
    type: adaptive_master_ndof
    params: {{robot: {urdf}, K_m: 0.05, Gamma_m: {gamma}, Lambda_m: 2.0, theta_hat0: {th0}}}
  hold: {{type: constant, params: {{n: 3, value: 0.3}}}}
  still: {{type: constant, params: {{n: 3, value: 0.0}}}}
connections:
  - arm.q -> ctrl.q_m
  - arm.qd -> ctrl.qd_m
  - hold.y -> ctrl.q_s
  - still.y -> ctrl.qd_s
  - still.y -> ctrl.qdd_s
  - ctrl.tau_m -> arm.tau
solver: {{step: 0.001, stop: {stop}}}
record: all
"""


def test_master_lyapunov_function_falls_on_a_urdf_arm():
    """Slave held at q_s = 0.3, tau_h = tau_e = 0: (13) is M s' + C s = -K s + Y_mr dtheta,
    (12) cancels the dtheta term in dV/dt, so dV/dt = -s^T K s <= 0 (Property 2, skew)."""
    pin = pytest.importorskip("pinocchio")
    from blocks.urdf.model import load_model
    from blocks.urdf.regressor import model_parameters

    model = load_model(HAPTIC)
    theta = np.array(model_parameters(model))
    th0 = [float(v) for v in 0.5 * theta]
    gamma = 2.0
    sc = scenario(MASTER.format(urdf=HAPTIC, gamma=gamma, th0=th0, stop=1.0))
    res = api.simulate(api.validate(sc))[0]
    assert res.status == "complete"
    cols = res.columns
    data = np.frombuffer(res.data).reshape(-1, len(cols))
    col = {c: i for i, c in enumerate(cols)}

    def sig(name, n):
        return data[:, [col[f"{name}[{k}]"] for k in range(n)]]

    q, s, th = sig("arm.q", 3), sig("ctrl.s_m", 3), sig("ctrl.theta_hat_m", 30)
    pm = pin.buildModelFromUrdf(str(HAPTIC))
    pd = pm.createData()
    V = []
    for qi, si, ti in zip(q, s, th):
        M = pin.crba(pm, pd, qi)
        M = np.triu(M) + np.triu(M, 1).T
        d = ti - theta
        V.append(0.5 * si @ M @ si + 0.5 * d @ d / gamma)
    V = np.array(V)
    dt = 0.001
    loss = -0.05 * 0.5 * ((s[1:] ** 2).sum(1) + (s[:-1] ** 2).sum(1))  # -s^T K s, trapezoid
    kinetic0 = V[0] - 0.5 * np.sum((th[0] - theta) ** 2) / gamma
    assert V[0] - V[-1] > 0.5 * kinetic0  # the s_m part mostly gone
    assert np.all(np.diff(V) <= 1e-12)
    drop, lost = V[-1] - V[0], loss.sum() * dt
    assert abs(drop - lost) < 0.02 * abs(lost)  # V(t) - V(0) = -int s^T K s (RK4 at 1 ms)


SLAVE = """
blocks:
  master:
    type: urdf_robot
    params: {{urdf: {urdf}, external_torque: true}}
    initial: {{q: [0.4, 0.2, 0.6]}}
  slave:
    type: urdf_robot
    params: {{urdf: {urdf}}}
    initial: {{q: [0.3, 0.3, 0.3]}}
  hand: {{type: expression, params: {{expr: ["0.02*sin(t)", "0.01", "-0.01*cos(2*t)"]}}}}
  mctrl: {{type: adaptive_master_ndof, params: {{robot: {urdf}, K_m: 0.002, Gamma_m: 0.01}}}}
  sctrl:
    type: adaptive_slave_ndof
    params: {{robot: {urdf}, K_s: 0.005, K_s_star: 0.001, Gamma_s: 0.01, Lambda: 0.02}}
  deadzone: {{type: deadzone, params: {{n: 3, b_r: 0.005, b_l: -0.005}}}}
  zero: {{type: constant, params: {{n: 3, value: 0.0}}}}  # accelerations not measured
connections:
  - hand.y -> master.tau_ext
  - hand.y -> mctrl.tau_h
  - hand.y -> sctrl.tau_h
  - master.q -> mctrl.q_m
  - master.qd -> mctrl.qd_m
  - slave.q -> mctrl.q_s
  - slave.qd -> mctrl.qd_s
  - zero.y -> mctrl.qdd_s
  - mctrl.tau_m -> master.tau
  - slave.q -> sctrl.q_s
  - slave.qd -> sctrl.qd_s
  - master.q -> sctrl.q_m
  - master.qd -> sctrl.qd_m
  - zero.y -> sctrl.qdd_m
  - sctrl.v -> deadzone.v
  - deadzone.tau -> slave.tau
solver: {{step: 0.001, stop: 0.02, coupling: {coupling}}}
record: all
"""


@pytest.mark.slow
@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_a_urdf_pair_runs_to_the_same_bits_in_every_engine(coupling):
    engines_agree(SLAVE.format(urdf=HAPTIC, coupling=coupling))


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ("{robot: nowhere.urdf}", "no such URDF file"),
        ("{robot: arm.xml}", "expected 'paper2dof' or a .urdf file"),
        ("{robot: ROBOT, K_m: [1, 2]}", r"'K_m': expected 1 or 3 numbers, got 2"),
        ("{robot: ROBOT, theta_hat0: [1, 2]}", r"'theta_hat0': expected 30 numbers"),
        ("{robot: ROBOT, coriolis: printed}", "'coriolis' applies to robot 'paper2dof'"),
        ("{form: niemeyer_slotine}", "'form' applies to a URDF robot"),
    ],
)
def test_bad_parameters_are_named(params, match):
    text = f"""
    blocks:
      c: {{type: adaptive_master_ndof, params: {params.replace("ROBOT", str(HAPTIC))}}}
    solver: {{step: 0.001, stop: 0.01}}
    """
    with pytest.raises(ScenarioError, match=match):
        api.validate(scenario(text))


ADAPTIVE_7DOF = ROOT / "scenarios" / "urdf" / "adaptive_7dof.yaml"


def joint_rmse(sets: list[str]) -> float:
    sc = api.load(ADAPTIVE_7DOF, ["solver.stop=3.0", *sets])
    rr = api.simulate(api.validate(sc))[0]
    assert rr.status == "complete", rr.error
    cols = {c: i for i, c in enumerate(rr.columns)}
    d = np.frombuffer(rr.data).reshape(-1, len(cols))
    e = (
        d[:, [cols[f"master.q[{k}]"] for k in range(7)]]
        - d[:, [cols[f"slave.q[{k}]"] for k in range(7)]]
    )
    return float(np.sqrt((e**2).mean()))


@pytest.mark.slow
def test_adaptation_makes_the_7dof_pair_track():
    """From half the true parameters (gravity half compensated), the adaptation laws (12),
    (21) bring the master-slave joint error down against the same run with them off."""
    adaptive = joint_rmse([])
    frozen = joint_rmse(["master_ctrl.Gamma_m=0.0", "slave_ctrl.Gamma_s=0.0"])
    assert adaptive < 0.1  # rad
    assert adaptive < 0.3 * frozen
