"""Real-time pacing (cosim/engine/realtime.py, ``solver.real_time``): the deadlines, the
overrun count, run.json's figures in every engine, the results unchanged by pacing, a clean
stop on SIGTERM. No upper bound on wall time is asserted (a loaded machine may miss
deadlines); lower bounds follow from the absolute deadlines themselves."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.engine import realtime
from cosim.errors import ScenarioError
from tests.cosim.test_fmu_isolation import fmu, load  # noqa: F401 (the test FMU, a fixture)

ROOT = Path(__file__).resolve().parents[2]

MSD = """
blocks:
  ref:   {type: expression, params: {expr: "0.5*sin(2*t)"}}
  ctrl:  {type: pd_controller, params: {Kp: 40, Kd: 8, Tf: 0.01}}
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 0.5, k: 4.0}, initial: {q: 0.2}}
connections:
  - ref.y -> ctrl.r
  - plant.q -> ctrl.q
  - ctrl.f -> plant.f
solver: {step: 0.001, stop: STOP, engine: ENGINE RT}
"""


def _msd(engine: str, stop: float, rt: float | None):
    text = MSD.replace("STOP", repr(stop)).replace("ENGINE", engine)
    text = text.replace("RT", "" if rt is None else f", real_time: {rt}")
    return api.loads(textwrap.dedent(text), filename="rt.yaml")


@pytest.mark.parametrize("n", [1, 50, 99, 100, 101, 1000])
def test_p99_with_zeros_is_numpys_nearest_rank(n):
    """The lateness percentile counts the on-time steps as zeros: numpy's inverted-CDF
    percentile of the full list (zeros included) is the reference."""
    rng = np.random.default_rng(n)
    for misses in {0, 1, n // 100, n // 10, n}:
        lates = rng.uniform(1e-5, 1e-2, size=misses)
        full = np.concatenate([np.zeros(n - misses), lates])
        ref = float(np.percentile(full, 99, method="inverted_cdf"))
        assert realtime.percentile_with_zeros(list(lates), n, 0.99) == ref


def test_overrun_counted_and_later_deadlines_not_shifted():
    """A step that overruns by three periods is a miss of lateness >= 2 periods; the deadlines
    stay absolute, so the next point, reached at once, is late too (a clock restarted after
    the overrun would count no second miss)."""
    h = 0.002
    p = realtime.Pacer(1.0, h)
    p.wait(0)
    time.sleep(3 * h)  # the work of point 0 takes three periods
    p.wait(1)
    assert p.misses == 1 and p.late_max >= 2 * h
    p.wait(2)  # d_2 = w0 + 2 h has passed as well
    assert p.misses == 2
    p.wait(5)  # d_5 = w0 + 5 h is ahead: waited for, on time
    assert p.misses == 2 and time.monotonic() >= p.wall0 + 5 * h
    p.finish()
    s = p.stats()
    assert s["steps"] == 3 and s["misses"] == 2 and s["late_max_s"] == p.late_max
    assert s["loop_time_s"] >= 5 * h


class _FakeClock:
    """``time`` for :mod:`cosim.engine.realtime`: ``monotonic`` reads a clock that moves only by
    ``sleep``, which oversleeps by ``overshoot[i]`` s on its i-th call (a loaded machine's
    late wake-up); ``work(dt)`` is a point's computation."""

    def __init__(self, overshoot):
        self.now, self.overshoot, self.calls = 100.0, list(overshoot), 0

    def monotonic(self):
        self.now += 1e-9  # each read costs a nanosecond: the spin ends
        return self.now

    def sleep(self, dt):
        extra = self.overshoot[self.calls] if self.calls < len(self.overshoot) else 0.0
        self.calls += 1
        self.now += dt + extra

    def work(self, dt):
        self.now += dt


def test_late_wake_up_is_a_miss_of_its_own_point(monkeypatch):
    """The reviewer's case: the work of each point takes 0.1 h, but the sleep before point 1
    wakes 1.7 h late. Point 1 starts l_1 = start - d_1 (about 1.7 h - spin) late: a miss of
    point 1 with that lateness (not 'on time', with only the remainder charged to point 2);
    point 2, reached at once after 0.1 h of work, is past d_2 too, by l_1 - 0.9 h; point 3 is
    on time. So late_max = l_1 >= wake_max, misses 2, late_mean (l_1 + l_2 + l_3) / 3."""
    h = 1e-3
    clock = _FakeClock([1.7 * h])
    monkeypatch.setattr(realtime, "time", clock)
    p = realtime.Pacer(1.0, h)
    p.wait(0)
    w0, starts = p.wall0, []
    for k in (1, 2, 3):
        clock.work(0.1 * h)
        p.wait(k)
        starts.append(clock.now)
    lates = [max(0.0, s - (w0 + k * h)) for k, s in zip((1, 2, 3), starts)]
    assert lates[0] > 1.7 * h - realtime.SPIN_PY_S - 1e-6 and lates[1] > 0.5 * h
    assert p.misses == 2 and p.late_max == pytest.approx(lates[0], abs=1e-8)
    assert lates[2] < p.tol
    assert p.late_max >= p.wake_max > 0.0
    assert p.late_sum == pytest.approx(sum(lates), abs=1e-8)
    assert list(p.lates) == pytest.approx(lates[:2], abs=1e-8)


def test_spin_overshoot_within_tolerance_is_no_miss(monkeypatch):
    """A wake-up within the tolerance (the spin's nanoseconds) is lateness, not a miss;
    tol = min(50 us, h / (10 factor))."""
    clock = _FakeClock([])
    monkeypatch.setattr(realtime, "time", clock)
    p = realtime.Pacer(1.0, 1e-3)
    p.wait(0)
    for k in range(1, 5):
        clock.work(1e-4)
        p.wait(k)
    assert p.misses == 0 and 0.0 < p.late_max < p.tol
    assert realtime.tolerance(1.0, 1e-3) == 50e-6
    assert realtime.tolerance(100.0, 1e-3) == pytest.approx(1e-6)


_FAKE_SLEEP_C = r"""
#include <time.h>
#include <errno.h>
/* clock_nanosleep that wakes 3 ms late (a loaded machine), for the pacing test */
static int late_sleep(clockid_t c, int f, const struct timespec *ts, struct timespec *r) {
    struct timespec t = *ts;
    t.tv_nsec += 3000000L;
    if (t.tv_nsec >= 1000000000L) { t.tv_sec += 1; t.tv_nsec -= 1000000000L; }
    return clock_nanosleep(c, f, &t, r);
}
#define clock_nanosleep late_sleep
"""


def test_c_pacing_charges_a_late_wake_up_to_its_point(tmp_path):
    """The C loop's pacing (realtime.C_SOURCE) built with a clock_nanosleep that wakes 3 ms
    late: point 1 (h = 10 ms, nothing to compute) starts >= 3 ms - spin past d_1, a miss of
    that lateness, late_max >= wake_max (the old rule counted it on time, late_max 0).
    Lower bounds only: a loaded machine makes it later, never earlier."""
    import ctypes
    import shutil

    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        pytest.skip("no C compiler")
    src = tmp_path / "pace.c"
    src.write_text(_FAKE_SLEEP_C + realtime.C_SOURCE + "void pace(long k) { cosim_pace(k); }\n")
    lib = tmp_path / "pace.so"
    subprocess.run([gcc, "-O2", "-shared", "-fPIC", str(src), "-o", str(lib)], check=True)
    so = ctypes.CDLL(str(lib))
    h = 0.01
    p = realtime.Pacer(1.0, h)
    buf = p.c_buffer(4)
    so.cosim_rt_set(buf)
    so.pace.argtypes = [ctypes.c_long]
    for k in range(3):
        so.pace(k)
    so.cosim_rt_set(None)
    p.finish()
    s = p.stats()
    assert s["steps"] == 2 and s["misses"] >= 2  # both wake-ups came 3 ms late
    assert s["late_max_s"] >= 3e-3 - realtime.SPIN_C_S
    assert s["late_max_s"] >= s["wake_max_s"] >= 3e-3 - realtime.SPIN_C_S
    assert s["late_mean_s"] >= 3e-3 - realtime.SPIN_C_S
    assert min(p.lates) >= 3e-3 - realtime.SPIN_C_S


@pytest.mark.parametrize("factor", [0.0, -1.0, float("inf"), float("nan")])
def test_bad_factor_refused(factor):
    with pytest.raises(ValueError, match="positive, finite"):
        realtime.Pacer(factor, 1e-3)


@pytest.mark.parametrize("value", ["0", "-2", "fast", ".inf", "true"])
def test_loader_refuses_bad_real_time(value):
    text = MSD.replace("STOP", "0.1").replace("ENGINE", "interpreted")
    text = text.replace("RT", f", real_time: {value}")
    with pytest.raises(ScenarioError, match=r"solver.real_time must be a positive number") as ei:
        api.loads(textwrap.dedent(text), filename="rt.yaml")
    assert "rt.yaml:10" in str(ei.value)  # the solver line


@pytest.mark.parametrize("engine,ran", [("interpreted", "interpreted"), ("python", "python"),
                                        ("compiled", "c")])  # fmt: skip
def test_paced_run_in_every_engine(engine, ran, tmp_path):
    """0.3 s of simulated time at twice the wall clock: every deadline checked once (points
    1..N), the loop at least N h / FACTOR long, run.json's figures written, and the results
    bit for bit those of the unpaced run."""
    stop, factor = 0.3, 2.0
    free = api.simulate(api.validate(_msd(engine, stop, None)))[1]
    res = api.run(_msd(engine, stop, factor), out_dir=tmp_path / "run", plots=False)
    assert res.run["engine"] == ran
    rt = json.loads((tmp_path / "run" / "run.json").read_text())["real_time"]
    n = round(stop / 0.001)
    assert rt["factor"] == factor and rt["steps"] == n
    assert rt["loop_time_s"] >= n * 0.001 / factor
    assert 0 <= rt["misses"] <= n and rt["late_max_s"] >= rt["late_p99_s"] >= 0.0
    assert rt["late_max_s"] >= rt["wake_max_s"] >= 0.0  # a late wake-up is lateness too
    assert (rt["misses"] == 0) == (rt["late_max_s"] <= rt["tolerance_s"])
    assert np.array_equal(res.data, free.data)  # pacing changes no number
    csv = np.loadtxt(tmp_path / "run" / "signals.csv", delimiter=",", skiprows=1)
    assert np.array_equal(csv, free.data)  # every row handed over, in ~10 ms blocks


def test_unpaced_run_has_no_real_time():
    res = api.simulate(api.validate(_msd("interpreted", 0.01, None)))[1]
    assert "real_time" not in res.run


@pytest.mark.skipif(sys.platform != "linux", reason="signals as on Linux")
def test_sigterm_stops_a_real_time_run_with_its_rows(tmp_path):
    """SIGTERM during a 30 s real-time run: status failed, 'terminated by SIGTERM', the rows
    computed so far kept and the pacing's figures for the steps it ran."""
    yml = tmp_path / "rt.yaml"
    yml.write_text(textwrap.dedent(MSD).replace("STOP", "30.0").replace("ENGINE", "compiled")
                   .replace("RT", ", real_time: 1.0"))  # fmt: skip
    out = tmp_path / "run"
    env = {**os.environ, "CI": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "cosim", "run", str(yml), "--out", str(out), "--no-plots"],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 20
        csv = out / "signals.csv"
        while time.monotonic() < deadline:  # until rows stream (the loop is running)
            if csv.exists() and csv.stat().st_size > 2000:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and "terminated by SIGTERM" in info["error"]
    rt = info["real_time"]
    assert 0 < info["steps"] < 30000 and rt["steps"] >= info["steps"] - 1
    rows = csv.read_text().splitlines()[1:]
    assert len(rows) == info["rows"] >= 1


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
def test_supervised_fmu_run_is_paced_in_the_child(fmu, tmp_path, engine):  # noqa: F811
    """A diagram with an FMU runs in a forked, supervised child (solver.isolation: process):
    the pacing is done there, where the loop runs, and its figures come back to run.json;
    the results are those of the unpaced run, bit for bit."""
    import dataclasses

    free = api.run(load(fmu, tmp_path, engine=engine), plots=False)
    sc = load(fmu, tmp_path, engine=engine)
    sc.solver = dataclasses.replace(sc.solver, real_time=8.0)  # 2 s in 0.25 s
    res = api.run(sc, out_dir=tmp_path / "run", plots=False)
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["isolation"] == "process" and info["status"] == "complete"
    assert info["real_time"]["steps"] == 2000 and info["real_time"]["factor"] == 8.0
    assert info["real_time"]["loop_time_s"] >= 2.0 / 8.0
    assert np.array_equal(res.data, free.data)


def _refuse(*a):
    raise PermissionError(1, "Operation not permitted")


@pytest.mark.skipif(not hasattr(os, "sched_setscheduler"), reason="Linux scheduling")
def test_priority_auto_falls_back_and_fifo_refused_is_a_clear_failure(monkeypatch):
    """real_time_priority: auto runs at normal priority where SCHED_FIFO is refused, and says
    so; fifo fails the run with what to do; the thread's own policy is back after a run."""
    before = (os.sched_getscheduler(0), os.sched_getparam(0))
    sc = _msd("interpreted", 0.02, 2.0)
    res = api.simulate(api.validate(sc))[1]  # where allowed (root, CAP_SYS_NICE): fifo 10
    assert res.run["real_time"]["scheduler"] in ("fifo 10", "normal")
    assert (os.sched_getscheduler(0), os.sched_getparam(0)) == before
    monkeypatch.setattr(os, "sched_setscheduler", _refuse)
    res = api.simulate(api.validate(sc))[1]
    rt = res.run["real_time"]
    assert res.run["status"] == "complete" and rt["scheduler"] == "normal"
    assert "SCHED_FIFO refused (PermissionError" in rt["scheduler_note"]
    sc.solver.real_time_priority = "fifo"
    res = api.simulate(api.validate(sc))[1]
    assert res.run["status"] == "failed"
    assert "solver.real_time_priority: fifo: SCHED_FIFO refused" in res.run["error"]
    assert "real_time_priority: auto or normal" in res.run["error"]


def test_loader_refuses_bad_real_time_priority():
    text = MSD.replace("STOP", "0.1").replace("ENGINE", "interpreted")
    text = text.replace("RT", ", real_time: 1.0, real_time_priority: max")
    with pytest.raises(ScenarioError, match=r"real_time_priority must be one of auto, fifo"):
        api.loads(textwrap.dedent(text), filename="rt.yaml")
