"""FMUs that crash or hang (cosim.engine.supervise, ``solver.isolation: process``): a
segfault in ``fmi2DoStep``, a ``fmi2DoStep`` that never returns past ``solver.fmu_timeout``,
and SIGTERM to a ``cosim run`` hung inside an FMU each leave a run folder that says what
happened (the block, the FMI call, the time), with the rows recorded before it; a normal run
gives the same results bit for bit with and without isolation. The misbehaving FMU is
data/misbehave/misbehave2.c (``crash_at``, ``hang_at``)."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

import tests.cosim.fmi_test_fmus as test_fmus
from cosim import api

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).parent / "data" / "misbehave"
ENGINES = ("interpreted", "compiled")
H = 1e-3
pytestmark = pytest.mark.skipif(
    shutil.which("gcc") is None or not hasattr(os, "fork"), reason="needs gcc and fork"
)


@pytest.fixture(scope="module")
def fmu(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("misbehave")
    saved = test_fmus.DATA
    test_fmus.DATA = DATA
    try:
        return test_fmus.build_test_fmu(folder, "misbehave2")
    finally:
        test_fmus.DATA = saved


def text(fmu: Path, *, crash_at=1e300, hang_at=1e300, engine="compiled", solver="") -> str:
    return (
        "blocks:\n"
        "  src: {type: expression, params: {expr: ['sin(3*t)']}}\n"
        f"  slave: {{type: fmu, params: {{path: '{fmu}', parameters: "
        f"{{crash_at: {crash_at!r}, hang_at: {hang_at!r}}}}}}}\n"
        "connections: [src.y -> slave.u]\n"
        f"solver: {{step: {H}, stop: 2.0, engine: {engine}{solver}}}\n"
        "record: [slave.x, src.y]\n"
        "metrics:\n"
        "  peak_x: {max_abs: [slave.x]}\n"
    )


def load(fmu: Path, folder: Path, isolation: str = "process", timeout=None, **kw):
    sc = api.loads(text(fmu, **kw), base_dir=str(folder), filename="t.yaml")
    sc.solver = dataclasses.replace(sc.solver, isolation=isolation, fmu_timeout=timeout)
    return sc


def whole_rows(path: Path) -> list[list[str]]:
    raw = path.read_text()
    assert raw.endswith("\n")  # whole rows only
    rows = list(csv.reader(raw.splitlines()))
    assert all(len(r) == len(rows[0]) for r in rows)
    return rows


def cosim(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "cosim", *args],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        **kw,
    )


def finish(proc: subprocess.Popen, timeout: float = 120) -> tuple[str, str]:
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    return out.decode(), err.decode()


# -- a segfault ---------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
def test_a_segfault_in_dostep_fails_the_run_with_the_rows_before_it(fmu, tmp_path, engine):
    out = tmp_path / "o"
    res = api.run(load(fmu, tmp_path, crash_at=1.5, engine=engine), out_dir=out, plots=False)
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "failed" and res.status == "failed"
    assert run["error"] == "block 'slave' (FMU) crashed with SIGSEGV in fmi2DoStep at t=1.5 s"
    assert run["steps"] == 1500 and run["t_end"] == pytest.approx(1.5)
    assert run["isolation"] == "process"
    rows = whole_rows(out / "signals.csv")
    # the interpreter hands over rows in blocks of 32, C in chunks of 666 steps (2000 values)
    assert run["rows"] == len(rows) - 1 >= 600
    assert float(rows[-1][0]) <= 1.5  # C: up to the point the crashing step starts from
    metrics = json.loads((out / "metrics.json").read_text())
    x = np.array([float(r[1]) for r in rows[1:]])
    assert metrics["peak_x"] == pytest.approx(np.max(np.abs(x)))
    assert len(res.time) == run["rows"]


@pytest.mark.parametrize("crash_at", [0.5, 1.5])
def test_in_c_every_row_before_the_crash_is_kept(fmu, tmp_path, crash_at):
    """The C chunk a crash cuts short is read from the row buffer the supervisor shares with
    the child: signals.csv ends at the last point before the crashing doStep (at 0.5 s no
    chunk of 666 rows was complete, so nothing had been handed over)."""
    out = tmp_path / "o"
    res = api.run(load(fmu, tmp_path, crash_at=crash_at, engine="compiled"), out_dir=out,
                  plots=False)  # fmt: skip
    rows = whole_rows(out / "signals.csv")[1:]
    n = round(crash_at / H)  # points 0 .. n-1 recorded, the crash in the step from point n
    assert res.run["engine"] == "c" and len(rows) in (n, n + 1)
    times = np.array([float(r[0]) for r in rows])
    assert np.allclose(np.diff(times), H) and times[0] == 0.0
    assert res.run["rows"] == len(rows) == len(res.time)


def test_a_crashed_run_leaves_no_unpacked_fmu_behind(fmu, tmp_path, monkeypatch):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    res = api.run(load(fmu, tmp_path, crash_at=0.1, engine="compiled"), out_dir=tmp_path / "o",
                  plots=False)  # fmt: skip
    assert res.status == "failed" and list(tmp.iterdir()) == []


def test_the_python_api_without_a_folder_returns_the_crash(fmu, tmp_path):
    res = api.run(load(fmu, tmp_path, isolation="auto", crash_at=0.25, engine="interpreted"))
    assert res.status == "failed"
    assert "crashed with SIGSEGV in fmi2DoStep at t=0.25 s" in res.run["error"]
    # the rows up to the last block of 32 handed over before the crash
    assert 250 - 32 <= len(res.time) <= 250 and res.time[-1] < 0.25


def test_cosim_run_exits_1_on_a_crash_without_a_traceback(fmu, tmp_path):
    scen = tmp_path / "crash.yaml"
    scen.write_text(text(fmu, crash_at=0.5))  # isolation: auto, an FMU: a process
    _, err = finish(cosim("run", str(scen), "--out", str(tmp_path / "o"), "--no-plots"))
    assert "crashed with SIGSEGV in fmi2DoStep at t=0.5 s" in err
    assert "Traceback" not in err
    run = json.loads((tmp_path / "o" / "run.json").read_text())
    assert run["status"] == "failed" and run["steps"] == 500


def test_isolation_none_keeps_the_old_behaviour(fmu, tmp_path):
    # the crash ends the whole process, and run.json still says "running"
    code = (
        "import sys, dataclasses; sys.path.insert(0, sys.argv[1]);"
        "from tests.cosim.test_fmu_isolation import load; from pathlib import Path; "
        "from cosim import api; "
        "sc = load(Path(sys.argv[2]), Path(sys.argv[3]), isolation='none', crash_at=0.5); "
        "api.run(sc, out_dir=sys.argv[3] + '/o', plots=False)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(ROOT), str(fmu), str(tmp_path)],
        capture_output=True,
        timeout=120,
    )
    assert proc.returncode == -signal.SIGSEGV
    run = json.loads((tmp_path / "o" / "run.json").read_text())
    assert run["status"] == "running" and run["steps"] == 0


# -- a hang -------------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
def test_a_hang_past_fmu_timeout_fails_the_run(fmu, tmp_path, engine):
    out = tmp_path / "o"
    t0 = time.monotonic()
    sc = load(fmu, tmp_path, timeout=1.0, hang_at=1.25, engine=engine)
    res = api.run(sc, out_dir=out, plots=False)
    took = time.monotonic() - t0
    run = json.loads((out / "run.json").read_text())
    assert res.status == run["status"] == "failed"
    assert run["error"] == (
        "block 'slave' (FMU) did not return from fmi2DoStep (called at t=1.25 s) within 1 s "
        "(solver.fmu_timeout); its process was killed"
    )
    assert run["steps"] == 1250
    rows = whole_rows(out / "signals.csv")
    assert run["rows"] == len(rows) - 1 >= 600 and float(rows[-1][0]) <= 1.25
    assert (out / "metrics.json").is_file()
    assert took < 30  # the watchdog's 1 s plus the run (generous: a loaded machine)


@pytest.mark.parametrize("engine", ENGINES)
def test_sigterm_ends_a_run_hung_in_an_fmu(fmu, tmp_path, engine):
    scen = tmp_path / "hang.yaml"
    scen.write_text(text(fmu, hang_at=0.3, engine=engine))  # no fmu_timeout: hangs for ever
    out = tmp_path / "o"
    proc = cosim("run", str(scen), "--out", str(out), "--no-plots", start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / "run.json").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # well into the hang
        assert proc.poll() is None
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = finish(proc, timeout=30)
        took = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 1, err
    assert took < 5, took  # the supervisor's grace is 0.5 s
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "failed" and run["error_type"] == "RunInterrupted"
    assert run["error"].startswith("terminated by SIGTERM at t=0.3 s: block 'slave' (FMU)")
    assert "fmi2DoStep" in run["error"] and "Traceback" not in err
    assert run["steps"] == 300
    whole_rows(out / "signals.csv")
    assert (out / "metrics.json").is_file()
    print(f"SIGTERM to exit: {took:.3f} s")


def test_the_solver_keys_in_yaml(fmu, tmp_path):
    scen = tmp_path / "hang.yaml"
    scen.write_text(text(fmu, hang_at=0.2, solver=", isolation: process, fmu_timeout: 0.5"))
    _, err = finish(cosim("run", str(scen), "--out", str(tmp_path / "o"), "--no-plots"))
    assert "did not return from fmi2DoStep (called at t=0.2 s) within 0.5 s" in err


@pytest.mark.parametrize(
    ("setting", "expected"),
    [
        ("isolation: sandbox", "solver.isolation must be one of auto, process, none"),
        ("fmu_timeout: -1", "solver.fmu_timeout must be a positive number of seconds"),
        ("fmu_timeout: .inf", "solver.fmu_timeout must be a positive number of seconds"),
    ],
)
def test_bad_solver_isolation_settings_are_clear_errors(fmu, tmp_path, setting, expected):
    scen = tmp_path / "bad.yaml"
    scen.write_text(text(fmu, solver=", " + setting))
    proc = cosim("validate", str(scen))
    _, err = finish(proc)
    assert proc.returncode == 1 and expected in err and "Traceback" not in err


# -- nothing goes wrong -------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ["interpreted", "python", "compiled"])
def test_a_normal_run_is_the_same_bit_for_bit_with_and_without_isolation(fmu, tmp_path, engine):
    runs = {}
    for iso in ("none", "process"):
        out = tmp_path / iso
        res = api.run(load(fmu, tmp_path, isolation=iso, engine=engine), out_dir=out, plots=False)
        runs[iso] = (res, (out / "signals.csv").read_bytes())
    (a, csv_a), (b, csv_b) = runs["none"], runs["process"]
    assert a.status == b.status == "complete" and a.run["steps"] == b.run["steps"] == 2000
    assert np.array_equal(a.data.view(np.int64), b.data.view(np.int64))
    assert a.metrics == b.metrics and csv_a == csv_b
    assert a.run["engine"] == b.run["engine"]
    assert (a.run["isolation"], b.run["isolation"]) == ("none", "process")
