"""Two FMUs in closed loop, side by side in one run (run by hand; not a test).

    python benchmarks/bench_fmu.py [--steps N] [--repeat R]

The diagram: the robot2dof plant FMU and the pd2dof PD controller FMU (both FMI 2.0, built by
``fmus``), the PD's reference a constant ``q_ref = [0.5, -0.3]`` rad, 20 s at h = 1 ms
(20 000 communication steps), Jacobi coupling (every FMU steps from t_k with the inputs of
t_k), the robot's ``q`` recorded. The same co-simulation four ways:

- **bare fmpy loop**: ``FMU2Slave`` objects, per step ``setReal`` (PD: q_ref, q, qd),
  ``getReal`` (PD: tau), ``setReal`` (robot: tau), ``doStep`` of both, ``getReal`` (robot:
  q, qd); what a hand-written Python master does, without recording;
- **generated Python** (``solver.engine: python``) and **C** (``solver.engine: compiled``,
  the default: the generated C calls the FMUs' FMI functions itself), the C once with gcc
  (an empty cache) and once from the cache; ``sim_wall_s``, code generation included;
- **libcosim** (``libcosimpy``, where it installs: ``pip install libcosimpy``; the row says
  why not otherwise): the same two FMUs, connections and step, a last-value observer to read
  the result, ``simulate_until(20 s)``.

- **isolation**: generated Python and C (from the cache), each with ``solver.isolation:
  none`` (in this process) and ``process`` (forked and supervised, rows over a pipe, the
  heartbeat written around each FMI call): the wall time of ``api.simulate`` end to end
  (fork, pipe and result included), side by side.

Every row's final ``q`` is compared with the C engine's (the bare loop and the engines make
the same FMI calls, so they agree to the bit; libcosim to its own initialization).
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from cosim import api
from cosim.engine.master import Master
from fmus.build import build_fmu

H = 0.001
Q_REF = (0.5, -0.3)

SCENARIO = """\
blocks:
  ref: {{type: constant, params: {{n: 2, value: [{r0}, {r1}]}}}}
  pd: {{type: fmu, params: {{path: {pd}}}}}
  robot: {{type: fmu, params: {{path: {robot}}}}}
connections:
  - ref.y -> pd.q_ref
  - robot.q -> pd.q
  - robot.qd -> pd.qd
  - pd.tau -> robot.tau
solver: {{step: {h}, stop: {stop}, algorithm: jacobi, engine: {engine}}}
record: [robot.q]
"""


class Bare:
    """One FMU as a bare fmpy ``FMU2Slave`` (instantiated and initialized at t = 0)."""

    def __init__(self, path: str, name: str):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=extract(path),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def refs(self, *names: str) -> list[int]:
        return [self.vr[n] for n in names]

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def bare(robot_path: str, pd_path: str, steps: int) -> tuple[float, list[float]]:
    robot, pd = Bare(robot_path, "robot"), Bare(pd_path, "pd")
    pd_in = pd.refs("q_ref[1]", "q_ref[2]", "q[1]", "q[2]", "qd[1]", "qd[2]")
    pd_out = pd.refs("tau[1]", "tau[2]")
    r_in = robot.refs("tau[1]", "tau[2]")
    r_out = robot.refs("q[1]", "q[2]", "qd[1]", "qd[2]")
    p, r = pd.fmu, robot.fmu
    y = r.getReal(r_out)
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * H
        p.setReal(pd_in, [*Q_REF, *y])
        r.setReal(r_in, p.getReal(pd_out))
        p.doStep(t, H)
        r.doStep(t, H)
        y = r.getReal(r_out)
    wall = time.perf_counter() - t0
    robot.close()
    pd.close()
    return wall, y[:2]


def engine(robot_path: str, pd_path: str, steps: int, name: str) -> tuple[float, float, list]:
    text = SCENARIO.format(
        r0=Q_REF[0], r1=Q_REF[1], pd=pd_path, robot=robot_path, h=H, stop=steps * H, engine=name
    )
    m = Master(api.validate(api.loads(text)))
    rr, _ = api.simulate(m.dg, master=m)
    assert rr.status == "complete", rr.error
    want = "c" if name == "compiled" else name
    assert rr.engine == want, (rr.engine, rr.engine_note)
    return rr.sim_wall_s, m.codegen_s, list(rr.data[-2:])


def isolated(robot_path: str, pd_path: str, steps: int, name: str, iso: str) -> tuple:
    """End-to-end wall time of one supervised-or-not run (``solver.isolation``)."""
    import dataclasses

    text = SCENARIO.format(
        r0=Q_REF[0], r1=Q_REF[1], pd=pd_path, robot=robot_path, h=H, stop=steps * H, engine=name
    )
    dg = api.validate(api.loads(text))
    dg.scenario.solver = dataclasses.replace(dg.scenario.solver, isolation=iso)
    m = Master(dg)
    t0 = time.perf_counter()
    rr, res = api.simulate(dg, master=m, supervised=True)
    wall = time.perf_counter() - t0
    assert rr.status == "complete" and res.run["isolation"] == iso, (rr.error, res.run)
    return wall, None, list(rr.data[-2:])


def libcosim(robot_path: str, pd_path: str, steps: int) -> tuple[float, list[float]] | str:
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
        from libcosimpy.CosimSlave import CosimLocalSlave
    except Exception as e:  # not installed, or its native library does not load here
        return f"libcosimpy unavailable ({type(e).__name__}: {e})"
    log_output_level(CosimLogLevel.WARNING)
    vr_r = {v.name: v.valueReference for v in read_model_description(robot_path).modelVariables}
    vr_p = {v.name: v.valueReference for v in read_model_description(pd_path).modelVariables}
    ex = CosimExecution.from_step_size(step_size=round(H * 1e9))
    ir = ex.add_local_slave(CosimLocalSlave(fmu_path=robot_path, instance_name="robot"))
    ip = ex.add_local_slave(CosimLocalSlave(fmu_path=pd_path, instance_name="pd"))
    if ir < 0 or ip < 0:
        return "libcosim could not load the FMUs"
    for j in (1, 2):
        ex.real_initial_value(ip, vr_p[f"q_ref[{j}]"], Q_REF[j - 1])
        ex.connect_real_variables(ir, vr_r[f"q[{j}]"], ip, vr_p[f"q[{j}]"])
        ex.connect_real_variables(ir, vr_r[f"qd[{j}]"], ip, vr_p[f"qd[{j}]"])
        ex.connect_real_variables(ip, vr_p[f"tau[{j}]"], ir, vr_r[f"tau[{j}]"])
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    t0 = time.perf_counter()
    ok = ex.simulate_until(target_time=round(steps * H * 1e9))
    wall = time.perf_counter() - t0
    if not ok:
        return "libcosim's simulate_until failed"
    return wall, list(obs.last_real_values(ir, [vr_r["q[1]"], vr_r["q[2]"]]))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n, rep = args.steps, args.repeat
    robot = str(build_fmu("robot2dof", fmi_version=2))
    pd = str(build_fmu("pd2dof", fmi_version=2))
    print(
        f"python {platform.python_version()}, robot2dof + pd2dof (FMI 2.0), {n} steps "
        f"of {H} s, jacobi, best of {rep}"
    )
    rows: list[tuple[str, float | str, float | None, list | None]] = []
    b = min((bare(robot, pd, n) for _ in range(rep)), key=lambda r: r[0])
    rows.append(("bare fmpy FMU2Slave loop", b[0], None, b[1]))
    py = min((engine(robot, pd, n, "python") for _ in range(rep)), key=lambda r: r[0])
    rows.append(("generated Python (engine: python)", py[0], py[1], py[2]))
    old = os.environ.get("TELEOP_COSIM_CACHE")
    built = []
    for _ in range(rep):  # gcc in an empty cache each time
        with tempfile.TemporaryDirectory() as d:
            os.environ["TELEOP_COSIM_CACHE"] = d
            built.append(engine(robot, pd, n, "compiled"))
    if old is None:
        os.environ.pop("TELEOP_COSIM_CACHE", None)
    else:
        os.environ["TELEOP_COSIM_CACHE"] = old
    c_built = min(built, key=lambda r: r[0])
    rows.append(("C engine, built (gcc, empty cache)", c_built[0], c_built[1], c_built[2]))
    engine(robot, pd, n, "compiled")  # fill the cache
    c = min((engine(robot, pd, n, "compiled") for _ in range(rep)), key=lambda r: r[0])
    rows.append(("C engine, from the cache", c[0], c[1], c[2]))
    for eng in ("python", "compiled"):
        for iso in ("none", "process"):
            r = min((isolated(robot, pd, n, eng, iso) for _ in range(rep)), key=lambda r: r[0])
            rows.append((f"{eng}, isolation: {iso} (end to end)", r[0], r[1], r[2]))
    lc = [libcosim(robot, pd, n) for _ in range(rep)]
    if isinstance(lc[0], str):
        rows.append(("libcosim (libcosimpy)", lc[0], None, None))
    else:
        best = min(lc, key=lambda r: r[0])
        rows.append(("libcosim (libcosimpy)", best[0], None, best[1]))
    ref_q = c[2]
    print(f"{'':<42} {'wall s':>8} {'us/step':>8} {'/ bare':>7} {'codegen s':>9}  final q - C's")
    for name, wall, gen, q in rows:
        if isinstance(wall, str):
            print(f"{name:<42} {wall}")
            continue
        dq = max(abs(a - r) for a, r in zip(q, ref_q))
        gen_t = f"{gen:9.3f}" if gen is not None else " " * 9
        print(f"{name:<42} {wall:8.3f} {1e6 * wall / n:8.2f} {wall / b[0]:7.2f} {gen_t}  {dq:.1e}")


if __name__ == "__main__":
    main()
