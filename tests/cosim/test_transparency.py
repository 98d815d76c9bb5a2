"""Transparency of the 1-DOF architectures (scenarios/architectures/) against Lawrence's
analysis: the 4-channel scheme's ideal conditions give Z_t = Z_e; PEB and DFR give the
closed forms written below; a run with a chirp gives the model's Z_t back."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.analysis import transparency as tr
from cosim.cli import main

ARCH = Path(__file__).resolve().parents[2] / "scenarios" / "architectures"
# the base's parameters (base.yaml, peb.yaml, dfr.yaml, lawrence_4ch.yaml)
M_M = M_S = 0.5  # kg
B_M = B_S = 2.0  # N s/m
K_C, B_C = 400.0, 40.0  # local PD controllers
K_E, B_E = 3000.0, 10.0  # the wall, in contact


def analyse(name: str) -> tr.Transparency:
    return tr.analyse(api.validate(api.load(ARCH / f"{name}.yaml")), name)


def impedances(freqs):
    """Velocity-form impedances at s = j 2 pi f: devices Z = m s + b, controllers
    C = B + K / s, the wall Z_e = b_e + k_e / s."""
    s = 2j * math.pi * np.asarray(freqs)
    Zm, Zs = M_M * s + B_M, M_S * s + B_S
    Cm = Cs = B_C + K_C / s
    Ze = B_E + K_E / s
    return Zm, Zs, Cm, Cs, Ze


def test_the_environment_is_the_wall_in_contact():
    r = analyse("peb")
    Ze = impedances(r.freqs)[4]
    assert np.allclose(tr.diagonal(r.Ze)[:, 0], Ze, rtol=1e-7)


def test_lawrence_4_channel_is_ideally_transparent():
    r = analyse("lawrence_4ch")
    zt, ze = tr.diagonal(r.Zt)[:, 0], tr.diagonal(r.Ze)[:, 0]
    assert np.allclose(zt, ze, rtol=1e-7)  # over 0.1 to 100 Hz
    assert r.metrics["transparency_log10_rms"] < 1e-7
    ideal = np.array([[0.0, 1.0], [1.0, 0.0]])  # [f_h; v_s] = H [v_m; f_e]
    assert np.allclose(r.H, ideal[None], atol=1e-7)


def test_peb_and_dfr_give_their_closed_forms():
    # the 4-channel Z_t = [Zcm Den - C1 (C4 - C2 Ze)] / [(1 + C6) Den + C3 (C4 - C2 Ze)],
    # Den = Zcs + (1 + C5) Ze, Zcm = Zm + Cm, Zcs = Zs + Cs (README.md of the scenarios)
    peb, dfr = analyse("peb"), analyse("dfr")
    Zm, Zs, Cm, Cs, Ze = impedances(peb.freqs)
    Zcm, Zcs = Zm + Cm, Zs + Cs
    peb_zt = (Zcm * (Zcs + Ze) - Cs * Cm) / (Zcs + Ze)  # C1 = Cs, C4 = Cm, C2 = C3 = 0
    dfr_zt = Zm + Cs * Ze / (Zcs + Ze)  # C1 = Cs, C2 = 1, C3 = C4 = 0, Cm = 0
    assert np.allclose(tr.diagonal(peb.Zt)[:, 0], peb_zt, rtol=1e-7)
    assert np.allclose(tr.diagonal(dfr.Zt)[:, 0], dfr_zt, rtol=1e-7)
    # PEB feels the devices' and controllers' stiffness at low frequency, far from the wall's
    assert peb.metrics["transparency_log10_rms"] > 0.3


@pytest.mark.parametrize("name", ["peb", "lawrence_4ch"])
def test_the_hybrid_matrix_gives_z_t_back(name):
    r = analyse(name)
    h11, h12, h21, h22 = (r.H[:, a, b] for a, b in ((0, 0), (0, 1), (1, 0), (1, 1)))
    ze = tr.diagonal(r.Ze)[:, 0]
    assert np.allclose(h11 + h12 * h21 * ze / (1 - h22 * ze), tr.diagonal(r.Zt)[:, 0], rtol=1e-7)


@pytest.mark.parametrize("name", ["peb", "lawrence_4ch"])
def test_a_run_with_a_chirp_gives_the_models_z_t(name, tmp_path):
    """Welch estimate from the run (h = 0.25 ms, chirp 0.2-20 Hz, in contact from 2 s) against
    the linearized model: within 5 % in the median, 25 % RMS (log10 0.1), over >= 8 points.
    (At the base's 1 ms the first-order coupling of the co-simulation costs PEB ~6 % at
    10-20 Hz.)"""
    overrides = ["solver.step=0.00025"]
    api.run(ARCH / f"{name}.yaml", out_dir=tmp_path / name, plots=False, overrides=overrides)
    dg = api.validate(api.load(ARCH / f"{name}.yaml"))
    r = tr.analyse(dg, name)
    r.estimate = tr.estimate_from_run(dg, tmp_path / name, (2.0, 20.0))
    f, zt, _ = r.estimate
    assert len(f) >= 8
    model = np.interp(f, r.freqs, tr.diagonal(r.Zt)[:, 0].real) + 1j * np.interp(
        f, r.freqs, tr.diagonal(r.Zt)[:, 0].imag
    )
    assert np.median(np.abs(zt[:, 0] / model - 1)) < 0.05
    assert tr.agreement(r)["run_vs_model_log10_rms"] < 0.1


def test_cli_transparency_writes_table_plot_and_metrics(tmp_path, capsys):
    out = tmp_path / "t"
    argv = ["transparency", str(ARCH / "peb.yaml"), str(ARCH / "lawrence_4ch.yaml")]
    assert main([*argv, "--out", str(out), "--band", "0.5:50"]) == 0
    printed = capsys.readouterr().out
    assert "peb" in printed and "transparency_log10_rms" in printed
    metrics = json.loads((out / "transparency.json").read_text())
    assert metrics["lawrence_4ch"]["transparency_log10_rms"] < 1e-7
    rows = (out / "transparency.csv").read_text().splitlines()
    assert rows[0].startswith("scenario,joint,freq_hz,abs_Zt") and len(rows) == 1 + 2 * 200
    assert float(rows[1].split(",")[2]) == pytest.approx(0.5)
    assert (out / "transparency.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, pattern",
    [
        (["scenarios/demo/msd_pd.yaml"], "no 'transparency:' section"),
        ([str(ARCH / "peb.yaml"), "--from-run", "a", "--from-run", "b"], "one run per scenario"),
    ],
)
def test_cli_transparency_errors(argv, pattern, capsys, tmp_path):
    assert main(["transparency", *argv, "--out", str(tmp_path / "t")]) == 1
    err = capsys.readouterr().err
    assert pattern in err and "Traceback" not in err


def test_a_run_reports_the_models_transparency_so_variants_rank_in_one_report(tmp_path, capsys):
    for name in ("peb", "dfr", "lawrence_4ch"):
        assert main(["run", str(ARCH / f"{name}.yaml"), "--out", str(tmp_path / name),
                     "--no-plots"]) == 0  # fmt: skip
    m = {n: json.loads((tmp_path / n / "metrics.json").read_text()) for n in ("peb", "dfr")}
    assert m["peb"]["transparency_log10_rms"] == pytest.approx(
        analyse("peb").metrics["transparency_log10_rms"]
    )
    capsys.readouterr()
    runs = [str(tmp_path / n) for n in ("peb", "dfr", "lawrence_4ch")]
    assert main(["report", *runs, "--no-paper"]) == 0
    table = capsys.readouterr().out
    assert "transparency_log10_rms" in table and "rmse_position" in table


@pytest.mark.parametrize("band", ["10:1", "abc", "0:5"])
def test_a_bad_band_is_a_usage_error(band, capsys):
    with pytest.raises(SystemExit) as e:
        main(["transparency", str(ARCH / "peb.yaml"), "--band", band])
    assert e.value.code == 2 and "--band" in capsys.readouterr().err


def test_from_run_must_be_a_run_of_that_scenario(tmp_path, capsys):
    assert main(["run", str(ARCH / "dfr.yaml"), "--out", str(tmp_path / "dfr"), "--no-plots"]) == 0
    capsys.readouterr()
    argv = ["transparency", str(ARCH / "peb.yaml"), "--from-run", str(tmp_path / "dfr")]
    assert main([*argv, "--out", str(tmp_path / "t")]) == 1
    assert "is a run of" in capsys.readouterr().err and not (tmp_path / "t").exists()
    (tmp_path / "copy").mkdir()
    (tmp_path / "copy" / "signals.csv").write_text("time\n0\n")
    argv = ["transparency", str(ARCH / "peb.yaml"), "--from-run", str(tmp_path / "copy")]
    assert main([*argv, "--out", str(tmp_path / "t")]) == 1
    assert "not a run folder" in capsys.readouterr().err


def test_scenarios_with_the_same_name_keep_their_results_apart(tmp_path):
    other = tmp_path / "peb.yaml"
    other.write_text("extends: architectures/peb.yaml\nsolver: {stop: 1.0}\n")
    out = tmp_path / "t"
    assert main(["transparency", str(ARCH / "peb.yaml"), str(other), "--out", str(out)]) == 0
    names = set(json.loads((out / "transparency.json").read_text()))
    assert len(names) == 2 and all(n.endswith("peb") for n in names)


def test_the_transparency_section_takes_overrides(tmp_path):
    sc = api.load(ARCH / "peb.yaml", ["transparency.band=[1, 10]", "transparency.points=20"])
    r = tr.analyse(api.validate(sc), "peb")
    assert r.freqs[0] == pytest.approx(1.0) and r.freqs[-1] == pytest.approx(10.0)
    assert len(r.freqs) == 20


def test_a_batch_analyses_what_it_can_and_names_each_refusal(tmp_path, capsys):
    """base.yaml has no teleoperator (Z_e undefined), pc_100ms a sampled controller from
    pc_20ms.yaml (extends): both refused, each message beginning with its scenario file (and
    the block's file:line), after the good one's results are written; exit 1."""
    delay = ARCH.parent / "delay"
    out = tmp_path / "t"
    argv = ["transparency", str(ARCH / "base.yaml"), str(ARCH / "peb.yaml"),
            str(delay / "pc_100ms.yaml"), "--out", str(out)]  # fmt: skip
    assert main(argv) == 1
    printed = capsys.readouterr()
    err = printed.err
    assert "unstable" not in printed.out  # peb's loop is stable: no such note
    assert f"refused: {ARCH / 'base.yaml'}: transparency: Z_e" in err
    pc = f"refused: {delay / 'pc_100ms.yaml'}: {delay / 'pc_20ms.yaml'}:"
    assert pc in err and "block 'pc'" in err and "Traceback" not in err
    assert set(json.loads((out / "transparency.json").read_text())) == {"peb"}


def test_a_metric_with_no_frequency_is_absent_with_the_reason(recwarn):
    notes: list[str] = []
    empty = np.zeros((0, 1), complex)
    assert tr.metrics_of(empty, empty, prefix="run_", notes=notes) == {}
    assert "not computed" in notes[0] and "no frequency of the band kept" in notes[0]
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]
    # a zero Z_e at one frequency is left out of the RMS, not a NaN
    zt, ze = np.array([[2.0], [5.0]], complex), np.array([[2.0], [0.0]], complex)
    assert tr.metrics_of(zt, ze) == {"transparency_log10_rms": 0.0,
                                     "transparency_phase_rms_deg": 0.0}  # fmt: skip


def test_an_unstable_loop_and_an_overridden_initial_state_are_noted(tmp_path, capsys):
    """dfr_100ms with the shipped 3000 N/m wall is unstable (tests/cosim/test_stability.py):
    its Z_t is noted as a formal response; a --set of an initial state that
    transparency.initial overrides is noted, not silently dropped."""
    delay = ARCH.parent / "delay"
    argv = ["transparency", str(delay / "dfr_100ms.yaml"), "--set", "slave.initial.q=0.0"]
    assert main([*argv, "--out", str(tmp_path / "t")]) == 0
    out = capsys.readouterr().out
    assert "closed loop is unstable at the operating point" in out
    assert "--set slave.initial.q: the operating point takes transparency.initial.slave" in out
