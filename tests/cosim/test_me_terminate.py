"""A Model Exchange FMU that asks to end the run (data/me_cvode/counter.h: a counter of time
events every `period` s; FMI 2 and FMI 3): status ``terminated`` with the block, time and
reason, no failure, and the last row where fmpy.simulate_fmu records its last point, the
values there fmpy's: every engine, both integrators and both couplings."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cosim import api

from .me_cvode_fmus import build

ENGINES = ("interpreted", "python", "compiled")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

#: (mode, period s, stop_at s): the request, its time (s), the run's last row (s), the reason
CASES = {
    # the event iteration at the time event 0.5 (a communication point): fmpy samples the
    # outputs there before the event iteration, then stops: the row at 0.5, n = 4
    "event_at_point": ((0, 0.1, 0.45), 0.5, 0.5, "counter: stop_at reached"),
    # CompletedIntegratorStep at 0.5: fmpy stops before it samples 0.5: the last row 0.4
    "completed_step": ((1, 0.1, 0.45), 0.5, 0.4, "CompletedIntegratorStep set terminate"),
    # the time event 0.45 inside the step [0.4, 0.5]: not a point of the grid: the step's start
    "event_in_step": ((0, 0.15, 0.4), 0.45, 0.4, "counter: stop_at reached"),
}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("me_terminate")
    build(d, "counter", 2)
    build(d, "counter", 3)
    return d


def fmpy_run(fmu: Path, mode: int, period: float, stop_at: float):
    import fmpy

    starts = {"mode": mode, "period": period, "stop_at": stop_at}
    return fmpy.simulate_fmu(
        str(fmu), stop_time=1.0, output_interval=0.1, start_values=starts, output=["x", "n"]
    )


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("coupling", ["monolithic", "cosimulation"])
@pytest.mark.parametrize("integrator", ["rk4", "cvode"])
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("fmi", [2, 3])
def test_counter_ends_the_run_where_fmpy_does(fmus, fmi, engine, integrator, coupling, case):
    (mode, period, stop_at), t_req, t_last, reason = CASES[case]
    fmu = fmus / f"counter{fmi}.fmu"
    text = textwrap.dedent(
        f"""
        blocks:
          c: {{type: fmu_model_exchange, params: {{path: {fmu.name}, integrator: {integrator},
               parameters: {{mode: {mode}, period: {period}, stop_at: {stop_at}}}}}}}
        connections: []
        solver: {{step: 0.1, stop: 1.0, engine: {engine}, coupling: {coupling}}}
        """
    )
    res = api.run(api.loads(text, filename="t.yaml", base_dir=str(fmus)))
    assert res.status == "terminated", res.run.get("error")
    term = res.run["terminated"]
    assert term["block"] == "c"
    assert abs(term["time"] - t_req) < 1e-9
    assert reason in term["reason"]
    assert abs(res.time[-1] - t_last) < 1e-9
    ref = fmpy_run(fmu, mode, period, stop_at)
    # fmpy's last row is the end point for the requests it samples (at its point or not)
    if case != "event_in_step":
        assert abs(ref["time"][-1] - t_last) < 1e-9
    else:
        assert abs(ref["time"][-1] - t_req) < 1e-9  # off the grid: fmpy at 0.45, we at 0.4
    for t, n, x in zip(res.time, res["c.n[0]"], res["c.x[0]"]):
        last = np.nonzero(np.abs(ref["time"] - t) < 1e-9)[0][-1]  # after any event there
        assert n == ref["n"][last], t
        assert abs(x - ref["x"][last]) < 1e-9, t


@pytest.mark.parametrize("fmi", [2, 3])
def test_engines_bit_identical(fmus, fmi):
    """The kept request at a communication point: one result in every engine."""
    rows = []
    for engine in ENGINES:
        text = textwrap.dedent(
            f"""
            blocks:
              c: {{type: fmu_model_exchange, params: {{path: counter{fmi}.fmu}}}}
            connections: []
            solver: {{step: 0.1, stop: 1.0, engine: {engine}, coupling: cosimulation}}
            """
        )
        res = api.run(api.loads(text, filename="t.yaml", base_dir=str(fmus)))
        assert res.status == "terminated"
        rows.append((res.time, res["c.n[0]"], res["c.x[0]"], res.run["terminated"]))
    for r in rows[1:]:
        for a, b in zip(r[:3], rows[0][:3]):
            np.testing.assert_array_equal(a, b)
        assert r[3] == rows[0][3]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("fmi", [2, 3])
def test_a_request_at_the_last_point_ends_the_run_terminated(fmus, fmi, engine):
    """The time event at 1.0 s, the run's last point, asks to stop: no later step acts on
    it, so the master's check after the last step finds it on the block (status
    terminated, not complete), with the row at 1.0 kept."""
    fmu = fmus / f"counter{fmi}.fmu"
    text = textwrap.dedent(
        f"""
        blocks:
          c: {{type: fmu_model_exchange, params: {{path: {fmu.name},
               parameters: {{mode: 0, period: 0.25, stop_at: 0.9}}}}}}
        connections: []
        solver: {{step: 0.1, stop: 1.0, engine: {engine}, coupling: cosimulation}}
        """
    )
    res = api.run(api.loads(text, filename="t.yaml", base_dir=str(fmus)))
    assert res.status == "terminated", (res.status, res.run.get("error"))
    assert abs(res.run["terminated"]["time"] - 1.0) < 1e-9
    assert abs(res.time[-1] - 1.0) < 1e-9
