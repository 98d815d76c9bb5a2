"""Messages and solver times around FMU blocks: the parameters that set an output's initial
value (``<InitialUnknowns>``, else by name), DefaultExperiment for ``fmu_model_exchange``
blocks too, a non-zero FMU start time, a clocked FMU as Model Exchange, and FMI 3 structural
parameters' min/max checked at validation. FMUs: data/input_starts (der(x) = u)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.errors import ScenarioError
from tests.cosim.test_fmi_interfaces import CLOCK, CS, every_type_fmu
from tests.cosim.test_fmu_input_starts import SRC, build_integ, x_of

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


def xml(fmi: int, de: str = "", drop: str = "", add: str = "") -> str:
    """integ<fmi>.xml with a DefaultExperiment ``de``, the text ``drop`` removed and the
    variables ``add`` appended."""
    text = (SRC / f"integ{fmi}.xml").read_text()
    if de:
        text = text.replace("<ModelVariables>", f"{de}\n  <ModelVariables>", 1)
    if drop:
        assert drop in text
        text = text.replace(drop, "")
    return text.replace("</ModelVariables>", f"{add}</ModelVariables>", 1)


def problems(folder: Path, text: str) -> str:
    with pytest.raises(ScenarioError) as e:
        api.validate(api.loads(text, base_dir=str(folder), filename="h.yaml"))
    return str(e.value)


def block(fmu: str, typ: str = "fmu", params: str = "", initial: str = "") -> str:
    extra = f"\n    initial: {initial}" if initial else ""
    head = f"blocks:\n  p:\n    type: {typ}\n    params: {{path: {fmu}{params}}}"
    return f"{head}{extra}\nrecord: [p.x]\n"


SOLVER = "solver: {stop: 0.1, step: 0.01}\n"
NO_INITIAL_UNKNOWN = {
    2: '<Unknown index="1" dependencies="4"/>',
    3: '<InitialUnknown valueReference="1" dependencies="4"/>',
}


@pytest.mark.parametrize("fmi", [2, 3])
def test_an_output_start_names_the_parameters_that_set_it(tmp_path, fmi):
    build_integ(tmp_path, fmi, "a", xml(fmi))
    msg = problems(tmp_path, block("a.fmu", initial="{x: 1.0}") + SOLVER)
    assert re.search(
        r"h\.yaml:3: .*block 'p' \(fmu\): initial: 'x' \(output\) has no start value to set; "
        r"its initial value is calculated from x_start \(<InitialUnknowns>\): set that in "
        r"'parameters' instead",
        msg,
    ), msg
    # without the dependencies: the parameters named like it, with 0 / start / init
    par2 = (
        '<ScalarVariable name="{}" valueReference="{}" causality="parameter" '
        'variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>'
    )
    par3 = '<Float64 name="{}" valueReference="{}" causality="parameter" variability="fixed"/>'
    par = par2 if fmi == 2 else par3
    add = par.format("x0", 7) + par.format("gain", 8)
    build_integ(tmp_path, fmi, "b", xml(fmi, drop=NO_INITIAL_UNKNOWN[fmi], add=add))
    msg = problems(tmp_path, block("b.fmu", initial="{x: 1.0}") + SOLVER)
    assert "parameters that may set its initial value (by name): x_start, x0: set one" in msg
    assert "gain" not in msg


@pytest.mark.parametrize("typ", ["fmu", "fmu_model_exchange"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_default_experiment_gives_the_solver_for_both_interfaces(tmp_path, fmi, typ):
    de = '<DefaultExperiment startTime="0" stopTime="0.5" stepSize="0.01"/>'
    build_integ(tmp_path, fmi, "e", xml(fmi, de))
    sc = api.loads(
        block("e.fmu", typ, ", parameters: {u: 0.5}"), base_dir=str(tmp_path), filename="h.yaml"
    )
    res = api.run(sc)
    assert res.status == "complete", res.run.get("error")
    assert res.run["solver_from_fmus"] == {"start": 0.0, "stop": 0.5, "step": 0.01}
    assert len(res.time) == 51
    np.testing.assert_allclose(x_of(res), 0.5 * res.time, rtol=0, atol=1e-12)


@pytest.mark.parametrize("typ", ["fmu", "fmu_model_exchange"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_a_non_zero_fmu_start_time(tmp_path, fmi, typ):
    de = '<DefaultExperiment startTime="1" stopTime="3"/>'
    build_integ(tmp_path, fmi, f"integ{fmi}", xml(fmi, de))
    fmu = f"integ{fmi}.fmu"
    # no step anywhere: say what the FMUs gave, that the run starts at 1 s, and what to set
    msg = problems(tmp_path, block(fmu, typ))
    assert re.search(
        rf"h\.yaml:1: solver: solver\.step is required \(s\).*p \({fmu}\): startTime=1, "
        r"stopTime=3, no stepSize; set solver\.step in the scenario \(the run starts at 1 s, "
        r"the FMUs' startTime\)",
        msg,
    ), msg
    # a step that does not divide the FMU's span: the scenario's line, not a command line
    msg = problems(tmp_path, block(fmu, typ) + "solver: {step: 0.3}\n")
    assert "<command line>" not in msg
    assert re.search(
        r"h\.yaml:6: solver: solver\.stop - solver\.start \(2\.0\) is not a whole", msg
    )
    assert "solver.start = 1 s, solver.stop = 3 s: taken from the FMUs' DefaultExperiment" in msg
    # a stop before the FMU's start: say the FMU starts at 1 s and what to give
    msg = problems(tmp_path, block(fmu, typ) + "solver: {step: 0.01, stop: 0.5}\n")
    assert "the FMUs start at 1 s: give solver.start (e.g. 0.0) or a solver.stop after it" in msg
    # the step only: it runs from 1 s to 3 s as fmpy runs it (x = u (t - 1))
    text = block(fmu, typ, ", parameters: {u: 0.5}") + "solver: {step: 0.01}\n"
    res = api.run(api.loads(text, base_dir=str(tmp_path), filename="h.yaml"))
    assert res.status == "complete" and res.time[0] == 1.0 and res.time[-1] == pytest.approx(3.0)
    np.testing.assert_allclose(x_of(res), 0.5 * (res.time - 1.0), rtol=0, atol=1e-12)
    import fmpy

    r = fmpy.simulate_fmu(
        str(tmp_path / fmu),
        start_values={"u": 0.5},
        output_interval=0.01,
        fmi_type="CoSimulation" if typ == "fmu" else "ModelExchange",
    )
    assert r["time"][0] == 1.0
    np.testing.assert_allclose(np.interp(r["time"], res.time, x_of(res)), r["x"], atol=1e-12)


@pytest.mark.parametrize(
    "iface",
    [
        CS,
        '<ModelExchange modelIdentifier="every"/>',
        '<ScheduledExecution modelIdentifier="every"/>',
    ],
    ids=["cs", "me", "se"],
)
def test_a_clocked_fmu_as_model_exchange_says_clocks(tmp_path, iface):
    every_type_fmu(tmp_path / "x.fmu", iface, CLOCK)
    text = "blocks:\n  plant: {type: fmu_model_exchange, params: {path: x.fmu}}\n" + SOLVER
    msg = problems(tmp_path, text)
    assert "co-simulation only" not in msg
    assert re.search(
        r"has FMI 3 Clocks \(tick\); teleop-cosim does not run clocked FMUs .*type fmu and "
        r"fmu_model_exchange alike\), and it offers (Co-Simulation|Model Exchange|Scheduled "
        r"Execution): export it without clocks",
        msg,
    ), msg


@pytest.mark.parametrize("typ", ["fmu", "fmu_model_exchange"])
@pytest.mark.parametrize("value,ok", [(0.5, True), (2.0, True), (2.5, False), (-1.0, False)])
def test_structural_parameter_range_is_checked_at_validation(tmp_path, typ, value, ok):
    add = (
        '<Float64 name="gain" valueReference="9" causality="structuralParameter" '
        'variability="fixed" start="1" min="0" max="2"/>'
    )
    build_integ(tmp_path, 3, "s", xml(3, add=add))
    text = block("s.fmu", typ, f", parameters: {{gain: {value}}}") + SOLVER
    sc = api.loads(text, base_dir=str(tmp_path), filename="h.yaml")
    if ok:
        api.validate(sc)
        return
    msg = problems(tmp_path, text)
    assert re.search(
        rf"h\.yaml:3: .*block 'p' \({typ}\): parameters: structural parameter 'gain' must be "
        rf"in \[0, 2\] \(its min/max\), got {value}",
        msg,
    ), msg


def test_an_fmu_path_that_is_a_fifo_is_refused_at_once_naming_what_it_is(tmp_path):
    """Reading a FIFO would hang; a folder or a FIFO is 'not a regular file', not 'not found'."""
    import os
    import subprocess
    import sys

    fifo = tmp_path / "plant.fmu"
    os.mkfifo(fifo)
    scen = tmp_path / "s.yaml"
    scen.write_text(
        "blocks:\n  p: {type: fmu, params: {path: plant.fmu}}\nsolver: {step: 0.1, stop: 1}\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "cosim", "validate", str(scen)],
        capture_output=True, text=True, timeout=30,
    )  # fmt: skip
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "plant.fmu is not a regular file, so not an FMU" in proc.stderr
