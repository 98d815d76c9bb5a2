"""An FMU from "another tool" in the paper's scenario (examples/foreign_robot/).

The TwoLinkArm FMU is hand-written C built with fmpy's headers only: other variable names,
joint torques in, angles and rates out, no external-torque input, no acceleration output.
Checked here: it builds and passes fmpy's validation; fmpy.simulate_fmu gives the project's
robot2dof FMU's trajectory to rounding (the same RK4); the acceleration it offers through
fmi2GetRealOutputDerivatives is robot2dof's qdd; the dirty derivative that stands in for the
missing acceleration output converges to the true acceleration as T shrinks and lags it by T;
and the swapped scenario (examples/foreign_robot/proposed_foreign.yaml) gives the metrics of
its FMU twin, scenarios/paper/printed/proposed_fmu.yaml.
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim import api

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "foreign_robot"
FOREIGN = EXAMPLE / "proposed_foreign.yaml"
EXACT = EXAMPLE / "proposed_foreign_exact.yaml"  # qdd from fmi2GetRealOutputDerivatives
TWIN = ROOT / "scenarios" / "paper" / "printed" / "proposed_fmu.yaml"
METRICS = ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2")
ALPHA = (0.06256, 0.00289, 0.04194)  # robot2dof's alpha1..3 = TwoLinkArm's arm.J1, J12, J2
PORTS = "{tau: [joint1.tau, joint2.tau], q: [joint1.phi, joint2.phi], qd: [joint1.w, joint2.w]}"


def _build_module():
    spec = importlib.util.spec_from_file_location("foreign_robot_build", EXAMPLE / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def arm_fmu(tmp_path_factory) -> Path:
    """TwoLinkArm.fmu built by the example's own script into a temporary folder."""
    return _build_module().build(tmp_path_factory.mktemp("foreign"))


@pytest.fixture(scope="module")
def robot2dof_fmu() -> Path:
    from fmus.build import build

    return build("robot2dof", fmi_version=2).path


def arm_acceleration(q, qd, tau, alpha=ALPHA):
    """M(q)^-1 (tau - C(q, qd) qd) of the 2-DOF robot (derived Coriolis form), per row:
    the reference the filtered derivative is compared with, written from the equations."""
    a1, a2, a3 = alpha
    g = 0.5 * a2
    s, c = np.sin(q[:, 0] - q[:, 1]), np.cos(q[:, 0] - q[:, 1])
    M = np.empty((len(q), 2, 2))
    M[:, 0, 0], M[:, 1, 1] = a1, a3
    M[:, 0, 1] = M[:, 1, 0] = -g * s
    rhs = np.stack([tau[:, 0] - g * c * qd[:, 1] ** 2, tau[:, 1] + g * c * qd[:, 0] ** 2], 1)
    return np.linalg.solve(M, rhs[:, :, None])[:, :, 0]


# ---- the FMU itself --------------------------------------------------------------------------


def test_the_fmu_builds_and_passes_fmpys_validation(arm_fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(arm_fmu)) == []
    md = read_model_description(str(arm_fmu))
    names = {v.name: v for v in md.modelVariables}
    assert sorted(n for n, v in names.items() if v.causality == "input") == [
        "joint1.tau",
        "joint2.tau",
    ]
    assert sorted(n for n, v in names.items() if v.causality == "output") == [
        "joint1.phi",
        "joint1.w",
        "joint2.phi",
        "joint2.w",
    ]
    assert md.coSimulation.maxOutputDerivativeOrder == 1
    assert md.modelExchange is None


def _torques(stop: float, n: int = 2001):
    t = np.linspace(0.0, stop, n)
    tau1, tau2 = 0.05 * np.sin(3.0 * t) + 0.01, -0.03 * np.cos(5.0 * t)
    return t, tau1, tau2


@pytest.mark.parametrize("substeps", [1, 4])
def test_simulate_fmu_gives_robot2dofs_trajectory_to_rounding(arm_fmu, robot2dof_fmu, substeps):
    """fmpy.simulate_fmu, the referee, runs both FMUs on the same torque signal, start state,
    inertias and damping: the same fixed-step RK4 on the same equations, so the angles and
    rates agree to rounding (bit for bit in practice) over 2000 steps."""
    from fmpy import simulate_fmu

    stop, h = 2.0, 1e-3
    t, tau1, tau2 = _torques(stop)
    common = {"stop_time": stop, "step_size": h, "output_interval": h}
    arm_in = np.array(
        list(zip(t, tau1, tau2)), [("time", "f8"), ("joint1.tau", "f8"), ("joint2.tau", "f8")]
    )
    zero = np.zeros_like(t)
    ref_in = np.array(
        list(zip(t, tau1, tau2, zero, zero)),
        [
            ("time", "f8"),
            ("tau[1]", "f8"),
            ("tau[2]", "f8"),
            ("tau_ext[1]", "f8"),
            ("tau_ext[2]", "f8"),
        ],
    )
    arm = simulate_fmu(
        str(arm_fmu), input=arm_in, **common,
        start_values={"joint1.phi": 0.3, "joint2.phi": -0.4, "joint1.w": 0.2,
                      "arm.J1": 0.07, "joint1.d": 0.01, "joint2.d": 0.02, "nSubSteps": substeps},
    )  # fmt: skip
    ref = simulate_fmu(
        str(robot2dof_fmu), input=ref_in, **common,
        start_values={"q[1]": 0.3, "q[2]": -0.4, "qd[1]": 0.2,
                      "alpha1": 0.07, "b1": 0.01, "b2": 0.02, "substeps": substeps},
    )  # fmt: skip
    assert len(arm) == len(ref) == 2001
    for mine, theirs in (("phi", "q"), ("w", "qd")):
        for j in (1, 2):
            a, b = arm[f"joint{j}.{mine}"], ref[f"{theirs}[{j}]"]
            assert np.ptp(b) > 0.05  # the robot moves
            np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)


def test_output_derivatives_give_robot2dofs_acceleration(arm_fmu, robot2dof_fmu):
    """fmi2GetRealOutputDerivatives of the rates (order 1) is the acceleration at the current
    state and inputs: robot2dof's qdd output after the same steps."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    def open_(path):
        md = read_model_description(str(path))
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=extract(str(path)),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="x",
        )
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        return md, fmu, {v.name: v.valueReference for v in md.modelVariables}

    _, arm, va = open_(arm_fmu)
    _, ref, vr = open_(robot2dof_fmu)
    try:
        for k in range(50):
            tau = [0.05 * np.sin(0.1 * k), -0.02]
            arm.setReal([va["joint1.tau"], va["joint2.tau"]], tau)
            ref.setReal([vr["tau[1]"], vr["tau[2]"]], tau)
            arm.doStep(k * 1e-3, 1e-3)
            ref.doStep(k * 1e-3, 1e-3)
        tau = [0.04, 0.03]
        arm.setReal([va["joint1.tau"], va["joint2.tau"]], tau)
        ref.setReal([vr["tau[1]"], vr["tau[2]"]], tau)
        got = arm.getRealOutputDerivatives(
            [va["joint1.w"], va["joint2.w"], va["joint1.phi"]], [1, 1, 1]
        )
        qdd = ref.getReal([vr["qdd[1]"], vr["qdd[2]"], vr["qd[1]"]])
        assert abs(qdd[0]) > 0.1
        np.testing.assert_allclose(got, qdd, rtol=1e-14, atol=0.0)
    finally:
        for f in (arm, ref):
            f.terminate()
            f.freeInstance()


def test_a_bad_inertia_is_a_clear_error_in_a_diagram(arm_fmu):
    text = f"""
blocks:
  arm: {{type: fmu, params: {{path: "{arm_fmu}", ports: {PORTS},
        parameters: {{arm.J1: 0.0}}}}}}
  tau: {{type: constant, params: {{n: 2, value: 0.0}}}}
connections: [tau.y -> arm.tau]
solver: {{step: 0.001, stop: 0.01}}
"""
    res = api.run(api.loads(text))
    assert res.status == "failed"
    assert "inertia not positive definite" in res.run["error"] and "arm.J1" in res.run["error"]


# ---- the dirty derivative standing in for the acceleration ------------------------------------


def _filtered(arm_fmu, T: float, h: float, stop: float, algorithm: str = "gauss-seidel"):
    """TwoLinkArm driven by 0.05 sin(10 t), -0.03 sin(10 t) N m with s / (T s + 1) on its
    rates, under co-simulation at step h: time, q, qd, tau, filtered and true acceleration."""
    text = f"""
blocks:
  drive: {{type: expression, params: {{expr: ["0.05*sin(10*t)", "-0.03*sin(10*t)"]}}}}
  arm: {{type: fmu, params: {{path: "{arm_fmu}", ports: {PORTS}}},
        initial: {{q: [0.3, -0.2]}}}}
  acc: {{type: first_order, params: {{n: 2, T: {T!r}, mode: derivative}}}}
connections: [drive.y -> arm.tau, arm.qd -> acc.u]
solver: {{step: {h!r}, stop: {stop!r}, coupling: cosimulation, algorithm: {algorithm}}}
"""
    res = api.run(api.loads(text))
    assert res.status == "complete", res.run.get("error")
    q, qd, tau = res.signal("arm.q"), res.signal("arm.qd"), res.signal("drive.y")
    return res.time, res.signal("acc.y"), arm_acceleration(q, qd, tau)


def test_the_filtered_derivative_converges_to_the_acceleration_as_T_shrinks(arm_fmu):
    """At a fixed small step (h = 10 us) the error of s / (T s + 1) applied to the rate is
    T times the jerk (the lag T: here T omega qdd with omega = 10 rad/s) plus the
    co-simulation's h / (2 T) qdd: it halves with T while T >> sqrt(h / (2 omega)) = 0.7 ms,
    and the filtered signal matches the true acceleration delayed by T to second order."""
    h, stop = 1e-5, 0.3
    errs, lagged = [], []
    for T in (8e-3, 4e-3, 2e-3, 1e-3):
        t, y, a = _filtered(arm_fmu, T, h, stop)
        late = t >= 0.1  # the filter's start-up (a few T) is over
        errs.append(np.max(np.abs(y[late] - a[late])))
        shift = round(T / h)  # a(t - T) on the recorded grid
        lagged.append(np.max(np.abs(y[late] - a[np.flatnonzero(late) - shift])))
    scale = np.max(np.abs(a[late]))
    ratios = [errs[i] / errs[i + 1] for i in range(3)]
    assert errs[-1] < 0.02 * scale
    assert all(e1 > e2 for e1, e2 in zip(errs, errs[1:]))
    assert 1.75 < ratios[0] < 2.1 and 1.6 < ratios[1] < 2.1, ratios
    # what is left once the lag T is taken out: (omega T)^2 / 2 and h / (2T) of qdd, small
    assert all(lg < 0.15 * e for lg, e in zip(lagged[:2], errs[:2])), (lagged, errs)


@pytest.mark.parametrize(("algorithm", "sign"), [("gauss-seidel", -1), ("jacobi", 1)])
def test_at_the_papers_step_the_filters_gain_is_off_by_h_over_2T(arm_fmu, algorithm, sign):
    """Under co-simulation the filter integrates the rate held over each step: with
    Gauss-Seidel it sees the FMU's new rate (stepped first), with Jacobi the old one. Its
    low-frequency gain is then (h/T) / (exp(h/T) - 1) ~ 1 - h/(2T), resp.
    (h/T) / (1 - exp(-h/T)) ~ 1 + h/(2T), with the lag T: at h = 1 ms, T = 2 ms, 0.77 and
    1.27 (least squares of the filtered against the true acceleration delayed by T)."""
    h, T = 1e-3, 2e-3
    t, y, a = _filtered(arm_fmu, T, h, 2.0, algorithm)
    late = t >= 0.2
    shift = round(T / h)
    ref = a[np.flatnonzero(late) - shift]
    gain = np.sum(y[late] * ref) / np.sum(ref * ref)
    r = h / T
    expected = r / (np.exp(r) - 1) if sign < 0 else r / (1 - np.exp(-r))
    assert gain == pytest.approx(expected, abs=0.01)


# ---- the swap in the paper's scenario ------------------------------------------------------------


def test_the_swapped_scenario_validates_with_the_foreign_ports(arm_fmu):
    sc = api.load(FOREIGN, [f"slave.path={arm_fmu}"])
    dg = api.validate(sc)
    assert sc.solver.coupling == "cosimulation"
    slave = dg.nodes["slave"]
    assert slave.in_sizes == {"tau": 2} and slave.out_sizes == {"q": 2, "qd": 2}
    # what needed the missing outputs, and gets them from the sum and the filter now
    wires = {(str(c.dst), str(c.src)) for c in sc.connections}
    assert ("slave.tau", "slave_input.y") in wires
    assert ("slave_input.u1", "environment.tau") in wires
    assert ("environment.qdd", "slave_acc.y") in wires
    assert ("master_ctrl.qdd_s", "slave_acc.y") in wires
    # the twin's loop went through both robots' accelerations; the master's side is left
    assert len(dg.loops) == 1


WITHOUT_SLAVE_ACCELERATION = """
extends: {base}
blocks:
  environment: {{params: {{mass_term: none}}}}
  zero_acc: {{type: constant, params: {{n: 2, value: 0.0}}}}
connections:
  - zero_acc.y -> master_ctrl.qdd_s
"""


def test_where_nothing_needs_the_acceleration_the_swap_is_exact(arm_fmu):
    """The port map and the sum in front of the FMU change nothing by themselves: with the
    environment's mass term off and master_ctrl's qdd_s zero (the slave's acceleration used
    nowhere, as in the flagship's reading), the foreign slave and its FMU twin run the same
    20 000 held-input RK4 steps bit for bit (tau_s - tau_e, held over the step, is the twin's
    tau + ext_sign tau_ext). So every difference below comes from the derivative."""
    runs = {}
    for name, base, over in (("twin", TWIN, []), ("foreign", FOREIGN, [f"slave.path={arm_fmu}"])):
        text = WITHOUT_SLAVE_ACCELERATION.format(base=base)
        sc = api.loads(text, base_dir=str(base.parent), overrides=["solver.stop=5.0", *over],
                       allow_extends=[ROOT])  # fmt: skip
        runs[name] = api.run(sc)
        assert runs[name].status == "complete", runs[name].run.get("error")
    tw, fo = runs["twin"], runs["foreign"]
    for sig in ("slave.q", "slave.qd", "master.q", "environment.tau", "operator.tau"):
        assert np.array_equal(tw.signal(sig), fo.signal(sig)), sig
    assert all(tw.metrics[m] == fo.metrics[m] for m in METRICS)


@pytest.fixture(scope="module")
def metrics(arm_fmu):
    over = ["solver.stop=5.0"]
    out = {"twin": api.run(api.load(TWIN, over)).metrics}
    runs = (("foreign", FOREIGN, None), ("no_acceleration", FOREIGN, "1e6"), ("exact", EXACT, None))
    for name, scenario, T in runs:
        extra = [f"slave.path={arm_fmu}"] + ([f"slave_acc.T={T}"] if T else [])
        res = api.run(api.load(scenario, over + extra))
        assert res.status == "complete", res.run.get("error")
        out[name] = res.metrics
    return out


def test_the_fmus_own_output_derivative_gives_the_twins_metrics(metrics):
    """With ``output_derivatives: {qdd: qd}`` the slave's acceleration is the FMU's own
    d(qd)/dt from the torque set at the communication point, the twin's qdd output to
    rounding (test above), inside the same algebraic loop: the metrics are the twin's to the
    loop solver's tolerance (measured: about 1e-8 relative), 100 times closer than the
    filtered derivative's at least."""
    tw, ex, fo = metrics["twin"], metrics["exact"], metrics["foreign"]
    for m in METRICS:
        assert ex[m] == pytest.approx(tw[m], rel=1e-6), (m, ex[m], tw[m])
        assert abs(ex[m] - tw[m]) < abs(fo[m] - tw[m]) / 100, (m, ex[m], fo[m], tw[m])


def test_the_swapped_scenario_gives_the_twins_metrics(metrics):
    """Within 1 % of proposed_fmu.yaml's over the first 5 s. The tolerance: the slave's
    acceleration enters through the environment's mass term and master_ctrl's qdd_s only
    (the rest of the swap is exact, above), and leaving it out moves the metrics by 2 %
    (positions) and 10 % (torques); the filter delivers it with a gain (h/T)/(exp(h/T) - 1)
    = 0.95 and a lag T = 10 ms, so some 5-10 % of that effect remains: 0.1 % (positions)
    and 0.5 % (torques) measured, a factor 2 inside the tolerance."""
    tw, fo = metrics["twin"], metrics["foreign"]
    for m in METRICS:
        assert fo[m] == pytest.approx(tw[m], rel=0.01), (m, fo[m], tw[m])
    assert fo["deadzone_active1"] == tw["deadzone_active1"] == 0.0


def test_without_the_acceleration_the_metrics_move_several_times_more(metrics):
    """The filtered derivative is needed: with it (almost) off (T = 1e6 s: its output is
    qd / 1e6) the metrics are at least 5 times farther from the twin's than with T = 10 ms
    (measured: about 20 times)."""
    tw, fo, no = metrics["twin"], metrics["foreign"], metrics["no_acceleration"]
    for m in METRICS:
        assert abs(no[m] - tw[m]) > 5 * abs(fo[m] - tw[m]), (m, no[m], fo[m], tw[m])


FLAGSHIP_FOREIGN = EXAMPLE / "flagship_foreign.yaml"
FLAGSHIP = ROOT / "scenarios" / "paper" / "proposed.yaml"


@pytest.fixture(scope="module")
def flagship_runs(arm_fmu):
    """5 s of the flagship at h = 0.25 ms: with the foreign slave, and native under both
    couplings."""
    over = ["solver.stop=5.0", "solver.step=0.00025"]
    runs = {
        "foreign": api.run(api.load(FLAGSHIP_FOREIGN, [*over, f"slave.path={arm_fmu}"])),
        "cosimulation": api.run(api.load(FLAGSHIP, [*over, "solver.coupling=cosimulation"])),
        "monolithic": api.run(api.load(FLAGSHIP, over)),
    }
    for name, res in runs.items():
        assert res.status == "complete", (name, res.run.get("error"))
    return runs


def test_in_the_flagship_the_swap_is_the_native_cosimulation_run(flagship_runs):
    """The flagship needs no acceleration, so the swap is a port map and a sum: the foreign
    FMU (its own RK4 of robot2dof's equations, held over the step) gives the native robot
    under ``coupling: cosimulation`` bit for bit, and the dead-zone acts as in the native run."""
    fo, co = flagship_runs["foreign"], flagship_runs["cosimulation"]
    for sig in ("slave.q", "slave.qd", "master.q", "environment.tau", "slave_torque.y"):
        assert np.array_equal(fo.signal(sig), co.signal(sig)), sig
    assert fo.metrics == co.metrics
    assert fo.metrics["deadzone_active1"] > 0.2


def test_in_the_flagship_the_held_fmu_costs_little_at_a_quarter_millisecond(flagship_runs):
    """Against the native flagship joined to the monolithic RK4 at the same h, the held FMU's
    first-order coupling error: position RMSEs within 1 % (measured 0.4 %), the dead-zone's
    active time within 0.02 (absolute)."""
    fo, mo = flagship_runs["foreign"].metrics, flagship_runs["monolithic"].metrics
    for m in ("rmse_q1", "rmse_q2"):
        assert fo[m] == pytest.approx(mo[m], rel=0.01), (m, fo[m], mo[m])
    for m in ("deadzone_active1", "deadzone_active2"):
        assert abs(fo[m] - mo[m]) < 0.02, (m, fo[m], mo[m])
