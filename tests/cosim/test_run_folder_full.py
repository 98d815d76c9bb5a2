"""A disk that is full when the run starts: no empty or garbled ``run.json`` is left where it
can be helped, and a folder whose ``run.json`` a full disk cut short, holding only a run's
files otherwise, is an earlier run's folder (reused), while a folder with other files is still
refused.

The full disk is a file size limit (``RLIMIT_FSIZE``: a write beyond it fails with EFBIG, which
the run treats as a full disk) in a child process."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.results.rundir import LOCK_NAME, OutputFolderError, RunFolder, is_run_folder

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "demo" / "msd_pd.yaml"
pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX file size limits")


def _limit(limit: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))

    return apply


def test_a_disk_full_at_start_leaves_no_empty_run_json_and_the_folder_is_reused(tmp_path):
    out = tmp_path / "o"
    proc = subprocess.run(
        [sys.executable, "-m", "cosim", "run", str(DEMO), "--out", str(out), "--no-plots"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "CI": "true"},
        preexec_fn=_limit(0),
        timeout=120,
    )
    assert proc.returncode == 1
    assert f"cannot write {out / 'scenario.resolved.yaml'}: File too large" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert sorted(p.name for p in out.iterdir()) == []  # no 0-byte run.json, no temporary file
    # the room is back: the folder is the run's again
    assert main(["run", str(DEMO), "--out", str(out), "--no-plots"]) == 0
    assert json.loads((out / "run.json").read_text())["status"] == "complete"


WRITE = """
import resource, sys
from pathlib import Path
from cosim.results.rundir import OutputWriteError, overwrite_in_place
resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[2]), resource.RLIM_INFINITY))
try:
    overwrite_in_place(Path(sys.argv[1]), '{"status": "failed", "versions": {}, "pad": "'
                       + "x" * 300 + '"}')
except OutputWriteError as e:
    print(e)
"""


def overwrite_with_limit(path: Path, limit: int) -> str:
    """:func:`overwrite_in_place` of a 330-byte text into ``path`` under a file size limit."""
    r = subprocess.run(
        [sys.executable, "-c", WRITE, str(path), str(limit)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_overwrite_in_place_keeps_the_old_text_when_the_new_one_does_not_fit(tmp_path):
    run_json = tmp_path / "run.json"
    old = '{"status": "running", "versions": {}}\n'
    run_json.write_text(old)
    msg = overwrite_with_limit(run_json, 200)  # room for 200 bytes, not 330
    assert f"cannot write {run_json}: File too large (its earlier text is kept)" in msg
    assert run_json.read_text() == old  # never half of the new text
    assert overwrite_with_limit(run_json, 1000) == ""
    assert json.loads(run_json.read_text())["status"] == "failed"


def test_an_unwritable_new_run_json_is_removed_unless_it_marks_the_runs_files(tmp_path):
    alone = tmp_path / "alone"
    alone.mkdir()
    assert "File too large" in overwrite_with_limit(alone / "run.json", 0)
    assert list(alone.iterdir()) == []
    # beside the run's other files, the empty run.json says whose they are
    beside = tmp_path / "beside"
    beside.mkdir()
    (beside / "scenario.resolved.yaml").write_text("blocks: {}\n")
    assert "File too large" in overwrite_with_limit(beside / "run.json", 100)
    assert (beside / "run.json").read_bytes() == b""
    with RunFolder(beside):
        assert sorted(p.name for p in beside.iterdir()) == [LOCK_NAME]


CUT_SHORT = [
    "",
    "\0" * 300,
    '{\n  "status": "failed",\n  "error": "cannot wri',
    '{\n  "sta',
]


def earlier_run(folder: Path, run_json: str, plots: bool = True) -> None:
    """A run's files, its run.json as given."""
    folder.mkdir()
    (folder / "run.json").write_text(run_json)
    (folder / "signals.csv").write_text("time,x\n0,1\n")
    (folder / "scenario.resolved.yaml").write_text("blocks: {}\n")
    (folder / "metrics.json").write_text("{}\n")
    (folder / LOCK_NAME).write_text("12345\n")
    if plots:
        (folder / "plots").mkdir()
        (folder / "plots" / "tracking.png").write_bytes(b"\x89PNG")


@pytest.mark.parametrize("text", CUT_SHORT, ids=["empty", "nuls", "cut", "head"])
def test_a_run_json_cut_short_marks_an_earlier_runs_folder(tmp_path, text):
    out = tmp_path / "o"
    earlier_run(out, text)
    assert is_run_folder(out)  # other commands do not write there either
    with RunFolder(out):
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]


def test_the_plots_of_a_run_that_never_closed_are_its_own(tmp_path):
    """A run whose last run.json could not be written keeps the one it wrote while running
    (``status: running``), which lists no plots."""
    out = tmp_path / "o"
    earlier_run(out, json.dumps({"status": "running", "versions": {}}))
    with RunFolder(out):
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]


FOREIGN = [
    ("", "notes.txt"),  # a cut-short run.json does not make other files a run's
    ("", "plots/notes.txt"),
    ("", "data/"),
    ("not json at all", "run.json"),  # another tool's run.json
    ('{"name": "mine"', "run.json"),
    ('{"status": "done"}', "run.json"),  # valid JSON, but not a run's
    ('{"status": "complete", "versions": {}}', "plots/tracking.png"),  # listed none
]


@pytest.mark.parametrize(("text", "foreign"), FOREIGN)
def test_a_folder_with_other_files_is_still_refused(tmp_path, text, foreign):
    out = tmp_path / "o"
    earlier_run(out, text)
    target = out / foreign.rstrip("/")
    if foreign.endswith("/"):
        target.mkdir()
    elif not target.exists():
        target.write_text("mine")
    before = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.name != LOCK_NAME)
    with pytest.raises(OutputFolderError, match="holds files that no run wrote") as ei:
        RunFolder(out).__enter__()
    assert foreign in str(ei.value)
    after = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.name != LOCK_NAME)
    assert after == before
