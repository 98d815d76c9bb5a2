"""``cosim report``: runs side by side with the paper's Table 3; ``--plots``: their shared
signals overlaid."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.cli import main
from cosim.results import report as report_mod
from cosim.results.paper_figures import columns_needed, paper_figure, plan_figures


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


# --- the paper's four runs: which scheme wins, and Figs 3-10 ----------------------------------

SIGNALS = ("master.q", "slave.q", "operator.tau", "environment.tau")


def paper_run(d, name, metrics, *, scale=1.0, status="complete", t_end=1.0, kinds=None):
    """A synthetic run of ``scenarios/paper/NAME.yaml``: metrics.json, run.json and the paper's
    signals, q_m = sin(t + j), q_s = q_m - 0.1 (j + 1) scale, tau_h = scale cos(t + j),
    tau_e = tau_h - 0.01 scale, on t = 0 .. t_end (11 rows); ``kinds`` as
    scenario.resolved.yaml's metrics section (name -> kind)."""
    fake_run(d, f"scenarios/paper/{name}.yaml", metrics, status=status)
    run = json.loads((d / "run.json").read_text())
    (d / "run.json").write_text(json.dumps({**run, "t_end": t_end}))
    t = np.linspace(0.0, t_end, 11)
    cols = {"time": t}
    for j in range(2):
        qm = np.sin(t + j)
        cols[f"master.q[{j}]"] = qm
        cols[f"slave.q[{j}]"] = qm - 0.1 * (j + 1) * scale
        cols[f"operator.tau[{j}]"] = scale * np.cos(t + j)
        cols[f"environment.tau[{j}]"] = scale * np.cos(t + j) - 0.01 * scale
    rows = [",".join(cols)] + [
        ",".join(repr(float(v[i])) for v in cols.values()) for i in range(11)
    ]
    (d / "signals.csv").write_text("\n".join(rows) + "\n")
    if kinds:
        body = "".join(f"  {k}: {{{v}: [master.q, slave.q]}}\n" for k, v in kinds.items())
        (d / "scenario.resolved.yaml").write_text("metrics:\n" + body)
    return d


def other_run(d):
    """A run of another scenario that shares one column with the paper's runs (so ``--plots``
    overlays one figure, and the paper's figures come from the paper's runs only)."""
    fake_run(d, "x/other.yaml", {"rmse_q1": 9.0})
    (d / "signals.csv").write_text("time,master.q[0]\n0.0,0.0\n1.0,1.0\n")
    return d


def verdict_rows(out: str) -> dict[str, list[str]]:
    """The comparison table's rows: metric -> its cells (split at two or more spaces)."""
    lines = out.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("proposed vs conventional"))
    rows = {}
    for ln in lines[start + 3 :]:
        if not ln.strip() or not ln[0].isalnum() or ln.startswith(("not ranked", "paper runs")):
            break
        cells = re.split(r"\s{2,}", ln.strip())
        rows[cells[0]] = cells[1:]
    return rows


FOUR = {
    "proposed": {"rmse_q1": 0.1, "rmse_q2": 0.2, "rmse_tau1": 0.30001, "peak": 1.0, "dz": 0.2},
    "conventional": {"rmse_q1": 0.2, "rmse_q2": 0.1, "rmse_tau1": 0.30004, "peak": 4.0, "dz": 0.5},
    "proposed_noise": {"rmse_q1": 0.1286, "rmse_q2": 0.3, "rmse_tau2": 0.2},
    "conventional_noise": {"rmse_q1": 0.2373, "rmse_q2": 0.3, "rmse_tau2": None},
}
KINDS = {"rmse_q1": "rmse", "rmse_q2": "rmse", "rmse_tau1": "rmse", "peak": "max_abs"}


def four_runs(tmp_path, **kw):
    return [
        paper_run(
            tmp_path / n, n, m, scale=2.0 if n.startswith("conv") else 1.0,
            kinds={**KINDS, "dz": "fraction_outside"}, **kw,
        )
        for n, m in FOUR.items()
    ]  # fmt: skip


def test_report_says_which_scheme_wins_each_metric_with_and_without_noise(tmp_path, capsys):
    dirs = four_runs(tmp_path)
    assert main(["report", *map(str, dirs)]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split()[1:5] == list(FOUR)  # the table as before
    rows = verdict_rows(out)
    assert rows == {
        "rmse_q1": ["proposed, 50% lower", "proposed, 45.8% lower", "proposed, 45.8% lower"],
        "rmse_q2": ["conventional, 50% lower", "tie", "proposed, 27.5% lower"],
        "rmse_tau1": ["tie", "proposed, 57% lower"],  # 0.3000 both to print precision
        "rmse_tau2": ["no winner (conventional: null)", "proposed, 64.9% lower"],
        "peak": ["proposed, 75% lower"],  # max_abs (scenario.resolved.yaml): lower is better
    }
    lines = out.splitlines()
    header = lines[lines.index(next(ln for ln in lines if ln.startswith("proposed vs"))) + 1]
    assert re.split(r"\s{2,}", header) == [
        "metric", "without noise", "with noise", "paper, with noise (Table 3)",
    ]  # fmt: skip
    assert "not ranked (no better direction): dz" in out  # fraction_outside has no direction
    assert "paper runs given: conventional (conventional), proposed (proposed), " in out
    assert "missing" not in out and "caution" not in out


def test_rmse_is_ranked_by_name_where_the_run_has_no_resolved_scenario(tmp_path, capsys):
    a = paper_run(tmp_path / "p", "proposed", {"rmse_x": 1.0, "final_y": 2.0})
    b = paper_run(tmp_path / "c", "conventional", {"rmse_x": 3.0, "final_y": 1.0})
    assert main(["report", str(a), str(b), "--markdown"]) == 0
    out = capsys.readouterr().out
    assert "| rmse_x | conventional, 66.7% lower |" not in out
    assert "| rmse_x | proposed, 66.7% lower |  |" in out
    assert "not ranked (no better direction): final_y" in out
    # in Markdown the notes after the table are a paragraph of their own, not table rows
    lines = out.splitlines()
    note = lines.index("not ranked (no better direction): final_y")
    assert lines[note - 1] == "" and lines[note - 2].startswith("| ")
    assert main(["report", str(a), str(b), "--no-paper"]) == 0  # no paper, no verdicts
    assert "proposed vs conventional" not in capsys.readouterr().out


def test_missing_failed_and_repeated_paper_runs_are_said(tmp_path, capsys):
    p = paper_run(tmp_path / "p", "proposed", {"rmse_q1": 0.1})
    cn = paper_run(tmp_path / "cn", "conventional_noise", {"rmse_q1": 0.2}, status="failed")
    pn = paper_run(tmp_path / "pn", "proposed_noise", {"rmse_q1": 0.1}, t_end=0.5)
    fmu = paper_run(tmp_path / "fmu", "proposed_fmu", {"rmse_q1": 0.3})
    assert main(["report", str(p), str(cn), str(pn), str(fmu)]) == 0
    out = capsys.readouterr().out
    assert "missing: conventional (scenarios/paper/): no comparison without noise; --plots " in out
    assert "leaves out Figs 3 and 5" in out
    assert (
        "proposed_fmu: another run of proposed, not compared (the first given, proposed, is)" in out
    )
    assert (
        "caution, with noise: proposed_noise complete at 0.5 s, conventional_noise failed at "
        "1 s; the metrics cover different spans" in out
    )
    assert verdict_rows(out)["rmse_q1"] == ["proposed, 50% lower", "proposed, 45.8% lower"]
    q = tmp_path / "q"
    only = paper_run(q, "conventional", {"rmse_q1": 0.1})
    assert main(["report", str(only)]) == 0
    out = capsys.readouterr().out
    assert "proposed vs conventional: no pair of the paper's runs given" in out
    assert (
        "missing: conventional_noise and proposed_noise (scenarios/paper/): no comparison " in out
    )
    assert "--plots leaves out Figs 4 and 6" in out and "Figs 7, 8, 9 and 10" in out


@pytest.fixture
def spy_paper(monkeypatch):
    """The paper figures the report draws, by file."""
    figs = {}
    draw = report_mod.paper_figure

    def spy(plan):
        figs[plan.spec.file] = fig = draw(plan)
        return fig

    monkeypatch.setattr(report_mod, "paper_figure", spy)
    return figs


def test_plots_of_the_four_runs_draw_figs_3_to_10_side_by_side(tmp_path, capsys, spy_paper):
    dirs = four_runs(tmp_path)
    out = tmp_path / "figs"
    other = other_run(tmp_path / "other")
    assert main(["report", *map(str, dirs), str(other), "--plots", str(out)]) == 0
    assert "wrote 5 figures" in capsys.readouterr().err
    files = ["fig3_4_positions.png", "fig5_6_torques.png", "fig7_8_positions_noise.png"]
    files.append("fig9_10_torques_noise.png")
    assert sorted(spy_paper) == sorted(files)
    for f in files:
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "master.q.png" in {p.name for p in out.iterdir()}  # the overlay as before
    fig = spy_paper["fig3_4_positions.png"]
    assert fig._suptitle.get_text().startswith(
        "fig3_4_positions.png: the paper's Fig. 3 (conventional) and Fig. 4 (proposed), positions"
    )
    grid = np.array(fig.axes).reshape(4, 2)
    titles = [[ax.get_title() for ax in row] for row in grid]
    assert titles[0] == [
        "Fig. 3(a) conventional: position of joint 1", "Fig. 4(a) proposed: position of joint 1",
    ]  # fmt: skip
    assert titles[3][1] == "Fig. 4(d) proposed: position error of joint 2"
    conv = report_mod.read_columns(
        dirs[1] / "signals.csv", report_mod.read_header(dirs[1] / "signals.csv"), []
    )
    t = conv["time"]
    (qm, qs) = grid[1][0].lines  # Fig. 3(b): joint 2 of the conventional run
    np.testing.assert_allclose(qm.get_ydata(), np.sin(t + 1))
    np.testing.assert_allclose(qs.get_ydata(), np.sin(t + 1) - 0.4)  # scale 2
    (err,) = grid[3][0].lines
    assert err.get_label() == "q_m - q_s, conventional"  # the legend names the scheme
    np.testing.assert_allclose(err.get_ydata(), 0.4)
    for row in grid:  # each row of the two schemes on the same y-limits (their errors differ)
        assert row[0].get_ylim() == row[1].get_ylim()
    noisy = spy_paper["fig9_10_torques_noise.png"]
    assert [ax.get_title() for ax in noisy.axes] == [
        "Fig. 9(a) conventional: torque of joint 1", "Fig. 10(a) proposed: torque of joint 1",
        "Fig. 9(b) conventional: torque of joint 2", "Fig. 10(b) proposed: torque of joint 2",
    ]  # fmt: skip
    assert [ln.get_label() for ln in noisy.axes[0].lines] == [
        "tau_h operator, conventional", "tau_e environment, conventional",
    ]  # fmt: skip
    index = (out / "index.md").read_text()
    assert "| [fig5_6_torques.png](fig5_6_torques.png) | Fig. 5 (conventional), Fig. 6" in index


def test_plots_of_some_paper_runs_draw_what_is_there(tmp_path, capsys, spy_paper):
    p = paper_run(tmp_path / "p", "proposed", {"rmse_q1": 0.1})
    cn = paper_run(tmp_path / "cn", "conventional_noise", {"rmse_q1": 0.2}, status="failed")
    out = tmp_path / "figs"
    other = other_run(tmp_path / "other")
    assert main(["report", str(p), str(cn), str(other), "--plots", str(out)]) == 0
    capsys.readouterr()
    assert sorted(spy_paper) == [
        "fig3_4_positions.png", "fig5_6_torques.png",
        "fig7_8_positions_noise.png", "fig9_10_torques_noise.png",
    ]  # fmt: skip
    one = spy_paper["fig3_4_positions.png"]
    assert [ax.get_title() for ax in one.axes][:2] == [
        "Fig. 4(a) proposed: position of joint 1", "Fig. 4(b) proposed: position of joint 2",
    ]  # fmt: skip
    assert len(one.axes) == 4  # one column
    assert "Fig. 3 not drawn: no run of conventional given" in one._suptitle.get_text()
    noisy = spy_paper["fig7_8_positions_noise.png"]
    assert "conventional: run cn (failed)" in noisy._suptitle.get_text()
    assert len(noisy.axes) == 2
    index = (out / "index.md").read_text()
    assert "Fig. 8 not drawn: no run of proposed_noise given" in index
    # a run that did not record the signals counts as missing for those figures
    (p / "signals.csv").write_text("time,master.q[0]\n0.0,1.0\n1.0,2.0\n")
    plan = report_mod.plan_plots([p, cn])
    data = [report_mod.read_columns(r.csv, r.columns, ["master.q[0]"]) for r in plan.runs]
    figs = plan_figures(plan.paper, [(r.label, r.columns) for r in plan.runs], data)
    assert [f.spec.file for f in figs] == [
        "fig7_8_positions_noise.png",
        "fig9_10_torques_noise.png",
    ]
    assert figs[0].left_out == ["Fig. 8 not drawn: no run of proposed_noise given"]


def test_short_real_paper_runs_give_the_figures(tmp_path, capsys):
    root = Path(__file__).resolve().parents[2]
    dirs = []
    for name in ("proposed", "conventional"):
        # past 1 s: the torque headline rmse_tau1/2 is over [1 s, end]
        sc = api.load(root / "scenarios" / "paper" / f"{name}.yaml", ["solver.stop=1.02"])
        api.run(sc, out_dir=tmp_path / name, plots=False)
        dirs.append(tmp_path / name)
    assert main(["report", *map(str, dirs)]) == 0
    assert set(verdict_rows(capsys.readouterr().out)) >= set(report_mod.TABLE3_ROWS)
    plan = report_mod.plan_plots(dirs)
    assert set(SIGNALS) <= set(plan.groups)  # the signals the figures draw are recorded
    data = [report_mod.read_columns(r.csv, r.columns, columns_needed(r.columns)) for r in plan.runs]
    figs = plan_figures(plan.paper, [(r.label, r.columns) for r in plan.runs], data)
    assert [f.spec.file for f in figs] == ["fig3_4_positions.png", "fig5_6_torques.png"]
    assert [(p.controller, p.label, p.joints) for p in figs[0].panels] == [
        ("conventional", "conventional", 2), ("proposed", "proposed", 2),
    ]  # fmt: skip
    fig = paper_figure(figs[0])
    ax = next(a for a in fig.axes if a.get_title() == "Fig. 4(a) proposed: position of joint 1")
    q_m, q_s = ax.lines
    assert q_m.get_ydata()[0] == 0.5 and q_s.get_ydata()[0] == 1.0  # q_m(0), q_s(0), Section 5
