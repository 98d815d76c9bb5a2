"""An FMU that asks to end the run (FMI 2 ``fmi2Discard`` with ``fmi2Terminated``, FMI 3
``fmi3DoStep``'s ``terminateSimulation``) ends it cleanly, as ``fmpy.simulate_fmu`` does: the
point fmpy records last is the run's last row, ``run.json`` says ``status: terminated`` with
the block, the time and the FMU's words, and ``cosim run`` exits 0. In every engine, FMI 2
and FMI 3 (test FMUs: data/fmu_stop/stop2.c, data/compiled_fmu/stop3.c)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.cli import main
from cosim.results.sweep_files import STATUSES
from tests.cosim.fmi_test_fmus import build_fmu

DATA = Path(__file__).parent / "data"
ENGINES = ("interpreted", "python", "compiled")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[int, Path]:
    d = tmp_path_factory.mktemp("stop")
    return {
        2: build_fmu(d, DATA / "fmu_stop", "stop2", 2),
        3: build_fmu(d, DATA / "compiled_fmu", "stop3", 3),
    }


def text(fmu: Path, engine: str, extra: str = "", isolation: str = "auto") -> str:
    return f"""\
blocks:
  u: {{type: constant, params: {{value: 2.0}}}}
  f: {{type: fmu, params: {{path: {fmu}, parameters: {{t_stop: 0.3{extra}}}}}}}
connections: [u.y -> f.u]
solver: {{step: 0.01, stop: 1.0, engine: {engine}, isolation: {isolation}}}
record: [f.x]
metrics:
  x_max: {{max: f.x}}
"""


def reference(fmu: Path, refuse: bool) -> np.ndarray:
    """fmpy.simulate_fmu's rows (time, x), its forced duplicate of the last point dropped."""
    import fmpy

    inp = np.array([(0.0, 2.0), (1.0, 2.0)], dtype=[("time", float), ("u", float)])
    starts = {"t_stop": 0.3, **({"refuse": 1.0} if refuse else {})}
    res = fmpy.simulate_fmu(
        str(fmu), stop_time=1.0, output_interval=0.01, input=inp, output=["x"],
        start_values=starts,
    )  # fmt: skip
    rows = np.column_stack([res["time"], res["x"]])
    if len(rows) > 1 and rows[-1, 0] == rows[-2, 0]:
        rows = rows[:-1]
    return rows


def signals(out: Path) -> np.ndarray:
    return np.loadtxt(out / "signals.csv", delimiter=",", skiprows=1, ndmin=2)


CASES = [(2, False), (2, True), (3, False)]  # (FMI version, the FMU refuses the last step)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize(("fmi", "refuse"), CASES)
def test_a_request_to_stop_ends_the_run_at_fmpys_last_point(fmus, tmp_path, engine, fmi, refuse):
    fmu = fmus[fmi]
    extra = ", refuse: 1" if refuse else ""
    sc = api.loads(text(fmu, engine, extra), filename=str(tmp_path / "s.yaml"))
    res = api.run(sc, out_dir=tmp_path / "run", plots=False)
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    ref = reference(fmu, refuse)
    rows = signals(tmp_path / "run")
    assert run["status"] == "terminated", run.get("error")
    assert run["error"] is None
    # the last point fmpy records: after the step (FMI 3, FMI 2 at its lastSuccessfulTime),
    # or the step's start where the FMU refused the step
    assert rows.shape == ref.shape and np.allclose(rows, ref, rtol=0, atol=1e-12)
    t_last = 0.3 if refuse else 0.31
    assert rows[-1, 0] == pytest.approx(t_last)
    assert run["t_end"] == pytest.approx(t_last) and run["rows"] == len(ref)
    stop = run["terminated"]
    assert stop["block"] == "f" and stop["time"] == pytest.approx(0.3 if refuse else 0.31)
    assert "t_stop reached, terminating" in stop["reason"]
    assert res.metrics["x_max"] == pytest.approx(rows[:, 1].max())
    if engine == "compiled":
        assert run["engine"] == "c", run.get("engine_note")


@pytest.mark.parametrize("isolation", ["none", "process"])
def test_cosim_run_prints_it_and_exits_0(fmus, tmp_path, capsys, isolation):
    path = tmp_path / "s.yaml"
    path.write_text(text(fmus[2], "compiled", isolation=isolation))
    code = main(["run", str(path), "--out", str(tmp_path / "run"), "--no-plots"])
    out = capsys.readouterr().out
    assert code == 0
    assert "status: terminated" in out
    assert "terminated: block 'f' asked to end the run at t=0.31 s: stop2: t_stop" in out
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run["terminated"]["block"] == "f" and run["isolation"]


def test_a_request_at_the_last_step_is_a_terminated_run(fmus, tmp_path):
    for engine in ENGINES:
        sc = api.loads(text(fmus[3], engine).replace("stop: 1.0", "stop: 0.31"), filename="s.yaml")
        res = api.run(sc, out_dir=tmp_path / engine, plots=False)
        assert res.run["status"] == "terminated", engine
        assert res.run["steps"] == 31 and res.run["terminated"]["reason"].startswith("stop3")


def test_a_sweep_resumes_past_terminated_runs():
    assert "terminated" in STATUSES
