"""The paper's scenarios (scenarios/paper/): closed-loop properties, step refinement,
reproducible noise, and the FMU plants giving the Python plants' metrics."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim import api

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"
PRINTED = PAPER / "printed"  # the reading closest to the printed text (paper-notes 17)
SCENARIOS = sorted(
    str(p.relative_to(PAPER)) for p in [*PAPER.glob("*.yaml"), *PRINTED.glob("*.yaml")]
)
METRICS = ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2")
ACTIVE = ("deadzone_active1", "deadzone_active2")


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_paper_scenario_validates_with_the_table3_metrics(name):
    if "fmu" in name and shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    sc = api.load(PAPER / name)
    dg = api.validate(sc)
    assert {m.name for m in sc.metrics} >= {*METRICS, *ACTIVE}
    assert sc.solver.step == 1e-3 and sc.solver.stop == 20.0
    # printed: the loop through both controllers' accelerations; the flagship has none
    assert len(dg.loops) == (1 if name.startswith("printed") else 0)


@pytest.fixture(scope="module")
def flagship():
    runs = {n: api.run(PAPER / f"{n}.yaml") for n in ("proposed", "conventional")}
    assert all(r.status == "complete" for r in runs.values())
    return runs


def test_in_the_flagship_the_deadzone_acts_and_the_schemes_differ(flagship):
    """The flagship's reading exists for this: the slave's command leaves the band on both
    joints, under both schemes, and the proposed compensation changes the result: its
    position errors are a fraction of the conventional ones, and so are its torque errors
    once the start-up transient is over (from 1 s on)."""
    p, c = flagship["proposed"].metrics, flagship["conventional"].metrics
    for m in ACTIVE:
        assert p[m] > 0.1 and c[m] > 0.005, (m, p[m], c[m])
    assert p["rmse_q1"] < c["rmse_q1"] / 5 and p["rmse_q2"] < c["rmse_q2"] / 2
    for j in ("1", "2"):
        assert p[f"rmse_tau{j}"] < 0.7 * c[f"rmse_tau{j}"]  # over [1 s, end]
    assert all(p[m] != c[m] for m in METRICS)


def test_in_the_printed_reading_the_deadzone_never_acts():
    """Why the flagship is not the printed reading: the slave's command stays inside the
    band, and without noise the two schemes give the same metrics to 4 digits."""
    over = ["solver.stop=5.0"]
    p = api.run(api.load(PRINTED / "proposed.yaml", over)).metrics
    c = api.run(api.load(PRINTED / "conventional.yaml", over)).metrics
    assert all(p[m] == 0.0 == c[m] for m in ACTIVE)
    assert all(p[m] == pytest.approx(c[m], rel=1e-4) for m in METRICS)


def with_lyapunov(stop: float):
    text = f"""\
extends: {PRINTED / "proposed.yaml"}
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


def paper_metrics(path: Path, h: float, coupling: str) -> np.ndarray:
    """The four metrics of a 4 s run at step ``h`` recorded on a 4 ms grid (a metric over
    samples carries an O(h) quadrature term of its own when the grid refines with h)."""
    res = api.run(
        api.load(
            path,
            [
                f"solver.step={h}",
                "solver.stop=4.0",
                f"solver.coupling={coupling}",
                f"solver.record_every={round(0.004 / h)}",
            ],
        )
    )
    assert res.status == "complete", res.run["error"]
    return np.array([res.metrics[m] for m in METRICS])


@pytest.mark.parametrize(
    ("coupling", "low", "high"), [("monolithic", 3.5, 4.6), ("cosimulation", 0.8, 1.3)]
)
def test_the_paper_metrics_converge_at_the_couplings_order(coupling, low, high):
    """The printed reading (its algebraic loop solved at every stage under monolithic):
    fourth order against a run at 0.125 ms, first order under cosimulation, in the largest
    relative error of the four (docs/paper-notes.md, section 16, has the table)."""
    path = PRINTED / "proposed.yaml"
    ref = paper_metrics(path, 1.25e-4, "monolithic")
    errs = [
        np.max(np.abs(paper_metrics(path, h, coupling) - ref) / ref) for h in (0.004, 0.002, 0.001)
    ]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > low) & (orders < high)), (errs, orders)


def test_the_flagship_needs_the_monolithic_coupling_at_1_ms():
    """Its stiff start (the springs' 500-1500 N m at t = 0 on the robots with the hand's and
    the environment's masses) diverges under the first-order coupling at 1 ms; monolithic
    runs it, and agrees with a run at a quarter of the step to 1e-4."""
    over = ["solver.stop=2.0"]
    co = api.run(api.load(PAPER / "proposed.yaml", [*over, "solver.coupling=cosimulation"]))
    assert co.status == "failed" and "non-finite" in co.run["error"]
    a = api.run(api.load(PAPER / "proposed.yaml", [*over, "solver.record_every=4"]))
    b = api.run(
        api.load(PAPER / "proposed.yaml", [*over, "solver.step=0.00025", "solver.record_every=16"])
    )
    for m in ("rmse_q1", "rmse_q2", "rmse_tau1_all", "rmse_tau2_all"):  # the whole run
        assert a.metrics[m] == pytest.approx(b.metrics[m], rel=1e-4), m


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
    py = api.run(api.load(PRINTED / f"{name}.yaml", [*over, "solver.coupling=cosimulation"]))
    fmu = api.run(api.load(PRINTED / f"{name}_fmu.yaml", over))
    assert py.status == fmu.status == "complete"
    assert py.run["coupling"] == fmu.run["coupling"] == "cosimulation"
    for m in METRICS:
        assert fmu.metrics[m] == pytest.approx(py.metrics[m], rel=1e-6)


def test_printed_adaptation_regressor_needs_the_master_acceleration_wired():
    from cosim.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"input 'master_ctrl.qdd_m' .* not connected"):
        api.validate(api.load(PRINTED / "proposed.yaml", ["master_ctrl.adaptation_regressor=Y_m"]))
