"""Settings that would silently do nothing are said at validation: a metric window or a
plot's ylim_after outside the run (no value, no limits) and a window running past the end
are noted (a run shortened for a quick look stays a run); fmu_timeout where no watchdog can
stop a hung call (isolation: none) is refused."""

from __future__ import annotations

import pytest

from cosim import api
from cosim.errors import ScenarioError

BASE = """\
blocks:
  a: {{type: expression, params: {{expr: "sin(t)"}}}}
solver: {{step: 0.01, stop: 2.0{solver}}}
metrics:
  m: {{mean: [a.y], window: {window}}}
plots:
  p: {{signals: [a.y]{plot}}}
"""


def load(window="[0.5, 1.5]", plot="", solver=""):
    return api.loads(BASE.format(window=window, plot=plot, solver=solver), filename="w.yaml")


@pytest.mark.parametrize("window", ["[5, 6]", "[2.5, null]", "[-3, -1]"])
def test_a_metric_window_outside_the_run_is_noted_and_has_no_value(window):
    sc = load(window)
    assert any("metric 'm' (w.yaml:5): window" in n and "so it has no value" in n
               for n in sc.notes), sc.notes  # fmt: skip
    assert "m" not in api.run(sc).metrics


def test_a_window_past_the_end_is_noted_and_taken_to_the_end():
    sc = load("[1.5, 5]")
    assert any("runs past the run's end at 2 s" in n for n in sc.notes)
    res = api.run(sc)
    assert res.status == "complete" and "m" in res.metrics


@pytest.mark.parametrize("after", ["5", "-1", "2.0"])
def test_ylim_after_outside_the_run_is_noted(after):
    sc = load(plot=f", ylim_after: {after}")
    assert any("plot 'p'" in n and "its y-limits are the whole run's" in n for n in sc.notes)


def test_fmu_timeout_with_isolation_none_is_an_error():
    with pytest.raises(ScenarioError, match=r"solver.fmu_timeout needs the run in a process"):
        load(solver=", isolation: none, fmu_timeout: 1")
    assert load(solver=", isolation: process, fmu_timeout: 1").solver.fmu_timeout == 1.0
