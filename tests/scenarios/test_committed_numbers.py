"""The numbers committed in the docs are those the code gives now: a cheap subset (the
noise-free ablation table of docs/ablations.md, written by docs/make_numbers.py) is checked
against fresh runs. Tolerance: 0.2 % relative (the table prints 4 significant digits, a
rounding of at most 0.05 %; a change of the engine or a block that moves a metric by more
fails here until `docs/make_numbers.py` is rerun). Also: every ablation scenario validates and
changes its base in one place, and `cosim paper` writes its report."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from cosim import api

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "ablations.md"
REL = 2e-3


def make_numbers():
    spec = importlib.util.spec_from_file_location("make_numbers", ROOT / "docs" / "make_numbers.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def committed_rows() -> dict[str, dict[str, str]]:
    text = make_numbers().read_block(DOC, "ablations")
    assert text, "docs/ablations.md has no <!-- numbers:ablations --> block"
    lines = [ln for ln in text.splitlines() if ln.startswith("|")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = {}
    for ln in lines[2:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows[cells[0]] = dict(zip(head, cells))
    return rows


@pytest.mark.parametrize("variant", ["proposed", "conventional", "no_adaptation"])
def test_the_committed_ablation_table_matches_a_fresh_run(variant):
    rows = committed_rows()
    row = rows[variant]
    path = ROOT / "scenarios" / "paper" / row["scenario"].strip("`")
    m = api.run(path, plots=False).metrics
    for col, metric in (("rmse_q1 (rad)", "rmse_q1"), ("rmse_q2 (rad)", "rmse_q2")):
        committed = float(row[col])
        assert m[metric] == pytest.approx(committed, rel=REL), (
            f"{variant} {metric}: docs/ablations.md says {committed}, a run gives "
            f"{m[metric]:.6g}: rerun `.venv/bin/python docs/make_numbers.py`"
        )


def test_the_block_writer_replaces_only_between_markers(tmp_path):
    mn = make_numbers()
    f = tmp_path / "doc.md"
    f.write_text(
        "a\n<!-- numbers:x -->\nold\n<!-- /numbers -->\n"
        "b\n<!-- numbers:y -->\nkeep\n<!-- /numbers -->\n"
    )
    assert mn.update_blocks({"x": "new\n"}, targets=(f,)) == {"x"}
    assert f.read_text() == (
        "a\n<!-- numbers:x -->\nnew\n<!-- /numbers -->\n"
        "b\n<!-- numbers:y -->\nkeep\n<!-- /numbers -->\n"
    )


ABLATIONS = sorted((ROOT / "scenarios" / "paper" / "ablations").glob("*.yaml"))


@pytest.mark.parametrize("path", ABLATIONS, ids=lambda p: p.stem)
def test_every_ablation_validates_and_extends_the_flagship(path):
    api.validate(api.load(path))
    text = path.read_text()
    assert "extends:" in text and "description:" in text


def test_cosim_paper_writes_one_report(tmp_path):
    from cosim.cli import main

    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--set", "solver.stop=1.5"]) == 0
    report = (out / "report.md").read_text()
    for f in ("fig3_4_positions.png", "fig5_6_torques.png", "deadzone.png"):
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"![{f}]({f})" in report
    assert "| rmse_q1 | rad |" in report and "proposed - conventional" in report
