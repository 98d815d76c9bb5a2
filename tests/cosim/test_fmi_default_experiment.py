"""``solver`` defaults from the FMUs' ``<DefaultExperiment>``: taken for the keys the scenario
leaves out, never over the scenario's own, and said in ``run.json``."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from cosim import api
from cosim.errors import ScenarioError
from tests.cosim.conftest import DATA, other_robot_fmu

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """Exp.fmu: the other_robot test FMU with a DefaultExperiment of 0.5 s at 5 ms."""
    d = tmp_path_factory.mktemp("experiment")
    xml = (DATA / "other_robot.xml").read_text()
    exp = '<DefaultExperiment startTime="0" stopTime="0.5" stepSize="0.005"/>\n  <ModelVariables'
    assert "DefaultExperiment" not in xml
    other_robot_fmu(d, "Exp.fmu", xml.replace("<ModelVariables", exp, 1))
    return d


SCENARIO = """\
blocks:
  tau: {type: constant, params: {n: 2, value: 0.1}}
  plant:
    type: fmu
    params:
      path: Exp.fmu
      ports: {tau: [torque1, torque2], tau_ext: [ext1, ext2], q: [pos1, pos2],
              qd: [vel1, vel2], qdd: [acc1, acc2]}
connections: [tau.y -> plant.tau]
record: [plant.q]
"""


def run(folder: Path, solver: str = ""):
    return api.run(api.loads(SCENARIO + solver, base_dir=str(folder), filename="e.yaml"))


def test_the_keys_the_scenario_leaves_out_come_from_the_fmu(folder):
    res = run(folder)
    assert res.status == "complete"
    assert res.run["t_stop"] == 0.5 and res.run["step"] == 0.005
    assert res.run["solver_from_fmus"] == {"start": 0.0, "stop": 0.5, "step": 0.005}
    assert res.time[-1] == pytest.approx(0.5) and len(res.time) == 101


def test_the_scenario_wins_where_it_gives_a_value(folder):
    res = run(folder, "solver: {stop: 0.2}\n")
    assert res.run["t_stop"] == 0.2 and res.run["step"] == 0.005
    assert res.run["solver_from_fmus"] == {"start": 0.0, "step": 0.005}
    given = run(folder, "solver: {start: 0.0, stop: 0.1, step: 0.01}\n")
    assert given.run["step"] == 0.01 and "solver_from_fmus" not in given.run


def test_a_taken_value_that_does_not_fit_says_where_it_came_from(folder):
    with pytest.raises(ScenarioError) as e:
        api.validate(
            api.loads(
                SCENARIO + "solver: {stop: 0.1234}\n", base_dir=str(folder), filename="e.yaml"
            )
        )
    msg = str(e.value)
    assert "not a whole number of steps" in msg and "DefaultExperiment" in msg
