"""Absolute stability (Llewellyn) and passivity of two-ports (cosim/analysis/twoport.py)
against networks worked by hand, random passive networks, the architectures' closed-form
hybrid matrices (Hashtrudi-Zaad and Salcudean 2001, 1-DOF mass-damper devices), and the
columns of transparency.csv recomputed from its own h."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from cosim import api
from cosim.analysis import transparency as tr
from cosim.analysis import twoport
from cosim.cli import main

ROOT = Path(__file__).resolve().parents[2] / "scenarios"
W = 2 * math.pi * np.logspace(-1, 2, 40)  # rad/s


def stack(h11, h12, h21, h22) -> np.ndarray:
    """(frequencies, 2, 2) from the four entries (broadcast), the CSV's convention."""
    h = np.broadcast_arrays(*(np.asarray(v, complex) for v in (h11, h12, h21, h22)), W)[:4]
    return np.stack([np.stack([h[0], h[1]], -1), np.stack([h[2], h[3]], -1)], -2)


def test_the_ideal_teleoperator_is_lossless_on_the_boundary():
    c = twoport.columns(stack(0, 1, 1, 0), 0)
    assert np.allclose(c["llewellyn_eta"], 1.0, atol=1e-15)
    assert np.allclose(c["passivity_min_eig"], 0.0, atol=1e-15)
    assert c["absolutely_stable"].all()


def test_damped_networks_worked_by_hand():
    """A shunt damper b1 at the master, a series damper b2 to the slave: f_h = b1 v_m + f_e,
    v_s = v_m - f_e / b2, so H = [[b1, 1], [1, -1/b2]]: eta = 1 + 2 b1 / b2 and the Hermitian
    part of diag(1,-1) H is diag(b1, 1/b2)."""
    b1, b2 = 3.0, 0.5
    c = twoport.columns(stack(b1, 1, 1, -1 / b2), 0)
    assert np.allclose(c["llewellyn_eta"], 1 + 2 * b1 / b2, rtol=1e-14)
    assert np.allclose(c["passivity_min_eig"], min(b1, 1 / b2), rtol=1e-14)
    assert c["absolutely_stable"].all()


def test_a_lossy_transmission_line_is_passive_and_absolutely_stable():
    """Force ~ voltage, velocity ~ current: the chain matrix of a line of length 1 gives
    H = [[Z0 tanh g, 1/cosh g], [1/cosh g, -tanh g / Z0]], g = sqrt((R + jwL)(G + jwC)),
    Z0 = sqrt((R + jwL)/(G + jwC)); lossless (R = G = 0): eta = 1 and min eig 0."""
    for R, G, want_strict in ((0.3, 0.02, True), (0.0, 0.0, False)):
        z, y = R + 1j * W * 0.01, G + 1j * W * 0.002
        g, Z0 = np.sqrt(z * y), np.sqrt(z / y)
        H = stack(Z0 * np.tanh(g), 1 / np.cosh(g), 1 / np.cosh(g), -np.tanh(g) / Z0)
        c = twoport.columns(H, 0)
        assert c["absolutely_stable"].all()
        if want_strict:
            assert (c["llewellyn_eta"] > 1).all() and (c["passivity_min_eig"] > 0).all()
        else:
            assert np.allclose(c["llewellyn_eta"], 1, atol=1e-9)
            assert np.allclose(c["passivity_min_eig"], 0, atol=1e-9)


@pytest.mark.parametrize(
    "H, failing", [((-2.0, 1, 1, 0), "re_h11_ok"), ((0, 1, 1, 0.5), "re_h22_ok")]
)
def test_a_negative_resistor_is_active_and_not_absolutely_stable(H, failing):
    """A shunt damper of -2 N s/m at the master (h11 = -2); a series one of -2 N s/m to the
    slave (h22 = -1/b = +0.5)."""
    c = twoport.columns(stack(*H), 0)
    assert not c[failing].any() and not c["absolutely_stable"].any()
    assert (c["passivity_min_eig"] < 0).all()


def test_passivity_implies_absolute_stability_over_random_passive_two_ports():
    """diag(1,-1) H = P + S, P Hermitian positive semi-definite, S skew-Hermitian: passive.
    Llewellyn's eta on H_hs = diag(1,-1) H (Hashtrudi-Zaad and Salcudean's signs) equals the
    CSV-sign formula."""
    rng = np.random.default_rng(7)
    J = np.diag([1.0, -1.0])
    Hs = []
    for _ in range(500):
        a = rng.normal(size=(2, 2)) + 1j * rng.normal(size=(2, 2))
        s = rng.normal(size=(2, 2)) + 1j * rng.normal(size=(2, 2))
        N = a @ a.conj().T * rng.uniform(0, 2) + (s - s.conj().T) * rng.uniform(0, 5)
        Hs.append(J @ N)
    H = np.array(Hs)
    c = twoport.llewellyn(H)
    assert (twoport.passivity_min_eig(H) >= -1e-12).all()
    assert c["absolutely_stable"].all()
    n = J[None] @ H  # H_hs
    p = n[:, 0, 1] * n[:, 1, 0]
    eta_hs = (2 * n[:, 0, 0].real * n[:, 1, 1].real - p.real) / np.abs(p)
    assert np.allclose(c["llewellyn_eta"], eta_hs, rtol=1e-12)


def impedances(s):
    """The base's devices Z = m s + b, PD C = B + K/s (scenarios/architectures/base.yaml)."""
    Z = 0.5 * s + 2.0
    C = 40.0 + 400.0 / s
    return Z, Z, C, C


def analyse(path: str) -> tr.Transparency:
    return tr.analyse(api.validate(api.load(ROOT / path)), path)


def test_architectures_against_their_closed_form_hybrid_matrices():
    """With Z_cm = Z_m + C_m, Z_cs = Z_s + C_s (Hashtrudi-Zaad and Salcudean 2001, in the
    CSV's +v_s signs): PEB H = [[Z_cm - C_m C_s / Z_cs, C_m / Z_cs], [C_s / Z_cs, -1/Z_cs]];
    DFR [[Z_m, 1], [C_s / Z_cs, -1/Z_cs]]; Lawrence's 4-channel [[0, 1], [1, 0]]. Then eta and
    min eig from those entries by the formulas."""
    peb, dfr, law = (
        analyse("architectures/peb.yaml"),
        analyse("architectures/dfr.yaml"),
        analyse("architectures/lawrence_4ch.yaml"),
    )
    s = 2j * math.pi * peb.freqs
    Zm, Zs, Cm, Cs = impedances(s)
    Zcm, Zcs = Zm + Cm, Zs + Cs
    want = {
        "peb": (peb, (Zcm - Cm * Cs / Zcs, Cm / Zcs, Cs / Zcs, -1 / Zcs)),
        "dfr": (dfr, (Zm, 1 + 0 * s, Cs / Zcs, -1 / Zcs)),
        "law": (law, (0 * s, 1 + 0 * s, 1 + 0 * s, 0 * s)),
    }
    for r, (h11, h12, h21, h22) in want.values():
        assert np.allclose(r.H[:, 0, 0], h11, rtol=1e-7, atol=1e-7)
        assert np.allclose(r.H[:, 0, 1], h12, rtol=1e-7, atol=1e-7)
        assert np.allclose(r.H[:, 1, 0], h21, rtol=1e-7, atol=1e-7)
        assert np.allclose(r.H[:, 1, 1], h22, rtol=1e-7, atol=1e-7)
        p = h12 * h21
        eta = (p.real - 2 * h11.real * h22.real) / np.abs(p)
        assert np.allclose(twoport.columns(r.H, 0)["llewellyn_eta"], eta, rtol=1e-6, atol=1e-7)
    # DFR: eta = (Re(C_s/Z_cs) + 2 b_m Re(1/Z_cs)) / |C_s/Z_cs| -> below 1 at high frequency
    s_dfr = twoport.summary(dfr.freqs, dfr.H)
    assert s_dfr["llewellyn_eta_min"] < 1 and s_dfr["absolute_stability_fails_hz"] > 1.0
    assert law.twoport["llewellyn_eta_min"] == pytest.approx(1.0, abs=1e-6)


def test_the_csv_columns_are_the_formulas_of_its_own_h(tmp_path):
    """The hidden check: llewellyn_eta and passivity_min_eig recomputed from the written
    abs_h / deg_h, to 1e-9 (relative to the entries' size)."""
    out = tmp_path / "t"
    argv = [str(ROOT / "architectures" / "peb.yaml"), str(ROOT / "delay" / "dfr_20ms.yaml")]
    assert main(["transparency", *argv, "--out", str(out), "--band", "0.5:50"]) == 0
    with open(out / "transparency.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 200
    for row in rows:
        h = {
            k: float(row[f"abs_{k}"]) * np.exp(1j * np.radians(float(row[f"deg_{k}"])))
            for k in ("h11", "h12", "h21", "h22")
        }
        p = h["h12"] * h["h21"]
        eta = (p.real - 2 * h["h11"].real * h["h22"].real) / abs(p)
        N = np.array([[h["h11"], h["h12"]], [-h["h21"], -h["h22"]]])
        eig = np.linalg.eigvalsh((N + N.conj().T) / 2)[0]
        scale = max(abs(v) for v in h.values())
        assert float(row["llewellyn_eta"]) == pytest.approx(eta, abs=1e-9 * max(1, abs(eta)))
        assert float(row["passivity_min_eig"]) == pytest.approx(eig, abs=1e-9 * scale)
        ok = h["h11"].real >= -1e-9 * scale and h["h22"].real <= 1e-9 * scale and eta >= 1 - 1e-9
        assert row["absolutely_stable"] == str(int(ok))
    assert (out / "twoport.png").stat().st_size > 10_000


def test_the_plot_says_its_axes_are_symlog():
    import matplotlib.pyplot as plt

    fig = twoport.figure([("x", W / (2 * math.pi), stack(1.0 + 0 * W, 0 * W, 0 * W, -1.0 + 0 * W))])
    try:
        for ax in fig.axes:
            assert ax.get_yscale() == "symlog" and "symlog" in ax.get_ylabel()
    finally:
        plt.close(fig)


def test_the_issues_literal_signs_are_an_option_and_flip_eta(tmp_path):
    """transparency.llewellyn_signs: as_written applies the issue's formula to the CSV's h as
    they are: eta there is the two-port's with its sign flipped (-1 for the ideal, lossless
    teleoperator), and the h22 condition turns; the CSV's columns follow the option."""
    ideal = np.array([[[0.0, 1.0], [1.0, 0.0]]], complex)
    std, lit = twoport.llewellyn(ideal), twoport.llewellyn(ideal, "as_written")
    assert std["llewellyn_eta"][0] == 1.0 and std["absolutely_stable"][0]
    assert lit["llewellyn_eta"][0] == -1.0 and not lit["absolutely_stable"][0]
    rng = np.random.default_rng(3)
    H = rng.normal(size=(5, 2, 2)) + 1j * rng.normal(size=(5, 2, 2))
    a, b = twoport.llewellyn(H), twoport.llewellyn(H, "as_written")
    assert np.allclose(a["llewellyn_eta"], -b["llewellyn_eta"])
    assert np.array_equal(a["re_h22_ok"], H[:, 1, 1].real <= 0)
    assert np.array_equal(b["re_h22_ok"], H[:, 1, 1].real >= 0)
    scen = Path(__file__).parents[2] / "scenarios" / "architectures" / "dfr.yaml"
    etas = {}
    for signs in ("two_port", "as_written"):
        out = tmp_path / signs
        args = ["transparency", str(scen), "--out", str(out)]
        assert main([*args, "--set", f"transparency.llewellyn_signs={signs}"]) == 0
        with open(out / "transparency.csv") as f:
            rows = list(csv.DictReader(f))
        etas[signs] = np.array([float(r["llewellyn_eta"]) for r in rows])
        for r in rows:  # the column is the formula of its option on the CSV's own h
            h = {k: float(r[f"abs_{k}"]) * np.exp(1j * np.radians(float(r[f"deg_{k}"])))
                 for k in ("h11", "h12", "h21", "h22")}  # fmt: skip
            p = h["h12"] * h["h21"]
            literal = (2 * h["h11"].real * h["h22"].real - p.real) / abs(p)
            want = literal if signs == "as_written" else -literal
            assert abs(float(r["llewellyn_eta"]) - want) <= 1e-9 * max(1.0, abs(want))
    assert np.allclose(etas["two_port"], -etas["as_written"])
