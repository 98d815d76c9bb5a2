"""Sweeps you can trust: keys that follow the files a run reads, killed and interrupted sweeps
that keep what finished and free their folder, damaged ``runs.jsonl`` lines skipped with a
warning, and sweeps too large to plan refused up front (``cosim/sweep.py``)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from cosim import sweep
from cosim.cli import main

ROOT = Path(__file__).resolve().parents[2]

NOISY = """\
blocks:
  ref: {type: expression, params: {expr: "0.5*sin(2*t)"}}
  sensor: {type: noise, params: {n: 1, sigma: [0.02], seed: 3}}
  ctrl: {type: pd_controller, params: {Kp: 40, Kd: 8, Tf: 0.01}}
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 0.5, k: 4.0}}
connections: [ref.y -> ctrl.r, plant.q -> sensor.u, sensor.y -> ctrl.q, ctrl.f -> plant.f]
solver: {step: 0.001, stop: STOP, engine: interpreted}
record: [plant.q, ref.y]
metrics:
  rmse_q: {rmse: [plant.q, ref.y]}
"""

FMU_SCENARIO = """\
blocks:
  tau: {type: expression, params: {expr: ["0.02*sin(3*t)", "-0.03*cos(2*t)"]}}
  ext: {type: expression, params: {expr: ["0.01*t", "0.005"]}}
  plant: {type: fmu, params: {path: plant.fmu}}
connections: [tau.y -> plant.tau, ext.y -> plant.tau_ext]
solver: {step: 0.01, stop: 0.1}
"""


@pytest.fixture
def noisy(tmp_path) -> Path:
    path = tmp_path / "a.yaml"
    path.write_text(NOISY.replace("STOP", "0.3"))
    return path


def jsonl_rows(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines() if line]


# -- 3: a run is keyed by the content of every file it reads ----------------------------------


def test_a_replaced_fmu_makes_its_runs_new(tmp_path):
    from cosim.fmi.block import build_builtin

    shutil.copy(build_builtin("robot2dof", 2), tmp_path / "plant.fmu")
    scen = tmp_path / "s.yaml"
    scen.write_text(FMU_SCENARIO)
    out = tmp_path / "o"
    first = sweep.execute(sweep.plan([str(scen)]), out, workers=1)
    assert first.ran == 1 and first.rows[0]["status"] == "complete"
    with zipfile.ZipFile(tmp_path / "plant.fmu", "a") as z:  # same name, other bytes
        z.comment = b"a rebuilt plant"
    again = sweep.execute(sweep.plan([str(scen)]), out, workers=1)
    assert (again.ran, again.skipped) == (1, 0)  # not reported complete from the old FMU


def test_a_changed_base_file_makes_its_runs_new(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(NOISY.replace("STOP", "0.3"))
    child = tmp_path / "child.yaml"
    child.write_text("extends: base.yaml\n")
    key = sweep.plan([str(child)])[0].key
    assert sweep.plan([str(child)])[0].key == key  # the same files: the same run
    base.write_text(NOISY.replace("STOP", "0.3") + "# rebuilt\n")
    assert sweep.plan([str(child)])[0].key != key


# -- 5: damaged runs.jsonl ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "line, pattern",
    [
        (b'{"key": "x", "scenario": "a", "status": "compl\xe9te"}', r"runs.jsonl:2: not UTF-8"),
        (b'{"key": "x", "scen', r"runs.jsonl:2: not a JSON row \(cut short"),
        (b'{"key": 7, "scenario": "a", "point": {}, "seed": 0, "status": "complete", '
         b'"metrics": {}}', r"runs.jsonl:2: 'key' is 7, expected a non-empty string"),
        (b'{"key": "x", "scenario": "a", "point": {}, "seed": 0, "status": "complete", '
         b'"metrics": [1]}', r"runs.jsonl:2: 'metrics' is \[1\], expected an object"),
        (b'{"key": "x", "scenario": "a", "point": {}, "seed": 0, "metrics": {}}',
         r"runs.jsonl:2: no 'status'"),
        (b"[1, 2]", r"runs.jsonl:2: a JSON array, not a row"),
        (b"null", r"runs.jsonl:2: a JSON null, not a row"),
        (b'{"key": "x", "scenario": "a", "point": {}, "seed": 0, "status": "complete", '
         b'"metrics": {"rmse_q": true}}', r"'metrics' is .*expected an object of numbers"),
        (b'{"key": "x", "scenario": "a", "point": {}, "seed": 0, "status": "complete", '
         b'"metrics": {"rmse_q": "x"}}', r"'metrics' is .*expected an object of numbers"),
        (b'{"key": "' + b"k" * 1_000_001 + b'"}', r"runs.jsonl:2: 1,000,0\d\d bytes, longer"),
    ],
)  # fmt: skip
def test_a_damaged_line_is_skipped_with_a_warning_naming_it(noisy, tmp_path, line, pattern):
    import re

    out = tmp_path / "o"
    first = sweep.execute(sweep.plan([str(noisy)], [], [], [0]), out, workers=1)
    assert first.ran == 1
    good = (out / "runs.jsonl").read_bytes()
    (out / "runs.jsonl").write_bytes(good + line)  # a cut last line: no newline after it
    again = sweep.execute(sweep.plan([str(noisy)], [], [], [0, 1]), out, workers=1)
    assert (again.ran, again.skipped) == (1, 1)
    assert any(re.search(pattern, w) for w in again.warnings), again.warnings
    # the new row was not glued onto the damaged line: every other line is a whole row
    lines = (out / "runs.jsonl").read_bytes().split(b"\n")
    assert lines[1] == line and lines[-1] == b""
    assert sorted(json.loads(x)["seed"] for x in lines[:1] + lines[2:-1]) == [0, 1]


def test_a_damaged_file_is_no_traceback_on_the_command_line(noisy, tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "runs.jsonl").write_bytes(b'\xff\xfe garbage\n{"key": 1}\n{"key": "x", "sc')
    rc = main(["sweep", str(noisy), "--seeds", "0:2", "--workers", "1", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "Traceback" not in err
    assert "runs.jsonl:1: not UTF-8" in err and "runs.jsonl:2: 'key' is 1, expected" in err
    assert "runs.jsonl:3: not a JSON row" in err
    assert len((out / "summary.csv").read_text().splitlines()) == 2  # header and rmse_q


@pytest.mark.parametrize("kind", ["symlink", "fifo", "folder"])
def test_a_runs_file_that_is_no_regular_file_is_refused(noisy, tmp_path, kind):
    """A symbolic link would have the sweep append its rows to the file it points to, a FIFO
    would hang it: both are refused before anything is read or written."""
    out = tmp_path / "o"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    rows = out / "runs.jsonl"
    if kind == "symlink":
        rows.symlink_to(victim)
    elif kind == "fifo":
        os.mkfifo(rows)
    else:
        rows.mkdir()
    proc = _cli(["sweep", str(noisy), "--seeds", "0:1", "--workers", "1", "--out", str(out)],
                30, tmp_path)  # fmt: skip
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "runs.jsonl is" in proc.stderr and "remove it, or choose another --out" in proc.stderr
    assert victim.read_text() == "keep me\n"


# -- 7: sizes -----------------------------------------------------------------------------------


def _cli(args: list[str], timeout: float, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "CI": "1"}
    return subprocess.run(
        [sys.executable, "-m", "cosim", *args],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout,
    )  # fmt: skip


def test_too_many_seeds_is_a_clear_error(noisy, tmp_path):
    r = _cli(["sweep", str(noisy), "--seeds", "0:200000000", "--out", "o"], 60, tmp_path)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr and "MemoryError" not in r.stderr
    assert "--seeds '0:200000000': seeds go up to 991" in r.stderr


def test_a_huge_grid_is_refused_with_its_size_before_planning(noisy, tmp_path):
    values = ",".join(str(1 + k / 1000) for k in range(1000))
    grid = ["--grid", f"plant.k={values}", "--grid", f"plant.m={values}"]
    t0 = time.monotonic()
    r = _cli(["sweep", str(noisy), *grid, "--out", "o"], 120, tmp_path)
    took = time.monotonic() - t0
    assert r.returncode == 1, r.stderr
    assert "1,000,000 runs (1 scenario(s) x 1,000,000 grid point(s))" in r.stderr
    assert "more than the limit of 100,000" in r.stderr and "--max-runs N" in r.stderr
    assert took < 60  # planning 10^6 points would take some 20 minutes
    print(f"refused in {took:.2f} s")


def test_max_runs_sets_the_limit(noisy, tmp_path, capsys):
    args = ["sweep", str(noisy), "--seeds", "0:3", "--workers", "1", "--out", str(tmp_path / "o")]
    assert main([*args, "--max-runs", "2"]) == 1
    assert "3 runs (1 scenario(s) x 1 grid point(s) x 3 seed(s))" in capsys.readouterr().err
    assert main([*args, "--max-runs", "3"]) == 0
    assert main([*args, "--max-runs", "0"]) == 1
    assert "--max-runs 0: expected at least 1" in capsys.readouterr().err


# -- 4, 6: killed and interrupted sweeps --------------------------------------------------------


def _children(pid: int) -> set[int]:
    """The child processes of ``pid`` (Linux /proc)."""
    kids: set[int] = set()
    with contextlib.suppress(OSError):
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/children") as f:
                kids |= {int(x) for x in f.read().split()}
    return kids


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _wait_rows(out: Path, n: int, proc: subprocess.Popen, limit: float = 60) -> None:
    end = time.monotonic() + limit
    while time.monotonic() < end:
        path = out / "runs.jsonl"
        if path.is_file() and path.read_text().count("\n") >= n:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the sweep ended early: {proc.communicate()}")
        time.sleep(0.05)
    raise AssertionError(f"no {n} rows in {limit} s")


@contextlib.contextmanager
def _sweep_process(args: list[str], cwd: Path):
    """A ``cosim sweep`` in its own process; every process it started is killed at the end."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "CI": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "cosim", "sweep", *args], cwd=cwd, env=env,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    seen: set[int] = set()
    try:
        yield proc, seen
    finally:
        seen |= _children(proc.pid)
        for pid in [proc.pid, *seen]:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.communicate(timeout=10)


@pytest.fixture
def short_and_long(tmp_path) -> Path:
    """A scenario whose runs at solver.stop=0.3 take a blink and at 300 some 10 s."""
    path = tmp_path / "a.yaml"
    path.write_text(NOISY.replace("STOP", "0.3"))
    return path


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")
def test_a_killed_sweep_leaves_no_worker_and_a_folder_that_resumes(short_and_long, tmp_path):
    args = [str(short_and_long), "--seeds", "0:2", "--workers", "2", "--out", "o"]
    more = [str(short_and_long), "--seeds", "0:4", "--grid", "solver.stop=0.3,300"]
    assert _cli(["sweep", *args], 120, tmp_path).returncode == 0  # a first sweep, summarised
    assert (tmp_path / "o" / "summary.csv").is_file()
    with _sweep_process([*more, "--workers", "2", "--out", "o"], tmp_path) as (proc, seen):
        _wait_rows(tmp_path / "o", 4, proc)  # the short runs done, the long ones in flight
        seen |= _children(proc.pid)
        workers = {p for p in seen if _alive(p)}
        assert len(workers) >= 2
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        t0 = time.monotonic()
        while any(map(_alive, workers)) and time.monotonic() - t0 < 5:
            time.sleep(0.02)
        took = time.monotonic() - t0
        assert not any(map(_alive, workers)), "the workers outlived the sweep"
        print(f"workers gone {took:.3f} s after the sweep was killed")
    o = tmp_path / "o"
    # what the killed sweep left says the summary is out of date, rather than showing it
    assert not (o / "summary.csv").exists() and (o / "summary.stale").is_file()
    r = _cli(["sweep", *args], 120, tmp_path)  # the folder is free: the resume runs
    assert r.returncode == 0, r.stderr
    assert "killed before writing runs.csv and summary.csv" in r.stderr
    assert (o / "summary.csv").is_file() and not (o / "summary.stale").exists()


@pytest.mark.skipif(not hasattr(signal, "SIGTERM"), reason="POSIX signals")
@pytest.mark.parametrize(
    "workers, signum, message",
    [
        (1, signal.SIGINT, "error: interrupted: rerun the same command"),
        (1, signal.SIGTERM, "error: terminated by SIGTERM: rerun the same command"),
        (2, signal.SIGINT, "error: interrupted: rerun the same command"),
        (2, signal.SIGTERM, "error: terminated by SIGTERM: rerun the same command"),
    ],
)
def test_a_signal_stops_the_sweep_at_once_with_what_finished(
    short_and_long, tmp_path, workers, signum, message
):
    args = [str(short_and_long), "--seeds", "0:4", "--grid", "solver.stop=0.3,300"]
    args += ["--workers", str(workers), "--out", "o"]
    with _sweep_process(args, tmp_path) as (proc, seen):
        _wait_rows(tmp_path / "o", 4, proc)  # the short runs done, a long one in flight
        time.sleep(0.3)
        seen |= _children(proc.pid)
        t0 = time.monotonic()
        proc.send_signal(signum)
        try:
            _, err = proc.communicate(timeout=5)
        except subprocess.TimeoutExpired:
            pytest.fail("the sweep went on for more than 5 s after the signal")
        took = time.monotonic() - t0
        print(f"{workers} worker(s), {signal.Signals(signum).name}: stopped in {took:.3f} s")
        assert proc.returncode == 1, err
        assert message in err and "Traceback" not in err
        t1 = time.monotonic()
        while any(map(_alive, seen)) and time.monotonic() - t1 < 5:
            time.sleep(0.02)
        assert not any(map(_alive, seen))
    o = tmp_path / "o"
    rows = jsonl_rows(o)
    # the finished runs kept; the run cut by the signal is not recorded (it is done again)
    assert len(rows) >= 4 and all(r["status"] == "complete" for r in rows), rows
    assert len(rows) < 8
    assert len((o / "runs.csv").read_text().splitlines()) == 1 + len(rows)
    assert (o / "summary.csv").is_file() and not (o / "summary.stale").exists()
