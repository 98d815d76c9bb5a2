"""``type: fmu_model_exchange`` with an FMI 3.0 Model Exchange FMU that has events: the
bouncing ball of data/model_exchange/ball3.c (state, time and step events as ball.c, plus a
structural parameter ``floor`` set in Configuration Mode).

The FMI 3 calls under test: ``fmi3EnterEventMode``, ``fmi3UpdateDiscreteStates`` (its
``nextEventTime`` and ``valuesOfContinuousStatesChanged``), ``fmi3CompletedIntegratorStep``,
``fmi3GetEventIndicators``, ``fmi3EnterConfigurationMode``. References: the analytic ball
(RK4 is exact on its piecewise quadratic flight), fmpy.simulate_fmu with CVode, the FMI 2
ball (ball.c) run through the same block, and the shift identity of the floor."""

from __future__ import annotations

import subprocess
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from tests.cosim.test_model_exchange import G1, G2, T_SWITCH, exact_ball, flight

SRC = Path(__file__).parent / "data" / "model_exchange"


def build(folder: Path, ident: str, fmi: int) -> Path:
    """``folder/ident.fmu`` from data/model_exchange/``ident``.c and .xml, compiled with
    gcc and fmpy's FMI headers (the binary in the FMI version's platform folder)."""
    import fmpy

    so = folder / f"{ident}.so"
    inc = Path(fmpy.__file__).parent / "c-code"
    cmd = ["gcc", "-shared", "-fPIC", "-O2", f"-I{inc}", str(SRC / f"{ident}.c"), "-lm"]
    subprocess.run([*cmd, "-o", str(so)], check=True)
    fmu = folder / f"{ident}.fmu"
    plat = fmpy.platform_tuple if fmi == 3 else fmpy.platform
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", (SRC / f"{ident}.xml").read_text())
        z.write(so, f"binaries/{plat}/{ident}.so")
    return fmu


@pytest.fixture(scope="module")
def balls(tmp_path_factory) -> Path:
    """A folder with ball3.fmu (FMI 3.0) and ball.fmu (FMI 2.0), both Model Exchange."""
    d = tmp_path_factory.mktemp("ball3")
    build(d, "ball3", 3)
    build(d, "ball", 2)
    return d


def ball(
    base_dir: Path,
    step: float,
    stop: float,
    coupling: str,
    *,
    fmu: str = "ball3.fmu",
    params: str = "",
    initial: str = "{}",
    engine: str = "python",
    push: str | None = None,
) -> api.Results:
    """A run of the ball alone (``push``: an expression of t wired to its input f)."""
    blocks = f"ball: {{type: fmu_model_exchange, params: {{path: {fmu}{params}}}, "
    blocks += f"initial: {initial}}}"
    wires = "[]"
    if push:
        blocks += f"\n  push: {{type: expression, params: {{expr: [{push!r}]}}}}"
        wires = "[push.y -> ball.f]"
    text = f"""
blocks:
  {blocks}
connections: {wires}
solver: {{step: {step!r}, stop: {stop!r}, coupling: {coupling}, engine: {engine}}}
"""
    sc = api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(base_dir))
    res = api.run(sc)
    assert res.status == "complete", res.run.get("error")
    return res


def bounce_rows(res: api.Results) -> list[float]:
    """The times of the rows at which the bounce counter went up."""
    n = res["ball.bounces[0]"]
    return [float(res.time[i]) for i in range(1, len(n)) if n[i] > n[i - 1]]


def test_ball3_fmu_is_valid(balls):
    """The FMI 3 test FMU passes fmpy's validation of its model description."""
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(balls / "ball3.fmu")) == []


def test_ball3_state_events_at_the_analytic_bounce_times(balls):
    """fmi3GetEventIndicators' sign change inside a step is located there (to 1e-12 s),
    fmi3EnterEventMode and fmi3UpdateDiscreteStates run, and valuesOfContinuousStatesChanged
    makes the block read the reset states: h(t) is the exact flight to 1e-10 m at every h,
    each bounce seen at the first row after it."""
    for h in (0.016, 0.0032, 0.00064):
        res = ball(balls, h, 1.6, "cosimulation")
        exact, bounces = exact_ball(res.time, 1.6)
        seen = bounce_rows(res)
        assert len(bounces) == len(seen) == 2
        for s, tb in zip(seen, bounces):
            assert 0.0 <= s - tb <= h * (1 + 1e-9)
        assert np.all(res["ball.v[0]"][res.time == seen[0]] > 0)  # the reset was read
        err = np.max(np.abs(res["ball.h[0]"] - exact))
        assert err < 1e-10, (h, err)


def test_ball3_time_event_at_its_time_under_cosimulation(balls):
    """nextEventTime from fmi3UpdateDiscreteStates (0.55 s, inside the step [0.54, 0.56])
    splits the block's own RK4 step: after the first bounce the flight is the exact one
    with the gravity switch at 0.55 s, to rounding."""
    res = ball(balls, 0.02, 1.2, "cosimulation")
    t, y, v = res.time, res["ball.h[0]"], res["ball.v[0]"]
    kb = int(np.argmax(res["ball.bounces[0]"] > 0))
    after = (t > t[kb]) & (res["ball.bounces[0]"] == 1.0)
    want = np.array([flight(t[kb], y[kb], v[kb], T_SWITCH, ti) for ti in t[after]])
    np.testing.assert_allclose(y[after], want[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(v[after], want[:, 1], rtol=0, atol=1e-12)
    g = res["ball.g_now[0]"]
    assert g[np.isclose(t, 0.54)][0] == G1 and g[np.isclose(t, 0.56)][0] == G2


def test_ball3_time_event_under_monolithic_at_its_time(balls):
    """Monolithic: the diagram's step is split at the time event (0.55 s, inside the step
    [0.54, 0.56]): the flight is the exact one with the switch at 0.55 s, not at 0.56 s."""
    res = ball(balls, 0.02, 1.2, "monolithic")
    t, y, v = res.time, res["ball.h[0]"], res["ball.v[0]"]
    kb = int(np.argmax(res["ball.bounces[0]"] > 0))
    after = (t > t[kb]) & (res["ball.bounces[0]"] == 1.0)
    want = [flight(t[kb], y[kb], v[kb], T_SWITCH, ti)[0] for ti in t[after]]
    np.testing.assert_allclose(y[after], want, rtol=0, atol=1e-12)
    wrong = [flight(t[kb], y[kb], v[kb], 0.56, ti)[0] for ti in t[after]]
    assert np.max(np.abs(y[after] - wrong)) > 1e-4
    g = res["ball.g_now[0]"]
    assert g[np.isclose(t, 0.54)][0] == G1 and g[np.isclose(t, 0.56)][0] == G2


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_ball3_step_event_from_completed_integrator_step(balls, coupling):
    """fmi3CompletedIntegratorStep's enterEventMode runs the event iteration after the
    first step ending at or after step_event_at (0.3 s: the row 0.31 s with h = 0.01)."""
    res = ball(balls, 0.01, 0.4, coupling, params=", parameters: {step_event_at: 0.3}")
    n = res["ball.step_events[0]"]
    assert n[-1] == 1.0
    assert res.time[np.argmax(n > 0)] == res.time[res.time >= 0.3][0]
    assert np.all(res["ball.bounces[0]"] == 0.0)


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_ball3_is_the_fmi2_ball(balls, coupling):
    """The FMI 3 and the FMI 2 ball (the same equations through the other standard's
    calls) give the same run: every column, with an input force following the stages
    (monolithic) or held (cosimulation), all three kinds of event on the way. Both compute
    the same floating-point operations in the same order, so "to rounding" is bit for bit."""
    kw = dict(params=", parameters: {step_event_at: 0.7}", push="0.5 * sin(5 * t)")
    r3 = ball(balls, 0.01, 2.0, coupling, **kw)
    r2 = ball(balls, 0.01, 2.0, coupling, fmu="ball.fmu", **kw)
    assert r3.columns == r2.columns
    assert r3["ball.bounces[0]"][-1] >= 2 and r3["ball.step_events[0]"][-1] == 1
    assert r3["ball.g_now[0]"][-1] == G2
    np.testing.assert_array_equal(r3.data, r2.data)


def test_ball3_against_fmpy_cvode(balls):
    """fmpy.simulate_fmu (FMI 3 Model Exchange, CVode, rtol 1e-10, its own root finding)
    as the referee: the block's ball at h = 0.2 ms is within O(h) of it, and closer than
    at 2 ms."""
    import fmpy

    ref = fmpy.simulate_fmu(
        str(balls / "ball3.fmu"),
        solver="CVode",
        relative_tolerance=1e-10,
        stop_time=1.5,
        output_interval=0.002,
        output=["h", "v"],
    )
    errs = []
    for h in (0.002, 0.0002):
        res = ball(balls, h, 1.5, "cosimulation")
        yi = np.interp(ref["time"], res.time, res["ball.h[0]"])
        errs.append(np.max(np.abs(yi - ref["h"])))
    assert errs[1] < 2e-3 and errs[1] < errs[0] / 4, errs


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_ball3_engines_bit_identical(balls, coupling):
    """The engines give the same run bit for bit, events and all (``compiled``: whichever
    way it runs the block)."""
    engines = ("interpreted", "python", "compiled")
    runs = [ball(balls, 0.01, 1.6, coupling, engine=e) for e in engines]
    for r in runs[1:]:
        assert np.array_equal(r.data, runs[0].data)
    assert runs[0].run["engine"] == "interpreted"
    assert runs[0]["ball.bounces[0]"][-1] == 2.0


# -- the structural parameter: Configuration Mode -----------------------------------------
def test_floor_is_refused_outside_configuration_mode(balls):
    """The test FMU itself refuses its structural parameter outside Configuration Mode
    (fmpy.simulate_fmu sets start values in Initialization Mode), so a run of the block
    that takes it has set it in Configuration Mode."""
    import fmpy

    with pytest.raises(Exception, match="fmi3SetFloat64"):
        fmpy.simulate_fmu(str(balls / "ball3.fmu"), start_values={"floor": 0.25}, stop_time=0.1)


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_structural_parameter_set_in_configuration_mode(balls, coupling):
    """``parameters: {floor: 0.25}`` (a structuralParameter) goes in Configuration Mode,
    ``g1`` (an ordinary parameter, refused there) in Initialization Mode. The ball on a
    floor at 0.25 m from h = 1 m is the ball on the floor 0 from h = 0.75 m shifted up by
    0.25 m (to rounding), and its first bounce comes at sqrt(2 0.75 / g1) (up to one step
    late); before it, h = 1 - g1 t^2 / 2 exactly (RK4 on a quadratic)."""
    g1, h = 4.0, 0.01
    common = ", t_switch: 5.0, g1: 4.0"
    up = ball(balls, h, 2.0, coupling, params=f", parameters: {{floor: 0.25{common}}}")
    low = ball(
        balls, h, 2.0, coupling, params=f", parameters: {{{common[2:]}}}", initial="{h: 0.75}"
    )
    tb = np.sqrt(2 * 0.75 / g1)
    seen = bounce_rows(up)
    assert len(seen) >= 2 and 0.0 <= seen[0] - tb <= h * (1 + 1e-9)
    t = up.time
    before = t < tb
    want = 1 - g1 * t[before] ** 2 / 2
    np.testing.assert_allclose(up["ball.h[0]"][before], want, rtol=0, atol=1e-14)
    assert bounce_rows(low) == seen
    np.testing.assert_allclose(up["ball.h[0]"], low["ball.h[0]"] + 0.25, rtol=0, atol=1e-12)
    np.testing.assert_allclose(up["ball.v[0]"], low["ball.v[0]"], rtol=0, atol=1e-12)
    assert np.min(up["ball.h[0]"]) > 0.25 - h * 3.0  # never far below the raised floor


def test_array_states_give_a_clear_error(balls, tmp_path):
    """An FMI 3 array as a continuous state (here v and der(v) of one element) is refused
    at validation with what to do, not run with a wrong number of states."""
    import fmpy

    from cosim.errors import ScenarioError

    xml = (SRC / "ball3.xml").read_text()
    for name, rest in (("v", 'start="0"'), ("der(v)", 'derivative="3"')):
        head = f'<Float64 name="{name}" '
        line = next(s for s in xml.splitlines() if head in s)
        xml = xml.replace(
            line, line.replace(f"{rest}/>", f'{rest}><Dimension start="1"/></Float64>')
        )
    with zipfile.ZipFile(tmp_path / "arr.fmu", "w") as z:
        z.writestr("modelDescription.xml", xml)
        z.write(balls / "ball3.so", f"binaries/{fmpy.platform_tuple}/ball3.so")
    text = """
    blocks:
      ball: {type: fmu_model_exchange, params: {path: arr.fmu}}
    connections: []
    solver: {step: 0.01, stop: 0.1}
    """
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(tmp_path)))
    msg = "\n".join(p.message for p in ei.value.problems)
    assert msg.startswith("block 'ball' (fmu_model_exchange)")
    assert "state derivative(s) der(v) are FMI 3 arrays" in msg and "scalar states" in msg


# -- FMI 3 arrays sized by a structural parameter (vec3.c) --------------------------------
@pytest.fixture(scope="module")
def vec_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("vec3")
    build(d, "vec3", 3)
    return d


def vec_run(base_dir: Path, n: int | None, expr: list[str], coupling: str) -> api.Results:
    given = f"n: {n}, k: 0.5" if n else "k: 0.5"
    text = f"""
    blocks:
      src: {{type: expression, params: {{expr: {expr!r}}}}}
      v: {{type: fmu_model_exchange, params: {{path: vec3.fmu, parameters: {{{given}}}}},
          initial: {{s: 1.0}}}}
    connections: [src.y -> v.u]
    solver: {{step: 0.1, stop: 1.0, coupling: {coupling}}}
    """
    res = api.run(api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(base_dir)))
    assert res.status == "complete", res.run.get("error")
    return res


def test_vec3_fmu_is_valid(vec_dir):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(vec_dir / "vec3.fmu")) == []


@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
def test_structural_parameter_sizes_the_array_ports(vec_dir, coupling):
    """n = 3 (fmi3SetUInt64 in Configuration Mode; the FMU refuses it elsewhere) makes the
    array input u and output y ports of 3, set and read with nValues = 3, and 3 event
    indicators: with u = (1, 2, 3)
    and k = 0.5, der(s) = k sum(u) = 3, so s = 1 + 3 t and y = (1, 2, 3) s, exactly (RK4 on
    a line)."""
    res = vec_run(vec_dir, 3, ["1.0", "2.0", "3.0"], coupling)
    t, s = res.time, res["v.s[0]"]
    np.testing.assert_allclose(s, 1 + 3 * t, rtol=0, atol=1e-13)
    for i in range(3):
        np.testing.assert_allclose(res[f"v.y[{i}]"], (i + 1) * s, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(res["v.der_s[0]"], np.full_like(t, 3.0))
    assert "v.y[3]" not in res.columns
    # the 3 event indicators z[i] = s - (i + 0.25) (fmi3GetEventIndicators with 3 values,
    # not fmpy's count from the start n = 2): s crosses 1.25, 2.25, 3.25 at t = 1/12, 5/12,
    # 3/4, each handled at the end of its step (the rows 0.1, 0.5, 0.8)
    level = res["v.level[0]"]
    ups = [round(float(t[i]), 9) for i in range(1, len(t)) if level[i] > level[i - 1]]
    assert ups == [0.1, 0.5, 0.8] and level[0] == 0.0 and level[-1] == 3.0


def test_default_structural_parameter_and_array_input_default(vec_dir):
    """Without n (its start, 2) the ports have 2 elements, the input's default is its start
    (0 0); with u = (1, t) under monolithic (the input following the RK4 stages),
    s = 1 + k (t + t^2 / 2) exactly."""
    text = """
    blocks:
      v: {type: fmu_model_exchange, params: {path: vec3.fmu}}
    connections: []
    solver: {step: 0.1, stop: 1.0}
    """
    dg = api.validate(api.loads(textwrap.dedent(text), filename="t.yaml", base_dir=str(vec_dir)))
    blk = dg.nodes["v"].block
    assert [(p.name, p.size, p.default) for p in blk.inputs] == [("u", 2, (0.0, 0.0))]
    assert (blk.outputs[0].name, blk.outputs[0].size) == ("y", 2)
    res = vec_run(vec_dir, None, ["1.0", "t"], "monolithic")
    t = res.time
    np.testing.assert_allclose(res["v.s[0]"], 1 + 0.5 * (t + t * t / 2), rtol=0, atol=1e-13)
    np.testing.assert_allclose(res["v.y[1]"], 2 * res["v.s[0]"], rtol=0, atol=1e-13)
