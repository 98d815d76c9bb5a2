"""Block type ``fmu``: ports from the model description, FMU vs Python plant, an FMU from
outside our build through a port map, and each error case."""

from __future__ import annotations

import json
import shutil
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.errors import ScenarioError
from cosim.fmi.model import read_fmu
from tests.cosim.conftest import other_robot_fmu

DATA = Path(__file__).parent / "data"
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="session")
def other_fmu(tmp_path_factory) -> Path:
    """Compile the hand-written FMU in data/ (not made by our build) and zip it."""
    return other_robot_fmu(tmp_path_factory.mktemp("other"))


def run_text(text: str, base_dir: Path, **kw):
    sc = api.loads(textwrap.dedent(text), base_dir=str(base_dir), filename="t.yaml")
    return api.run(sc, **kw)


OPEN_LOOP = """\
blocks:
  tau: {{type: expression, params: {{expr: ["0.02*sin(3*t)", "-0.03*cos(2*t)"]}}}}
  ext: {{type: expression, params: {{expr: ["0.01*t", "0.005"]}}}}
  py: {{type: robot2dof, params: {{ext_sign: -1.0, substeps: 3}}, initial: {{q: [1.0, 0.2]}}}}
  plant: {{type: fmu, params: {params}, initial: {{q: [1.0, 0.2]}}}}
connections:
  - tau.y -> py.tau
  - ext.y -> py.tau_ext
  - tau.y -> plant.tau
  - ext.y -> plant.tau_ext
solver: {{step: 0.002, stop: 3.0}}
"""


@pytest.mark.parametrize("fmi", [2, 3])
def test_builtin_fmu_equals_python_plant(tmp_path, fmi):
    params = (
        f"{{plant: robot2dof, fmi_version: {fmi}, parameters: {{ext_sign: -1.0, substeps: 3}}}}"
    )
    res = run_text(OPEN_LOOP.format(params=params), tmp_path)
    assert res.status == "complete", res.run["error"]
    for port in ("q", "qd", "qdd"):
        a, b = res.signal(f"plant.{port}"), res.signal(f"py.{port}")
        assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(b)))
    assert np.ptp(res["py.q[0]"]) > 0.1  # it really moved


def test_ports_and_feedthrough_from_model_description():
    from cosim.fmi.block import build_builtin

    info = read_fmu(build_builtin("robot2dof", 2))
    assert [(n, len(v)) for n, v in info.inputs] == [("tau", 2), ("tau_ext", 2)]
    assert [(n, len(v)) for n, v in info.outputs] == [("q", 2), ("qd", 2), ("qdd", 2)]
    assert info.feedthrough == {"q": (), "qd": (), "qdd": ("tau", "tau_ext")}
    assert info.can_get_set_state


def test_fmu_from_elsewhere_swapped_into_slave_through_port_map(tmp_path, other_fmu):
    shutil.copy(other_fmu, tmp_path / "OtherRobot.fmu")
    params = (
        "{path: OtherRobot.fmu, parameters: {ext_gain: -1.0}, ports: {tau: [torque1, "
        "torque2], tau_ext: [ext1, ext2], q: [pos1, pos2], qd: [vel1, vel2], "
        "qdd: [acc1, acc2]}}"
    )
    text = OPEN_LOOP.format(params=params).replace("substeps: 3", "substeps: 1")
    res = run_text(text, tmp_path)
    assert res.status == "complete", res.run["error"]
    for port in ("q", "qd", "qdd"):
        assert np.max(np.abs(res.signal(f"plant.{port}") - res.signal(f"py.{port}"))) <= 1e-9
    info = read_fmu(tmp_path / "OtherRobot.fmu")  # without a map: one port per variable
    assert ("torque1", 1) in [(n, len(v)) for n, v in info.inputs]


def test_fmu_is_freed_after_run(tmp_path):
    params = "{plant: robot2dof}"
    sc = api.loads(OPEN_LOOP.format(params=params), base_dir=str(tmp_path))
    dg = api.validate(sc)
    from cosim.engine.master import Master

    m = Master(dg)
    rr = m.run()
    assert rr.status == "complete"
    handle = m.X[m.c.names.index("plant")]
    assert handle.instantiated and handle.fmu is None  # terminated and freed


def write_zip(path: Path, files: dict[str, str | bytes]) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        for name, data in files.items():
            z.writestr(name, data)
    return path


def md_text(interface: str) -> str:
    xml = (DATA / "other_robot.xml").read_text()
    return xml.replace(
        '<CoSimulation modelIdentifier="other_robot" '
        'canHandleVariableCommunicationStepSize="true"/>',
        interface,
    )


ONE_FMU = """\
blocks:
  plant: {{type: fmu, params: {params}}}
solver: {{step: 0.01, stop: 0.1}}
"""


def fmu_problems(tmp_path, params) -> str:
    with pytest.raises(ScenarioError) as ei:
        api.validate(
            api.loads(ONE_FMU.format(params=params), base_dir=str(tmp_path), filename="t.yaml")
        )
    p = ei.value.problems[0]
    assert p.where.line == 2
    return p.message


def test_error_file_missing(tmp_path):
    assert "FMU file not found" in fmu_problems(tmp_path, "{path: nope.fmu}")


def test_error_not_a_zip(tmp_path):
    (tmp_path / "x.fmu").write_text("hello")
    assert "not an FMU (not a zip archive)" in fmu_problems(tmp_path, "{path: x.fmu}")


def test_error_no_binary_for_platform(tmp_path, other_fmu):
    write_zip(
        tmp_path / "w.fmu",
        {
            "modelDescription.xml": (DATA / "other_robot.xml").read_text(),
            "binaries/win64/other_robot.dll": b"MZ",
            "sources/other_robot.c": "int x;",
        },
    )
    msg = fmu_problems(tmp_path, "{path: w.fmu}")
    assert "no binary for this platform" in msg and "win64" in msg and "sources" in msg


def test_error_model_exchange_only(tmp_path):
    write_zip(
        tmp_path / "me.fmu",
        {"modelDescription.xml": md_text('<ModelExchange modelIdentifier="other_robot"/>')},
    )
    assert "Model Exchange only" in fmu_problems(tmp_path, "{path: me.fmu}")


def test_error_mapped_variable_missing(tmp_path, other_fmu):
    shutil.copy(other_fmu, tmp_path / "o.fmu")
    msg = fmu_problems(tmp_path, "{path: o.fmu, ports: {tau: [torque1, torqueX]}}")
    assert "maps variable 'torqueX', which the FMU does not have" in msg


def test_error_size_mismatch_with_wiring(tmp_path):
    text = """\
blocks:
  c: {type: constant, params: {n: 3}}
  plant: {type: fmu, params: {plant: robot2dof}}
connections: [c.y -> plant.tau]
solver: {step: 0.01, stop: 0.1}
"""
    with pytest.raises(ScenarioError, match=r"'c.y' has 3 element\(s\) and 'plant.tau' 2"):
        api.validate(api.loads(text, base_dir=str(tmp_path)))


def test_error_status_during_run_stops_with_fmu_log_and_keeps_results(tmp_path):
    # an infinite torque from t = 0.5 s: the FMU reports a non-finite state with fmi2Error
    text = """\
blocks:
  tau: {type: expression, params: {expr: ["0.01 if t < 0.5 else 1e308*10", "0"]}}
  plant: {type: fmu, params: {plant: robot2dof}}
connections: [tau.y -> plant.tau]
solver: {step: 0.01, stop: 20.0}
record: [plant.q]
"""
    res = run_text(text, tmp_path, out_dir=tmp_path / "out", plots=False)
    assert res.status == "failed"
    err = res.run["error"]
    # Gauss-Seidel: the plant steps from 0.49 s with the source's value at 0.5 s
    assert "FMU block 'plant': doStep from t=0.49 s failed: fmi2SetReal returned status 3" in err
    assert "FMU log" in err and 'value inf for variable "tau[1]" is not finite' in err
    assert len(res.time) == 50 and res.time[-1] == pytest.approx(0.49)
    rows = (tmp_path / "out" / "signals.csv").read_text().strip().splitlines()
    assert len(rows) == len(res.time) + 1
    assert json.loads((tmp_path / "out" / "run.json").read_text())["status"] == "failed"


def test_fmu_state_get_set_roundtrip(tmp_path):
    from cosim.fmi.block import FMUBlock, build_builtin
    from cosim.testing import make_params

    blk = FMUBlock()
    p = make_params(blk, plant="robot2dof")
    assert blk.configure("plant", p, str(tmp_path)) == []
    x = blk.initial_state(p, {"q": [0.3, 0.1]})
    try:
        u = [(0.01, 0.02), (0.0, 0.0)]
        blk.step(0.0, 0.01, x, u, p)
        s = blk.get_state(x)
        blk.step(0.01, 0.01, x, u, p)
        y1 = blk.output(0.02, x, u, p)
        blk.set_state(x, s)
        blk.step(0.01, 0.01, x, u, p)
        assert blk.output(0.02, x, u, p) == y1
    finally:
        blk.terminate(x)
    assert build_builtin("robot2dof", 2).is_file()


def test_error_unknown_builtin_plant(tmp_path):
    assert "unknown built-in plant 'robot3'" in fmu_problems(tmp_path, "{plant: robot3}")


def test_error_path_and_plant_both_or_neither(tmp_path):
    assert "give exactly one" in fmu_problems(tmp_path, "{}")


def test_missing_compiler_gives_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "/nonexistent/cc")
    monkeypatch.setenv("PATH", str(tmp_path))
    msg = fmu_problems(tmp_path, "{plant: robot2dof}")
    assert "no C compiler found" in msg


def test_fmu_inspect_cli(capsys):
    from cosim.cli import main
    from cosim.fmi.block import build_builtin

    assert main(["fmu", "inspect", str(build_builtin("robot2dof", 3))]) == 0
    out = capsys.readouterr().out
    assert "FMI 3.0" in out and "output qdd[2]" in out and "feedthrough: tau, tau_ext" in out
    assert main(["fmu", "inspect", "/nonexistent.fmu"]) == 1


@pytest.mark.parametrize(
    "params,initial,pattern",
    [
        ("{plant: robot2dof, parameters: {nosuch: 1}}", "{}", "no variable or port 'nosuch'"),
        ("{plant: robot2dof, parameters: {alpha1: abc}}", "{}", "'alpha1' expects a number"),
        ("{plant: robot2dof, parameters: {substeps: 2.5}}", "{}", "'substeps' expects a 32-bit"),
        ("{plant: robot2dof}", "{q: [1, 2, 3]}", "'q' has 2 element\\(s\\), got 3 values"),
        ("{plant: robot2dof}", "{qdd: [1, 2]}", "'qdd\\[1\\]' \\(output\\) has no start value"),
        ("{plant: robot2dof, ports: {tau: 5}}", "{}", "expected a mapping \\{port: \\[variable"),
    ],
)
def test_start_values_checked_before_the_run(tmp_path, params, initial, pattern):
    text = f"""\
blocks:
  plant: {{type: fmu, params: {params}, initial: {initial}}}
solver: {{step: 0.01, stop: 0.1}}
"""
    with pytest.raises(ScenarioError, match=pattern):
        api.validate(api.loads(text, base_dir=str(tmp_path)))


@pytest.mark.parametrize("outcome", ["complete", "failed"])
def test_the_extracted_fmu_folder_is_removed_when_the_run_ends(tmp_path, monkeypatch, outcome):
    import tempfile

    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    expr = "0.01" if outcome == "complete" else "0.01 if t < 0.05 else 1e308*10"
    text = f"""\
blocks:
  tau: {{type: expression, params: {{expr: ["{expr}", "0"]}}}}
  a: {{type: fmu, params: {{plant: robot2dof}}}}
  b: {{type: fmu, params: {{plant: robot2dof}}}}
connections: [tau.y -> a.tau, tau.y -> b.tau]
solver: {{step: 0.01, stop: 0.2}}
"""
    res = run_text(text, tmp_path)
    assert res.status == outcome
    assert not list(scratch.glob("teleop-cosim-fmu-*"))
