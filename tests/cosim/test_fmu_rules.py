"""FMI rules an importer must keep, with the hand-written FMU of data/fmi_types/rules3.c
(FMI 3): which calls it makes (an input holding a NaN is set again at every call, in every
engine), in which state it sets a start value (``initial="approx"`` only in the Instantiated
state, as fmpy.simulate_fmu does), how it loads an FMU that can be instantiated only once
per process (each instance its own copy of the library), and how a library that fails to
load is named."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.engine.master import Master
from tests.cosim.fmi_test_fmus import build_test_fmu

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("rules")
    build_test_fmu(d, "rules3")
    build_test_fmu(d, "once3", source="rules3", defines=("ONCE_PER_PROCESS",))
    (d / "broken").mkdir()
    build_test_fmu(d / "broken", "rules3", defines=("MISSING_SYMBOL",))
    return d


def run(text: str, folder: Path, engine: str = "interpreted", **solver):
    sc = api.loads(textwrap.dedent(text), filename="rules.yaml", base_dir=str(folder))
    dg = api.validate(sc)
    dg.scenario.solver.engine = engine
    for k, v in solver.items():
        setattr(dg.scenario.solver, k, v)
    m = Master(dg)
    res, _ = api.simulate(dg, master=m)
    rows = np.frombuffer(res.data).reshape(-1, len(res.columns))
    return m, res, rows


NAN_INPUTS = """
blocks:
  one: {type: expression, params: {expr: "1 + 0*t"}}
  nan_late: {type: expression, params: {expr: "1 + 1e308 * (t + 1) * 0"}}
  f: {type: fmu, params: {path: rules3.fmu}}
  g: {type: fmu, params: {path: rules3.fmu}}
connections: [one.y -> f.u, nan_late.y -> g.u]
solver: {step: 0.1, stop: 1.0}
record: [f.nset, g.nset]
"""


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_an_input_holding_a_nan_is_set_again_at_every_call_in_every_engine(fmus, algorithm):
    """1 + 1e308 (t + 1) 0 is 1 until 1e308 (t + 1) overflows (t >= 0.8: inf * 0 = NaN). An
    unchanged input is not set again, where unchanged is C's == (NaN is never equal): so the
    count of fmi3SetFloat64 calls stays put for the constant input and grows at every
    communication point once the input is NaN, the same in the interpreter, the generated
    Python and C, bit for bit."""
    rows = {}
    for engine in ("interpreted", "python", "compiled"):
        m, res, r = run(NAN_INPUTS, fmus, engine, algorithm=algorithm)
        assert res.status == "complete", res.error
        rows[engine] = r
        if engine == "compiled":
            assert m.engine_used == "c", m.engine_note
    for engine in ("python", "compiled"):
        assert np.array_equal(rows["interpreted"].view(np.int64), rows[engine].view(np.int64))
    t, f_nset, g_nset = rows["interpreted"].T
    assert np.all(np.diff(f_nset) == 0)  # the constant input: set once, at the first point
    late = t >= 0.8 - 1e-9
    assert np.all(np.diff(g_nset[~late]) == 0)
    assert np.all(np.diff(g_nset[late]) > 0), g_nset  # NaN: set at every call from t = 0.8


def test_an_approx_start_value_is_set_before_initialization_mode(fmus):
    """g (a local with initial="approx") may be set in the Instantiated state only; the FMU
    refuses it in Initialization Mode. x' = g u with u = 1 and g = 2: x(1) = 2, as
    fmpy.simulate_fmu gives."""
    from fmpy import simulate_fmu

    ref = simulate_fmu(
        str(fmus / "rules3.fmu"),
        start_values={"g": 2.0, "u": 1.0},
        stop_time=1.0,
        step_size=0.1,
        output=["x"],
    )
    _, res, rows = run(
        """
        blocks:
          a: {type: constant, params: {n: 1, value: [1.0]}}
          f: {type: fmu, params: {path: rules3.fmu, parameters: {g: 2.0}}}
        connections: [a.y -> f.u]
        solver: {step: 0.1, stop: 1.0}
        record: [f.x]
        """,
        fmus,
    )
    assert res.status == "complete", res.error
    # (the sums of ten 0.2 steps round apart: fmpy's last step is cut to end at stop_time)
    assert rows[-1, 1] == pytest.approx(ref["x"][-1], rel=1e-15)
    assert ref["x"][-1] == pytest.approx(2.0, rel=1e-12)  # g = 1 would give 1


TWO_INSTANCES = """
blocks:
  a: {type: expression, params: {expr: "1 + 0*t"}}
  b: {type: expression, params: {expr: "-3 + 0*t"}}
  f1: {type: fmu, params: {path: NAME.fmu}}
  f2: {type: fmu, params: {path: NAME.fmu}}
connections: [a.y -> f1.u, b.y -> f2.u]
solver: {step: 0.1, stop: 1.0}
record: [f1.x, f2.x]
"""


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
def test_an_fmu_instantiable_once_per_process_gets_a_library_per_instance(fmus, engine):
    """once3 keeps x in a global variable and says canBeInstantiatedOnlyOncePerProcess: two
    blocks of it must each load a copy of their own, or they integrate one shared x (their
    sum, -2 t). Each integrates its own input: x1 = t, x2 = -3 t."""
    _, res, rows = run(TWO_INSTANCES.replace("NAME", "once3"), fmus, engine)
    assert res.status == "complete", res.error
    t, x1, x2 = rows.T
    # x at a communication point is the state before that step (outputs, then step)
    assert np.allclose(x1, t, atol=1e-12) and np.allclose(x2, -3 * t, atol=1e-12)
    _, res2, rows2 = run(TWO_INSTANCES.replace("NAME", "rules3"), fmus, engine)
    # the same as the FMU with per-instance state
    assert res2.status == "complete" and np.array_equal(rows, rows2)


def test_a_library_that_fails_to_load_is_named_with_its_block_and_file(fmus):
    sc = api.loads(
        textwrap.dedent(
            """
            blocks:
              a: {type: constant, params: {n: 1, value: [1.0]}}
              plant: {type: fmu, params: {path: rules3.fmu}}
            connections: [a.y -> plant.u]
            solver: {step: 0.1, stop: 1.0}
            """
        ),
        filename="rules.yaml",
        base_dir=str(fmus / "broken"),
    )
    res = api.run(sc)
    assert res.status == "failed"
    msg = res.run["error"]
    assert "FMU block 'plant': instantiation of rules3.fmu failed" in msg, msg
    assert "fmi3GetOutputDerivatives" in msg, msg
