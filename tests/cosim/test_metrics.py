"""Metrics of a run (``cosim/results/records.py``), here ``fraction_outside``: the fraction
of the run's time a signal lies strictly outside a band, and its YAML
(``cosim/scenario/outputs.py``)."""

from __future__ import annotations

import json
import math
import re
import textwrap

import numpy as np
import pytest

from cosim import api
from cosim.cli import main
from cosim.errors import ScenarioError
from cosim.results.records import fraction_outside


def sine_periods(periods: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 2 * math.pi * periods, round(2 * math.pi * periods / h) + 1)
    return t, np.sin(t)


@pytest.mark.parametrize("s", [0.1, 0.5, 0.9, 0.99])
def test_a_sine_over_whole_periods_is_outside_1_minus_2_asin_s_over_pi(s):
    """|sin t| > s for the fraction 1 - (2/pi) asin(s) of a period. The trapezoid rule places
    each of the 4 crossings a period to within half a recorded interval."""
    exact = 1.0 - 2.0 / math.pi * math.asin(s)
    errors = []
    for h in (0.01, 0.001):
        t, x = sine_periods(3, h)
        got = fraction_outside(t, x, -s, s)
        bound = 4 * 3 * (h / 2) / t[-1]
        assert got.shape == (1,)
        assert abs(got[0] - exact) <= bound, (h, got[0], exact)
        errors.append(abs(got[0] - exact))
    assert errors[1] <= errors[0]  # no worse on the finer grid


def test_a_band_wider_than_the_signal_gives_0_and_a_point_band_on_a_positive_signal_1():
    t, x = sine_periods(2, 0.01)
    assert fraction_outside(t, x, -1.5, 1.5)[0] == 0.0
    assert fraction_outside(t, 2.0 + x, 0.0, 0.0)[0] == 1.0
    assert fraction_outside(t, -2.0 + x, 0.0, 0.0)[0] == 1.0
    # strictly outside: on the band's edges is inside
    edges = np.where(x > 0, 1.0, -1.0)
    assert fraction_outside(t, edges, -1.0, 1.0)[0] == 0.0
    assert fraction_outside(t, 0.0 * x, 0.0, 0.0)[0] == 0.0


def test_each_sample_weighs_the_time_it_stands_for():
    """Inside on [0, 1] sampled every 0.1 s, outside on (1, 10] sampled every 1 s: by the
    count of samples a bit under half are outside; by time, 8.8 of the 10 s (the crossing
    between the samples at 1 and 2 s is placed where the chord from 0 to 5 crosses 1)."""
    t = np.concatenate([np.linspace(0.0, 1.0, 11), np.arange(2.0, 11.0)])
    x = np.where(t <= 1.0, 0.0, 5.0)
    assert np.mean(np.abs(x) > 1.0) == pytest.approx(9 / 20)
    assert fraction_outside(t, x, -1.0, 1.0)[0] == pytest.approx(0.88, abs=1e-12)
    # a uniform grid thinned (record_every: 10) gives the same value within the grid error
    tf, xf = sine_periods(4, 0.001)
    fine = fraction_outside(tf, xf, -0.5, 0.5)[0]
    coarse = fraction_outside(tf[::10], xf[::10], -0.5, 0.5)[0]
    assert abs(fine - coarse) <= 16 * 0.01 / 2 / tf[-1]


def test_columns_are_independent_nan_is_null_and_inf_is_outside():
    t = np.linspace(0.0, 1.0, 5)
    x = np.column_stack([np.zeros(5), [0, 0, 0, 0, np.inf], [0, np.nan, 0, 0, 0]])
    got = fraction_outside(t, x, -1.0, 1.0)
    assert got[0] == 0.0 and got[1] == pytest.approx(0.125) and math.isnan(got[2])
    # one row (no elapsed time): the fraction of the samples
    assert fraction_outside(np.array([0.0]), np.array([[3.0, 0.5]]), 0.0, 1.0).tolist() == [1, 0]


SCENARIO = """\
blocks:
  ref: {type: expression, params: {expr: ["sin(t)", "2 + sin(t)"]}}
solver: {step: 0.001, stop: 6.283}
record: all
metrics:
"""


def test_a_run_computes_fraction_outside_per_element(tmp_path):
    text = SCENARIO + textwrap.indent(
        textwrap.dedent("""\
        dz: {fraction_outside: {signal: ref.y, band: [-0.5, 0.5]}}
        dz0: {fraction_outside: {signal: "ref.y[0]", band: [-0.5, 0.5]}}
        zero: {fraction_outside: {signal: "ref.y[1]", band: [0, 0]}}
        wide: {fraction_outside: {signal: "ref.y[0]", band: [-1.5, 1.5]}}
        """),
        "  ",
    )
    res = api.run(api.loads(text, filename="dz.yaml"), out_dir=tmp_path / "run", plots=False)
    assert res.status == "complete"
    m = res.metrics
    assert set(m) == {"dz[0]", "dz[1]", "dz0", "zero", "wide"}
    assert m["dz[0]"] == pytest.approx(2 / 3, abs=2e-3)
    assert m["dz0"] == m["dz[0]"]
    assert m["dz[1]"] == 1.0 and m["zero"] == 1.0 and m["wide"] == 0.0
    assert json.loads((tmp_path / "run" / "metrics.json").read_text()) == m


BAD = [
    ("{signal: ref.y}", r"metric 'dz': 'band' is missing; fraction_outside takes"),
    ("{band: [0, 1]}", r"metric 'dz': 'signal' is missing"),
    ("{signal: ref.y, band: [15, -15]}", r"metric 'dz': 'band' \[lo, hi\] needs lo <= hi"),
    ("{signal: ref.y, band: [a, 1]}", r"metric 'dz': 'band' must be \[lo, hi\], two finite"),
    ("{signal: ref.y, band: [0, .inf]}", r"'band' must be \[lo, hi\], two finite numbers"),
    ("{signal: ref.y, band: [0, 1, 2]}", r"'band' must be \[lo, hi\]"),
    ("{signal: ref.y, band: 1}", r"'band' must be \[lo, hi\]"),
    ("{signal: ref.y, band: [true, 1]}", r"'band' must be \[lo, hi\]"),
    ("ref.y", r"metric 'dz': fraction_outside takes \{signal: a, band: \[lo, hi\]\}"),
    ("{signal: ref.y, band: [0, 1], bnad: 2}", r"unknown key 'bnad' in metric 'dz'"),
    ("{signal: 'ref.y[', band: [0, 1]}", r"metric 'dz' signal 'ref.y\[' is not a signal"),
]


@pytest.mark.parametrize(("body", "pattern"), BAD, ids=[b for b, _ in BAD])
def test_a_bad_fraction_outside_names_the_metric_and_its_line(body, pattern):
    text = SCENARIO + f"  ok: {{max: ref.y}}\n  dz: {{fraction_outside: {body}}}\n"
    with pytest.raises(ScenarioError) as ei:
        api.loads(text, filename="dz.yaml")
    (p,) = ei.value.problems
    assert re.search(pattern, p.message), p.message
    assert p.where.file == "dz.yaml" and p.where.line == 7  # the metric's line


def test_a_bad_band_on_its_own_line_is_reported_there_by_the_cli(tmp_path, capsys):
    f = tmp_path / "dz.yaml"
    f.write_text(
        SCENARIO
        + "  dz:\n    fraction_outside:\n      signal: ref.y\n      band: [1, -1]\n"
        + "  other: {fraction_outside: {signal: ref.y}}\n"
    )
    assert main(["validate", str(f)]) == 1
    err = capsys.readouterr().err
    assert f"{f}:9: metric: metric 'dz': 'band' [lo, hi] needs lo <= hi, got [1, -1]" in err
    assert f"{f}:10: metric: metric 'other': 'band' is missing" in err  # every problem at once
    assert "Traceback" not in err


WINDOWED = """\
blocks:
  r: {type: expression, params: {expr: "t"}}
  s: {type: expression, params: {expr: "sin(t)"}}
solver: {step: 0.001, stop: 4.0}
metrics:
  whole: {max: r.y}
  later: {min: r.y, window: [1.0, 3.0]}
  later_max: {max: r.y, window: [1.0, 3.0]}
  later_final: {final: r.y, window: [1.0, 3.0]}
  rms_sine: {rmse: [s.y, r.y], window: [0.0, 0.0005]}
  dz_late: {fraction_outside: {signal: s.y, band: [-0.5, 0.5]}, window: [3.0, 4.0]}
"""


def test_a_window_restricts_a_metric_to_a_part_of_the_run():
    """t over [1, 3]: min 1, max 3, final 3; sin(t) on [3, 4] is below -0.5 from
    pi + asin(0.5) = 3.665 s on, 0.335 of that second; a window inside the first recorded
    interval averages the interpolant there (sin t - t = O(t^3): about 0)."""
    m = api.run(api.loads(WINDOWED)).metrics
    assert m["whole"] == pytest.approx(4.0)
    assert m["later"] == pytest.approx(1.0) and m["later_max"] == pytest.approx(3.0)
    assert m["later_final"] == pytest.approx(3.0)
    assert m["rms_sine"] == pytest.approx(0.0, abs=1e-9)  # sin t - t over [0, 0.5 ms]
    assert m["dz_late"] == pytest.approx(4.0 - (math.pi + math.asin(0.5)), abs=1e-3)


@pytest.mark.parametrize("window", ["[3.0, 1.0]", "[1.0]", "[0, .inf]", "'soon'"])
def test_a_bad_window_is_a_clear_error_with_its_line(window):
    text = WINDOWED.replace("window: [1.0, 3.0]}\n  later_max", f"window: {window}}}\n  later_max")
    with pytest.raises(ScenarioError) as e:
        api.loads(text, filename="w.yaml")
    msg = str(e.value)
    assert "metric 'later'" in msg and "'window' must be [t0, t1]" in msg and "w.yaml:" in msg
