"""A NaN an FMU produces is blamed on that FMU, not on the block that the file lists first and
that only passed the value on (two FMUs in a loop, the second in file order produces NaN at
t=0.5: data/fmu_stop/stop2.c), in every engine."""

from __future__ import annotations

import shutil

import pytest

from cosim import api
from tests.cosim.fmi_test_fmus import build_fmu
from tests.cosim.test_fmu_terminate import DATA, ENGINES

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def stop2(tmp_path_factory):
    return build_fmu(tmp_path_factory.mktemp("nan"), DATA / "fmu_stop", "stop2", 2)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("isolation", ["none", "process"])
def test_the_fmu_that_produced_the_nan_is_named(stop2, tmp_path, engine, isolation):
    text = f"""\
blocks:
  pd: {{type: fmu, params: {{path: {stop2}, parameters: {{g: -2.0, t_stop: 10}}}}}}
  robot: {{type: fmu, params: {{path: {stop2}, parameters: {{t_stop: 10, t_nan: 0.5}}}}}}
connections: [robot.x -> pd.u, pd.y -> robot.u]
solver: {{step: 0.01, stop: 1.0, engine: {engine}, isolation: {isolation}}}
record: [pd.y, robot.x]
"""
    res = api.run(api.loads(text, filename="s.yaml"), out_dir=tmp_path / "run", plots=False)
    assert res.run["status"] == "failed"
    err = res.run["error"]
    assert err.startswith("non-finite value nan in block 'robot', output x[0], at t=0.5 s"), err
    assert res.run["steps"] == 50
