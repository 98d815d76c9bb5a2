"""``cosim report --rank``: any set of runs ranked on named metrics, best first, with units."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.errors import CosimError, ScenarioError
from cosim.results.report import report

SCENARIO = """\
metrics:
  rmse_x: {{rmse: [a.y, b.y], unit: {unit}}}
  energy_min: {{min: a.y{better}}}
  peak: {{max: a.y}}
"""


def fake_run(
    root: Path, name: str, metrics: dict, *, unit: str = "m", better: str = "", scenario=None
) -> Path:
    """A run folder as `cosim run` leaves it, without running anything."""
    d = root / name
    d.mkdir(parents=True)
    (d / "metrics.json").write_text(json.dumps(metrics))
    sc = scenario or f"scenarios/variants/{name}.yaml"
    (d / "run.json").write_text(json.dumps({"scenario": sc, "status": "complete", "t_end": 1.0}))
    extra = f", better: {better}" if better else ""
    (d / "scenario.resolved.yaml").write_text(SCENARIO.format(unit=unit, better=extra))
    return d


def ranking(text: str) -> dict[str, str]:
    """Metric -> its ranking line's runs, from the text report."""
    lines = text.split("ranked, best first")[1].splitlines()[1:]
    return {ln.split()[0]: ln for ln in lines if ln and not ln.startswith("not ranked")}


def test_runs_are_ranked_best_first_with_the_unit_and_ties_share_a_rank(tmp_path):
    a = fake_run(tmp_path, "peb", {"rmse_x": 0.30, "energy_min": -1.0, "peak": 2.0})
    b = fake_run(tmp_path, "dfr", {"rmse_x": 0.10, "energy_min": 0.0, "peak": 1.0})
    c = fake_run(tmp_path, "wave", {"rmse_x": 0.10000001, "energy_min": -0.5, "peak": 3.0})
    text = report([a, b, c], rank=["rmse_x"])
    line = ranking(text)["rmse_x"]
    assert " m " in line and "lower is better" in line
    # dfr and wave agree to 4 significant digits: both first; peb third, +200 % from the best
    assert line.index("1. dfr") < line.index("1. wave") < line.index("3. peb 0.3 (+200%)")
    assert any(ln.startswith("rmse_x (m) ") for ln in text.splitlines())  # the table's row


def test_better_higher_reverses_the_order_and_null_goes_last_absent_is_named(tmp_path):
    a = fake_run(tmp_path, "a", {"rmse_x": 1.0, "energy_min": -1.0}, better="higher")
    b = fake_run(tmp_path, "b", {"rmse_x": 2.0, "energy_min": 0.0}, better="higher")
    c = fake_run(tmp_path, "c", {"rmse_x": None, "energy_min": -0.5}, better="higher")
    d = fake_run(tmp_path, "d", {"energy_min": -2.0}, better="higher")
    lines = ranking(report([a, b, c, d], rank=["energy_min", "rmse_x"]))
    e = lines["energy_min"]
    assert e.index("1. b") < e.index("2. c") < e.index("3. a") < e.index("4. d")
    r = lines["rmse_x"]
    assert r.index("1. a") < r.index("2. b") < r.index("-. c null") < r.index("absent: d")


def test_a_named_metric_without_a_direction_or_absent_everywhere_is_an_error(tmp_path):
    a = fake_run(tmp_path, "a", {"rmse_x": 1.0, "peak": 1.0})
    b = fake_run(tmp_path, "b", {"rmse_x": 2.0, "peak": 2.0})
    with pytest.raises(CosimError, match=r"no better direction.*better: higher"):
        report([a, b], rank=["peak"])
    with pytest.raises(CosimError, match=r"no run has this metric.*rmse_x"):
        report([a, b], rank=["rmse_y"])
    # 'all' (the default for runs that are not the paper's) lists peak as not ranked
    text = report([a, b])
    assert "not ranked (no better direction; add 'better:' to rank): peak" in text
    assert "rmse_x" in ranking(text)


def test_opposite_directions_are_refused_and_different_units_are_cautioned(tmp_path):
    a = fake_run(tmp_path, "a", {"energy_min": 1.0, "rmse_x": 1.0}, better="higher")
    b = fake_run(tmp_path, "b", {"energy_min": 2.0, "rmse_x": 2.0}, better="lower", unit="rad")
    with pytest.raises(CosimError, match=r"opposite directions.*a: higher.*b: lower"):
        report([a, b], rank=["energy_min"])
    text = report([a, b], rank=["rmse_x"])
    assert "caution, rmse_x: the runs' scenarios give different units (m, rad)" in text
    assert "rmse_x (m, rad)" in text


def test_the_paper_pair_is_not_ranked_unless_asked(tmp_path):
    a = fake_run(tmp_path, "p", {"rmse_x": 1.0}, scenario="scenarios/paper/proposed.yaml")
    b = fake_run(tmp_path, "c", {"rmse_x": 2.0}, scenario="scenarios/paper/conventional.yaml")
    assert "ranked, best first" not in report([a, b])
    assert "1. proposed 1; 2. conventional 2" in report([a, b], rank=["rmse_x"])


def test_the_cli_ranks_and_explains_a_bad_metric(tmp_path, capsys):
    a = fake_run(tmp_path, "a", {"rmse_x": 1.0})
    b = fake_run(tmp_path, "b", {"rmse_x": 0.5})
    assert main(["report", str(a), str(b), "--rank", "rmse_x", "--markdown"]) == 0
    out = capsys.readouterr().out
    assert "| rmse_x | m | lower is better | 1. b 0.5; 2. a 1 (+100%) |" in out
    assert main(["report", str(a), str(b), "--rank", "nope"]) == 1
    assert "no run has this metric" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("option", "message"),
    [
        ("unit: 1", "'unit' must be a short text"),
        ("unit: " + "x" * 30, "'unit' must be a short text"),
        ("better: smaller", "'better' must be lower or higher"),
    ],
)
def test_bad_unit_or_better_is_an_error_at_its_line(tmp_path, option, message):
    from cosim import api

    base = Path(__file__).parents[2] / "scenarios" / "demo" / "msd_pd.yaml"
    text = base.read_text().replace("unit: m}", option + "}", 1)
    assert text != base.read_text()
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as e:
        api.load(path)
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if option in ln)
    assert f"s.yaml:{line}" in str(e.value) and message in str(e.value)


def test_close_values_are_told_apart_and_unlike_spans_are_cautioned(tmp_path):
    """Ranks are decided at 4 significant digits, not the table's 4 decimals (0.0031713 and
    0.0031792 print alike there); runs of different lengths, or not complete, get a caution."""
    a = fake_run(tmp_path, "a", {"rmse_x": 0.0031792})
    b = fake_run(tmp_path, "b", {"rmse_x": 0.0031713})
    text = report([a, b], rank=["rmse_x"])
    assert "1. b 0.003171; 2. a 0.003179 (+0.249%)" in text
    assert "caution" not in text
    run = json.loads((a / "run.json").read_text())
    (a / "run.json").write_text(json.dumps({**run, "status": "failed", "t_end": 0.4}))
    text = report([a, b], rank=["rmse_x"])
    assert "caution: not complete, ranked on what they computed: a (failed)" in text
    assert "caution: the runs end at different times (a 0.4 s, b 1 s)" in text
