"""``feedthrough:`` on an FMU block: supplies the output dependencies an FMU leaves out (taken
as "every output depends on every input", which makes a false algebraic loop) or overrides
them; names checked with the block's file and line."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.errors import AlgebraicLoopError, ScenarioError
from cosim.fmi.model import read_fmu
from tests.cosim.conftest import DATA, other_robot_fmu

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    """OtherRobot.fmu (dependencies declared) and NoDeps.fmu (the same binary, the same
    model description without any dependencies attribute) in one folder."""
    d = tmp_path_factory.mktemp("feedthrough")
    xml = (DATA / "other_robot.xml").read_text()
    no_deps = re.sub(r'\s+dependencies="[^"]*"', "", xml)
    assert "dependencies" not in no_deps and "<Outputs>" in no_deps
    other_robot_fmu(d, "OtherRobot.fmu", xml)
    other_robot_fmu(d, "NoDeps.fmu", no_deps)
    return d


PORTS = (
    "ports: {tau: [torque1, torque2], tau_ext: [ext1, ext2], q: [pos1, pos2], "
    "qd: [vel1, vel2], qdd: [acc1, acc2]}"
)
# a closed loop through q and qd only: a loop if q or qd depended on tau
CLOSED_LOOP = """\
blocks:
  ref: {{type: expression, params: {{expr: ["0.3*sin(2*t)", "-0.2*sin(3*t)"]}}}}
  kq: {{type: gain, params: {{k: -0.5, n: 2}}}}
  kd: {{type: gain, params: {{k: -0.1, n: 2}}}}
  plant: {{type: fmu, params: {{path: {fmu}, {ports}{extra}}}, initial: {{q: [1.0, 0.2]}}}}
connections:
  - kq.y -> plant.tau
  - ref.y -> plant.tau_ext
  - plant.q -> kq.u
  - plant.qd -> kd.u
record: [plant.q, plant.qd, plant.qdd, kd.y]
solver: {{step: 0.002, stop: 1.0}}
"""
OVERRIDE = ", feedthrough: {q: [], qd: [], qdd: [tau, tau_ext]}"


def load(folder: Path, fmu: str, extra: str = ""):
    text = CLOSED_LOOP.format(fmu=fmu, ports=PORTS, extra=extra)
    return api.loads(text, base_dir=str(folder), filename="t.yaml")


def test_no_dependencies_is_all_inputs(fmus):
    info = read_fmu(fmus / "NoDeps.fmu")
    assert set(info.feedthrough.values()) == {None}
    declared = read_fmu(fmus / "OtherRobot.fmu")
    assert declared.feedthrough["pos1"] == () and declared.feedthrough["acc1"] is not None


def test_false_loop_without_the_override_and_none_with_it(fmus):
    with pytest.raises(AlgebraicLoopError, match=r"plant\.q"):
        api.validate(load(fmus, "NoDeps.fmu"))
    dg = api.validate(load(fmus, "NoDeps.fmu", OVERRIDE))
    assert not dg.loops
    a = api.run(load(fmus, "NoDeps.fmu", OVERRIDE))
    b = api.run(load(fmus, "OtherRobot.fmu"))
    assert a.status == b.status == "complete"
    for col in ("plant.q", "plant.qd", "plant.qdd"):
        assert np.array_equal(a.signal(col), b.signal(col))
    assert np.ptp(a["plant.q[0]"]) > 0.05


def test_override_replaces_declared_dependencies(fmus):
    # declared: qdd depends on tau and tau_ext; said to depend on nothing, no loop either way,
    # but an override claiming q depends on tau makes the loop the FMU does not have
    with pytest.raises(AlgebraicLoopError, match=r"plant\.q"):
        api.validate(load(fmus, "OtherRobot.fmu", ", feedthrough: {q: [tau]}"))
    dg = api.validate(load(fmus, "OtherRobot.fmu", ", feedthrough: {qdd: []}"))
    blk = dg.nodes["plant"].block
    assert {p.name: p.feedthrough for p in blk.outputs}["qdd"] == ()
    assert {p.name: p.feedthrough for p in blk.outputs}["q"] == ()


@pytest.mark.parametrize(
    "extra,pattern",
    [
        (", feedthrough: {qq: []}", r"'qq' is not an output port of the FMU; outputs: q, qd, qdd"),
        (
            ", feedthrough: {qdd: [tau, torque]}",
            r"output 'qdd' lists 'torque', which is not an input port of the FMU; "
            r"inputs: tau, tau_ext",
        ),
        (", feedthrough: {qdd: tau}", r"'qdd' expects a list of input ports \(\[\] for none\)"),
        (", feedthrough: [q]", r"parameter 'feedthrough': expected a mapping \{output:"),
    ],
)
def test_bad_feedthrough_names_the_block_file_and_line(fmus, extra, pattern):
    with pytest.raises(ScenarioError) as ei:
        api.validate(load(fmus, "NoDeps.fmu", extra))
    (p,) = ei.value.problems
    assert re.search(pattern, p.message), p.message
    assert p.message.startswith("block 'plant' (fmu): ")
    assert (p.where.file, p.where.line) == ("t.yaml", 5)
