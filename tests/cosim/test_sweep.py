"""Sweeps: every run as it would run alone, on local processes and on a Dask cluster (started
on loopback here), resumable, failures recorded, summaries with paired differences."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cosim import api, sweep
from cosim.cli import main
from cosim.results.rundir import OutputFolderError, RunFolder

NOISY = """\
blocks:
  ref: {type: expression, params: {expr: "0.5*sin(2*t)"}}
  sensor: {type: noise, params: {n: 1, sigma: [0.02], seed: 3}}
  ctrl: {type: pd_controller, params: {Kp: KP, Kd: 8, Tf: 0.01}}
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 0.5, k: 4.0}}
connections: [ref.y -> ctrl.r, plant.q -> sensor.u, sensor.y -> ctrl.q, ctrl.f -> plant.f]
solver: {step: 0.001, stop: 0.5}
record: [plant.q, ref.y]
metrics:
  rmse_q: {rmse: [plant.q, ref.y]}
"""


@pytest.fixture
def scen(tmp_path) -> tuple[Path, Path]:
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(NOISY.replace("KP", "40"))
    b.write_text(NOISY.replace("KP", "20"))
    return a, b


def rows_of(out: Path) -> list[dict[str, str]]:
    with open(out / "runs.csv") as f:
        return list(csv.DictReader(f))


def test_every_run_is_the_run_alone_on_two_workers(scen, tmp_path):
    a, _ = scen
    specs = sweep.plan([str(a)], sweep.parse_axes(["plant.k=1,4"], "--grid"), [], [0, 1, 2])
    res = sweep.execute(specs, tmp_path / "o", workers=2)
    assert res.ran == 6 and len(res.rows) == 6
    for row in res.rows:
        alone = api.run(api.load(a, list(next(s for s in specs if s.key == row["key"]).overrides)))
        assert row["status"] == "complete" and row["metrics"] == alone.metrics
    seeds = {r["seed"] for r in res.rows}
    assert seeds == {0, 1, 2} and len({r["metrics"]["rmse_q"] for r in res.rows}) == 6


def test_a_dask_cluster_gives_the_local_results(scen, tmp_path):
    distributed = pytest.importorskip("distributed")
    a, _ = scen
    specs = sweep.plan([str(a)], [], [], [0, 1, 2, 3])
    local = sweep.execute(specs, tmp_path / "local", workers=1)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, protocol="tcp://",
        host="127.0.0.1", dashboard_address=None,
    ) as cluster:  # fmt: skip
        remote = sweep.execute(specs, tmp_path / "dask", scheduler=cluster.scheduler_address)
    by_key = {r["key"]: r["metrics"] for r in local.rows}
    assert remote.ran == 4
    for r in remote.rows:
        assert r["metrics"] == by_key[r["key"]], (r["status"], r["error"], r["metrics"])


def test_an_interrupted_sweep_resumes_without_running_anything_twice(scen, tmp_path):
    a, _ = scen
    out = tmp_path / "o"
    first = sweep.execute(sweep.plan([str(a)], [], [], [0, 1, 2]), out, workers=1)
    assert first.ran == 3
    with open(out / "runs.jsonl", "a") as f:  # a crash in the middle of writing a row
        f.write('{"key": "cut')
    again = sweep.execute(sweep.plan([str(a)], [], [], [0, 1, 2, 3, 4]), out, workers=1)
    assert again.ran == 2 and again.skipped == 3
    rows = rows_of(out)
    assert len(rows) == 5 and len({r["key"] for r in rows}) == 5


def test_a_failing_point_is_recorded_and_the_others_complete(scen, tmp_path, capsys):
    a, _ = scen
    out = tmp_path / "o"
    argv = ["sweep", str(a), "--grid", "plant.k=4,-1e7", "--seeds", "0:2", "--workers", "2"]
    assert main([*argv, "--out", str(out)]) == 1  # a failed run: exit 1
    rows = rows_of(out)
    bad = [r for r in rows if r["plant.k"] == "-1e7"]
    good = [r for r in rows if r["plant.k"] == "4"]
    assert all(r["status"] == "failed" and "non-finite" in r["error"] for r in bad)
    assert all(r["status"] == "complete" and float(r["rmse_q"]) > 0 for r in good)
    with open(out / "summary.csv") as f:
        summary = list(csv.DictReader(f))
    assert [s["plant.k"] for s in summary] == ["4"]  # only complete runs are summarised
    assert "failed:" in capsys.readouterr().err


def test_summary_has_t_intervals_and_the_paired_difference(scen, tmp_path):
    a, b = scen
    res = sweep.execute(sweep.plan([str(a), str(b)], [], [], list(range(6))), tmp_path / "o")
    rows = rows_of(tmp_path / "o")
    va = np.array([float(r["rmse_q"]) for r in rows if r["scenario"] == str(a)])
    vb = np.array([float(r["rmse_q"]) for r in rows if r["scenario"] == str(b)])
    with open(tmp_path / "o" / "summary.csv") as f:
        summary = {s["scenario"]: s for s in csv.DictReader(f)}
    sa = summary[str(a)]
    assert float(sa["mean"]) == pytest.approx(va.mean()) and int(sa["n"]) == 6
    half = 2.570581835636314 * va.std(ddof=1) / math.sqrt(6)  # t(0.975, 5)
    assert float(sa["ci95_high"]) - float(sa["mean"]) == pytest.approx(half)
    d = summary[f"{a} - {b}"]  # paired on the seeds: the mean of the per-seed differences
    seeds_a = {int(r["seed"]): float(r["rmse_q"]) for r in rows if r["scenario"] == str(a)}
    seeds_b = {int(r["seed"]): float(r["rmse_q"]) for r in rows if r["scenario"] == str(b)}
    diff = np.array([seeds_a[s] - seeds_b[s] for s in range(6)])
    assert float(d["mean"]) == pytest.approx(diff.mean()) and float(d["mean"]) < 0
    assert float(d["std"]) == pytest.approx(diff.std(ddof=1))
    assert res.ran == 12 and vb.mean() > va.mean()


def test_a_grid_point_plot_with_its_band(scen, tmp_path):
    a, _ = scen
    specs = sweep.plan([str(a)], sweep.parse_axes(["plant.k=1,4,16"], "--grid"), [], [0, 1])
    res = sweep.execute(specs, tmp_path / "o", workers=2)
    pngs = [p for p in res.files if p.suffix == ".png"]
    assert [p.name for p in pngs] == ["rmse_q_vs_plant.k.png"] and pngs[0].stat().st_size > 5000


def test_two_sweeps_into_one_folder_are_refused(scen, tmp_path):
    a, _ = scen
    with RunFolder(tmp_path / "o"), pytest.raises(OutputFolderError, match="in use"):
        sweep.execute(sweep.plan([str(a)], [], [], [0]), tmp_path / "o")


@pytest.mark.parametrize(
    "extra, pattern",
    [
        (["--grid", "plant.k"], "expected NAME=V1,V2"),
        (["--seeds", "5:2"], "expected 0 <= A < B"),
        (["--grid", "plant.nope=1,2"], "no parameter 'nope'|unknown parameter|nope"),
        (["--zip", "plant.k=1,2", "--zip", "plant.b=1,2,3"], "as many values each"),
    ],
)
def test_bad_sweeps_are_clear_errors_before_any_run(scen, tmp_path, capsys, extra, pattern):
    import re

    a, _ = scen
    assert main(["sweep", str(a), *extra, "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert re.search(pattern, err) and "Traceback" not in err
    assert not (tmp_path / "o" / "runs.jsonl").exists()


def test_zipped_axes_vary_together(scen, tmp_path):
    a, _ = scen
    specs = sweep.plan(
        [str(a)], [], sweep.parse_axes(["plant.k=1,4", "plant.b=0.5,2"], "--zip"), [None]
    )
    assert [dict(s.point) for s in specs] == [
        {"plant.k": "1", "plant.b": "0.5"},
        {"plant.k": "4", "plant.b": "2"},
    ]
    json.dumps([s.overrides for s in specs])  # plain data, sent to workers as it is


def test_a_zipped_axis_plots_one_line_per_scenario(scen, tmp_path):
    a, _ = scen
    axes = sweep.parse_axes(["plant.k=1,4,16", "plant.b=0.5,1,2"], "--zip")
    res = sweep.execute(sweep.plan([str(a)], [], axes, [0, 1]), tmp_path / "o", workers=2)
    names = sorted(p.name for p in res.files if p.suffix == ".png")
    assert names == ["rmse_q_vs_plant.b.png", "rmse_q_vs_plant.k.png"]  # one figure per axis


def dies_on_seed_2(spec):
    """A worker that is killed on the run of seed 2 (module level: pickled by name)."""
    import os
    import signal

    if spec.seed == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return REAL_RUN_ONE(spec)


REAL_RUN_ONE = sweep.run_one


def test_a_lost_worker_stops_the_sweep_with_what_was_done(scen, tmp_path, monkeypatch):
    """A worker killed mid-sweep: the finished runs are kept, and a rerun finishes the rest."""
    a, _ = scen
    specs = sweep.plan([str(a)], [], [], list(range(4)))
    monkeypatch.setattr(sweep, "run_one", dies_on_seed_2)
    res = sweep.execute(specs, tmp_path / "o", workers=2)
    assert res.interrupted and "worker process was lost" in res.interrupted
    monkeypatch.setattr(sweep, "run_one", REAL_RUN_ONE)
    again = sweep.execute(specs, tmp_path / "o", workers=2)
    assert again.interrupted is None and again.ran == 4 - res.ran
    assert sorted(r["seed"] for r in again.rows) == [0, 1, 2, 3]
