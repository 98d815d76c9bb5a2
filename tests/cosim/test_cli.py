"""The ``cosim`` command line: outputs, exit codes, streaming on failure."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from cosim.cli import main

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "demo" / "msd_pd.yaml"


def test_run_writes_every_output(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(DEMO), "--out", str(out), "--set", "plant.k=5"]) == 0
    printed = capsys.readouterr().out
    assert "rmse_q" in printed and "status: complete" in printed
    with open(out / "signals.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0][0] == "time" and "plant.q[0]" in rows[0]
    assert len(rows) == 1 + 5001
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == {"rmse_q", "max_error_q"}
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "complete" and run["steps"] == 5000 and run["t_end"] == 5.0
    assert run["sim_wall_s"] > 0
    assert set(run["versions"]) == {"teleop-cosim", "fmpy", "numpy", "python"}
    resolved = (out / "scenario.resolved.yaml").read_text()
    assert "k: 5" in resolved
    assert (out / "plots" / "tracking.png").stat().st_size > 1000


def test_no_plots(tmp_path, capsys):
    assert main(["run", str(DEMO), "--out", str(tmp_path), "--no-plots"]) == 0
    assert not (tmp_path / "plots").exists()
    assert "engine: c" in capsys.readouterr().out


def test_validate_exit_codes(tmp_path, capsys):
    assert main(["validate", str(DEMO)]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text("blocks:\n  a: {type: nope}\nsolver: {step: 1, stop: 2}\n")
    assert main(["validate", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:2: unknown-block-type" in err
    assert "Traceback" not in err


def test_usage_error_exit_code_2():
    with pytest.raises(SystemExit) as ei:
        main(["run"])
    assert ei.value.code == 2
    with pytest.raises(SystemExit) as ei:
        main(["frobnicate"])
    assert ei.value.code == 2


def test_blocks_lists_and_describes(capsys):
    assert main(["blocks"]) == 0
    out = capsys.readouterr().out
    assert "mass_spring_damper" in out and "continuous" in out
    assert main(["blocks", "mass_spring_damper"]) == 0
    out = capsys.readouterr().out
    assert "qdd[1]  feedthrough: f" in out and "q[1]  feedthrough: none" in out
    assert "m = 1.0" in out
    assert "compiled engine (with the default parameters):\n  output inlined, step inlined" in out
    assert main(["blocks", "lyapunov"]) == 0
    assert "output inlined" in capsys.readouterr().out
    assert main(["blocks", "mass_spring_dampr"]) == 1
    assert "did you mean mass_spring_damper" in capsys.readouterr().err


def test_graph_dot(tmp_path, capsys):
    assert main(["graph", str(DEMO)]) == 0
    dot = capsys.readouterr().out
    assert dot.startswith("digraph") and '"plant":o_q -> "pd":i_q' not in dot
    assert '"plant":o_q -> "ctrl":i_q' in dot
    out = tmp_path / "g.dot"
    assert main(["graph", str(DEMO), "-o", str(out)]) == 0
    assert out.read_text().startswith("digraph")


def test_failed_run_exit_1_keeps_results(tmp_path, capsys):
    sc = tmp_path / "blow.yaml"
    sc.write_text(
        textwrap.dedent("""\
        blocks:
          i: {type: integrator, initial: {x: 1.0}}
          g: {type: gain, params: {k: 1.0e5}}
        connections: [i.y -> g.u, g.y -> i.u]
        solver: {step: 0.01, stop: 10.0}
    """)
    )
    assert main(["run", str(sc), "--out", str(tmp_path / "o"), "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert "non-finite value" in err and "Traceback" not in err
    run = json.loads((tmp_path / "o" / "run.json").read_text())
    assert run["status"] == "failed" and "non-finite" in run["error"]


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_leaves_valid_csv_and_run_json(tmp_path):
    sc = tmp_path / "long.yaml"
    sc.write_text(DEMO.read_text().replace("stop: 5.0", "stop: 2000.0"))
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [sys.executable, "-m", "cosim", "run", str(sc), "--out", str(out), "--no-plots"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "CI": "true"},
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        csvf = out / "signals.csv"
        if csvf.exists() and csvf.stat().st_size > 50_000:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, _err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "failed" and "interrupted" in run["error"]
    with open(out / "signals.csv") as f:
        rows = list(csv.reader(f))
    n = len(rows[0])
    assert len(rows) > 10 and all(len(r) == n for r in rows)
    # t_end = start + steps h, the point the run reached; the last row is there, or one step
    # before it where the signal came before that point's outputs (C stops between steps)
    h = 0.001
    assert run["t_end"] == pytest.approx(run["steps"] * h)
    assert run["t_end"] - h - 1e-9 <= float(rows[-1][0]) <= run["t_end"] + 1e-9
    assert run["rows"] == len(rows) - 1
    assert 0 < run["t_end"] < 2000


def test_python_m_cosim_entry_point():
    r = subprocess.run(
        [sys.executable, "-m", "cosim", "validate", str(DEMO)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0 and "valid" in r.stdout


def test_unwritable_output_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["run", str(DEMO), "--out", str(f), "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert "error: cannot write" in err and "Traceback" not in err
    assert main(["graph", str(DEMO), "-o", str(tmp_path / "no" / "such" / "g.dot")]) == 1
    assert "error: cannot write" in capsys.readouterr().err


def test_cache_reports_and_clears_the_compiled_runs(tmp_path, monkeypatch, capsys):
    from cosim.compiled import reuse

    monkeypatch.setenv("TELEOP_COSIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(reuse, "_KEPT", type(reuse._KEPT)())  # not a program kept in memory
    assert main(["run", str(DEMO), "--out", str(tmp_path / "o"), "--no-plots"]) == 0
    capsys.readouterr()
    assert main(["cache"]) == 0
    out = capsys.readouterr().out
    assert "compiled runs" in out and "2 files" in out  # the C source and its library
    assert "FMUs" in out and "0 files" in out
    assert main(["cache", "--clear"]) == 0
    assert "cleared 2 files" in capsys.readouterr().out
    assert not list((tmp_path / "cache" / "codegen").glob("run_*"))


@pytest.mark.parametrize(
    "argv",
    [
        ["run", str(DEMO), "--set", "plant.k"],
        ["validate", str(DEMO), "--set", "plant.k"],
        ["graph", str(DEMO), "--set", "plant.k"],
        ["fmu", "build", "--set", "alpha1"],
    ],
)
def test_set_without_equals_is_a_usage_error_in_every_subcommand(argv, capsys):
    assert main(argv) == 2
    assert "expected NAME=VALUE" in capsys.readouterr().err


def test_nothing_from_a_scenario_reaches_the_terminal_raw(tmp_path, capsys):
    sc = tmp_path / "esc.yaml"
    sc.write_text(
        'blocks:\n  "b\\e[31m": {type: "gain\\e]0;owned\\a", params: {k: 1}}\n'
        "solver: {step: 0.1, stop: 1.0}\n"
    )
    assert main(["validate", str(sc)]) == 1
    err = capsys.readouterr().err
    assert "\x1b" not in err and "\x07" not in err
    assert r"\x1b" in err


def test_allow_extends_opens_another_folder_to_extends(tmp_path, capsys):
    shared = tmp_path / "shared"
    shared.mkdir()
    (shared / "base.yaml").write_text(DEMO.read_text())
    mine = tmp_path / "mine"
    mine.mkdir()
    sc = mine / "variant.yaml"
    sc.write_text("extends: ../shared/base.yaml\nsolver: {stop: 0.5}\n")
    assert main(["validate", str(sc)]) == 1
    assert "--allow-extends" in capsys.readouterr().err
    assert main(["validate", str(sc), "--allow-extends", str(shared)]) == 0
    out = tmp_path / "o"
    argv = ["run", str(sc), "--allow-extends", str(shared), "--out", str(out), "--no-plots"]
    assert main(argv) == 0
    assert json.loads((out / "run.json").read_text())["steps"] == 500
