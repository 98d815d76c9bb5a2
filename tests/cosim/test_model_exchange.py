"""``type: fmu_model_exchange``: Model Exchange FMUs whose continuous state the engine
integrates (cosim/fmi/model_exchange.py).

References: the native ``robot2dof`` block (monolithic), the co-simulation robot2dof FMU
(cosimulation, same substeps), the analytic bouncing ball (bounce times, the time event's
gravity switch: RK4 is exact on the ball's quadratic flight), fmpy.simulate_fmu with CVode,
and the engines against each other (bit for bit)."""

from __future__ import annotations

import math
import subprocess
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.engine.master import Master
from cosim.errors import ScenarioError

DATA = Path(__file__).parent / "data"
G1, G2, T_SWITCH, E = 9.81, 6.0, 0.55, 0.8  # the ball's defaults (ball.xml)


def _zip(folder: Path, name: str, source: Path, xml: str, ident: str) -> Path:
    import fmpy

    so = folder / f"{ident}.so"
    if not so.exists():
        inc = Path(fmpy.__file__).parent / "c-code"
        cmd = ["gcc", "-shared", "-fPIC", "-O2", f"-I{inc}", str(source), "-o", str(so), "-lm"]
        subprocess.run(cmd, check=True)
    fmu = folder / name
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", xml)
        z.write(so, f"binaries/{fmpy.platform}/{ident}.so")
    return fmu


@pytest.fixture(scope="module")
def ball_dir(tmp_path_factory) -> Path:
    """A folder with ball.fmu (data/model_exchange/ball.c, FMI 2.0 Model Exchange)."""
    d = tmp_path_factory.mktemp("ball")
    src = DATA / "model_exchange"
    _zip(d, "ball.fmu", src / "ball.c", (src / "ball.xml").read_text(), "ball")
    return d


def run(text: str, base_dir: Path | str = ".", **solver) -> api.Results:
    sc = api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(base_dir))
    for k, v in solver.items():
        setattr(sc.solver, k, v)
    res = api.run(sc)
    assert res.status == "complete", res.run.get("error")
    return res


def ball(
    base_dir, step: float, stop: float, coupling: str, engine="python", params=""
) -> api.Results:
    return run(
        f"""
        blocks:
          ball: {{type: fmu_model_exchange, params: {{path: ball.fmu{params}}}}}
        connections: []
        solver: {{step: {step!r}, stop: {stop!r}, coupling: {coupling}, engine: {engine}}}
        """,
        base_dir,
    )


# -- the analytic ball ----------------------------------------------------------------------------
def flight(t0: float, h0: float, v0: float, t_switch: float, t: float) -> tuple[float, float]:
    """(h, v) at ``t`` of a free flight from (h0, v0) at t0, gravity G1 then G2 from
    ``t_switch`` (exact: piecewise quadratic)."""
    if t <= t_switch or t0 >= t_switch:
        g = G1 if t <= t_switch else G2
        dt = t - t0
        return h0 + v0 * dt - 0.5 * g * dt * dt, v0 - g * dt
    hs, vs = flight(t0, h0, v0, t_switch, t_switch)
    dt = t - t_switch
    return hs + vs * dt - 0.5 * G2 * dt * dt, vs - G2 * dt


def landing(t0: float, h0: float, v0: float) -> float:
    """When the flight from (h0, v0) at t0 reaches the floor (the switch at T_SWITCH)."""
    g = G1 if t0 < T_SWITCH else G2
    t = t0 + (v0 + math.sqrt(v0 * v0 + 2 * g * h0)) / g
    if t0 < T_SWITCH < t:
        hs, vs = flight(t0, h0, v0, T_SWITCH, T_SWITCH)
        t = T_SWITCH + (vs + math.sqrt(vs * vs + 2 * G2 * hs)) / G2
    return t


def exact_ball(ts: np.ndarray, stop: float) -> tuple[np.ndarray, list[float]]:
    """h(t) of the ball from h = 1 at rest, and its bounce times up to ``stop``."""
    bounces = []
    t0, h0, v0 = 0.0, 1.0, 0.0
    while True:
        tb = landing(t0, h0, v0)
        if tb > stop:
            break
        bounces.append(tb)
        t0, h0, v0 = tb, 0.0, -E * flight(t0, h0, v0, T_SWITCH, tb)[1]
    out = []
    for t in ts:
        start = (0.0, 1.0, 0.0)
        s0, sh, sv = start
        for tb in bounces:
            if tb > t:
                break
            sv = -E * flight(s0, sh, sv, T_SWITCH, tb)[1]
            s0, sh = tb, 0.0
        out.append(flight(s0, sh, sv, T_SWITCH, t)[0])
    return np.array(out), bounces


def test_ball_bounce_times_and_trajectory_converge_with_h(ball_dir):
    """State events are located inside their step (cosim.engine.events): at every step the
    bounces are the analytic ones and h(t) is the exact flight to 1e-10 m (RK4 is exact on
    the quadratic flight, the bounce times found to 1e-12 s); the bounce shows at the first
    row after it."""
    for h in (0.016, 0.0032, 0.00064):  # 0.55 (the time event) is no communication point
        res = ball(ball_dir, h, 1.6, "cosimulation")
        exact, bounces = exact_ball(res.time, 1.6)
        assert len(bounces) == 2
        n = res["ball.bounces[0]"]
        seen = [res.time[i] for i in range(1, len(n)) if n[i] > n[i - 1]]
        assert len(seen) == 2
        for s, tb in zip(seen, bounces):
            assert 0.0 <= s - tb <= h * (1 + 1e-9)
        err = np.max(np.abs(res["ball.h[0]"] - exact))
        assert err < 1e-10, (h, err)


def test_time_event_at_its_time_under_cosimulation(ball_dir):
    """The block's own step splits at nextEventTime (0.55 s, inside the step [0.54, 0.56]):
    after the first bounce the flight is the exact one with the switch at 0.55 (RK4 is
    exact on a quadratic), to rounding; g_now switches between the rows 0.54 and 0.56."""
    h = 0.02
    res = ball(ball_dir, h, 1.2, "cosimulation")
    t, y, v = res.time, res["ball.h[0]"], res["ball.v[0]"]
    kb = int(np.argmax(res["ball.bounces[0]"] > 0))  # the row after the bounce
    after = (t > t[kb]) & (res["ball.bounces[0]"] == 1.0)
    want = [flight(t[kb], y[kb], v[kb], T_SWITCH, ti) for ti in t[after]]
    np.testing.assert_allclose(y[after], [w[0] for w in want], rtol=0, atol=1e-12)
    np.testing.assert_allclose(v[after], [w[1] for w in want], rtol=0, atol=1e-12)
    g = res["ball.g_now[0]"]
    assert g[np.isclose(t, 0.54)][0] == G1 and g[np.isclose(t, 0.56)][0] == G2


def test_time_event_under_monolithic_at_its_time(ball_dir):
    """Monolithic: the step of the diagram is split at 0.55 s too (cosim.engine.coupling):
    the flight is the exact one with the switch at 0.55, not at the step's end 0.56."""
    h = 0.02
    res = ball(ball_dir, h, 1.2, "monolithic")
    t, y, v = res.time, res["ball.h[0]"], res["ball.v[0]"]
    kb = int(np.argmax(res["ball.bounces[0]"] > 0))
    after = (t > t[kb]) & (res["ball.bounces[0]"] == 1.0)
    want = [flight(t[kb], y[kb], v[kb], T_SWITCH, ti) for ti in t[after]]
    np.testing.assert_allclose(y[after], [w[0] for w in want], rtol=0, atol=1e-12)
    wrong = [flight(t[kb], y[kb], v[kb], 0.56, ti)[0] for ti in t[after]]
    assert np.max(np.abs(y[after] - wrong)) > 1e-4


def test_ball_against_fmpy_cvode(ball_dir):
    """fmpy.simulate_fmu (CVode, rtol 1e-10, its own root finding) as the referee: the
    engine's ball at h = 0.2 ms is within O(h) of it, and closer than at 2 ms."""
    import fmpy

    ref = fmpy.simulate_fmu(
        str(ball_dir / "ball.fmu"),
        solver="CVode",
        relative_tolerance=1e-10,
        stop_time=1.5,
        output_interval=0.002,
        output=["h", "v"],
    )
    errs = []
    for h in (0.002, 0.0002):
        res = ball(ball_dir, h, 1.5, "cosimulation")
        yi = np.interp(ref["time"], res.time, res["ball.h[0]"])
        errs.append(np.max(np.abs(yi - ref["h"])))
    assert errs[1] < 2e-3 and errs[1] < errs[0] / 4, errs


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_ball_engines_bit_identical(ball_dir, coupling):
    runs = [ball(ball_dir, 0.01, 1.6, coupling, engine=e) for e in ("interpreted", "python")]
    runs.append(ball(ball_dir, 0.01, 1.6, coupling, engine="compiled"))
    # its FMI calls in C (cosim.compiled.me_code); monolithic: events located by the
    # interpreter inside the diagram's step
    assert runs[2].run["engine"] == ("c" if coupling == "cosimulation" else "interpreted")
    assert runs[0].run["engine"] == "interpreted"
    for r in runs[1:]:
        assert np.array_equal(r.data, runs[0].data)
    assert runs[0]["ball.bounces[0]"][-1] == 2.0


def test_ball_der_port_and_input_feedthrough(ball_dir):
    """``der`` is the state derivative (der(h) = v, der(v) = f - g), its feedthrough from
    <Derivatives> (der(v) depends on f), the outputs' from <Outputs> (none); a named
    derivative port maps derivative variables."""
    text = """
    blocks:
      push: {type: expression, params: {expr: ["2 * t"]}}
      ball:
        type: fmu_model_exchange
        params: {path: ball.fmu, ports: {acc: ["der(v)"]}, der_port: dx}
    connections: [push.y -> ball.f]
    solver: {step: 0.01, stop: 0.3}
    """
    dg = api.validate(api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(ball_dir)))
    blk = dg.nodes["ball"].block
    feed = {p.name: blk.feedthrough_of(p) for p in blk.outputs}
    assert feed == {
        "h": (),
        "v": (),
        "g_now": (),
        "bounces": (),
        "step_events": (),
        "dx": ("f",),
        "acc": ("f",),
        "der_h": (),  # der(v) is in acc, so no der_v
    }
    res = run(text, ball_dir)
    np.testing.assert_array_equal(res["ball.dx[0]"], res["ball.v[0]"])
    np.testing.assert_allclose(res["ball.acc[0]"], 2 * res.time - G1, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(res["ball.dx[1]"], res["ball.acc[0]"])


@pytest.fixture(scope="module")
def osc_dir(tmp_path_factory) -> Path:
    """A folder with osc2.fmu (data/model_exchange/osc2.c: two oscillators and an
    integral, FMI 2.0 Model Exchange, derivatives der(q[1]), der(p_1), der(s))."""
    d = tmp_path_factory.mktemp("osc")
    src = DATA / "model_exchange"
    _zip(d, "osc2.fmu", src / "osc2.c", (src / "osc2.xml").read_text(), "osc2")
    return d


def test_derivative_ports_grouped_by_name(osc_dir):
    """der(q[1]), der(q[2]) make the port der_q and der(p_1), der(p_2) der_p (in index
    order, beside the whole vector der), their feedthrough from <Derivatives> (der(p_i)
    depends on u[i]); der(s), an output, stays the output port it is (no der_s). The
    values: der_q = p and der_p = u - w^2 q (w = 1, 2), and the run is the analytic
    oscillator q[i] = cos(w[i] t) to RK4's accuracy (h^4)."""
    text = """
    blocks:
      push: {type: expression, params: {expr: ["0.0", "0.5 * t"]}}
      osc: {type: fmu_model_exchange, params: {path: osc2.fmu}}
    connections: [push.y -> osc.u]
    solver: {step: 0.01, stop: 2.0}
    """
    dg = api.validate(api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(osc_dir)))
    blk = dg.nodes["osc"].block
    ports = {p.name: (p.size, p.doc, blk.feedthrough_of(p)) for p in blk.outputs}
    assert ports["der_q"] == (2, "der(q[1]), der(q[2])", ())
    assert ports["der_p"] == (2, "der(p_1), der(p_2)", ("u",))
    assert ports["der"][0] == 5 and ports["der"][2] == ("u",)
    assert "der_s" not in ports and "der(s)" in [p.doc for p in blk.outputs if p.size == 1]
    res = run(text, osc_dir)
    t = res.time
    for i, w in enumerate((1.0, 2.0)):
        q, p = res[f"osc.q[{i}]"], res[f"osc.p[{i}]"]
        np.testing.assert_array_equal(res[f"osc.der_q[{i}]"], p)
        np.testing.assert_array_equal(res[f"osc.der[{i}]"], p)
        u = 0.5 * t if i == 1 else 0.0 * t
        np.testing.assert_allclose(res[f"osc.der_p[{i}]"], u - w * w * q, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(res[f"osc.der[{i + 2}]"], res[f"osc.der_p[{i}]"])
    # q1 = cos t (u1 = 0); q2 = cos 2t + (0.5 t - sin(2t) / 4) / 4 (u2 = 0.5 t)
    np.testing.assert_allclose(res["osc.q[0]"], np.cos(t), rtol=0, atol=1e-9)
    q2 = np.cos(2 * t) + (0.5 * t - np.sin(2 * t) / 4) / 4
    np.testing.assert_allclose(res["osc.q[1]"], q2, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res["osc.s[0]"], np.sin(t), rtol=0, atol=1e-9)


def test_derivative_ports_mapped_or_taken_are_not_grouped(osc_dir):
    """A derivative named in ``ports:`` is left out of the automatic port of its name, and
    an automatic name taken by another port (``der_port: der_q``) is not made again (the
    derivatives stay in the whole vector)."""
    text = """
    blocks:
      osc:
        type: fmu_model_exchange
        params: {path: osc2.fmu, der_port: der_q, ports: {acc: ["der(p_2)"]}}
    connections: []
    solver: {step: 0.01, stop: 0.1}
    """
    dg = api.validate(api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(osc_dir)))
    blk = dg.nodes["osc"].block
    ports = {p.name: p.doc for p in blk.outputs}
    assert ports["der_q"].count("der(") == 5  # the whole vector, under the name asked for
    assert ports["der_p"] == "der(p_1)"
    assert ports["acc"] == "der(p_2)"


def test_ball_fmu_is_valid(ball_dir):
    """The test FMU itself passes fmpy's validation of its model description."""
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(ball_dir / "ball.fmu")) == []


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_step_event_from_completed_integrator_step(ball_dir, coupling):
    """fmi2CompletedIntegratorStep's enterEventMode flag runs the event iteration after the
    first step ending at or after step_event_at (0.3 s: at 0.31 s with h = 0.01)."""
    res = ball(ball_dir, 0.01, 0.4, coupling, params=", parameters: {step_event_at: 0.3}")
    n = res["ball.step_events[0]"]
    assert n[-1] == 1.0
    assert res.time[np.argmax(n > 0)] == res.time[res.time >= 0.3][0]
    assert np.all(res["ball.bounces[0]"] == 0.0)  # no state event meanwhile


def test_initial_state_is_the_fmus_after_initialization(ball_dir):
    """The engine's initial x is read from the FMU after Initialization Mode (here the
    build-time guess is spoilt on purpose: the run still starts at the FMU's h = 1), in
    every engine."""
    text = """
    blocks:
      ball: {type: fmu_model_exchange, params: {path: ball.fmu}}
    connections: []
    solver: {step: 0.01, stop: 0.2}
    """
    rows = []
    for engine in ("interpreted", "python"):
        dg = api.validate(
            api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(ball_dir))
        )
        dg.nodes["ball"].x0 = [7.0, 7.0]
        dg.scenario.solver.engine = engine
        r = Master(dg).run()
        assert r.status == "complete", r.error
        data = np.frombuffer(r.data).reshape(-1, len(r.columns))
        assert data[0, r.columns.index("ball.h[0]")] == 1.0
        assert data[0, r.columns.index("ball.v[0]")] == 0.0
        rows.append(data)
    assert np.array_equal(rows[0], rows[1])


def test_ball_parameters_and_initial(ball_dir):
    """``parameters`` set start values; ``initial`` sets the states (by variable name),
    read back from the FMU after initialization: h(t) = 2 + 1 t - g t^2 / 2 exactly."""
    res = run(
        """
        blocks:
          ball:
            type: fmu_model_exchange
            params: {path: ball.fmu, parameters: {g1: 2.0}}
            initial: {h: 2.0, v: 1.0}
        connections: []
        solver: {step: 0.05, stop: 0.5}
        """,
        ball_dir,
    )
    t = res.time
    np.testing.assert_allclose(res["ball.h[0]"], 2 + t - t * t, rtol=0, atol=1e-13)


# -- the robot as Model Exchange ----------------------------------------------------------
ROBOT = """
blocks:
  torque: {{type: expression, params: {{expr: ["0.3 * sin(3 * t)", "0.2 * cos(2 * t)"]}}}}
  ext: {{type: expression, params: {{expr: ["0.05 * sin(t)", "0.0"]}}}}
  robot: {robot}
  damper: {{type: gain, params: {{n: 2, k: -0.02}}}}
  inertia: {{type: gain, params: {{n: 2, k: -0.01}}}}
  ext_sum: {{type: sum, params: {{n: 2, signs: "++"}}}}
connections:
  - torque.y -> robot.tau
  - robot.qd -> damper.u
  - robot.qdd -> inertia.u  # the algebraic loop through qdd, as in the paper's wiring
  - damper.y -> ext_sum.u0
  - inertia.y -> ext_sum.u1
  - ext_sum.y -> robot.tau_ext
solver:
  step: 0.002
  stop: 1.5
  coupling: {coupling}
  engine: {engine}
  loops: {{mode: iterate, method: newton, tolerance: 1e-13}}
"""
NATIVE = "{type: robot2dof, params: {ext_sign: 1.0, substeps: 2}, initial: {q: [0.5, 1.5]}}"


def me_robot(fmi: int, substeps: int = 2, extra: str = "") -> str:
    return (
        f"{{type: fmu_model_exchange, params: {{plant: robot2dof, fmi_version: {fmi}, "
        f"substeps: {substeps}{extra}}}, initial: {{q: [0.5, 1.5]}}}}"
    )


def robot_run(robot: str, coupling="monolithic", engine="python") -> api.Results:
    return run(ROBOT.format(robot=robot, coupling=coupling, engine=engine))


@pytest.mark.parametrize("fmi", [2, 3])
def test_me_robot_monolithic_matches_native(fmi):
    """Joined to the monolithic RK4 (its inputs following the stages) and inside the
    algebraic loop through qdd, the ME robot is the native robot2dof up to rounding (q, qd)
    and up to the loop's tolerance (qdd: the ME block's ``der`` port changes where the loop
    is torn, so the Newton iterates differ), and its ``der`` is its own and the native qdd."""
    nat = robot_run(NATIVE)
    me = robot_run(me_robot(fmi))
    assert me.run["coupling"] == "monolithic"
    for port, tol in (("q", 1e-12), ("qd", 1e-12), ("qdd", 1e-13 * 20)):
        for j in (0, 1):
            a, b = nat[f"robot.{port}[{j}]"], me[f"robot.{port}[{j}]"]
            np.testing.assert_allclose(b, a, rtol=0, atol=tol * (1 + np.max(np.abs(a))))
    assert np.max(np.abs(nat["robot.q[0]"] - 0.5)) > 0.01  # it moves
    for j in (0, 1):
        np.testing.assert_array_equal(me[f"robot.der[{j}]"], me[f"robot.qd[{j}]"])
        np.testing.assert_allclose(
            me[f"robot.der[{j + 2}]"], me[f"robot.qdd[{j}]"], rtol=0, atol=1e-13
        )
        np.testing.assert_allclose(
            me[f"robot.der[{j + 2}]"], nat[f"robot.qdd[{j}]"], rtol=0, atol=1e-10
        )


@pytest.mark.parametrize("fmi", [2, 3])
def test_me_robot_cosimulation_matches_the_cs_fmu(fmi):
    """Under cosimulation the block steps alone by RK4 with its substeps and inputs held:
    the co-simulation robot2dof FMU with the same substeps, up to rounding."""
    cs = robot_run(
        f"{{type: fmu, params: {{plant: robot2dof, fmi_version: {fmi}, parameters: "
        "{substeps: 3}}, initial: {q: [0.5, 1.5]}}",
        coupling="cosimulation",
    )
    me = robot_run(me_robot(fmi, substeps=3), coupling="cosimulation")
    for port in ("q", "qd", "qdd"):
        for j in (0, 1):
            a, b = cs[f"robot.{port}[{j}]"], me[f"robot.{port}[{j}]"]
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * (1 + np.max(np.abs(a))))


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_me_robot_engines_bit_identical(coupling):
    runs = [robot_run(me_robot(3), coupling, e) for e in ("interpreted", "python", "compiled")]
    for r in runs[1:]:
        assert np.array_equal(r.data, runs[0].data)
    assert [r.run["engine"] for r in runs] == ["interpreted", "python", "c"]


FLAGSHIP = """
extends: paper/proposed.yaml
blocks:
  slave:
    type: fmu_model_exchange
    params:
      plant: robot2dof
      fmi_version: {fmi}
      parameters: {{ext_sign: -1.0, alpha1: 0.16256, alpha3: 0.14194}}
    initial: {{q: [1.0, 1.0], qd: [0.0, 0.0]}}
solver: {{coupling: monolithic, stop: {stop}}}
"""


def test_flagship_with_the_me_slave_matches_native(tmp_path):
    """scenarios/paper/proposed.yaml with the slave robot a Model Exchange robot2dof (in the
    algebraic loop through qdd, as the native one): monolithic, the same run to rounding."""
    stop = 3.0
    nat = api.load(Path(__file__).parents[2] / "scenarios/paper/proposed.yaml")
    nat.solver.stop = stop
    nat_res = api.run(nat)
    (tmp_path / "me.yaml").write_text(FLAGSHIP.format(fmi=3, stop=stop))
    me_res = api.run(api.load(tmp_path / "me.yaml"))
    assert nat_res.status == me_res.status == "complete", me_res.run.get("error")
    assert me_res.run["coupling"] == "monolithic"
    for j in (0, 1):
        a, b = nat_res[f"slave.q[{j}]"], me_res[f"slave.q[{j}]"]
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
        a, b = nat_res[f"master.q[{j}]"], me_res[f"master.q[{j}]"]
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
    for k, v in nat_res.metrics.items():
        if "rmse" in k and math.isfinite(v):
            assert abs(me_res.metrics[k] - v) <= 1e-9 * max(1.0, abs(v)), k


# -- errors and the instance's end --------------------------------------------------------
def problems(text: str, base_dir) -> str:
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(base_dir)))
    return "\n".join(p.message for p in ei.value.problems)


@pytest.mark.parametrize(
    "params,initial,pattern",
    [
        ("{path: ball.fmu, der_port: h}", "{}", r"already has a port 'h'.*der_port"),
        ("{path: ball.fmu, der_port: 'a b'}", "{}", r"'der_port': expected a port name"),
        ("{path: ball.fmu, ports: {x: ['der(v)', g1]}}", "{}", r"'x' mixes state derivatives"),
        ("{path: ball.fmu, ports: {x: ['der(v)', h]}}", "{}", r"'x' mixes state derivatives"),
        ("{path: ball.fmu, ports: {x: [g1]}}", "{}", r"'x' maps 'g1', which is no input"),
        ("{path: ball.fmu, feedthrough: {der: [tau]}}", "{}", r"'tau', which is not an input"),
        ("{path: ball.fmu, parameters: {g3: 1.0}}", "{}", r"no variable or port 'g3'"),
        ("{path: ball.fmu}", "{hh: 1.0}", r"unknown state 'hh'; states: .*\bh, step_event_at"),
        ("{path: ball.fmu}", "{h: [1.0, 2.0]}", r"initial: 'h' expects a number"),
        ("{path: ball.fmu}", "{g_now: 1.0}", r"'g_now' \(output\) has no start value"),
        ("{path: ball.fmu, plant: robot2dof}", "{}", r"give exactly one"),
        ("{path: nothere.fmu}", "{}", r"FMU file not found"),
    ],
)
def test_bad_options_give_a_clear_error(ball_dir, params, initial, pattern):
    import re

    msg = problems(
        f"""
        blocks:
          ball: {{type: fmu_model_exchange, params: {params}, initial: {initial}}}
        connections: []
        solver: {{step: 0.01, stop: 1.0}}
        """,
        ball_dir,
    )
    assert re.search(pattern, msg), msg
    assert msg.startswith("block 'ball' (fmu_model_exchange)")


def test_interfaces_point_to_each_other(ball_dir, tmp_path):
    """``fmu`` on a Model-Exchange-only FMU says to use fmu_model_exchange, and
    fmu_model_exchange on a co-simulation-only FMU says to use fmu."""
    from tests.cosim.conftest import other_robot_fmu

    msg = problems(
        "blocks:\n  b: {type: fmu, params: {path: ball.fmu}}\nconnections: []\n"
        "solver: {step: 0.1, stop: 1}\n",
        ball_dir,
    )
    assert "Model Exchange only" in msg and "use type fmu_model_exchange" in msg
    other_robot_fmu(tmp_path)
    msg = problems(
        "blocks:\n  b: {type: fmu_model_exchange, params: {path: OtherRobot.fmu}}\n"
        "connections: []\nsolver: {step: 0.1, stop: 1}\n",
        tmp_path,
    )
    assert "no Model Exchange interface" in msg and "use type fmu" in msg


def _master(text: str, base_dir) -> Master:
    return Master(
        api.validate(api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(base_dir)))
    )


def test_failing_initialization_names_the_fmu_log_and_frees(ball_dir):
    m = _master(
        """
        blocks:
          ball: {type: fmu_model_exchange, params: {path: ball.fmu, parameters: {e: 2.0}}}
        connections: []
        solver: {step: 0.01, stop: 0.1}
        """,
        ball_dir,
    )
    r = m.run()
    assert r.status == "failed" and r.error_type == "FMUError"
    assert "FMU block 'ball': initialization at t=0 s failed" in r.error
    assert "e must be in [0, 1]" in r.error  # the FMU's own log
    assert m.dg.nodes["ball"].block.inst is None  # terminated and freed


def test_failed_run_still_frees_the_instance(ball_dir):
    m = _master(
        """
        blocks:
          bad: {type: expression, params: {expr: ["log(0.3 - t)"]}}
          ball: {type: fmu_model_exchange, params: {path: ball.fmu}}
        connections: [bad.y -> ball.f]
        solver: {step: 0.01, stop: 1.0}
        """,
        ball_dir,
    )
    blk = m.dg.nodes["ball"].block
    r = m.run()
    assert r.status == "failed" and 0.2 < r.t_end < 0.4, (r.status, r.t_end, r.error)
    assert blk.inst is None
