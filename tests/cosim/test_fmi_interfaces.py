"""FMUs the ``fmu`` block cannot run get a correct message (Clocks, Scheduled Execution, no
interface, no binary); a source-only FMU is built with ``cosim fmu compile`` (fmpy's own
routine); ``cosim fmu inspect`` shows every variable of every type, also of FMUs it cannot
run; the DefaultExperiment rule."""

from __future__ import annotations

import shutil
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.cli import main
from cosim.errors import FMUError, ScenarioError
from cosim.fmi.model import default_experiment, read_fmu

TYPES = """\
<TypeDefinitions><EnumerationType name="Modes"><Item name="a" value="1"/>\
<Item name="b" value="2"/></EnumerationType></TypeDefinitions>"""
EVERY_TYPE = """\
<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Every" instantiationToken="{{0-0-0-0-1}}">
  {iface}
  {types}
  <DefaultExperiment startTime="0.5" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt32 name="n" valueReference="1" causality="structuralParameter" variability="fixed"
      start="3"/>
    <Float32 name="v" valueReference="2" causality="input" start="1 2 3">
      <Dimension valueReference="1"/></Float32>
    <Float64 name="m" valueReference="3" causality="output" unit="m">
      <Dimension start="2"/><Dimension start="4"/></Float64>
    <Int8 name="i8" valueReference="4" causality="parameter" variability="fixed" start="-3"/>
    <UInt64 name="u64" valueReference="10" causality="output" variability="discrete"/>
    <Boolean name="flag" valueReference="5" causality="output" variability="discrete"/>
    <String name="label" valueReference="6" causality="parameter" variability="fixed">
      <Start value="hi"/></String>
    <Binary name="blob" valueReference="7" causality="parameter" variability="fixed"/>
    {clock}
    <Enumeration name="mode" valueReference="9" causality="parameter" variability="fixed"
      declaredType="Modes" start="1"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="3"/><Output valueReference="5"/>\
<Output valueReference="10"/></ModelStructure>
</fmiModelDescription>"""
CLOCK = '<Clock name="tick" valueReference="8" causality="input" intervalVariability="triggered"/>'
CS = '<CoSimulation modelIdentifier="every"/>'


def every_type_fmu(path: Path, iface: str = CS, clock: str = CLOCK) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", EVERY_TYPE.format(iface=iface, types=TYPES, clock=clock))
    return path


ONE_FMU = """\
blocks:
  plant: {type: fmu, params: {path: x.fmu}}
solver: {step: 0.01, stop: 0.1}
"""


def problem_of(folder: Path) -> str:
    with pytest.raises(ScenarioError) as ei:
        api.validate(api.loads(ONE_FMU, base_dir=str(folder), filename="t.yaml"))
    (p,) = ei.value.problems
    assert (p.where.file, p.where.line) == ("t.yaml", 2)
    return p.message


@pytest.mark.parametrize(
    "iface,clock,pattern",
    [
        (CS, CLOCK, r"has FMI 3 Clocks \(tick\); teleop-cosim does not run clocked FMUs"),
        (
            '<ScheduledExecution modelIdentifier="every"/>',
            CLOCK,
            r"offers Scheduled Execution only; teleop-cosim runs co-simulation FMUs: export it "
            r"with Co-Simulation \(a built-in solver\) enabled and without Clocks",
        ),
        (
            '<ModelExchange modelIdentifier="every"/><ScheduledExecution modelIdentifier="e"/>',
            CLOCK,
            r"offers Model Exchange and Scheduled Execution only",
        ),
        ("", "", r"declares no interface \(no <CoSimulation>, <ModelExchange> or "),
        (CS, "", r"no binary for this platform .*no binaries\. Export it for this platform"),
    ],
)
def test_fmus_that_cannot_run_get_the_reason(tmp_path, iface, clock, pattern):
    every_type_fmu(tmp_path / "x.fmu", iface, clock)
    msg = problem_of(tmp_path)
    assert "offers no interface" not in msg
    assert pytest.importorskip("re").search(pattern, msg), msg


def test_inspect_shows_every_variable_of_every_type_with_dimensions(tmp_path, capsys):
    path = every_type_fmu(tmp_path / "x.fmu")
    assert main(["fmu", "inspect", str(path)]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines()[6:] if line.strip()}
    expect = {
        "time": ["independent", "continuous", "Float64"],
        "n": ["structuralParameter", "fixed", "UInt32", "3"],
        "v": ["input", "continuous", "Float32", "[n=3]", "1", "2", "3"],
        "m": ["output", "continuous", "Float64", "[2,4]", "m"],
        "i8": ["parameter", "fixed", "Int8", "-3"],
        "u64": ["output", "discrete", "UInt64"],
        "flag": ["output", "discrete", "Boolean"],
        "label": ["parameter", "fixed", "String", "hi"],
        "blob": ["parameter", "fixed", "Binary"],
        "tick": ["input", "discrete", "Clock"],
        "mode": ["parameter", "fixed", "Enumeration", "1"],
    }
    for name, cols in expect.items():
        assert rows[name][1:] == cols, rows[name]
    assert "default experiment: start 0.5, stop 2, step 0.01" in out
    assert "not usable as an fmu block: the FMU has FMI 3 Clocks (tick)" in out


def test_inspect_of_a_non_real_fmi2_fmu_lists_it_and_says_why(tmp_path, capsys):
    md = """<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="I" guid="{x}">
  <CoSimulation modelIdentifier="i"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="output" variability="discrete"
      initial="exact"><Integer start="4"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="1" causality="input" variability="discrete">
      <Boolean start="true"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"""
    with zipfile.ZipFile(tmp_path / "i.fmu", "w") as z:
        z.writestr("modelDescription.xml", md)
    assert main(["fmu", "inspect", str(tmp_path / "i.fmu")]) == 0
    out = capsys.readouterr().out
    assert "k                output              discrete     Integer" in out
    assert "on               input               discrete     Boolean" in out
    assert "not usable as an fmu block: no binary for this platform" in out


@pytest.mark.parametrize(
    "body,expect",
    [
        ('<CoSimulation modelIdentifier="e"/><ModelVariables/>', "(no variables)"),
        ("<ModelVariables/>", "interfaces: none"),
        ('<CoSimulation modelIdentifier="e"/>', "it has no <ModelVariables> element"),
        ('<CoSimulation modelIdentifier="e"/><ModelVariables>', "not well-formed XML"),
    ],
)
@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_inspect_of_a_near_empty_model_description(tmp_path, capsys, body, expect, version):
    token = 'guid="{x}"' if version == "2.0" else 'instantiationToken="{x}"'
    text = f'<fmiModelDescription fmiVersion="{version}" modelName="E" {token}>{body}'
    with zipfile.ZipFile(tmp_path / "e.fmu", "w") as z:
        z.writestr("modelDescription.xml", text + "</fmiModelDescription>")
    code = main(["fmu", "inspect", str(tmp_path / "e.fmu")])
    out, err = capsys.readouterr()
    assert expect in out + err and "Traceback" not in out + err
    assert code == (1 if "element" in expect or "XML" in expect else 0)


def info_with(tmp_path: Path, name: str, de: str):
    text = (
        f'<fmiModelDescription fmiVersion="2.0" modelName="E" guid="{{x}}">'
        f'<CoSimulation modelIdentifier="e"/>{de}<ModelVariables/></fmiModelDescription>'
    )
    with zipfile.ZipFile(tmp_path / name, "w") as z:
        z.writestr("modelDescription.xml", text)
    from fmpy import read_model_description

    class Info:  # what default_experiment reads of an FMUInfo
        md = read_model_description(str(tmp_path / name), validate=False)

    return Info


def test_default_experiment_rule(tmp_path):
    a = info_with(tmp_path, "a.fmu", '<DefaultExperiment startTime="1" stopTime="5"/>')
    b = info_with(
        tmp_path, "b.fmu", '<DefaultExperiment startTime="1" stopTime="4" stepSize="1e-3"/>'
    )
    c = info_with(tmp_path, "c.fmu", "")
    assert default_experiment([a]) == {"start": 1.0, "stop": 5.0}
    assert default_experiment([b]) == {"start": 1.0, "stop": 4.0, "step": 1e-3}
    assert default_experiment([a, b]) == {"start": 1.0}  # stop disagrees, step not in a
    assert default_experiment([a, c]) == {}
    assert default_experiment([]) == {}


# ---- source-only FMUs and `cosim fmu compile` ---------------------------------------------

needs_build = pytest.mark.skipif(
    shutil.which("gcc") is None or shutil.which("cmake") is None, reason="needs gcc and cmake"
)

OPEN_LOOP = """\
blocks:
  tau: {type: expression, params: {expr: ["0.02*sin(3*t)", "-0.03*cos(2*t)"]}}
  plant: {type: fmu, params: {path: x.fmu}, initial: {q: [1.0, 0.2]}}
connections: [tau.y -> plant.tau]
solver: {step: 0.002, stop: 1.0}
"""


def run_fmu(folder: Path):
    res = api.run(api.loads(OPEN_LOOP, base_dir=str(folder), filename="t.yaml"))
    assert res.status == "complete", res.run["error"]
    return np.column_stack([res.signal("plant.q"), res.signal("plant.qd"), res.signal("plant.qdd")])


@needs_build
@pytest.mark.parametrize("fmi", [2, 3])
def test_source_only_fmu_hint_then_cosim_fmu_compile(tmp_path, fmi, capsys):
    from cosim.fmi.block import build_builtin

    built = build_builtin("robot2dof", fmi)
    (tmp_path / "ref").mkdir()
    shutil.copy(built, tmp_path / "ref" / "x.fmu")
    src = tmp_path / "x.fmu"
    with zipfile.ZipFile(built) as zi, zipfile.ZipFile(src, "w") as zo:
        for n in zi.namelist():
            if not n.startswith("binaries/"):
                zo.writestr(n, zi.read(n))
    msg = problem_of(tmp_path)
    assert "no binary for this platform" in msg
    assert f"build the binary with `cosim fmu compile {src}`" in msg
    assert "fmpy.build.build_platform_binary" in msg
    out = tmp_path / "compiled.fmu"
    assert main(["fmu", "compile", str(src), "--out", str(out)]) == 0
    assert f"{out}  (binary built for this platform with fmpy)" in capsys.readouterr().out
    assert not any(n.startswith("binaries/") for n in zipfile.ZipFile(src).namelist())
    assert main(["fmu", "compile", str(src)]) == 0  # in place
    assert read_fmu(src).feedthrough == {"q": (), "qd": (), "qdd": ("tau", "tau_ext")}
    # fmpy's cmake build (Release: -O3) vs ours (-O2 -ffp-contract=off): the same C, no FMA
    # contraction on x86-64 without -march, so the same operations in the same order
    assert np.array_equal(run_fmu(tmp_path), run_fmu(tmp_path / "ref"))


@needs_build
def test_compile_errors_are_clear(tmp_path, capsys):
    every_type_fmu(tmp_path / "x.fmu")
    assert main(["fmu", "compile", str(tmp_path / "x.fmu")]) == 1
    assert "has no sources/ folder: there is nothing to compile" in capsys.readouterr().err
    assert main(["fmu", "compile", str(tmp_path / "nope.fmu")]) == 1
    assert "FMU file not found" in capsys.readouterr().err
    with zipfile.ZipFile(tmp_path / "s.fmu", "w") as z:  # sources but no list of them
        z.writestr("modelDescription.xml", EVERY_TYPE.format(iface=CS, types=TYPES, clock=""))
        z.writestr("sources/every.c", "int x;")
    with pytest.raises(FMUError, match="lists no source files"):
        from cosim.fmi.model import compile_fmu

        compile_fmu(tmp_path / "s.fmu")
    with zipfile.ZipFile(tmp_path / "b.fmu", "w") as z:  # sources that do not compile
        z.writestr(
            "modelDescription.xml",
            textwrap.dedent("""\
                <fmiModelDescription fmiVersion="2.0" modelName="B" guid="{x}">
                <CoSimulation modelIdentifier="b"><SourceFiles><File name="b.c"/></SourceFiles>
                </CoSimulation><ModelVariables><ScalarVariable name="x" valueReference="0"
                causality="output"><Real/></ScalarVariable></ModelVariables><ModelStructure>
                <Outputs><Unknown index="1"/></Outputs></ModelStructure></fmiModelDescription>"""),
        )
        z.writestr("sources/b.c", "this is not C")
    assert main(["fmu", "compile", str(tmp_path / "b.fmu")]) == 1
    err = capsys.readouterr().err
    assert "compiling the sources failed" in err and "Traceback" not in err
