"""``cosim ssp export`` / ``import``: an FMU-only scenario as an SSP 1.0 archive and back, read
by fmpy's own SSP reader, and a round trip that runs bit for bit the same."""

from __future__ import annotations

import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim import api
from cosim.cli import main
from cosim.ssp import SSPError, export_ssp, import_ssp
from tests.cosim.conftest import other_robot_fmu

DATA = Path(__file__).parent / "data"
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

PORTS = (
    "ports: {tau: [torque1, torque2], tau_ext: [ext1, ext2], q: [pos1, pos2], "
    "qd: [vel1, vel2], qdd: [acc1, acc2]}"
)
# robot A swings from its initial velocity; its positions are robot B's external torque
CHAIN = f"""\
description: two robots in a chain
blocks:
  A:
    type: fmu
    params: {{path: robot.fmu, {PORTS}, parameters: {{inertia_a1: 0.07}}}}
    initial: {{qd: [0.5, -0.3]}}
  B:
    type: fmu
    params: {{path: robot.fmu, {PORTS}, parameters: {{ext_gain: 2.0, inertia_a3: 0.05}}}}
connections:
  - A.q -> B.tau_ext
record: [A.q, A.qd, B.q, B.qd, B.qdd]
solver: {{step: 0.002, stop: 0.5}}
"""


@pytest.fixture(scope="module")
def robot(tmp_path_factory) -> Path:
    """The hand-written OtherRobot FMU (tests/cosim/data/other_robot.*), built with gcc."""
    return other_robot_fmu(tmp_path_factory.mktemp("ssp_fmu"), "robot.fmu")


@pytest.fixture
def chain(tmp_path, robot) -> Path:
    shutil.copy(robot, tmp_path / "robot.fmu")
    path = tmp_path / "chain.yaml"
    path.write_text(CHAIN)
    return path


def test_export_is_read_by_fmpy(chain, robot, tmp_path):
    from fmpy.ssp.ssd import read_ssd

    out = tmp_path / "chain.ssp"
    assert main(["ssp", "export", str(chain), "-o", str(out)]) == 0
    ssd = read_ssd(str(out), validate=True)  # against the SSP 1.0 schema fmpy ships
    comps = {c.name: c for c in ssd.system.elements}
    assert sorted(comps) == ["A", "B"]
    assert comps["A"].source == "resources/A.fmu"
    assert {(c.name, c.kind) for c in comps["B"].connectors} >= {
        ("torque1", "input"),
        ("ext2", "input"),
        ("pos1", "output"),
        ("acc2", "output"),
    }
    cons = {
        (c.startElement, c.startConnector, c.endElement, c.endConnector)
        for c in ssd.system.connections
    }
    assert cons == {("A", "pos1", "B", "ext1"), ("A", "pos2", "B", "ext2")}

    def values(name):
        (binding,) = comps[name].parameterBindings
        (pset,) = binding.parameterValues
        return {p.name: (p.type, float(p.value)) for p in pset.parameters}

    assert values("A") == {
        "inertia_a1": ("Real", 0.07),
        "vel1": ("Real", 0.5),
        "vel2": ("Real", -0.3),
    }
    assert values("B") == {"ext_gain": ("Real", 2.0), "inertia_a3": ("Real", 0.05)}
    with zipfile.ZipFile(out) as z:
        assert z.read("resources/B.fmu") == robot.read_bytes()
        text = z.read("SystemStructure.ssd").decode()
    assert 'startTime="0.0" stopTime="0.5"' in text
    assert 'type="org.teleop-cosim.solver"' in text and 'step="0.002"' in text


def test_round_trip_runs_bit_for_bit(chain, tmp_path):
    ssp, back = tmp_path / "chain.ssp", tmp_path / "back" / "chain.yaml"
    back.parent.mkdir()
    export_ssp(chain, ssp)
    assert main(["ssp", "import", str(ssp), "-o", str(back)]) == 0
    assert (back.parent / "chain_ssp" / "resources" / "A.fmu").is_file()
    assert main(["validate", str(back)]) == 0
    doc = yaml.safe_load(back.read_text())
    assert doc["solver"]["step"] == 0.002 and doc["solver"]["stop"] == 0.5
    assert doc["blocks"]["A"]["params"]["parameters"] == {
        "inertia_a1": 0.07,
        "vel1": 0.5,
        "vel2": -0.3,
    }
    # the FMU block's own grouping: other_robot's names (pos1, ...) are one port each
    assert doc["blocks"]["B"]["params"]["ports"]["ext1"] == ["ext1"]
    assert sorted(doc["connections"]) == ["A.pos1 -> B.ext1", "A.pos2 -> B.ext2"]
    a = api.run(api.load(chain))
    b = api.run(api.load(back))
    assert a.status == b.status == "complete"
    assert np.array_equal(a.time, b.time) and len(a.time) == 251
    for blk in "AB":
        for port, names in (("q", "pos"), ("qd", "vel")):
            for i in range(2):
                assert np.array_equal(a[f"{blk}.{port}[{i}]"], b[f"{blk}.{names}{i + 1}[0]"])
    for i in range(2):
        assert np.array_equal(a[f"B.qdd[{i}]"], b[f"B.acc{i + 1}[0]"])
    assert np.ptp(a["B.qdd[0]"]) > 0.1  # B is driven through the connection
    # and exported again, the imported scenario gives the same connections and values
    export_ssp(back, tmp_path / "again.ssp")
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(tmp_path / "again.ssp"))
    assert len(ssd.system.connections) == 2


SSD_HEAD = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<ssd:SystemStructureDescription version="1.0" name="hand"\n'
    '  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"\n'
    '  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"\n'
    '  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">\n'
)
SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="p"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="ext_gain"><ssv:Real value="-1.5"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def archive(path: Path, system: str, robot: Path | None, files: dict | None = None) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        tail = "</ssd:SystemStructureDescription>\n"
        z.writestr("SystemStructure.ssd", SSD_HEAD + system + tail)
        if robot is not None:
            z.write(robot, "resources/robot.fmu")
        for name, text in (files or {}).items():
            z.writestr(name, text)
    return path


def component(name: str, inner: str = "") -> str:
    return f'<ssd:Component name="{name}" source="resources/robot.fmu">{inner}</ssd:Component>'


def test_import_ssv_system_bindings_reversed_connection_and_defaults(robot, tmp_path):
    """A hand-written SSD: a .ssv parameter set, System-level bindings (``B.vel1``, and
    ``prefix="B."``),
    a connection written input-first, no DefaultExperiment (documented defaults), a component
    name that is not an identifier, and two components sharing one FMU file."""
    system = (  # in the schema's order: ParameterBindings, Elements, Connections
        '<ssd:System name="s">'
        "<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>"
        '<ssv:ParameterSet version="1.0" name="sys"><ssv:Parameters>'
        '<ssv:Parameter name="B.vel1"><ssv:Real value="0.25"/></ssv:Parameter>'
        "</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>"
        '<ssd:ParameterBinding prefix="B."><ssd:ParameterValues>'
        '<ssv:ParameterSet version="1.0" name="b"><ssv:Parameters>'
        '<ssv:Parameter name="inertia_a2"><ssv:Real value="0.003"/></ssv:Parameter>'
        "</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>"
        "</ssd:ParameterBindings><ssd:Elements>"
        + component(
            "robot-1",
            '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/>'
            "</ssd:ParameterBindings>",
        )
        + component("B")
        + "</ssd:Elements><ssd:Connections>"
        '<ssd:Connection startElement="B" startConnector="ext1" endElement="robot-1" '
        'endConnector="pos1"/></ssd:Connections></ssd:System>'
    )
    ssp = archive(tmp_path / "hand.ssp", system, robot, {"resources/p.ssv": SSV})
    from fmpy.ssp.ssd import read_ssd

    read_ssd(str(ssp), validate=True)  # a valid SSD, as fmpy reads it
    out = tmp_path / "hand.yaml"
    notes = import_ssp(ssp, out, fmu_dir=tmp_path / "fmus")
    assert any("solver.step = 0.001 s" in n for n in notes)
    assert any("solver.stop = 1 s" in n for n in notes)
    doc = yaml.safe_load(out.read_text())
    assert sorted(doc["blocks"]) == ["B", "robot_1"]
    assert doc["blocks"]["robot_1"]["params"]["parameters"] == {"ext_gain": -1.5}
    assert doc["blocks"]["B"]["params"]["parameters"] == {"vel1": 0.25, "inertia_a2": 0.003}
    assert doc["blocks"]["B"]["params"]["path"] == "fmus/resources/robot.fmu"
    assert doc["connections"] == ["robot_1.pos1 -> B.ext1"]
    assert doc["solver"] == {"step": 0.001, "stop": 1.0}
    assert api.run(api.load(out)).status == "complete"


def bad_case(name: str, tmp_path: Path, robot: Path) -> Path:
    ok = '<ssd:System name="s"><ssd:Elements>' + component("A") + "</ssd:Elements>"
    cases = {
        "nested": ok.replace("</ssd:Elements>", '<ssd:System name="inner"/></ssd:Elements>')
        + "</ssd:System>",
        "dictionary": ok.replace(
            "</ssd:Elements>",
            '<ssd:SignalDictionaryReference name="d" dictionary="x"/></ssd:Elements>',
        )
        + "</ssd:System>",
        "transform": ok + "<ssd:Connections>"
        '<ssd:Connection startElement="A" startConnector="pos1" endElement="A" '
        'endConnector="ext1"><ssc:LinearTransformation factor="2"/></ssd:Connection>'
        "</ssd:Connections></ssd:System>",
        "outer": ok + "<ssd:Connections>"
        '<ssd:Connection startConnector="u" endElement="A" endConnector="ext1"/>'
        "</ssd:Connections></ssd:System>",
        "connector": ok + "<ssd:Connections>"
        '<ssd:Connection startElement="A" startConnector="nope" endElement="A" '
        'endConnector="ext1"/></ssd:Connections></ssd:System>',
        "two_inputs": ok + "<ssd:Connections>"
        '<ssd:Connection startElement="A" startConnector="torque1" endElement="A" '
        'endConnector="ext1"/></ssd:Connections></ssd:System>',
        "parameter": ok.replace(
            "></ssd:Component>",
            "><ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>"
            '<ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>'
            '<ssv:Parameter name="mass"><ssv:Real value="1"/></ssv:Parameter>'
            "</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>"
            "</ssd:ParameterBindings></ssd:Component>",
        )
        + "</ssd:System>",
        "escape": ok.replace("resources/robot.fmu", "../robot.fmu") + "</ssd:System>",
        "missing_ssv": ok.replace(
            "></ssd:Component>",
            '><ssd:ParameterBindings><ssd:ParameterBinding source="p.ssv"/>'
            "</ssd:ParameterBindings></ssd:Component>",
        )
        + "</ssd:System>",
    }
    if name == "missing_fmu":
        return archive(tmp_path / "x.ssp", ok + "</ssd:System>", None)
    if name == "not_xml":
        return archive(tmp_path / "x.ssp", "<ssd:System", robot)
    return archive(tmp_path / "x.ssp", cases[name], robot)


@pytest.mark.parametrize(
    "case,message",
    [
        ("missing_fmu", r"component 'A' references resources/robot\.fmu, which the archive"),
        ("not_xml", r"SystemStructure\.ssd: not well-formed XML"),
        ("nested", r"<System> is not supported by cosim ssp import"),
        ("dictionary", r"<SignalDictionaryReference> is not supported"),
        ("transform", r"has a <LinearTransformation>; transformations on connections are not"),
        ("outer", r"reaches the System's own connectors; not supported"),
        ("connector", r"'nope' is not an input or output variable of component 'A''s FMU"),
        ("two_inputs", r"joins two inputs"),
        ("parameter", r"component 'A' set 'mass', which its FMU does not have"),
        ("escape", r"source '\.\./robot\.fmu' does not name a file inside the archive"),
        ("missing_ssv", r"the archive has no p\.ssv"),
    ],
)
def test_bad_archives_are_clear_errors(case, message, robot, tmp_path, capsys):
    ssp = bad_case(case, tmp_path, robot)
    assert main(["ssp", "import", str(ssp), "-o", str(tmp_path / "s.yaml")]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert re.search(message, err), err


def test_not_an_archive_and_no_ssd(tmp_path, capsys):
    junk = tmp_path / "junk.ssp"
    junk.write_text("not a zip")
    assert main(["ssp", "import", str(junk), "-o", str(tmp_path / "s.yaml")]) == 1
    assert "junk.ssp is not an SSP archive (not a zip file)" in capsys.readouterr().err
    empty = tmp_path / "empty.ssp"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "hi")
    assert main(["ssp", "import", str(empty), "-o", str(tmp_path / "s.yaml")]) == 1
    assert "empty.ssp is not an SSP archive: the archive has no SystemStructure.ssd" in (
        capsys.readouterr().err
    )
    assert main(["ssp", "import", str(tmp_path / "none.ssp"), "-o", "s.yaml"]) == 1
    assert "SSP archive not found" in capsys.readouterr().err


def test_export_refuses_what_ssp_cannot_hold(chain, tmp_path, capsys):
    mixed = tmp_path / "mixed.yaml"
    mixed.write_text(
        CHAIN.replace(
            "connections:",
            "  ref: {type: expression, params: {expr: ['sin(t)', '0']}}\n"
            "  k: {type: gain, params: {k: 2, n: 2}}\nconnections:\n  - ref.y -> k.u\n"
            "  - k.y -> A.tau",
        )
    )
    assert main(["ssp", "export", str(mixed), "-o", str(tmp_path / "m.ssp")]) == 1
    err = capsys.readouterr().err
    assert "blocks 'ref' (expression), 'k' (gain) are not FMUs" in err
    assert not (tmp_path / "m.ssp").exists()
    delayed = tmp_path / "delayed.yaml"
    delayed.write_text(
        CHAIN.replace("  - A.q -> B.tau_ext", "  - {from: A.q, to: B.tau_ext, delayed: true}")
    )
    with pytest.raises(SSPError, match=r"delayed connections \(A\.q -> B\.tau_ext\)"):
        export_ssp(delayed, tmp_path / "d.ssp")


def test_builtin_plant_is_built_and_solver_keys_travel(tmp_path):
    """``plant:`` is built to the FMU cache (as validate does) and that file goes into the
    archive; the solver keys beside step travel in the annotation and come back."""
    src = tmp_path / "plant.yaml"
    src.write_text(
        "blocks:\n  P: {type: fmu, params: {plant: robot2dof, parameters: {alpha1: 0.07}}, "
        "initial: {q: [0.5, 1.5], qd: [0.4, 0.0]}}\n"
        "solver: {step: 0.001, stop: 0.05, loops: {mode: iterate, tolerance: 1.0e-9}}\n"
    )
    export_ssp(src, tmp_path / "p.ssp")
    import_ssp(tmp_path / "p.ssp", tmp_path / "p.yaml")
    doc = yaml.safe_load((tmp_path / "p.yaml").read_text())
    assert doc["solver"] == {
        "start": 0.0,
        "step": 0.001,
        "stop": 0.05,
        "loops": {"mode": "iterate", "tolerance": 1e-9},
    }
    params = doc["blocks"]["P"]["params"]
    assert params["ports"]["q"] == ["q[1]", "q[2]"]
    assert params["parameters"] == {
        "alpha1": 0.07,
        "q[1]": 0.5,
        "q[2]": 1.5,
        "qd[1]": 0.4,
        "qd[2]": 0.0,
    }
    a, b = api.run(api.load(src)), api.run(api.load(tmp_path / "p.yaml"))
    assert np.array_equal(a["P.q[1]"], b["P.q[1]"]) and np.ptp(a["P.q[1]"]) > 0
