"""Microseconds per communication step of an FMU plant inside the master, next to a bare fmpy
``FMU2Slave`` set/step/get loop on the same FMU, in one run (run by hand; not a test).

    python benchmarks/bench_fmu.py [--steps N]

Both drive the robot2dof FMU (FMI 2.0, built by ``fmus``) with the same time-varying torque
``tau = [0.01 sin t, 0.02 cos t]``: the bare loop sets the inputs, steps and reads all six
outputs each step; the master does the same through the diagram (expression source -> fmu
block), recording the plant's q. The master's figure includes evaluating the source block.
"""

from __future__ import annotations

import argparse
import math
import platform
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from cosim import api
from fmus.build import build_fmu

SCENARIO = """\
blocks:
  tau: {{type: expression, params: {{expr: ["0.01*sin(t)", "0.02*cos(t)"]}}}}
  plant: {{type: fmu, params: {{path: {path}}}}}
connections: [tau.y -> plant.tau]
solver: {{step: 0.001, stop: {stop}, algorithm: {alg}}}
record: [plant.q]
"""


def bare(path: str, steps: int) -> float:
    md = read_model_description(path)
    unzip = extract(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vr["tau[1]"], vr["tau[2]"]]
    outs = [vr[n] for n in ("q[1]", "q[2]", "qd[1]", "qd[2]", "qdd[1]", "qdd[2]")]
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzip,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="bare",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h = 0.001
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * h
        fmu.setReal(ins, [0.01 * math.sin(t), 0.02 * math.cos(t)])
        fmu.doStep(t, h)
        fmu.getReal(outs)
    wall = time.perf_counter() - t0
    fmu.terminate()
    fmu.freeInstance()
    return wall


def in_master(path: str, steps: int, alg: str) -> float:
    sc = api.loads(SCENARIO.format(path=path, stop=steps * 0.001, alg=alg))
    rr, _ = api.simulate(api.validate(sc))
    assert rr.status == "complete", rr.error
    return rr.sim_wall_s


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args()
    path = str(build_fmu("robot2dof", fmi_version=2))
    n = args.steps
    print(f"python {platform.python_version()}, robot2dof FMI 2.0, {n} steps, best of 3")
    b = min(bare(path, n) for _ in range(3))
    print(f"{'bare fmpy FMU2Slave loop':<34} {1e6 * b / n:8.2f} us/step")
    for alg in ("gauss-seidel", "jacobi"):
        m = min(in_master(path, n, alg) for _ in range(3))
        print(
            f"{'master (' + alg + ')':<34} {1e6 * m / n:8.2f} us/step  "
            f"overhead {100 * (m - b) / b:+.0f} %"
        )


if __name__ == "__main__":
    main()
