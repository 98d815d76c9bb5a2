"""Run folders you can trust: signals end a run cleanly, write errors are named and leave whole
rows, one run per folder, a reused folder holds only the new run's files.

Signals, file-size limits and concurrent runs are real: each runs ``cosim run`` as a child
process."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cosim import api
from cosim.cli import main
from cosim.results.rundir import LOCK_NAME, OutputFolderError, OutputWriteError, RunFolder

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "demo" / "msd_pd.yaml"
H = 0.001  # the demo's step
pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and locks")


def long_demo(tmp_path: Path, stop: float = 2000.0) -> Path:
    sc = tmp_path / "long.yaml"
    sc.write_text(DEMO.read_text().replace("stop: 5.0", f"stop: {stop}"))
    return sc


def start_run(sc: Path, out: Path, *extra: str, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "cosim", "run", str(sc), "--out", str(out), *extra],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "CI": "true"},
        **kw,
    )


def wait_for_rows(out: Path, size: int = 50_000, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        f = out / "signals.csv"
        if f.exists() and f.stat().st_size > size:
            return
        time.sleep(0.05)
    raise AssertionError("the run wrote no rows in time")


def whole_rows(path: Path) -> list[list[str]]:
    """The CSV's rows, checked whole: every line ends with a newline and has every field."""
    text = path.read_text()
    assert text.endswith("\n"), "signals.csv ends inside a row"
    rows = list(csv.reader(text.splitlines()))
    n = len(rows[0])
    assert all(len(r) == n for r in rows), "a row with missing fields"
    for r in rows[1:]:
        [float(v) for v in r]
    return rows


def no_temporary_files(out: Path) -> None:
    left = [p.name for p in out.rglob("*") if p.name.endswith(".tmp")]
    assert not left, left


# -- signals ------------------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ["compiled", "interpreted"])
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_end_the_run_like_ctrl_c(tmp_path, sig, engine):
    out = tmp_path / "o"
    proc = start_run(long_demo(tmp_path), out, "--set", f"solver.engine={engine}")
    wait_for_rows(out)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    run = json.loads((out / "run.json").read_text())
    name = signal.Signals(sig).name
    assert run["status"] == "failed" and run["error_type"] == "RunInterrupted"
    assert run["error"].startswith(f"terminated by {name} at t=")
    assert name in err.decode()
    rows = whole_rows(out / "signals.csv")
    assert run["rows"] == len(rows) - 1 > 10
    assert run["t_end"] == pytest.approx(run["steps"] * H)
    assert run["t_end"] - H - 1e-9 <= float(rows[-1][0]) <= run["t_end"] + 1e-9
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == {"rmse_q", "max_error_q"}  # for what was computed
    assert not (out / LOCK_NAME).exists()
    no_temporary_files(out)


# -- write errors -------------------------------------------------------------------------------


def _limit_file_size(limit: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_a_file_size_limit_fails_the_run_naming_the_file_and_keeps_whole_rows(tmp_path):
    out = tmp_path / "o"
    proc = start_run(
        long_demo(tmp_path, 50.0), out, "--no-plots", preexec_fn=_limit_file_size(150_000)
    )
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert f"cannot write {out / 'signals.csv'}" in err.decode()
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "failed" and run["error_type"] == "OutputWriteError"
    assert "signals.csv" in run["error"] and "File too large" in run["error"]
    rows = whole_rows(out / "signals.csv")
    assert (out / "signals.csv").stat().st_size <= 150_000
    assert f"the first {len(rows) - 1} rows" in run["error"]
    assert run["rows"] == len(rows) - 1  # run.json and the metrics describe the file's rows
    assert json.loads((out / "metrics.json").read_text())
    no_temporary_files(out)


@contextlib.contextmanager
def tiny_disk(path: Path, size: str):
    """A small tmpfs at ``path`` (root only; skipped elsewhere)."""
    path.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True
    )
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def test_a_full_disk_fails_the_run_naming_the_file(tmp_path):
    with tiny_disk(tmp_path / "disk", "160k") as disk:
        out = disk / "o"
        proc = start_run(long_demo(tmp_path, 50.0), out)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 1
        assert "No space left on device" in err.decode()
        run = json.loads((out / "run.json").read_text())
        assert run["status"] == "failed" and "signals.csv" in run["error"]
        assert "No space left on device" in run["error"]
        whole_rows(out / "signals.csv")
        no_temporary_files(out)


def test_run_json_written_in_place_when_no_copy_fits(tmp_path, monkeypatch):
    """A full disk leaves no room for the temporary copy: run.json is then overwritten in
    place; if even that fails, the error names run.json and the run's outcome."""
    import cosim.api as api_mod

    real = api_mod.write_json

    def no_room(path, obj):
        if path.name == "run.json" and obj.get("status") != "running":
            raise OutputWriteError(path, OSError(28, "No space left on device"))
        real(path, obj)

    monkeypatch.setattr(api_mod, "write_json", no_room)
    res = api.run(api.load(DEMO), out_dir=tmp_path / "a", plots=False)
    run = json.loads((tmp_path / "a" / "run.json").read_text())
    assert run["status"] == "complete" == res.status and run["steps"] == 5000

    def fails(path, data):
        raise OutputWriteError(path, OSError(28, "No space left on device"))

    monkeypatch.setattr(api_mod, "overwrite_in_place", fails)
    with pytest.raises(OutputWriteError, match=r"run\.json: No space left.*outcome: complete"):
        api.run(api.load(DEMO), out_dir=tmp_path / "b", plots=False)
    no_temporary_files(tmp_path)


def test_cli_says_when_even_run_json_cannot_be_written(tmp_path, monkeypatch, capsys):
    import cosim.api as api_mod

    def fails(path, *a):
        raise OutputWriteError(path, OSError(28, "No space left on device"))

    real = api_mod.write_json
    monkeypatch.setattr(
        api_mod,
        "write_json",
        lambda p, o: fails(p) if p.name == "run.json" and o["status"] != "running" else real(p, o),
    )
    monkeypatch.setattr(api_mod, "overwrite_in_place", fails)
    assert main(["run", str(DEMO), "--out", str(tmp_path / "o"), "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert "cannot write" in err and "run.json" in err and "Traceback" not in err


# -- one run per folder ---------------------------------------------------------------------------


def test_a_second_run_on_a_busy_folder_refuses_naming_the_first(tmp_path):
    out = tmp_path / "o"
    first = start_run(long_demo(tmp_path), out, "--no-plots")
    try:
        wait_for_rows(out, 20_000)
        second = subprocess.run(
            [sys.executable, "-m", "cosim", "run", str(DEMO), "--out", str(out)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert second.returncode == 1
        assert f"is in use by another run (pid {first.pid})" in second.stderr
        assert json.loads((out / "run.json").read_text())["status"] == "running"
        header = (out / "signals.csv").read_text().splitlines()[0]
        assert header.startswith("time,")  # the first run's file, untouched
    finally:
        first.send_signal(signal.SIGKILL)  # dies holding the lock: the lock file stays
        first.communicate(timeout=60)
    assert (out / LOCK_NAME).exists()
    # a stale lock (its process gone) is taken over; the dead run's files are replaced
    assert main(["run", str(DEMO), "--out", str(out), "--no-plots"]) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "complete" and run["steps"] == 5000
    assert len(whole_rows(out / "signals.csv")) == 5002
    assert not (out / LOCK_NAME).exists()


def test_the_lock_is_exclusive_within_a_process_too(tmp_path):
    with RunFolder(tmp_path / "o"), pytest.raises(OutputFolderError, match="in use"):
        RunFolder(tmp_path / "o").acquire()
    with RunFolder(tmp_path / "o"):  # released: free again
        assert (tmp_path / "o" / LOCK_NAME).read_text().strip() == str(os.getpid())
    assert not (tmp_path / "o" / LOCK_NAME).exists()


# -- reused folders -------------------------------------------------------------------------------


def test_a_reused_folder_holds_only_the_new_runs_files(tmp_path):
    out = tmp_path / "o"
    assert main(["run", str(DEMO), "--out", str(out)]) == 0
    assert (out / "plots" / "tracking.png").exists()
    other = tmp_path / "other.yaml"
    other.write_text(
        DEMO.read_text()
        .replace("tracking:", "position:")
        .replace("max_error_q: {max_abs: [plant.q, ref.y], unit: m}", "")
    )
    (out / ".run.json.abcd1234.tmp").write_text("left by a killed writer")
    assert main(["run", str(other), "--out", str(out)]) == 0
    assert sorted(p.name for p in (out / "plots").iterdir()) == ["position.png"]
    assert set(json.loads((out / "metrics.json").read_text())) == {"rmse_q"}
    assert json.loads((out / "run.json").read_text())["scenario"] == str(other)
    no_temporary_files(out)
    # --no-plots: the earlier plots go too
    assert main(["run", str(DEMO), "--out", str(out), "--no-plots"]) == 0
    assert not (out / "plots").exists()


@pytest.mark.parametrize(
    "foreign", ["notes.txt", "plots/notes.txt", "plots/mine.png", "data/", "signals.csv"]
)
def test_a_folder_with_other_files_is_refused_and_left_alone(tmp_path, capsys, foreign):
    out = tmp_path / "o"
    target = out / foreign.rstrip("/")
    if foreign.endswith("/"):
        target.mkdir(parents=True)
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text("mine")
    assert main(["run", str(DEMO), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "holds files that no run wrote" in err and foreign in err
    assert target.read_text() == "mine" if target.is_file() else target.exists()
    assert foreign == "signals.csv" or not (out / "signals.csv").exists()  # nothing written
    assert not (out / LOCK_NAME).exists()


def test_a_symlinked_lock_file_is_refused_and_its_target_left_alone(tmp_path, capsys):
    precious = tmp_path / "precious.txt"
    precious.write_text("keep me")
    out = tmp_path / "o"
    out.mkdir()
    (out / LOCK_NAME).symlink_to(precious)
    assert main(["run", str(DEMO), "--out", str(out), "--no-plots"]) == 1
    assert "is a symbolic link" in capsys.readouterr().err
    assert precious.read_text() == "keep me"


def test_other_commands_do_not_write_into_a_run_folder(tmp_path, capsys):
    run_dir = tmp_path / "r"
    assert main(["run", str(DEMO), "--out", str(run_dir), "--no-plots"]) == 0
    capsys.readouterr()
    assert main(["report", str(run_dir), "--plots", str(run_dir)]) == 1
    assert "is a run folder" in capsys.readouterr().err
    assert main(["run", str(DEMO), "--out", str(run_dir), "--no-plots"]) == 0  # still a run's
