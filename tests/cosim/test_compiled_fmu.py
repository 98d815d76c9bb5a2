"""FMU blocks in the C engine (cosim.compiled.fmu_code): the generated C calls the FMUs' FMI
functions and gives the interpreter's results bit for bit, its failures as the same FMUError
with the rows computed so far; fmpy's own simulate_fmu and the analytic solution referee."""

from __future__ import annotations

import copy
import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.compiled import fmu_code
from cosim.engine.master import Master
from cosim.fmi.handle import FMUHandle
from fmus.build import build_fmu
from tests.cosim.conftest import scenario

ROOT = Path(__file__).resolve().parents[2]
PRINTED = ROOT / "scenarios" / "paper" / "printed"
ENGINES = ("interpreted", "python", "compiled")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


def run_engines(make_sc, progress=None):
    """{engine: (master, RunResult)} of a fresh scenario per engine."""
    out = {}
    for engine in ENGINES:
        dg = api.validate(make_sc())
        dg.scenario.solver.engine = engine
        m = Master(dg)
        rr, _ = api.simulate(dg, master=m, progress=progress)
        out[engine] = (m, rr)
    return out


def assert_same_runs(runs) -> None:
    """Every engine: the interpreter's status, error, steps, loop statistics and samples (the
    bits of every float); the compiled engine ran in C."""
    ri = runs["interpreted"][1]
    a = np.frombuffer(ri.data).view(np.int64)
    for engine in ("python", "compiled"):
        r = runs[engine][1]
        assert (r.status, r.error, r.steps) == (ri.status, ri.error, ri.steps), engine
        assert r.loop_stats == ri.loop_stats
        b = np.frombuffer(r.data).view(np.int64)
        assert a.shape == b.shape and np.array_equal(a, b), engine
    mc = runs["compiled"][0]
    assert mc.engine_used == "c", mc.engine_note


@pytest.mark.parametrize("name", ["proposed_fmu", "conventional_fmu"])
def test_paper_fmu_scenarios_run_in_c_with_the_interpreters_bits(name):
    # both robots as FMUs, the master's FMI 2.0 and the slave's FMI 3.0
    runs = run_engines(lambda: api.load(PRINTED / f"{name}.yaml", ["solver.stop=1.5"]))
    assert_same_runs(runs)
    m, r = runs["compiled"]
    assert r.status == "complete" and r.steps == 1500
    fmus = {n for n, nd in m.dg.nodes.items() if nd.block.type_name == "fmu"}
    assert fmus == {"master", "slave"}
    assert {c.split(".")[0] for c in m.compiled.called} == fmus
    assert "fmi3DoStep" not in m.compiled.source  # Python's code names the glue, not FMI
    assert len(m.compiled.c.tr.fmus) == 2
    if name == "proposed_fmu":  # the loop through both robots' accelerations, iterated
        assert m.c.loops and r.loop_stats[0]["evaluations"] > 1500
        assert {"master", "slave"} <= set(m.c.loops[0].names)


ROBOT_PD = """\
blocks:
  ref: {{type: expression, params: {{expr: ["0.5*sin(2*t)", "-0.3"]}}}}
  pd: {{type: fmu, params: {{plant: pd2dof, fmi_version: {v}}}}}
  robot: {{type: fmu, params: {{plant: robot2dof, fmi_version: {v}, parameters: {{b1: 0.01}}}},
          initial: {{q: [0.2, 0.1]}}}}
connections: [ref.y -> pd.q_ref, robot.q -> pd.q, robot.qd -> pd.qd, pd.tau -> robot.tau]
solver: {{step: 0.002, stop: 3.0, algorithm: {alg}}}
record: [robot.q, robot.qdd, pd.tau, pd.r]
"""


@pytest.mark.parametrize(
    "alg", ["gauss-seidel", "jacobi", "jacobi, coupling: monolithic, record_every: 3"]
)
@pytest.mark.parametrize("v", [2, 3])
def test_two_fmus_in_closed_loop_give_the_interpreters_bits(v, alg):
    runs = run_engines(lambda: scenario(ROBOT_PD.format(v=v, alg=alg)))
    assert_same_runs(runs)
    _, r = runs["compiled"]
    q = np.frombuffer(r.data).reshape(-1, len(r.columns))[:, 1:3]
    assert r.status == "complete" and np.ptp(q[:, 0]) > 0.1  # it moved


def test_an_algebraic_loop_through_fmus_iterated_in_c():
    # the robot's qdd feeds back into its own torque through a gain: a loop robot.qdd ->
    # g -> robot.tau through the FMU's feedthrough, solved by Newton at every point
    text = """\
blocks:
  tau: {type: expression, params: {expr: ["0.02*sin(3*t)", "0.01"]}}
  g: {type: gain, params: {n: 2, k: -0.01}}
  s: {type: sum, params: {n: 2, signs: "++"}}
  robot: {type: fmu, params: {plant: robot2dof, fmi_version: 3}}
connections: [tau.y -> s.u0, g.y -> s.u1, s.y -> robot.tau, robot.qdd -> g.u]
solver: {step: 0.001, stop: 1.0, loops: {mode: iterate, method: newton, tolerance: 1.0e-12}}
record: [robot.q, robot.qdd, s.y]
"""
    runs = run_engines(lambda: scenario(text))
    assert_same_runs(runs)
    m, r = runs["compiled"]
    assert m.c.loops and r.loop_stats[0]["evaluations"] >= 2 * 1000
    # the loop's solution: tau = tau_0 - 0.01 qdd(tau), qdd the FMU's own at that tau
    rows = np.frombuffer(r.data).reshape(-1, len(r.columns))
    t, qdd, s = rows[:, 0], rows[:, 3:5], rows[:, 5:7]
    tau0 = np.column_stack([0.02 * np.sin(3 * t), np.full_like(t, 0.01)])
    assert np.allclose(s, tau0 - 0.01 * qdd, rtol=0, atol=1e-11)  # tolerance 1e-12 (1 + |z|)


FAILING = """\
blocks:
  tau: {{type: step, params: {{n: 2, time: 0.5, initial: [0.01, 0.0], final: [1.0e308, 0.0]}}}}
  g: {{type: gain, params: {{n: 2, k: {k}}}}}
  plant: {{type: fmu, params: {{plant: robot2dof, fmi_version: {v}}}}}
connections: [tau.y -> g.u, g.y -> plant.tau]
solver: {{step: 0.01, stop: 20.0, algorithm: {alg}}}
record: [plant.q, plant.qdd]
"""


@pytest.mark.parametrize(
    ("k", "alg", "call"),
    [
        # an infinite torque: the FMU refuses it in its setter
        (10.0, "gauss-seidel", "doStep from t=0.49 s failed: fmi{v}Set{real} returned status 3"),
        (10.0, "jacobi", "reading outputs at t=0.5 s failed: fmi{v}Set{real} returned status 3"),
        # a finite torque whose acceleration overflows: the getter, or doStep, fails
        (1.0, "gauss-seidel", "doStep from t=0.49 s failed: fmi{v}DoStep returned status 3"),
        (1.0, "jacobi", "reading outputs at t=0.5 s failed: fmi{v}Get{real} returned status 3"),
    ],
)
@pytest.mark.parametrize("v", [2, 3])
def test_a_failing_fmi_call_stops_c_with_the_python_error_and_keeps_the_rows(v, k, alg, call):
    runs = run_engines(lambda: scenario(FAILING.format(v=v, k=k, alg=alg)))
    assert_same_runs(runs)  # the same message, FMU log included, the same rows
    _, r = runs["compiled"]
    real = "Float64" if v == 3 else "Real"
    assert r.status == "failed" and r.error_type == "FMUError"
    assert f"FMU block 'plant': {call.format(v=v, real=real)} (Error)" in r.error
    assert "FMU log:" in r.error and "[ERROR]" in r.error
    rows = np.frombuffer(r.data).reshape(-1, len(r.columns))
    assert len(rows) == 50 and rows[-1, 0] == pytest.approx(0.49)
    assert np.isfinite(rows).all()


@pytest.fixture(scope="module")
def stop3(tmp_path_factory) -> Path:
    """data/compiled_fmu/stop3.c: an FMI 3 integrator that asks to terminate at t_stop and
    warns on every step where ``warn`` is set, compiled with fmpy's headers and zipped."""
    import subprocess
    import zipfile

    import fmpy

    d = tmp_path_factory.mktemp("stop3")
    src = Path(__file__).parent / "data" / "compiled_fmu"
    inc = Path(fmpy.__file__).parent / "c-code"
    cmd = ["gcc", "-shared", "-fPIC", "-O2", f"-I{inc}", str(src / "stop3.c"), "-lm"]
    subprocess.run([*cmd, "-o", str(d / "stop3.so")], check=True)
    with zipfile.ZipFile(d / "stop3.fmu", "w") as z:
        z.writestr("modelDescription.xml", (src / "stop3.xml").read_text())
        z.write(d / "stop3.so", f"binaries/{fmpy.platform_tuple}/stop3.so")
    return d / "stop3.fmu"


@pytest.mark.parametrize("warn", [0, 1])
@pytest.mark.parametrize("t_stop", [0.3, 10.0])
def test_terminate_simulation_ends_the_run_and_a_warning_passes(stop3, warn, t_stop):
    text = f"""\
blocks:
  u: {{type: expression, params: {{expr: "1 + t"}}}}
  f: {{type: fmu, params: {{path: {stop3}, parameters: {{warn: {warn}, t_stop: {t_stop}}}}}}}
connections: [u.y -> f.u]
solver: {{step: 0.01, stop: 1.0}}
record: [f.x]
"""
    runs = run_engines(lambda: scenario(text))
    assert_same_runs(runs)
    r = runs["compiled"][1]
    rows = np.frombuffer(r.data).reshape(-1, 2)
    k = np.minimum(np.arange(len(rows)), 30 if t_stop < 1.0 else len(rows))
    # x(t_k) = sum_{j=1..k} h u(t_j): Gauss-Seidel holds the source's u(t + h) over the step
    # (the step that asks to stop does not advance x: its row at 0.31 holds x(0.3))
    assert np.allclose(rows[:, 1], 0.01 * k + 0.0001 * k * (k + 1) / 2, rtol=0, atol=1e-12)
    if t_stop > 1.0:
        assert r.status == "complete" and len(rows) == 101
        return
    # the run ends cleanly at fmpy's last point, t + h of the step that asked (issue 20)
    assert r.status == "terminated" and r.error is None and r.steps == 31 and len(rows) == 32
    assert r.terminated["block"] == "f" and r.terminated["time"] == pytest.approx(0.31)
    assert r.terminated["reason"] == "stop3: t_stop reached, terminating"


def test_an_fmu_failing_its_initialization_fails_as_in_python():
    text = """\
blocks:
  c: {type: constant, params: {n: 2, value: [0.0, 0.0]}}
  robot: {type: fmu, params: {plant: robot2dof, parameters: {alpha1: -1.0}}}
connections: [c.y -> robot.tau]
solver: {step: 0.01, stop: 1.0}
"""
    runs = run_engines(lambda: scenario(text))
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert r.status == "failed" and r.steps == 0 and r.rows == 0
    assert "FMU block 'robot': initialization at t=0 s failed" in r.error
    assert "not positive definite" in r.error


def test_ctrl_c_during_the_c_run_keeps_the_rows_and_frees_the_fmus():
    calls = []

    def progress(t):
        calls.append(t)
        if t > 0.5:
            raise KeyboardInterrupt

    dg = api.validate(scenario(ROBOT_PD.format(v=2, alg="gauss-seidel")))
    m = Master(dg)
    rr, _ = api.simulate(dg, master=m, progress=progress)
    assert m.engine_used == "c"
    assert rr.status == "failed" and rr.error_type == "RunInterrupted"
    assert "interrupted at t=" in rr.error
    rows = np.frombuffer(rr.data).reshape(-1, len(rr.columns))
    assert rr.steps > 0.5 / 0.002 and len(rows) in (rr.steps, rr.steps + 1)
    assert all(x.fmu is None for x in m.X if isinstance(x, FMUHandle))
    # the rows are the interpreter's first ones, bit for bit
    dg = api.validate(scenario(ROBOT_PD.format(v=2, alg="gauss-seidel")))
    dg.scenario.solver.engine = "interpreted"
    ri, _ = api.simulate(dg)
    full = np.frombuffer(ri.data).reshape(-1, len(ri.columns))[: len(rows)]
    assert np.array_equal(full.view(np.int64), rows.view(np.int64))


def test_the_c_code_holds_no_fmu_number_so_other_values_reuse_the_library(monkeypatch, tmp_path):
    from cosim.compiled import c_runner

    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path))
    before = c_runner.BUILDS[0]
    finals = []
    for kp, q0 in ((2.0, 0.2), (5.0, -0.4)):
        text = (
            ROBOT_PD.format(v=3, alg="jacobi")
            .replace(
                "plant: pd2dof, fmi_version: 3}",
                f"plant: pd2dof, fmi_version: 3, parameters: {{kp1: {kp}}}}}",
            )
            .replace("q: [0.2, 0.1]", f"q: [{q0}, 0.1]")
        )
        m = Master(api.validate(scenario(text)))
        rr, _ = api.simulate(m.dg, master=m)
        assert m.engine_used == "c" and rr.status == "complete"
        finals.append(rr.data[-8])
    assert c_runner.BUILDS[0] - before == 1  # one gcc run for both
    assert finals[0] != finals[1]


def test_fmus_of_real_scalars_take_the_plain_c_path_others_the_typed_one():
    dg = api.validate(scenario(ROBOT_PD.format(v=3, alg="jacobi")))
    blk = dg.nodes["robot"].block
    assert fmu_code.c_capable(blk) and fmu_code.plain(blk)
    port, vs = blk.info.inputs[0]
    other = copy.copy(vs[0])
    other.type = "Int32"  # an integer port: C too, with the typed groups' conversions
    blk.info.inputs[0] = (port, [other, *vs[1:]])
    assert fmu_code.c_capable(blk) and not fmu_code.plain(blk)
    assert not fmu_code.c_capable(dg.nodes["ref"].block)  # not an FMU


# -- the pd2dof FMU against fmpy's own simulate_fmu and the analytic solution -------------------
@pytest.mark.parametrize("v", [2, 3])
def test_pd2dof_in_c_matches_fmpy_simulate_fmu_and_the_analytic_solution(v, tmp_path):
    from fmpy import simulate_fmu

    q_ref, q, qd, kp, kd, t_f = (0.5, -0.2), (0.1, 0.3), (0.05, -0.1), (2.0, 1.0), (0.3, 0.2), 0.05
    text = f"""\
blocks:
  ref: {{type: constant, params: {{n: 2, value: [{q_ref[0]}, {q_ref[1]}]}}}}
  qm: {{type: constant, params: {{n: 2, value: [{q[0]}, {q[1]}]}}}}
  qdm: {{type: constant, params: {{n: 2, value: [{qd[0]}, {qd[1]}]}}}}
  pd: {{type: fmu, params: {{plant: pd2dof, fmi_version: {v}}}}}
connections: [ref.y -> pd.q_ref, qm.y -> pd.q, qdm.y -> pd.qd]
solver: {{step: 0.001, stop: 0.5}}
record: [pd.r, pd.tau]
"""
    m = Master(api.validate(scenario(text)))
    rr, _ = api.simulate(m.dg, master=m)
    assert m.engine_used == "c" and rr.status == "complete"
    ours = np.frombuffer(rr.data).reshape(-1, 5)
    path = build_fmu("pd2dof", fmi_version=v, out_dir=tmp_path)
    starts = {f"{n}[{j + 1}]": val[j] for n, val in (("q_ref", q_ref), ("q", q), ("qd", qd))
              for j in range(2)}  # fmt: skip
    ref = simulate_fmu(
        str(path),
        start_values=starts,
        step_size=0.001,
        output_interval=0.001,
        stop_time=0.5,
        output=["r[1]", "r[2]", "tau[1]", "tau[2]"],
    )
    n = min(len(ref), len(ours))
    assert n > 490
    for j, name in enumerate(["r[1]", "r[2]", "tau[1]", "tau[2]"]):
        assert np.allclose(ours[:n, 1 + j], ref[name][:n], rtol=0, atol=1e-13), name
    # r = q_ref (1 - exp(-t / t_f)) (RK4 at h / t_f = 0.02: to 1e-9),
    # tau = kp (r - q) + kd (rd - qd)
    t = ours[:, 0]
    for j in range(2):
        r = q_ref[j] * (1 - np.exp(-t / t_f))
        rd = (q_ref[j] - r) / t_f
        assert np.allclose(ours[:, 1 + j], r, rtol=0, atol=1e-9)
        tau = kp[j] * (r - q[j]) + kd[j] * (rd - qd[j])
        assert np.allclose(ours[:, 3 + j], tau, rtol=0, atol=1e-8)
