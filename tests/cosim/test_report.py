"""``cosim report``: runs side by side with the paper's Table 3; ``--plots``: their shared
signals overlaid."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cosim import api
from cosim.cli import main
from cosim.results import report as report_mod


def fake_run(d, scenario, metrics, status="complete"):
    d.mkdir()
    (d / "metrics.json").write_text(json.dumps(metrics))
    (d / "run.json").write_text(json.dumps({"scenario": scenario, "status": status, "t_end": 3.5}))
    return d


def test_report_table_with_paper_columns(tmp_path, capsys):
    a = fake_run(
        tmp_path / "a",
        "scenarios/paper/proposed_noise.yaml",
        {"rmse_q1": 0.11111, "rmse_q2": 0.2, "rmse_tau1": 0.3, "rmse_tau2": 0.4},
    )
    b = fake_run(
        tmp_path / "b", "x/conventional_noise.yaml", {"rmse_q1": 0.5, "extra": 1.0}, status="failed"
    )
    assert main(["report", str(a), str(b)]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[0]
    assert header.split()[1:] == [
        "proposed_noise",
        "conventional_noise",
        "paper",
        "conventional",
        "paper",
        "proposed",
    ]
    q1 = next(line for line in out.splitlines() if line.startswith("rmse_q1"))
    assert q1.split()[1:] == ["0.1111", "0.5000", "0.2373", "0.1286"]
    assert "extra" in out and "conventional_noise: failed at t = 3.5 s" in out
    assert main(["report", str(a), "--markdown", "--no-paper"]) == 0
    md = capsys.readouterr().out
    assert md.startswith("| metric | proposed_noise |") and "paper" not in md


def test_report_on_a_folder_that_is_not_a_run(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 1
    assert "not a run folder" in capsys.readouterr().err


# --- --plots: the signals the runs share, overlaid ------------------------------------------

DIAGRAM = """\
blocks:
  ref: {{type: expression, params: {{expr: ["sin(t)", "{expr}"]}}}}
  g: {{type: gain, params: {{n: 2, k: {k}}}}}
  i: {{type: integrator, params: {{n: 2}}}}
connections:
  - ref.y -> g.u
  - g.y -> i.u
solver: {{step: {step}, stop: {stop}}}
record: {record}
"""


def real_run(d, *, k=2.0, step=0.01, stop=0.5, record="all", expr="cos(t)", file="test.yaml"):
    """A small run in folder ``d``: ref (2 elements) -> gain g -> integrator i."""
    text = DIAGRAM.format(k=k, step=step, stop=stop, record=record, expr=expr)
    res = api.run(api.loads(text, filename=file), out_dir=d, plots=False)
    return d, res


@pytest.fixture
def spy_figures(monkeypatch):
    """The matplotlib figures the report draws, by signal."""
    figs = {}
    draw = report_mod.overlay_figure

    def spy(signal, columns, series):
        figs[signal] = fig = draw(signal, columns, series)
        return fig

    monkeypatch.setattr(report_mod, "overlay_figure", spy)
    return figs


def test_plots_overlay_exactly_the_shared_signals(tmp_path, capsys, spy_figures):
    a, ra = real_run(tmp_path / "a")  # records everything, 51 rows
    # another gain, another step and length; only ref.y and g.y[0] of what a records
    b, rb = real_run(tmp_path / "b", k=3.0, step=0.02, stop=0.3, record='[ref.y, "g.y[0]"]')
    out = tmp_path / "figs" / "new"  # created, parents too
    assert main(["report", str(a), str(b), "--no-paper", "--plots", str(out)]) == 0
    std = capsys.readouterr()
    assert std.out.startswith("metric") and "wrote 2 figures" in std.err  # the table as before
    assert sorted(p.name for p in out.iterdir()) == ["g.y.png", "index.md", "ref.y.png"]
    for png in ("g.y.png", "ref.y.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert not list(out.glob(f".{png}.*.tmp"))
    assert set(spy_figures) == {"ref.y", "g.y"}  # i.y (only in a) is not drawn
    panels = {s: [ax for ax in f.axes if ax.get_visible()] for s, f in spy_figures.items()}
    assert [ax.get_title() for ax in panels["ref.y"]] == ["ref.y[0]", "ref.y[1]"]
    assert [ax.get_title() for ax in panels["g.y"]] == ["g.y[0]"]  # g.y[1] is only in a
    for axes in panels.values():
        for ax in axes:
            col = ax.get_title()
            assert ax.get_xlabel() == "time (s)"
            assert [ln.get_label() for ln in ax.lines] == ["a", "b"]  # one line per run
            assert [t.get_text() for t in ax.get_legend().get_texts()] == ["a", "b"]
            for ln, res in zip(ax.lines, (ra, rb)):  # each run on its own time axis
                np.testing.assert_array_equal(ln.get_xdata(), res.time)
                np.testing.assert_array_equal(ln.get_ydata(), res[col])
    assert len(ra.time) == 51 and len(rb.time) == 16
    index = (out / "index.md").read_text()
    assert "[ref.y.png](ref.y.png)" in index and "[g.y.png](g.y.png)" in index
    assert "| g.y[1] | a |" in index and "| i.y[0] | a |" in index  # listed as not plotted
    assert "| a |" in index and "| 51 | 0 to 0.5 |" in index and "| 16 | 0 to 0.3 |" in index


def test_a_failed_run_is_drawn_with_what_it_has(tmp_path):
    a, _ = real_run(tmp_path / "a")
    # sqrt of a negative number at t = 0.26 s fails the run
    c, rc = real_run(tmp_path / "c", expr="sqrt(0.25 - t)")
    assert rc.status == "failed" and len(rc.time) == 26
    made = report_mod.plot_runs([a, c], tmp_path / "figs")
    assert [p.signal for p in made] == ["ref.y", "g.y", "i.y"]
    for p in made:
        assert p.error is None and p.path.is_file()
        for col, lines in p.panels.items():
            assert [label for label, _, _ in lines] == ["a", "c (failed)"]
            (_, ta, _), (_, tc, yc) = lines
            assert ta[-1] == 0.5 and tc[-1] == 0.25
            np.testing.assert_array_equal(yc, rc[col])
    index = (tmp_path / "figs" / "index.md").read_text()
    assert "| c (failed) |" in index and "| failed | 26 | 0 to 0.25 |" in index


def test_labels_are_scenario_stems_when_folder_names_collide(tmp_path):
    a, _ = real_run(tmp_path / "x" / "run", file="slow.yaml")
    b, _ = real_run(tmp_path / "y" / "run", k=5.0, file="fast.yaml")
    c, _ = real_run(tmp_path / "other", k=7.0, file="fast.yaml")
    plan = report_mod.plan_plots([a, b, c])
    assert [r.label for r in plan.runs] == ["slow", "fast", "other"]
    plan = report_mod.plan_plots([a, a])  # the same folder twice: the folder, then #k
    assert [r.label for r in plan.runs] == [f"{a} #1", f"{a} #2"]


def test_a_figure_that_cannot_be_drawn_is_said_in_the_index(tmp_path, capsys):
    a, _ = real_run(tmp_path / "a")
    b, _ = real_run(tmp_path / "b")
    # values near the float limits (a diverging run) defeat matplotlib's tick locator
    (b / "signals.csv").write_text(
        "time,ref.y[0],g.y[0]\n0.0,1e308,inf\n0.1,-1e308,nan\n0.2,1e300,-inf\n"
    )
    out = tmp_path / "figs"
    assert main(["report", str(a), str(b), "--plots", str(out)]) == 0
    err = capsys.readouterr().err
    assert "wrote 1 figures" in err and "warning: could not draw ref.y" in err
    assert sorted(p.name for p in out.iterdir()) == ["g.y.png", "index.md"]
    assert "| ref.y | 1 | not drawn: ValueError" in (out / "index.md").read_text()


def test_large_vectors_wrap_onto_rows_of_panels():
    t = np.linspace(0.0, 1.0, 11)
    cols = [f"v.y[{i}]" for i in range(6)]
    data = {c: t * i for i, c in enumerate(cols)}
    short = {c: v[:5] for c, v in data.items()}
    fig = report_mod.overlay_figure("v.y", cols, [("a", t, data), ("b", t[:5], short)])
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(fig.axes) == 8 and [ax.get_title() for ax in shown] == cols  # 2 rows of 4
    rows = [ax.get_subplotspec().rowspan.start for ax in shown]
    assert rows == [0, 0, 0, 0, 1, 1]
    assert all([len(ln.get_xdata()) for ln in ax.lines] == [11, 5] for ax in shown)


def test_only_the_shared_columns_are_read(tmp_path):
    f = tmp_path / "signals.csv"
    f.write_text("time,a.y[0],b.y[0]\n0.0,1.5,not-a-number\n0.5,nan,also-not\n1.0,-inf,x\n")
    got = report_mod.read_columns(f, report_mod.read_header(f), ["a.y[0]"])
    assert list(got) == ["time", "a.y[0]"]
    np.testing.assert_array_equal(got["time"], [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(got["a.y[0]"], [1.5, np.nan, -np.inf])


@pytest.mark.parametrize(
    ("case", "pattern"),
    [
        ("not_a_run", r"error: \S*empty: not a run folder"),
        ("no_csv", r"error: \S*/b: no signals\.csv"),
        (
            "bad_csv",
            r"error: \S*/b/signals\.csv: not a cosim signals\.csv \(its first column is 'x'",
        ),
        (
            "no_shared",
            r"error: no signal is recorded in all 2 runs, nothing to plot \(a: ref\.y; "
            r"b: g\.y\)",
        ),
    ],
)
def test_plot_errors(tmp_path, capsys, case, pattern):
    import re

    a, _ = real_run(tmp_path / "a", record="[ref.y]" if case == "no_shared" else "all")
    b, _ = real_run(tmp_path / "b", record="[g.y]")
    if case == "not_a_run":
        b = tmp_path / "empty"
        b.mkdir()
    elif case == "no_csv":
        (b / "signals.csv").unlink()
    elif case == "bad_csv":
        (b / "signals.csv").write_text("x,y\n1,2\n")
    out = tmp_path / "figs"
    assert main(["report", str(a), str(b), "--plots", str(out)]) == 1
    std = capsys.readouterr()
    assert re.search(pattern, std.err), std.err
    assert "Traceback" not in std.err and std.out == ""  # checked before the table is printed
    assert not out.exists()


def test_report_shows_only_the_rows_some_run_has_and_tiny_values_readably(tmp_path, capsys):
    a = fake_run(tmp_path / "a", "x/a.yaml", {"rmse_force": 4.96e-11, "big": 2.5e7})
    b = fake_run(tmp_path / "b", "x/b.yaml", {"rmse_force": 0.6312})
    assert main(["report", str(a), str(b), "--no-paper"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert not any(line.startswith("rmse_q1") for line in lines)  # no run has Table 3's rows
    row = next(line for line in lines if line.startswith("rmse_force"))
    assert row.split()[1:] == ["4.96e-11", "0.6312"]
    assert next(line for line in lines if line.startswith("big")).split()[1] == "2.5e+07"


def test_table_3_only_beside_runs_of_the_papers_scenarios(tmp_path, capsys):
    a = fake_run(tmp_path / "a", "scenarios/architectures/adaptive_4ch.yaml", {"rmse_q1": 0.05})
    assert main(["report", str(a)]) == 0
    out = capsys.readouterr().out
    assert "paper" not in out.splitlines()[0] and "Table 3" not in out
