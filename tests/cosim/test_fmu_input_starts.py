"""Start values of unwired FMU inputs (cosim/fmi/starts.py ``input_ports``): a value given in
``parameters:`` or ``initial:`` for an input that no wire drives is what that input holds for
the whole run, in every engine, for ``fmu`` and ``fmu_model_exchange`` blocks, FMI 2 and 3,
and through an SSP export and import; a wire, where there is one, drives it.

The FMU (data/input_starts/integ2.c, integ3.c: co-simulation and model exchange) integrates
its input, der(x) = u from x = x_start = 0, so a held u = 0.5 gives x(t) = 0.5 t exactly
(the co-simulation step is exact, RK4 is exact on a constant). The referee is
``fmpy.simulate_fmu`` with ``start_values={"u": 0.5}`` and no input signal."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim import api
from cosim.ssp import export_ssp, import_ssp
from tests.cosim.fmi_test_fmus import compile_binary, zip_fmu

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

SRC = Path(__file__).parent / "data" / "input_starts"
ENGINES = {"compiled": "c", "python": "python", "interpreted": "interpreted"}
TYPES = {"fmu": "CoSimulation", "fmu_model_exchange": "ModelExchange"}


def build_integ(folder: Path, fmi: int, name: str | None = None, xml: str | None = None) -> Path:
    """``folder/<name>.fmu`` (default ``integ<fmi>``) from data/input_starts/integ<fmi>.c with
    the model description ``xml`` (default: integ<fmi>.xml); the binary is built once per
    folder."""
    ident = f"integ{fmi}"
    so = folder / f"{ident}.so"
    if not so.exists():
        compile_binary(SRC / f"{ident}.c", so)
    xml = xml or (SRC / f"{ident}.xml").read_text()
    return zip_fmu(folder / f"{name or ident}.fmu", xml, so, ident, fmi)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("input_starts")
    for fmi in (2, 3):
        build_integ(d, fmi)
    return d


def scenario(
    fmi: int,
    typ: str,
    engine: str = "compiled",
    starts: str = "",
    extra: str = "",
    coupling: str = "auto",
) -> str:
    """A scenario of one block ``p`` of integ<fmi>.fmu; ``starts`` is ``parameters: {...}``
    (inside params) or ``initial: {...}`` (beside them), ``extra`` more top-level text."""
    params = f"{{path: integ{fmi}.fmu" + (f", {starts}" if starts.startswith("parameters") else "")
    initial = f"\n    {starts}" if starts.startswith("initial") else ""
    return (
        f"blocks:\n  p:\n    type: {typ}\n    params: {params}}}{initial}\n{extra}"
        "record: [p.x]\nsolver: {start: 0.0, stop: 1.0, step: 0.01, "
        f"engine: {engine}, coupling: {coupling}}}\n"
    )


def run(folder: Path, text: str) -> api.Results:
    res = api.run(api.loads(text, base_dir=str(folder), filename="s.yaml"))
    assert res.status == "complete", res.run.get("error")
    return res


def fmpy_x(folder: Path, fmi: int, typ: str, u: float) -> tuple[np.ndarray, np.ndarray]:
    """(time, x) of ``fmpy.simulate_fmu`` on integ<fmi>.fmu with the start value u, no input."""
    import fmpy

    r = fmpy.simulate_fmu(
        str(folder / f"integ{fmi}.fmu"),
        start_values={"u": u},
        stop_time=1.0,
        output_interval=0.01,
        fmi_type=TYPES[typ],
    )
    return r["time"], r["x"]


def x_of(res: api.Results) -> np.ndarray:
    return res.signal("p.x")[:, 0] if res.signal("p.x").ndim == 2 else res.signal("p.x")


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("typ", TYPES)
@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("starts", ["parameters: {u: 0.5}", "initial: {u: 0.5}"])
def test_an_unwired_input_holds_its_given_start_value(folder, fmi, typ, engine, starts):
    ft, fx = fmpy_x(folder, fmi, typ, 0.5)
    np.testing.assert_allclose(fx, 0.5 * ft, rtol=0, atol=1e-12)  # the referee: x = u t
    for coupling in ("cosimulation", "monolithic") if typ != "fmu" else ("auto",):
        res = run(folder, scenario(fmi, typ, engine, starts, coupling=coupling))
        if coupling != "monolithic" or "located inside" not in res.run.get("engine_note", ""):
            assert res.run["engine"] == ENGINES[engine], res.run.get("engine_note")
        t, x = res.time, x_of(res)
        np.testing.assert_allclose(x, 0.5 * t, rtol=0, atol=1e-12)  # x(t) = u t with u = 0.5
        np.testing.assert_allclose(np.interp(ft, t, x), fx, rtol=0, atol=1e-12)


@pytest.mark.parametrize("typ", TYPES)
@pytest.mark.parametrize("fmi", [2, 3])
def test_initial_wins_over_parameters_and_a_wire_wins_over_both(folder, fmi, typ):
    both = "initial: {u: 0.25}"
    text = scenario(fmi, typ, "compiled", both).replace(
        "params: {path: integ", "params: {parameters: {u: 0.5}, path: integ"
    )
    res = run(folder, text)
    np.testing.assert_allclose(x_of(res), 0.25 * res.time, rtol=0, atol=1e-12)
    wired = "  c: {type: constant, params: {n: 1, value: -0.2}}\nconnections: [c.y -> p.u]\n"
    for engine in ENGINES:
        res = run(folder, scenario(fmi, typ, engine, "parameters: {u: 0.5}", wired))
        np.testing.assert_allclose(x_of(res), -0.2 * res.time, rtol=0, atol=1e-12)


@pytest.mark.parametrize("fmi", [2, 3])
def test_an_unwired_input_with_no_start_anywhere_must_be_wired_unless_given(folder, fmi):
    """An input whose model description gives no start (FMI 2 allows it for a ``calculated``
    input's absence, a hand-written one may omit it): unwired it is an error, with a start
    value in ``parameters:`` it runs and holds it."""
    xml = (SRC / f"integ{fmi}.xml").read_text()
    xml = xml.replace(
        '<Real start="0"/></ScalarVariable>\n    <ScalarVariable name="x_start"',
        '<Real/></ScalarVariable>\n    <ScalarVariable name="x_start"',
    )
    xml = xml.replace(
        'causality="input" variability="continuous" start="0"/>',
        'causality="input" variability="continuous"/>',
    )
    build_integ(folder, fmi, f"nostart{fmi}", xml)
    text = scenario(fmi, "fmu", "compiled").replace(f"integ{fmi}.fmu", f"nostart{fmi}.fmu")
    with pytest.raises(Exception, match=r"p\.u.*not connected"):
        api.validate(api.loads(text, base_dir=str(folder), filename="s.yaml"))
    given = text.replace("}\n", ", parameters: {u: 0.5}}\n", 1)
    res = run(folder, given)
    np.testing.assert_allclose(x_of(res), 0.5 * res.time, rtol=0, atol=1e-12)


@pytest.mark.parametrize("fmi", [2, 3])
def test_ssp_round_trip_keeps_the_unwired_input_start(folder, tmp_path, fmi):
    """Exported, the archive holds u = 0.5 (as fmpy's SSD reader reads it, and as
    fmpy.simulate_fmu runs the FMU with it); imported back, the scenario runs the same
    numbers bit for bit."""
    from fmpy.ssp.ssd import read_ssd

    src = tmp_path / "integ.yaml"
    shutil.copy(folder / f"integ{fmi}.fmu", tmp_path)
    src.write_text(scenario(fmi, "fmu", "compiled", "parameters: {u: 0.5}"))
    a = api.run(api.load(src))
    ssp = tmp_path / "integ.ssp"
    export_ssp(src, ssp)
    ssd = read_ssd(str(ssp))
    (comp,) = ssd.system.elements
    values = {
        p.name: float(p.value)
        for b in comp.parameterBindings
        for p in b.parameterValues[0].parameters
    }
    assert values == {"u": 0.5}
    ft, fx = fmpy_x(folder, fmi, "fmu", values["u"])  # another tool, from the archive's value
    back = tmp_path / "back" / "integ.yaml"
    back.parent.mkdir()
    import_ssp(ssp, back)
    assert yaml.safe_load(back.read_text())["blocks"]["p"]["params"]["parameters"] == {"u": 0.5}
    b = api.run(api.load(back))
    assert a.status == b.status == "complete"
    assert np.array_equal(a.time, b.time) and np.array_equal(x_of(a), x_of(b))
    np.testing.assert_allclose(np.interp(ft, b.time, x_of(b)), fx, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x_of(b), 0.5 * b.time, rtol=0, atol=1e-12)
