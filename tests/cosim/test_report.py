"""``cosim report``: runs side by side with the paper's Table 3."""

from __future__ import annotations

import json

from cosim.cli import main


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
