"""Helpers for engine tests: scenarios from YAML strings, the hand-written test FMU."""

from __future__ import annotations

import subprocess
import textwrap
import zipfile
from pathlib import Path

import pytest

from cosim import api
from cosim.errors import ScenarioError


def scenario(text: str, **kw):
    return api.loads(textwrap.dedent(text), filename="test.yaml", **kw)


def problems_of(text: str) -> list:
    """All problems reported for a scenario text (parse or diagram stage)."""
    with pytest.raises(ScenarioError) as ei:
        api.validate(scenario(text))
    return ei.value.problems


@pytest.fixture
def make():
    return scenario


DATA = Path(__file__).parent / "data"


def other_robot_fmu(folder: Path, name: str = "OtherRobot.fmu", xml: str | None = None) -> Path:
    """The hand-written 2-DOF robot FMU of data/other_robot.c (FMI 2, names of "another tool":
    torque1, pos1, ...), compiled with gcc and fmpy's FMI headers into ``folder`` (once) and
    zipped as ``name`` with the model description ``xml`` (default: data/other_robot.xml)."""
    import fmpy

    so = folder / "other_robot.so"
    if not so.exists():
        inc = Path(fmpy.__file__).parent / "c-code"
        cmd = ["gcc", "-shared", "-fPIC", "-O2", f"-I{inc}", str(DATA / "other_robot.c")]
        subprocess.run([*cmd, "-o", str(so), "-lm"], check=True)
    fmu = folder / name
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", xml or (DATA / "other_robot.xml").read_text())
        z.write(so, f"binaries/{fmpy.platform}/other_robot.so")
    return fmu
