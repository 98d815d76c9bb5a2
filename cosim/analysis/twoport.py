"""Absolute stability (Llewellyn) and passivity of a teleoperator's two-port, per frequency,
from its hybrid matrix ``H`` (:mod:`cosim.analysis.transparency`).

**Convention of H** (the CSV's ``h``): ``[f_h; v_s] = H [v_m; f_e]``, ``f_h`` the operator's
force on the master, ``v_m`` the master's velocity, ``f_e`` the force the slave applies to the
environment, ``v_s`` the slave's velocity; the ideal teleoperator is ``H = [[0, 1], [1, 0]]``.

**Passivity.** The power into the two-port is ``P = v_m f_h - v_s f_e`` (the operator pushes
energy in at the master; the slave gives it to the environment). With ``x = [v_m; f_e]``,
``P = Re(x^H J H x)``, ``J = diag(1, -1)``, so the two-port is passive at ``w`` iff the
Hermitian part ``(J H + (J H)^H) / 2`` is positive semi-definite:

    passivity_min_eig = lambda_min((J H + (J H)^H) / 2)   >= 0: passive at that frequency

(n joints: ``J = diag(I_n, -I_n)`` on the 2n x 2n matrix; per joint on its 2 x 2 entries).
The ideal teleoperator is lossless: ``J H = [[0, 1], [-1, 0]]``, min eig 0.

**Absolute stability** (Llewellyn 1952; Hashtrudi-Zaad and Salcudean 2001, whose two-port
has its port-2 flow into the network, ``[f_h; -v_s] = H_hs [v_m; f_e]``, ``H_hs = J H``): the
two-port is stable with every passive operator and environment iff

    Re h11_hs >= 0,  Re h22_hs >= 0,
    eta = (2 Re h11_hs Re h22_hs - Re(h12_hs h21_hs)) / |h12_hs h21_hs|  >= 1.

In the CSV's own signs (``h21_hs = -h21``, ``h22_hs = -h22``):

    re_h11_ok: Re h11 >= 0,   re_h22_ok: Re h22 <= 0,
    llewellyn_eta = (Re(h12 h21) - 2 Re h11 Re h22) / |h12 h21|.

The issue's formula ``(2 Re h11 Re h22 - Re(h12 h21)) / |h12 h21|`` taken literally on the
CSV's ``+v_s`` signs gives -1 for the ideal, lossless teleoperator, which Llewellyn's theorem
puts at the boundary +1: that is the other sign convention's eta with its sign flipped
(docs/paper-notes.md). ``absolutely_stable`` is all three, each with a tolerance of
``TOL`` times the size of H (a lossless two-port sits on the boundary exactly, up to rounding).
Passivity implies absolute stability (the converse does not hold).
"""

from __future__ import annotations

import numpy as np

#: relative tolerance of the conditions (times max |h| at that frequency)
TOL = 1e-9
COLUMNS = ("llewellyn_eta", "re_h11_ok", "re_h22_ok", "absolutely_stable", "passivity_min_eig")


def joint(H: np.ndarray, i: int) -> np.ndarray:
    """Joint ``i``'s 2 x 2 two-port from the 2n x 2n ``H`` (frequencies, 2n, 2n)."""
    n = H.shape[1] // 2
    idx = [i, n + i]
    return H[:, idx][:, :, idx]


def passivity_min_eig(H: np.ndarray) -> np.ndarray:
    """The smallest eigenvalue of the Hermitian part of ``J H`` per frequency (shape:
    frequencies), ``H`` (frequencies, 2n, 2n) in the CSV's convention."""
    n = H.shape[1] // 2
    J = np.diag([1.0] * n + [-1.0] * n)
    N = J[None] @ H
    herm = (N + np.conj(np.swapaxes(N, 1, 2))) / 2
    return np.linalg.eigvalsh(herm)[:, 0]


#: ``transparency.llewellyn_signs``: ``two_port`` (the criterion on ``J H``, the standard
#: two-port's signs: the default) or ``as_written`` (the issue's formula on the CSV's h as
#: they are, with Re h22 >= 0: the alternative, which puts a lossless teleoperator at -1)
LLEWELLYN_SIGNS = ("two_port", "as_written")


def llewellyn(H2: np.ndarray, signs: str = "two_port") -> dict[str, np.ndarray]:
    """Llewellyn's criterion on 2 x 2 ``H2`` (frequencies, 2, 2), CSV convention: the columns
    ``llewellyn_eta``, ``re_h11_ok``, ``re_h22_ok``, ``absolutely_stable`` (frequencies).
    ``signs``: :data:`LLEWELLYN_SIGNS`."""
    h11, h12, h21, h22 = H2[:, 0, 0], H2[:, 0, 1], H2[:, 1, 0], H2[:, 1, 1]
    p = h12 * h21
    flip = -1.0 if signs == "as_written" else 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = flip * (p.real - 2 * h11.real * h22.real) / np.abs(p)
    tol = TOL * np.max(np.abs(H2), axis=(1, 2))
    ok11 = h11.real >= -tol
    ok22 = flip * h22.real <= tol
    # |h12 h21| = 0: a unilateral two-port, stable iff both real parts are (eta = +inf)
    eta = np.where(np.abs(p) == 0, np.inf, eta)
    stable = ok11 & ok22 & (eta >= 1 - TOL * np.maximum(1.0, np.abs(np.nan_to_num(eta))))
    return {"llewellyn_eta": eta, "re_h11_ok": ok11, "re_h22_ok": ok22, "absolutely_stable": stable}


def columns(H: np.ndarray, i: int, signs: str = "two_port") -> dict[str, np.ndarray]:
    """Joint ``i``'s columns (frequencies each): Llewellyn's and ``passivity_min_eig``."""
    H2 = joint(H, i)
    out = llewellyn(H2, signs)
    out["passivity_min_eig"] = passivity_min_eig(H2)
    return out


def summary(
    freqs: np.ndarray, H: np.ndarray, prefix: str = "", signs: str = "two_port"
) -> dict[str, float | None]:
    """Per joint (``[i]`` with several): the minimum over the band of ``llewellyn_eta`` and of
    ``passivity_min_eig``, and the first frequency (Hz) where absolute stability, and where
    passivity, fails (None: nowhere in the band); ``passivity_min_eig_full``: the 2n x 2n
    two-port's minimum (several joints)."""
    n = H.shape[1] // 2
    out: dict[str, float | None] = {}
    if not len(freqs):  # nothing kept (an estimate from runs with low coherence everywhere)
        return out

    def first(bad: np.ndarray) -> float | None:
        return float(freqs[np.argmax(bad)]) if bad.any() else None

    for i in range(n):
        c = columns(H, i, signs)
        sfx = "" if n == 1 else f"[{i}]"
        out[f"{prefix}llewellyn_eta_min{sfx}"] = float(np.min(c["llewellyn_eta"]))
        out[f"{prefix}passivity_min_eig_min{sfx}"] = float(np.min(c["passivity_min_eig"]))
        out[f"{prefix}absolute_stability_fails_hz{sfx}"] = first(~c["absolutely_stable"])
        scale = TOL * np.max(np.abs(joint(H, i)), axis=(1, 2))
        out[f"{prefix}passivity_fails_hz{sfx}"] = first(c["passivity_min_eig"] < -scale)
    if n > 1:
        out[f"{prefix}passivity_min_eig_full_min"] = float(np.min(passivity_min_eig(H)))
    return out


ETA_LINTHRESH = 1.0  # twoport.png's eta axis: linear in |eta| < 1, log beyond
EIG_LINTHRESH = 0.1  # ... and the passivity eigenvalue's: linear in |.| < 0.1


def plot(series: list[tuple[str, np.ndarray, np.ndarray]], path) -> None:
    """``twoport.png``: :func:`figure` written to ``path``."""
    fig = figure(series)  # first: it picks the Agg backend
    from cosim.results.rundir import write_png

    write_png(fig, path)


def figure(series: list[tuple[str, np.ndarray, np.ndarray]]):
    """``twoport.png``: Llewellyn's eta and the passivity eigenvalue over frequency, one line
    per scenario and joint (``series``: (label, freqs, H)), with the boundaries eta = 1 and
    min eig = 0, and the frequencies where absolute stability fails shaded per line. Both
    vertical axes are symlog (linear within ``linthresh``, log beyond: :data:`ETA_LINTHRESH`,
    :data:`EIG_LINTHRESH`), and their labels say so. A matplotlib figure (close it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_eta, ax_eig) = plt.subplots(2, 1, figsize=(8.0, 7.0), sharex=True)
    colors: dict[str, str] = {}  # a scenario's run drawn in its model's colour
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for label, f, H in series:
        n = H.shape[1] // 2
        est = label.endswith("(run)")
        for i in range(n):
            c = columns(H, i)
            name = label if n == 1 else f"{label} [{i}]"
            key = name.replace(" (run)", "")
            color = colors.setdefault(key, cycle[len(colors) % len(cycle)])
            style = {"marker": "o", "ms": 3, "ls": "none"} if est else {}
            if est and not len(f):
                name += ": no frequency kept (low coherence)"
            ax_eta.semilogx(f, c["llewellyn_eta"], color=color, label=name, **style)
            ax_eig.semilogx(f, c["passivity_min_eig"], color=color, label=name, **style)
    ax_eta.axhline(1.0, color="k", lw=1, ls="--", label="eta = 1 (boundary)")
    ax_eig.axhline(0.0, color="k", lw=1, ls="--", label="0 (lossless)")
    ax_eta.set_yscale("symlog", linthresh=ETA_LINTHRESH)
    lo, hi = ax_eta.get_ylim()
    ax_eta.set_ylim(min(lo, -0.2), max(hi, 2.0))  # 0 and 1 both marked on the axis
    ax_eta.set_yticks(sorted({t for t in (-10.0, -1.0, 0.0, 0.5, 1.0, 10.0, 100.0)
                              if min(lo, -0.2) <= t <= max(hi, 2.0)}))  # fmt: skip
    ax_eta.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax_eig.set_yscale("symlog", linthresh=EIG_LINTHRESH)
    ax_eta.set_title("absolute stability: Llewellyn's eta (>= 1 with Re h11 >= 0, Re h22 <= 0)")
    ax_eta.set_ylabel(f"eta (1; symlog axis:\nlinear in |eta| < {ETA_LINTHRESH:g}, log beyond)")
    ax_eig.set_title("passivity: min eig of Herm(diag(1,-1) H) (>= 0: passive)")
    ax_eig.set_ylabel(
        f"min eig (mixed units of H; symlog axis:\nlinear in |.| < {EIG_LINTHRESH:g}, log beyond)"
    )
    ax_eig.set_xlabel("frequency (Hz)")
    for ax in (ax_eta, ax_eig):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
