"""The two-port estimated from simulated runs (cosim/analysis/estimate.py): two experiments
with independent excitations, the H1 estimator against the linear model where the model
exists, coherence reported where it does not."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.analysis import estimate as es
from cosim.analysis import transparency as tr
from cosim.cli import main

SCEN = Path(__file__).resolve().parents[2] / "scenarios"


def test_the_environment_experiment_swaps_the_excitations():
    sc = api.load(SCEN / "delay" / "dfr_20ms.yaml")
    op, env = es.experiments(sc)
    assert op is sc
    assert env.blocks["env_force"].type == "chirp"
    chirp = {k: sc.blocks["excitation"].params[k] for k in ("f0", "f1", "duration", "amplitude")}
    assert {k: env.blocks["env_force"].params[k] for k in chirp} == chirp
    assert env.blocks["excitation"].type == "constant"
    assert env.blocks["excitation"].params["value"] == 0.0
    assert env.blocks["forward"].params == sc.blocks["forward"].params


def simulate(name: str, tmp_path: Path):
    sc = api.load(SCEN / f"{name}.yaml")
    op, env = es.experiments(sc)
    dirs = []
    for sub, s in (("op", op), ("env", env)):
        assert api.run(s, out_dir=tmp_path / sub, plots=False).status == "complete"
        dirs.append(tmp_path / sub)
    dg_op, dg_env = api.validate(op), api.validate(env)
    return dg_op, es.estimate_h(dg_op, dirs[0], dg_env, dirs[1])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["architectures/dfr", "delay/dfr_20ms"])
def test_h1_from_two_runs_is_the_models_h(name, tmp_path):
    """Where the coherence is high, each entry within 3 % of the model in the median (12 s
    runs at h = 1 ms; 2 to 12 s, the chirp's 3.5 to 20 Hz). The undelayed DFR's estimate is
    within 1.2 %: what is left at 20 ms is the delayed loop's lightly damped resonance."""
    dg, est = simulate(name, tmp_path)
    r = tr.analyse(dg, name)
    f, H = est.freqs[est.kept], est.H[est.kept]
    assert len(f) >= 15 and est.coh[est.kept].min() >= es.MIN_COHERENCE
    for a in (0, 1):
        for b in (0, 1):
            m = np.interp(f, r.freqs, r.H[:, a, b].real) + 1j * np.interp(
                f, r.freqs, r.H[:, a, b].imag
            )
            err = np.median(np.abs(H[:, a, b] / m - 1))
            assert err < (0.012 if name.endswith("/dfr") else 0.03), (a, b, err)


@pytest.mark.slow
def test_simulate_estimates_a_scenario_the_model_refuses(tmp_path, capsys):
    """pc_20ms: no model (the passivity controller); --simulate runs both experiments and
    writes the estimate with its coherence per frequency."""
    out = tmp_path / "t"
    assert main(["transparency", str(SCEN / "delay" / "pc_20ms.yaml"), "--simulate",
                 "--out", str(out)]) == 0  # fmt: skip
    printed = capsys.readouterr().out
    assert "no model" in printed and "'pc'" in printed
    with open(out / "transparency_run.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 10
    coh = np.array([[float(r["coh_f_h"]), float(r["coh_v_s"])] for r in rows])
    assert np.all((coh >= 0) & (coh <= 1 + 1e-9))
    assert {r["kept"] for r in rows} <= {"0", "1"}
    data = json.loads((out / "transparency.json").read_text())["pc_20ms"]
    assert "twoport_run" in data and "twoport" not in data
    assert data["run_transparency_log10_rms"] > 0  # Z_t from the operator-excited run
    assert (out / "runs" / "pc_20ms" / "environment" / "signals.csv").exists()


@pytest.mark.slow
def test_the_delayed_dfr_is_active_in_a_run_as_in_the_model():
    """A hand estimate (Welch, 2 s segments, 2 to 12 s) of Z_t at 7.8 Hz from runs of
    dfr_20ms: with a 0.1 N chirp the slave stays on the wall and the run is the model's (|Z_t|
    within 5 %, phase within 10 degrees, both with Re Z_t < 0: active); with the scenario's
    1 N the slave leaves the wall (the issue's +162 degrees), still active, no longer linear."""
    from scipy.signal import csd

    path = SCEN / "delay" / "dfr_20ms.yaml"
    r = tr.analyse(api.validate(api.load(path)), "dfr_20ms")
    for amp, linear in ((0.1, True), (1.0, False)):
        res = api.run(api.load(path, [f"excitation.amplitude={amp}"]))
        t = np.asarray(res.time)
        k = (t >= 2.0) & (t <= 12.0)
        names = ("excitation.y", "hand.y", "master.qd", "slave.q")
        sig = {n: np.asarray(res.signal(n)).ravel()[k] for n in names}
        f, a = csd(sig["excitation.y"], sig["hand.y"], fs=1000.0, nperseg=2048)
        _, b = csd(sig["excitation.y"], sig["master.qd"], fs=1000.0, nperseg=2048)
        i = int(np.argmin(abs(f - 7.8)))
        z = a[i] / b[i]
        m = np.interp(f[i], r.freqs, r.Zt[:, 0, 0].real) + 1j * np.interp(
            f[i], r.freqs, r.Zt[:, 0, 0].imag
        )
        assert z.real < 0 and m.real < 0
        assert (sig["slave.q"].min() >= 0.05) == linear  # in contact throughout, or not
        if linear:
            assert abs(z / m) == pytest.approx(1.0, abs=0.05)
            assert abs(np.degrees(np.angle(z / m))) < 10


@pytest.mark.parametrize(
    "extra, pattern",
    [
        (["--from-env-run", "a"], "give the operator-excited runs too"),
        (["--simulate", "--from-run", "a"], "leave out --from-run"),
        (["--from-run", "a", "--from-env-run", "b", "--from-env-run", "c"], "one run per"),
    ],
)
def test_the_run_options_are_checked_before_any_work(extra, pattern, tmp_path, capsys):
    argv = ["transparency", str(SCEN / "delay" / "pc_20ms.yaml"), *extra]
    assert main([*argv, "--out", str(tmp_path / "t")]) == 1
    err = capsys.readouterr().err
    assert pattern in err and "Traceback" not in err and not (tmp_path / "t").exists()


@pytest.fixture(scope="module")
def dfr_runs(tmp_path_factory):
    """Short runs of architectures/dfr (4 s: the window [2, 12] s cut to [2, 4]): excited at
    the operator, at the environment, with another wall, and too short (1.5 s)."""
    d = tmp_path_factory.mktemp("dfr_runs")
    path = SCEN / "architectures" / "dfr.yaml"
    short = ["solver.stop=4"]
    sc_op, sc_env = es.experiments(api.load(path, short))
    for name, sc in (("op", sc_op), ("env", sc_env)):
        assert api.run(sc, out_dir=d / name, plots=False).status == "complete"
    for name, sets in (("k300", [*short, "wall.k=300"]), ("short", ["solver.stop=1.5"])):
        assert api.run(path, out_dir=d / name, plots=False, overrides=sets).status == "complete"
    return path, d


def test_runs_of_the_wrong_experiment_are_refused(dfr_runs, tmp_path, capsys):
    """The same folder twice, the runs swapped, a run of another wall: each refused with the
    reason (before any estimate); the right pair is accepted, the window's truncation
    noted."""
    path, d = dfr_runs
    base = ["transparency", str(path), "--out", str(tmp_path / "t")]
    cases = [
        (["--from-run", d / "op", "--from-env-run", d / "op"], "the same folder"),
        (["--from-run", d / "env", "--from-env-run", d / "op"], "does not excite the operator"),
        (["--from-run", d / "op", "--from-env-run", d / "k300"], "blocks.wall.params.k"),
        (["--from-run", d / "k300"], "blocks.wall.params.k"),
    ]
    for extra, pattern in cases:
        capsys.readouterr()
        assert main([*base, *map(str, extra)]) == 1
        err = capsys.readouterr().err
        assert pattern in err and err.startswith(f"error: {path}") and "Traceback" not in err
    assert main([*base, "--from-run", str(d / "op"), "--from-env-run", str(d / "env")]) == 0
    out = capsys.readouterr().out
    assert "the run ends inside the window [2, 12] s" in out and "estimated on [2, 4] s" in out


@pytest.mark.slow
def test_a_run_made_from_another_folder_is_the_same_scenario(dfr_runs, tmp_path, monkeypatch):
    """run.json records the path as typed (relative to where `cosim run` ran): the scenario
    named by its absolute path elsewhere is the same file, and its content decides."""
    import shutil

    _, d = dfr_runs
    (tmp_path / "sub").mkdir()
    for f in ("dfr.yaml", "base.yaml"):
        shutil.copy(SCEN / "architectures" / f, tmp_path / "sub" / f)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "sub/dfr.yaml", "--set", "solver.stop=3", "--out", "r", "--no-plots"]) == 0
    monkeypatch.chdir(d)
    argv = ["transparency", str(tmp_path / "sub" / "dfr.yaml"), "--from-run", str(tmp_path / "r")]
    assert main([*argv, "--out", str(tmp_path / "t")]) == 0


def test_a_run_too_short_for_the_window_names_both(dfr_runs):
    path, d = dfr_runs
    dg = api.validate(api.load(path))
    with pytest.raises(es.LinearizationError, match=r"window \[2, 12\] s .*spans 0 to 1.5 s"):
        tr.estimate_from_run(dg, d / "short")
