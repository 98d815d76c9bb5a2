"""A run's plots read as a reader of the paper reads them: a vector's elements named
(`elements: joint` gives "joint 1", "joint 2", never "[0]"), the error panel in the signals'
unit, and `ylim_after` keeping a start-up transient from flattening the rest."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from cosim import api
from cosim.errors import ScenarioError
from cosim.results import records

SCENARIO = """\
blocks:
  a: {type: expression, params: {expr: ["-1500*exp(-t/0.003) + sin(t)", "cos(t)"]}}
  b: {type: expression, params: {expr: ["sin(t)", "cos(t)"]}}
solver: {step: 0.01, stop: 5.0}
plots:
  torques: {signals: [a.y, b.y], error: true, ylabel: N m, elements: joint, ylim_after: 1.0}
"""


def test_elements_units_and_limits_after_the_transient(tmp_path, monkeypatch):
    drawn = []
    monkeypatch.setattr(plt, "close", lambda fig: drawn.append(fig))  # keep the figure
    res = api.run(api.loads(SCENARIO, filename="t.yaml"), out_dir=tmp_path / "o")
    assert res.status == "complete" and (tmp_path / "o/plots/torques.png").is_file()
    (fig,) = drawn
    top, err = fig.axes[0], fig.axes[2]
    assert top.get_title().endswith(", joint 1") and "[0]" not in top.get_title()
    assert [ln.get_label() for ln in top.lines] == ["a.y, joint 1", "b.y, joint 1"]
    assert err.get_ylabel() == "error (N m)"
    lo, hi = top.get_ylim()
    assert lo > -1.2 and hi < 1.2  # the -1500 N m at t = 0 is outside the limits
    lo, hi = err.get_ylim()
    assert hi - lo < 1e-3  # a - b after 1 s is -1500 exp(-333): zero, not the spike


def test_bad_plot_options_are_clear_errors():
    bad = SCENARIO.replace("ylim_after: 1.0", "ylim_after: soon").replace(
        "elements: joint", "elements: 3"
    )
    with pytest.raises(ScenarioError) as ei:
        api.loads(bad, filename="t.yaml")
    text = str(ei.value)
    assert "'ylim_after' must be a time in s" in text and "'elements' must be a word" in text


def test_limits_after_leave_a_panel_without_later_samples_alone():
    fig, axes = plt.subplots(1, 1, squeeze=False)
    t = np.linspace(0.0, 0.5, 51)
    axes[0][0].plot(t, -1500 * np.exp(-t))
    before = axes[0][0].get_ylim()
    records._limits_after(axes, t, 1.0)
    assert axes[0][0].get_ylim() == before
    plt.close(fig)
