"""The paper's scenarios (scenarios/paper/): closed-loop properties, step refinement,
reproducible noise, and the FMU plants giving the Python plants' metrics."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim import api

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"
SCENARIOS = sorted(p.name for p in PAPER.glob("*.yaml"))
METRICS = ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2")


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_paper_scenario_validates_with_the_table3_metrics(name):
    if "fmu" in name and shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    sc = api.load(PAPER / name)
    dg = api.validate(sc)
    assert {m.name for m in sc.metrics} >= set(METRICS)
    assert sc.solver.step == 1e-3 and sc.solver.stop == 20.0
    assert len(dg.loops) == 1  # the loop through both controllers' accelerations


def with_lyapunov(stop: float):
    text = f"""\
extends: {PAPER / "proposed.yaml"}
blocks:
  V: {{type: lyapunov}}
connections:
  - master_ctrl.s_m -> V.s_m
  - master.q -> V.q_m
  - master_ctrl.theta_hat_m -> V.theta_hat_m
  - slave_ctrl.s_eps -> V.s_eps
  - slave.q -> V.q_s
  - slave_ctrl.theta_hat_s -> V.theta_hat_s
  - slave_ctrl.phi_hat -> V.phi_hat
"""
    return api.run(api.loads(text, overrides=[f"solver.stop={stop}"]))


@pytest.fixture(scope="module")
def lyap_run():
    res = with_lyapunov(20.0)
    assert res.status == "complete", res.run["error"]
    return res


def test_master_part_of_V_follows_its_energy_balance(lyap_run):
    """d/dt V_m = C3/C2 (-s_m' K_m s_m + C2 s_m' (tau_h - tau_e)) along the run (from (13));
    the integral of the right side equals the change of V_m to the integrator's accuracy."""
    res = lyap_run
    t, Vm = res.time, res["V.V_m[0]"]
    s = res.signal("master_ctrl.s_m")
    dtau = res.signal("operator.tau") - res.signal("environment.tau")
    rate = -0.01 * np.sum(s * s, axis=1) + np.sum(s * dtau, axis=1)  # K_m = 0.01, C2 = C3 = 1
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    change = Vm - Vm[0]
    assert abs(change[-1]) > 1e-3  # V_m really changes
    assert np.max(np.abs(change - integral)) < 1e-3 * abs(change[-1])
    # here the dissipation wins over the force-channel work: V_m never increases
    assert np.max(np.diff(Vm)) < 1e-9


def test_total_V_is_not_monotone_with_table2_gains(lyap_run):
    """What does not hold: V of (27) increases at times. The proof needs
    eig_min(K_s eps + K_s*) >= alpha/m + beta/2m, which Table 2's gains miss with a +-15
    dead-zone (11 < 15; docs/paper-notes.md), and it drops the force-channel terms."""
    V = lyap_run["V.V[0]"]
    dV = np.diff(V)
    assert np.max(dV) > 1e-7 and np.mean(dV > 1e-12) > 0.05
    assert V[-1] < V[0] * 1.05  # but it stays bounded near its start


def test_position_error_converges(lyap_run):
    """Theorem 1 (ii): Delta q_m = q_m - q_s -> 0. Its envelope shrinks window by window and
    after 18 s it is below 3 % of its start (slowly: K_m = 0.01 and the slave's v stays inside
    the dead band, see docs/paper-notes.md)."""
    res = lyap_run
    t = res.time
    dq = np.max(np.abs(res.signal("master.q") - res.signal("slave.q")), axis=1)
    assert dq[0] == pytest.approx(0.5)
    env = [np.max(dq[(t >= a) & (t < a + 5.0)]) for a in (0.0, 5.0, 10.0, 15.0)]
    assert all(later < earlier for earlier, later in zip(env, env[1:])), env
    assert np.max(dq[t > 18.0]) < 0.03 * dq[0]


def test_metrics_converge_as_the_step_shrinks():
    vals = []
    for h in (0.002, 0.001, 0.0005):
        res = api.run(api.load(PAPER / "proposed.yaml", [f"solver.step={h}", "solver.stop=4.0"]))
        assert res.status == "complete", res.run["error"]
        vals.append(np.array([res.metrics[m] for m in METRICS]))
    d1 = np.max(np.abs(vals[0] - vals[1]))
    d2 = np.max(np.abs(vals[1] - vals[2]))
    assert d2 < 0.7 * d1  # converging (first order: d1/d2 ~ 2)
    assert d2 < 1e-3 * np.max(np.abs(vals[2]))


def test_noise_runs_reproducible_for_a_fixed_seed():
    over = ["solver.stop=1.0"]
    a = api.run(api.load(PAPER / "proposed_noise.yaml", over))
    b = api.run(api.load(PAPER / "proposed_noise.yaml", over))
    c = api.run(api.load(PAPER / "proposed_noise.yaml", [*over, "tau_h_sensor.seed=99"]))
    assert np.array_equal(a.data, b.data)
    assert not np.array_equal(a["tau_h_sensor.y[0]"], c["tau_h_sensor.y[0]"])
    assert a.metrics == b.metrics != c.metrics


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("name", ["proposed", "conventional"])
def test_fmu_plants_give_the_python_plants_metrics(name):
    """Under the same coupling: an FMU is co-simulated (auto), the native twin as well."""
    over = ["solver.stop=5.0"]
    py = api.run(api.load(PAPER / f"{name}.yaml", [*over, "solver.coupling=cosimulation"]))
    fmu = api.run(api.load(PAPER / f"{name}_fmu.yaml", over))
    assert py.status == fmu.status == "complete"
    assert py.run["coupling"] == fmu.run["coupling"] == "cosimulation"
    for m in METRICS:
        assert fmu.metrics[m] == pytest.approx(py.metrics[m], rel=1e-6)


def test_printed_adaptation_regressor_needs_the_master_acceleration_wired():
    from cosim.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"input 'master_ctrl.qdd_m' .* not connected"):
        api.validate(api.load(PAPER / "proposed.yaml", ["master_ctrl.adaptation_regressor=Y_m"]))
