"""``solver.start`` reaches the FMU: it is initialized at the first communication point and
stepped from there, FMI 2 and FMI 3, compared with ``fmpy.simulate_fmu(start_time=1.0)``."""

from __future__ import annotations

import shutil

import fmpy
import numpy as np
import pytest

from cosim import api
from cosim.engine.master import Master
from cosim.fmi.block import build_builtin

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

SCENARIO = """\
blocks:
  tau: {{type: expression, params: {{expr: ["0.02*sin(3*t)", "-0.03*cos(2*t)"]}}}}
  plant: {{type: fmu, params: {{plant: robot2dof, fmi_version: {fmi}}}, initial: {{q: [1.0, 0.2]}}}}
connections: [tau.y -> plant.tau]
solver: {{step: 0.01, start: 1.0, stop: 1.5, engine: {engine}}}
"""


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_the_fmu_is_initialized_at_solver_start(tmp_path, fmi, engine):
    sc = api.loads(SCENARIO.format(fmi=fmi, engine=engine), base_dir=str(tmp_path))
    m = Master(api.validate(sc))
    assert m.run().status == "complete"
    log = "\n".join(m.X[m.c.names.index("plant")].log)
    assert f"fmi{fmi}ExitInitializationMode: initialized at t = 1," in log, log


@pytest.mark.parametrize("fmi", [2, 3])
def test_start_time_run_equals_fmpy_simulate_fmu(tmp_path, fmi):
    res = api.run(api.loads(SCENARIO.format(fmi=fmi, engine="compiled"), base_dir=str(tmp_path)))
    assert res.status == "complete", res.run["error"]
    t, tau = res.time, res.signal("tau.y")
    assert t[0] == 1.0 and t[-1] == pytest.approx(1.5)
    # Gauss-Seidel: over [t_k, t_k+1] the plant holds the source's value at t_k+1; fmpy
    # applies row k of its input table before the step from t_k, so row k gets that value
    held = np.vstack([tau[1:], tau[-1:]])
    signal = np.array(
        [(t[k], *held[k]) for k in range(len(t))],
        dtype=[("time", float), ("tau[1]", float), ("tau[2]", float)],
    )
    ref = fmpy.simulate_fmu(
        str(build_builtin("robot2dof", fmi)),
        start_time=1.0,
        stop_time=1.5,
        output_interval=0.01,
        input=signal,
        start_values={"q[1]": 1.0, "q[2]": 0.2},
    )
    assert np.array_equal(ref["time"], t)
    # not to the last bit: fmpy steps by t_k+1 - t_k (1.0 + (k+1) 0.01 minus 1.0 + k 0.01),
    # which differs from h = 0.01 by rounding, the master by h; a loop stepping by h through
    # fmpy gives the same bits (see below). qdd at t_0 is taken with the source at t_0 here
    # and with the held value in fmpy's table: compared from t_1 on.
    for i in (1, 2):
        for name, col, rows in (("q", "q", 0), ("qd", "qd", 0), ("qdd", "qdd", 1)):
            a, b = res[f"plant.{col}[{i - 1}]"][rows:], ref[f"{name}[{i}]"][rows:]
            assert np.max(np.abs(a - b)) <= 1e-14, (name, i)
    assert np.ptp(res["plant.q[0]"]) > 1e-3  # it moved


@pytest.mark.parametrize("fmi", [2, 3])
def test_start_time_run_equals_an_fmpy_loop_to_the_last_bit(tmp_path, fmi):
    res = api.run(api.loads(SCENARIO.format(fmi=fmi, engine="compiled"), base_dir=str(tmp_path)))
    t, tau = res.time, res.signal("tau.y")
    path = build_builtin("robot2dof", fmi)
    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = fmpy.extract(str(path), str(tmp_path / "unzipped"))
    f = fmpy.instantiate_fmu(unzip, md, "CoSimulation")
    if fmi == 2:
        f.setupExperiment(startTime=1.0)
        f.enterInitializationMode()
        get, put = f.getReal, f.setReal
    else:
        f.enterInitializationMode(startTime=1.0)
        get, put = f.getFloat64, f.setFloat64
    put([vr["q[1]"], vr["q[2]"]], [1.0, 0.2])
    f.exitInitializationMode()
    out, ins, names = [], [vr["tau[1]"], vr["tau[2]"]], ["q[1]", "q[2]", "qd[1]", "qd[2]"]
    for k in range(len(t)):
        put(ins, list(tau[k]))
        out.append(get([vr[n] for n in (*names, "qdd[1]", "qdd[2]")]))
        if k + 1 < len(t):
            put(ins, list(tau[k + 1]))
            f.doStep(currentCommunicationPoint=t[k], communicationStepSize=0.01)
    f.terminate()
    f.freeInstance()
    ours = np.column_stack([res.signal("plant.q"), res.signal("plant.qd"), res.signal("plant.qdd")])
    assert np.array_equal(np.array(out), ours)
