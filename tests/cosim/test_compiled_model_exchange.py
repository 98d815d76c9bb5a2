"""Model Exchange FMU blocks in the C engine (cosim.compiled.me_code): the generated C makes
the FMU's FMI calls (time, states, inputs, derivatives, outputs, the end of a step and its
cheap event tests, cosimulation's RK4) and hands the event iteration and a step a time event
splits to Python; the results are the interpreter's bit for bit, its failures the same
FMUError with the same rows. Referees: the interpreter, and the analytic bouncing ball
(tests/cosim/test_model_exchange.py: RK4 is exact on its quadratic flight)."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.compiled import me_code
from cosim.engine.master import Master
from cosim.errors import FMUError
from cosim.fmi.model_exchange import _Instance
from tests.cosim.test_model_exchange import DATA, G1, G2, T_SWITCH, _zip, flight

ROOT = Path(__file__).resolve().parents[2]
ENGINES = ("interpreted", "python", "compiled")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def ball_dir(tmp_path_factory) -> Path:
    """A folder with ball.fmu (data/model_exchange/ball.c, FMI 2.0 Model Exchange)."""
    d = tmp_path_factory.mktemp("ball_c")
    src = DATA / "model_exchange"
    _zip(d, "ball.fmu", src / "ball.c", (src / "ball.xml").read_text(), "ball")
    return d


def run_engines(text: str, base_dir: Path | str = ".") -> dict:
    """{engine: (master, RunResult)} of a fresh scenario per engine."""
    out = {}
    for engine in ENGINES:
        sc = api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(base_dir))
        dg = api.validate(sc)
        dg.scenario.solver.engine = engine
        m = Master(dg)
        rr, _ = api.simulate(dg, master=m)
        out[engine] = (m, rr)
    return out


def assert_same_runs(runs, c: bool = True) -> None:
    """Every engine: the interpreter's status, error, steps and samples (every float's
    bits); the compiled engine ran in C (``c``), else (a monolithic diagram whose state
    events the interpreter locates inside the step) interpreted, saying why."""
    ri = runs["interpreted"][1]
    a = np.frombuffer(ri.data).view(np.int64)
    for engine in ("python", "compiled"):
        r = runs[engine][1]
        assert (r.status, r.error, r.steps) == (ri.status, ri.error, ri.steps), engine
        b = np.frombuffer(r.data).view(np.int64)
        assert a.shape == b.shape and np.array_equal(a, b), engine
    mc = runs["compiled"][0]
    if not c:
        assert mc.engine_used == "interpreted" and "inside monolithic steps" in mc.engine_note
        return
    assert mc.engine_used == "c", mc.engine_note


def rows_of(r) -> np.ndarray:
    return np.frombuffer(r.data).reshape(-1, len(r.columns))


@pytest.fixture
def callbacks(monkeypatch) -> list:
    """The kinds of the C code's calls back into Python (1 step, 2 state, 3 time event,
    4 a split step), recorded."""
    seen: list = []
    orig = me_code.MECall.called_back

    def spy(self, kind, t, h):
        seen.append(kind)
        return orig(self, kind, t, h)

    monkeypatch.setattr(me_code.MECall, "called_back", spy)
    return seen


BALL = """
blocks:
  ball: {{type: fmu_model_exchange, params: {{path: ball.fmu{params}}}}}
connections: []
solver: {{step: {h!r}, stop: {stop!r}, coupling: {coupling}}}
"""


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_ball_state_and_time_events_in_c_bit_identical(ball_dir, coupling, callbacks):
    """The bouncing ball (state events: two bounces; the time event at 0.55 s, inside the
    step [0.54, 0.56]) in C: the interpreter's bits; before the first bounce the exact
    flight (RK4 is exact on a quadratic), the gravity switched where the coupling says."""
    runs = run_engines(BALL.format(params="", h=0.02, stop=1.6, coupling=coupling), ball_dir)
    assert_same_runs(runs, c=coupling == "cosimulation")
    rows = rows_of(runs["compiled"][1])
    cols = runs["compiled"][1].columns
    t, y, g = rows[:, 0], rows[:, cols.index("ball.h[0]")], rows[:, cols.index("ball.g_now[0]")]
    assert rows[-1, cols.index("ball.bounces[0]")] == 2.0
    t_sw = T_SWITCH  # the step split at the time event, in both couplings
    before = rows[:, cols.index("ball.bounces[0]")] == 0.0
    want = [flight(0.0, 1.0, 0.0, t_sw, ti)[0] for ti in t[before]]
    np.testing.assert_allclose(y[before], want, rtol=0, atol=1e-12)
    assert g[np.isclose(t, 0.54)][0] == G1 and g[np.isclose(t, 0.56)][0] == G2
    # cosimulation: C hands every step of a FMU with event indicators to Python, which
    # locates the events (4); monolithic ran interpreted (no C, no callbacks)
    assert callbacks == ([4] * 80 if coupling == "cosimulation" else [])


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_step_event_of_completed_integrator_step_in_c(ball_dir, coupling, callbacks):
    """fmi2CompletedIntegratorStep's enterEventMode flag, read in C: the event iteration
    (in Python) after the first step ending at or after step_event_at = 0.3 s."""
    params = ", parameters: {step_event_at: 0.3}"
    runs = run_engines(BALL.format(params=params, h=0.01, stop=0.4, coupling=coupling), ball_dir)
    assert_same_runs(runs, c=coupling == "cosimulation")
    r = runs["compiled"][1]
    rows = rows_of(r)
    n = rows[:, r.columns.index("ball.step_events[0]")]
    assert n[-1] == 1.0 and rows[np.argmax(n > 0), 0] == rows[rows[:, 0] >= 0.3][0, 0]
    if coupling == "cosimulation":  # the steps (4) and the step event's iteration (1)
        assert sorted(set(callbacks)) == [1, 4] and callbacks.count(1) == 1
    else:
        assert callbacks == []


FLAGSHIP = """
extends: {root}/scenarios/paper/proposed.yaml
blocks:
  master:
    type: fmu_model_exchange
    params:
      plant: robot2dof
      fmi_version: {fmi}
      parameters: {{ext_sign: 1.0, alpha1: 0.26256, alpha3: 0.24194}}
    initial: {{q: [0.5, 1.5], qd: [0.0, 0.0]}}
  slave:
    type: fmu_model_exchange
    params:
      plant: robot2dof
      fmi_version: {fmi}
      parameters: {{ext_sign: -1.0, alpha1: 0.16256, alpha3: 0.14194}}
    initial: {{q: [1.0, 1.0], qd: [0.0, 0.0]}}
solver: {{coupling: monolithic, stop: 0.3}}
"""


@pytest.mark.parametrize("fmi", [2, 3])
def test_flagship_with_me_robots_in_c_bit_identical(fmi):
    """scenarios/paper/proposed.yaml with both robots Model Exchange robot2dof FMUs (in the
    algebraic loop through qdd, substeps 10 of the joined RK4): C gives the interpreter's
    bits, and the run is the native robots' to rounding."""
    runs = run_engines(FLAGSHIP.format(root=ROOT, fmi=fmi))
    assert_same_runs(runs)
    r = runs["compiled"][1]
    nat = api.load(ROOT / "scenarios/paper/proposed.yaml", ["solver.stop=0.3"])
    nat.solver.coupling = "monolithic"
    rn = api.run(nat)
    for name in ("slave.q[0]", "slave.q[1]", "master.q[0]", "master.q[1]"):
        a = rows_of(r)[:, r.columns.index(name)]
        np.testing.assert_allclose(a, rn[name], rtol=0, atol=1e-9)
    assert np.ptp(rn["slave.q[0]"]) > 1e-3  # it moves


ROBOT_COSIM = """
blocks:
  tau: {{type: expression, params: {{expr: ["0.3 * sin(5 * t)", "0.1"]}}}}
  robot:
    type: fmu_model_exchange
    params: {{plant: robot2dof, fmi_version: {fmi}, parameters: {{ext_sign: 1.0}}, substeps: 3}}
    initial: {{q: [0.5, 1.5]}}
connections: [tau.y -> robot.tau]
solver: {{step: 0.01, stop: 1.0, coupling: cosimulation}}
"""


@pytest.mark.parametrize("fmi", [2, 3])
def test_cosimulation_rk4_substeps_in_c_bit_identical(fmi, callbacks):
    """Under cosimulation the block's RK4 (3 substeps, the input held, no time event: no
    Python at all) runs in C: the interpreter's bits."""
    runs = run_engines(ROBOT_COSIM.format(fmi=fmi))
    assert_same_runs(runs)
    r = runs["compiled"][1]
    assert np.ptp(rows_of(r)[:, r.columns.index("robot.q[0]")]) > 0.01
    assert callbacks == []


FAILING = """
blocks:
  tau: {{type: step, params: {{n: 2, time: 0.5, initial: [0.01, 0.0], final: [1.0e308, 0.0]}}}}
  g: {{type: gain, params: {{n: 2, k: {k}}}}}
  plant: {{type: fmu_model_exchange, params: {{plant: robot2dof, fmi_version: {v}}}}}
connections: [tau.y -> g.u, g.y -> plant.tau]
solver: {{step: 0.01, stop: 2.0, coupling: {coupling}}}
record: [plant.q, plant.qdd]
"""


@pytest.mark.parametrize(
    ("k", "coupling", "call"),
    [
        # an infinite torque: the FMU refuses it in its setter
        (10.0, "monolithic", "reading outputs at t=0.5 s failed: fmi{v}Set{real}"),
        (10.0, "cosimulation", "derivatives at t=0.49 s failed: fmi{v}Set{real}"),
        # a finite torque whose acceleration overflows: the getters fail
        (1.0, "monolithic", "reading outputs at t=0.5 s failed: fmi{v}Get{real}"),
        (1.0, "cosimulation", "derivatives at t=0.49 s failed: {der}"),
    ],
)
@pytest.mark.parametrize("v", [2, 3])
def test_a_failing_fmi_call_stops_c_with_the_python_error_and_rows(v, k, coupling, call):
    runs = run_engines(FAILING.format(v=v, k=k, coupling=coupling))
    assert_same_runs(runs)  # the same message (FMU log included), the same rows
    r = runs["compiled"][1]
    real = "Float64" if v == 3 else "Real"
    der = "fmi3GetContinuousStateDerivatives" if v == 3 else "fmi2GetDerivatives"
    assert r.status == "failed" and r.error_type == "FMUError"
    want = call.format(v=v, real=real, der=der)
    assert f"FMU block 'plant': {want} returned status 3 (Error)" in r.error
    assert "FMU log:" in r.error
    rows = rows_of(r)
    assert len(rows) == 50 and rows[-1, 0] == pytest.approx(0.49)
    assert np.isfinite(rows).all()


def test_an_error_in_the_python_event_iteration_is_raised_as_it_was(ball_dir, monkeypatch):
    """An exception in the event iteration C handed to Python (here: made to fail at the
    first bounce) stops the C run with that exception's text and the rows so far."""
    orig = _Instance.event

    def failing(self, t, x, u, what, point=True):
        if "state event" in what:
            raise FMUError(f"FMU block 'ball': {what} failed on purpose")
        return orig(self, t, x, u, what, point)

    monkeypatch.setattr(_Instance, "event", failing)
    text = BALL.format(params="", h=0.01, stop=1.0, coupling="cosimulation")
    runs = run_engines(text, ball_dir)
    assert_same_runs(runs)
    r = runs["compiled"][1]
    # the bounce at 0.4515 s, located inside the step [0.45, 0.46]
    assert r.status == "failed" and "state event at t=0.451524 s failed on purpose" in r.error
    assert len(rows_of(r)) == 46


def test_only_real_scalar_model_exchange_blocks_go_to_c(ball_dir):
    sc = api.loads(
        textwrap.dedent(BALL.format(params="", h=0.01, stop=0.1, coupling="monolithic")),
        filename="t.yaml",
        base_dir=str(ball_dir),
    )
    dg = api.validate(sc)
    blk = dg.nodes["ball"].block
    assert me_code.c_capable(blk)
    assert not me_code.c_capable(object())


@pytest.fixture(scope="module")
def counting_dir(tmp_path_factory) -> Path:
    """A folder with ball.fmu built from data/compiled_me/counting_ball.c: the ball, its
    calls counted, failing from t = 1 s with the counts in its log."""
    d = tmp_path_factory.mktemp("counting_ball")
    xml = (DATA / "model_exchange" / "ball.xml").read_text()
    _zip(d, "ball.fmu", DATA / "compiled_me" / "counting_ball.c", xml, "ball")
    return d


COUNTED = """
blocks:
  push: {{type: step, params: {{n: 1, time: 0.3, initial: [0.0], final: [2.0]}}}}
  ball: {{type: fmu_model_exchange, params: {{path: ball.fmu}}}}
connections: [push.y -> ball.f]
solver: {{step: 0.02, stop: 2.0, coupling: {coupling}}}
"""


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_c_makes_the_same_fmi_calls_with_the_same_skips(counting_dir, coupling):
    """The FMU counts its calls (time, states, inputs, outputs, derivatives, the end of a
    step, the indicators, the event iteration) and logs the counts when it fails at 1 s:
    the C run's log is the interpreter's, so C made as many of each call (it skipped the
    unchanged time, states and inputs, and reused the outputs, where Python does)."""
    runs = run_engines(COUNTED.format(coupling=coupling), counting_dir)
    assert_same_runs(runs, c=coupling == "cosimulation")
    r = runs["compiled"][1]
    assert r.status == "failed" and "fmi2GetDerivatives returned status 3" in r.error
    line = next(ln for ln in r.error.splitlines() if "calls: " in ln)
    counts = dict(
        (k, int(n)) for k, n in (p.rsplit(" ", 1) for p in line.split("calls: ")[1].split(", "))
    )
    assert counts["NewDiscreteStates"] >= 3  # initialization, a bounce, the time event
    assert 0 < counts["SetReal"] < counts["GetDerivatives"]  # unchanged inputs not set again
    assert counts["SetTime"] < counts["GetDerivatives"] + counts["CompletedIntegratorStep"]


@pytest.fixture(scope="module")
def ball3_dir(tmp_path_factory) -> Path:
    """A folder with ball3.fmu (data/model_exchange/ball3.c: the ball in FMI 3.0)."""
    import subprocess
    import zipfile

    import fmpy

    d = tmp_path_factory.mktemp("ball3_c")
    src, so = DATA / "model_exchange", d / "ball3.so"
    inc = Path(fmpy.__file__).parent / "c-code"
    cmd = ["gcc", "-shared", "-fPIC", "-O2", f"-I{inc}", str(src / "ball3.c"), "-lm"]
    subprocess.run([*cmd, "-o", str(so)], check=True)
    with zipfile.ZipFile(d / "ball.fmu", "w") as z:
        z.writestr("modelDescription.xml", (src / "ball3.xml").read_text())
        z.write(so, f"binaries/{fmpy.platform_tuple}/ball3.so")
    return d


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_fmi3_ball_events_in_c_bit_identical(ball3_dir, coupling, callbacks):
    """The FMI 3.0 ball: fmi3CompletedIntegratorStep and fmi3GetEventIndicators in C, the
    events' fmi3UpdateDiscreteStates iteration in Python; the interpreter's bits."""
    runs = run_engines(BALL.format(params="", h=0.02, stop=1.6, coupling=coupling), ball3_dir)
    assert_same_runs(runs, c=coupling == "cosimulation")
    r = runs["compiled"][1]
    assert rows_of(r)[-1, r.columns.index("ball.bounces[0]")] == 2.0
    assert callbacks == ([4] * 80 if coupling == "cosimulation" else [])
