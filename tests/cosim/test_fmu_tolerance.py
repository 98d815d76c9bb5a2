"""The relative tolerance a co-simulation FMU is told at initialization (fmi2SetupExperiment's
toleranceDefined/tolerance, fmi3EnterInitializationMode's): solver.tolerance for every fmu
block, a block's own `tolerance` over it, none (toleranceDefined false) by default."""

from __future__ import annotations

import textwrap

import fmpy.fmi2
import fmpy.fmi3
import pytest

from cosim import api
from cosim.errors import ScenarioError

SCENARIO = """\
blocks:
  tau: {{type: expression, params: {{expr: ["0.0", "0.0"]}}}}
  plant: {{type: fmu, params: {{plant: robot2dof, fmi_version: {fmi}{extra}}}}}
connections: [tau.y -> plant.tau]
solver: {{step: 0.01, stop: 0.05, isolation: none{solver}}}
"""


def told(monkeypatch, fmi: int, extra: str = "", solver: str = "") -> list:
    """The tolerances the FMU was told (None: toleranceDefined false)."""
    seen: list = []
    if fmi == 2:
        real = fmpy.fmi2._FMU2.setupExperiment

        def spy(self, tolerance=None, startTime=0.0, stopTime=None):
            seen.append(tolerance)
            return real(self, tolerance=tolerance, startTime=startTime, stopTime=stopTime)

        monkeypatch.setattr(fmpy.fmi2._FMU2, "setupExperiment", spy)
    else:
        real = fmpy.fmi3._FMU3.enterInitializationMode

        def spy(self, tolerance=None, startTime=0.0, stopTime=None):
            seen.append(tolerance)
            return real(self, tolerance=tolerance, startTime=startTime, stopTime=stopTime)

        monkeypatch.setattr(fmpy.fmi3._FMU3, "enterInitializationMode", spy)
    text = SCENARIO.format(fmi=fmi, extra=extra, solver=solver)
    res = api.run(api.loads(textwrap.dedent(text), filename="t.yaml"))
    assert res.status == "complete", res.run.get("error")
    return seen


@pytest.mark.parametrize("fmi", [2, 3])
def test_solver_tolerance_reaches_the_fmu_and_a_block_tolerance_wins(monkeypatch, fmi):
    assert told(monkeypatch, fmi) == [None]
    assert told(monkeypatch, fmi, solver=", tolerance: 1.0e-6") == [1e-6]
    assert told(monkeypatch, fmi, ", tolerance: 1.0e-9", ", tolerance: 1.0e-6") == [1e-9]


@pytest.mark.parametrize("bad", ["2", "0", "'x'"])
def test_a_bad_block_tolerance_is_a_clear_error(bad):
    text = SCENARIO.format(fmi=2, extra=f", tolerance: {bad}", solver="")
    with pytest.raises(
        ScenarioError, match=r"parameter 'tolerance': expected a number in \(0, 1\)"
    ):
        api.validate(api.loads(text, filename="t.yaml"))
