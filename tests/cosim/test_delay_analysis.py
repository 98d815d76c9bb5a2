"""Delays in the linear analysis (cosim/analysis/linearize.py): a constant channel delay is
exp(-s T); the delayed DFR and wave-variable teleoperators against their closed forms; the
cut system's contract (DelayLink, the channels' signals, delay_loop); what is refused."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.analysis import transparency as tr
from cosim.analysis.linearize import LinearizationError, linearize
from cosim.cli import main
from cosim.errors import ScenarioError

DELAY = Path(__file__).resolve().parents[2] / "scenarios" / "delay"
H = 0.001  # s: the scenarios' step


def load(name: str, sets: list[str] | None = None):
    return api.validate(api.load(DELAY / f"{name}.yaml", sets))


def parts(freqs):
    """The base's impedances at s = j 2 pi f (architectures/base.yaml): devices Z = m s + b,
    the slave's PD C_s = B + K/s, the wall in contact Z_e = b_e + k_e / s."""
    s = 2j * math.pi * np.asarray(freqs)
    Z = 0.5 * s + 2.0
    return s, Z, Z, 40.0 + 400.0 / s, 10.0 + 3000.0 / s


def dfr_zt(freqs, T1, T2, hold=None):
    """DFR with x_m, v_m delayed by T1 to the slave and f_e by T2 back: Z_s v_s = C_s (e1 v_m -
    v_s) - f_e, f_e = Z_e v_s, Z_m v_m = f_h - e2 f_e, so Z_t = Z_m + e1 e2 C_s Z_e / (Z_s + C_s
    + Z_e), e_i = exp(-s T_i) (times the hold (1 - exp(-s h)) / (s h) each, with zoh)."""
    s, Zm, Zs, Cs, Ze = parts(freqs)
    e = np.exp(-s * (T1 + T2))
    if hold:
        e = e * ((1 - np.exp(-s * hold)) / (s * hold)) ** 2
    return Zm + e * Cs * Ze / (Zs + Cs + Ze)


def test_the_delayed_dfr_is_the_exact_delay_formula():
    """The issue's check: Z_t of dfr_20ms from the model against the formula built from the
    undelayed DFR's parts, to 1e-9 over the band; and its H."""
    r = tr.analyse(load("dfr_20ms"), "dfr_20ms")
    zt = dfr_zt(r.freqs, 0.01, 0.01)
    assert np.max(np.abs(tr.diagonal(r.Zt)[:, 0] / zt - 1)) < 1e-9
    s, Zm, Zs, Cs, _ = parts(r.freqs)
    e = np.exp(-s * 0.01)
    want = [Zm, e, e * Cs / (Zs + Cs), -1 / (Zs + Cs)]  # [f_h; v_s] = H [v_m; f_e]
    got = [r.H[:, 0, 0], r.H[:, 0, 1], r.H[:, 1, 0], r.H[:, 1, 1]]
    for g, w in zip(got, want):
        assert np.max(np.abs(g - w) / np.abs(w)) < 1e-9
    # in contact and delayed, the operator's side is active somewhere in the band
    assert np.any(tr.diagonal(r.Zt)[:, 0].real < 0)
    assert r.twoport["passivity_min_eig_min"] < 0
    assert any("energy" in n and "left out" in n for n in r.notes)


def test_unequal_delays_hold_rounding_and_the_zoh_model():
    """Forward 5 ms, backward 15 ms: only the round trip enters Z_t. 10.5 ms held is read at
    11 ms (fractional: hold), interpolated it is 10.5 ms. zoh adds the packets' hold."""
    sets = ["forward.delay=0.005", "backward.delay=0.015"]
    r = tr.analyse(load("dfr_20ms", sets), "x")
    assert np.max(np.abs(tr.diagonal(r.Zt)[:, 0] / dfr_zt(r.freqs, 0.005, 0.015) - 1)) < 1e-9
    inputs, outputs = ["excitation.y"], ["hand.y", "master.qd"]
    at = {"master": {"q": 0.055}, "slave": {"q": 0.055}}
    for frac, T in (("hold", 0.011), ("interpolate", 0.0105)):
        dg = load("dfr_20ms", ["forward.delay=0.0105", f"forward.fractional={frac}"])
        lin = linearize(dg, inputs, outputs, initial=at)
        got = [(d.block, d.T, d.n) for d in lin.delays]
        assert got == [("forward", pytest.approx(T), 2), ("backward", pytest.approx(0.01), 1)]
    lin = linearize(load("dfr_20ms"), inputs, outputs, initial=at, delay_model="zoh")
    f = np.logspace(-1, 2, 30)
    g = lin.frequency_response(f)
    assert np.allclose(g[0, 0] / g[1, 0], dfr_zt(f, 0.01, 0.01, hold=H), rtol=1e-9)


def test_the_cut_system_and_its_delay_loop():
    """The contract of stability.py: the channels' outputs after the requested inputs, their
    inputs after the requested outputs; closing the cut system with T -> 0 gives the undelayed
    diagram's response; delay_loop gives G_dd and E; system() refuses."""
    at = {"master": {"q": 0.055}, "slave": {"q": 0.055}}
    inputs, outputs = ["excitation.y"], ["hand.y", "master.qd"]
    tiny = ["forward.delay=1e-9", "backward.delay=1e-9"]
    tiny += ["forward.fractional=interpolate", "backward.fractional=interpolate"]
    lin = linearize(load("dfr_20ms", tiny), inputs, outputs, initial=at)
    assert lin.n_in == 1 and lin.n_out == 2
    assert lin.inputs[1:] == ["forward.y[0]", "forward.y[1]", "backward.y[0]"]
    assert lin.outputs[2:] == ["forward.u[0]", "forward.u[1]", "backward.u[0]"]
    assert lin.B.shape[1] == 4 and lin.C.shape[0] == 5
    direct = linearize(load("dfr_0ms"), inputs, outputs, initial=at)
    assert direct.delays == [] and direct.system().nstates == direct.A.shape[0]
    f = np.logspace(-1, 2, 25)
    assert np.allclose(lin.frequency_response(f), direct.frequency_response(f), rtol=1e-6)
    G_dd, E = lin.delay_loop(f)
    assert G_dd.shape == (25, 3, 3) and E.shape == (25, 3)
    assert np.allclose(E, np.exp(-2j * math.pi * f[:, None] * 1e-9))
    # forward carries x_m, v_m to the PD; backward f_e: only backward -> forward is a path
    assert np.allclose(G_dd[:, 2, 2], 0) and np.allclose(G_dd[:, :2, :2], 0)
    with pytest.raises(LinearizationError, match="no finite state space"):
        lin.system()


def test_wave_variables_give_the_scattering_closed_form():
    """wave_20ms: the slave side seen from v_d is Z_l = C_s (Z_s + Z_e) / (Z_s + Z_e + C_s),
    which reflects w = G u', G = (Z_l - b) / (Z_l + b); the master feels F_m = b (1 + e G) /
    (1 - e G) v_m, e = exp(-s T) the round trip, so Z_t = Z_m + b (1 + e G) / (1 - e G)."""
    r = tr.analyse(load("wave_20ms"), "wave_20ms")
    s, Zm, Zs, Cs, Ze = parts(r.freqs)
    b = 40.0
    Zl = Cs * (Zs + Ze) / (Zs + Ze + Cs)
    G = (Zl - b) / (Zl + b) * np.exp(-s * 0.02)
    assert np.max(np.abs(tr.diagonal(r.Zt)[:, 0] / (Zm + b * (1 + G) / (1 - G)) - 1)) < 1e-9


@pytest.mark.parametrize(
    "name, sets, pattern",
    [
        ("dfr_20ms", ["forward.jitter=0.002"], r"'forward' \(channel\) has jitter"),
        ("dfr_20ms", ["backward.loss_model=bernoulli", "backward.loss=0.1"], "packet loss"),
        ("pc_20ms", [], r"'pc' \(passivity_controller\) is sampled and in the loop"),
        ("tdpn_20ms", [], r"'pc_m' \(tdpn_controller\) is sampled"),
    ],
)
def test_what_has_no_linear_model_is_refused_with_the_reason(name, sets, pattern):
    with pytest.raises(LinearizationError, match=pattern):
        tr.analyse(load(name, sets), name)


def test_cosim_transparency_on_the_delay_scenarios(tmp_path, capsys):
    """Every delay scenario has a transparency section; the channels' ones analyse, the
    controllers' are refused (estimate them from runs)."""
    for p in DELAY.glob("*.yaml"):
        assert api.load(p).transparency is not None, p
    ok = [str(DELAY / f"{n}.yaml") for n in ("dfr_0ms", "dfr_100ms", "wave_100ms")]
    assert main(["transparency", *ok, "--out", str(tmp_path / "t")]) == 0
    printed = capsys.readouterr().out
    assert "passivity_min_eig_min" in printed and "left out" in printed
    assert main(["transparency", str(DELAY / "pc_100ms.yaml"), "--out", str(tmp_path / "u")]) == 1
    err = capsys.readouterr().err
    assert "'pc'" in err and "estimate from a run" in err and "Traceback" not in err


def test_wave_variables_are_passive_and_plain_dfr_is_not():
    """Niemeyer and Slotine: the wave-variable two-port is passive at any delay, so absolutely
    stable over the band; plain DFR is not. Without delay, DFR's J H = [[Z_m, 1], [-C_s/Z_cs,
    1/Z_cs]] is passive while 4 b_m Re Z_cs >= |Z_s|^2, i.e. up to w = sqrt(4 b_m (b_s + B_s) -
    b_s^2) / m_s (5.8 Hz here), and the first failing frequency is the first grid point past
    that (by hand: the Hermitian part's determinant)."""
    for name in ("wave_20ms", "wave_100ms"):
        r = tr.analyse(load(name), name)
        assert r.twoport["passivity_min_eig_min"] > -1e-9
        assert r.twoport["passivity_fails_hz"] is None
        assert r.twoport["absolute_stability_fails_hz"] is None
    r = tr.analyse(load("dfr_0ms"), "dfr_0ms")
    w = math.sqrt(4 * 2.0 * (2.0 + 40.0) - 2.0**2) / 0.5
    first = r.freqs[np.argmax(r.freqs > w / (2 * math.pi))]
    assert r.twoport["passivity_fails_hz"] == pytest.approx(first, rel=1e-12)
    for name in ("dfr_20ms", "dfr_100ms"):
        r = tr.analyse(load(name), name)
        assert r.twoport["passivity_fails_hz"] < first


def test_the_delay_model_is_a_transparency_key():
    """`transparency.delay_model: zoh` reaches the model; a bad value is a problem with its
    place."""
    r = tr.analyse(load("dfr_20ms", ["transparency.delay_model=zoh"]), "zoh")
    assert np.allclose(tr.diagonal(r.Zt)[:, 0], dfr_zt(r.freqs, 0.01, 0.01, hold=H), rtol=1e-9)
    with pytest.raises(ScenarioError, match="'delay_model': expected exact"):
        api.load(DELAY / "dfr_20ms.yaml", ["transparency.delay_model=pade"])
