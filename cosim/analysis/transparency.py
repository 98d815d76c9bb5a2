"""Transparency of a teleoperator: the impedance the operator feels, ``Z_t = f_h / v_m``,
against the environment's, ``Z_e = f_e / v_s``, from the linearized diagram and from a run.

Signals (a scenario's ``transparency:`` section, :class:`~cosim.engine.spec.TransparencySpec`):
``f_h`` the force the operator applies to the master, ``v_m`` the master's velocity, ``f_e`` the
force the slave applies to the environment, ``v_s`` the slave's velocity (n joints each).

**From the model.** The diagram is linearized (:mod:`cosim.analysis.linearize`) from the
operator-side ``excitation`` to the four signals; whatever enters there (a force, a hand
position), ``Z_t(jw) = G_fh(jw) G_vm(jw)^-1`` and ``Z_e(jw) = G_fe G_vs^-1`` (n x n): the
ratios of responses to one excitation do not depend on it. With an ``environment_excitation``
too, the two-port's hybrid matrix follows from both columns,

    [f_h; v_s] = H [v_m; f_e],   H = [G_fh; G_vs] [G_vm; G_fe]^-1,

in this convention an ideal (transparent) teleoperator has ``H = [[0, 1], [1, 0]]``, and
``Z_t = h11 + h12 h21 Z_e / (1 - h22 Z_e)`` (checked against the direct ratio in the tests).
Lawrence (1993) and Hashtrudi-Zaad and Salcudean (2001) write ``-v_s``: their ``h21`` and ``h22``
are these with the other sign.

**From a run.** With a broadband excitation (a chirp) recorded in the run, the same ratios are
estimated from cross-spectra with the excitation (Welch): ``Z_t,ii ~ S(e_i, f_h,i) / S(e_i,
v_m,i)``, joint by joint (exact for one joint; for several, exact where the joints decouple).
H from two runs (excited at the operator, then at the environment) is
:mod:`cosim.analysis.estimate`'s H1 estimate; neither needs the model, so a scenario the model
refuses (a sampled controller in the loop) is estimated from runs alone
(:func:`without_model`).

**The two-port's stability and passivity**, per frequency where H is known:
:mod:`cosim.analysis.twoport` (Llewellyn's eta on ``H_hs = diag(1, -1) H``, the smallest
eigenvalue of the Hermitian part of ``diag(1, -1) H``), written as CSV columns.

**Delays.** Constant channel delays are ``exp(-s T)`` in the model
(:mod:`cosim.analysis.linearize`; ``transparency.delay_model``: ``exact`` or ``zoh``).

**Metric.** Over the band, on a log-spaced grid, the RMS of ``log10 |Z_t,ii / Z_e,ii|``
(0: the operator feels the environment's magnitude exactly; 1: a factor of 10 off) and the RMS
phase difference in degrees: ``transparency_log10_rms`` and ``transparency_phase_rms_deg``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim.analysis import twoport
from cosim.analysis.linearize import LinearizationError, linearize
from cosim.engine.block import ExternalStateBlock
from cosim.engine.diagram import Diagram
from cosim.engine.spec import SignalRef, TransparencySpec
from cosim.errors import Problem

MIN_COHERENCE = 0.97  # an estimate from a run keeps the frequencies the excitation drives
MIN_EXCITATION = 0.1  # ... and where it has at least this share of its largest power density


@dataclass
class Transparency:
    """Z_t and Z_e over ``freqs`` (Hz), shape (frequencies, n, n); ``H`` (frequencies, 2n, 2n)
    where the environment side was excited too; ``estimate``: (freqs, Z_t diagonal) from a
    run."""

    name: str
    freqs: np.ndarray
    Zt: np.ndarray
    Ze: np.ndarray
    H: np.ndarray | None = None
    estimate: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # freqs, Zt, Ze diagonal
    metrics: dict[str, float] = field(default_factory=dict)
    #: the two-port's summary (:func:`cosim.analysis.twoport.summary`), model and run
    twoport: dict[str, float | None] = field(default_factory=dict)
    #: H estimated from two runs (:mod:`cosim.analysis.estimate`)
    run_h: object | None = None
    notes: list[str] = field(default_factory=list)  # what the model left out and why
    llewellyn_signs: str = "two_port"  # transparency.llewellyn_signs (cosim.analysis.twoport)


def _names(dg: Diagram, refs: list[SignalRef]) -> list[str]:
    out: list[str] = []
    for r in refs:
        if r.block not in dg.nodes or r.port not in dg.nodes[r.block].out_sizes:
            raise LinearizationError(f"transparency: {r} is not an output of the diagram")
        out += dg.signal_names(r)
    return out


def check(dg: Diagram) -> list[Problem]:
    """Problems of the diagram's ``transparency:`` section, before any run: every signal an
    output of the diagram (with its size), the operating point's blocks and states known, its
    values the states' own (checked by the blocks), the band and the excitation's sizes."""
    spec = dg.scenario.transparency
    if spec is None:
        return []
    out: list[Problem] = []
    loc = spec.loc
    sizes: dict[str, int] = {}
    for key in ("excitation", "f_h", "v_m", "f_e", "v_s", "environment_excitation"):
        n = 0
        for r in getattr(spec, key):
            node = dg.nodes.get(r.block)
            if node is None:
                out.append(
                    Problem("transparency", f"transparency '{key}': no block '{r.block}'", loc)
                )
                continue
            if r.port not in node.out_sizes:
                out.append(
                    Problem(
                        "transparency",
                        f"transparency '{key}': {r} is not an output (block '{r.block}' outputs: "
                        f"{', '.join(node.out_sizes) or 'none'})",
                        loc,
                    )
                )
                continue
            size = node.out_sizes[r.port]
            if r.start is not None and r.stop > size:
                out.append(
                    Problem(
                        "transparency",
                        f"transparency '{key}': {r}: '{r.port}' has {size} element(s)",
                        loc,
                    )
                )
                continue
            n += len(r.indices(size))
        sizes[key] = n
    if not out:
        want = sizes["f_h"]
        for key in ("excitation", "v_m", "f_e", "v_s"):
            if sizes[key] != want:
                out.append(
                    Problem(
                        "transparency",
                        f"transparency: '{key}' has {sizes[key]} element(s), f_h {want}: the "
                        "two-port's signals have one element per joint",
                        loc,
                    )
                )
        env = sizes["environment_excitation"]
        if env and env != want:
            out.append(
                Problem(
                    "transparency",
                    f"transparency: 'environment_excitation' has {env} element(s), f_h {want}",
                    loc,
                )
            )
    for name, given in spec.initial.items():
        node = dg.nodes.get(name)
        if node is None or not node.block.has_state or isinstance(node.block, ExternalStateBlock):
            out.append(
                Problem(
                    "transparency",
                    f"transparency 'initial': '{name}' is not a block with states",
                    loc,
                )
            )
            continue
        known = {st.name for st in node.block.states}
        unknown = [k for k in given if k not in known]
        if unknown:
            out.append(
                Problem(
                    "transparency",
                    f"transparency 'initial': block '{name}' has no state "
                    f"{', '.join(map(repr, unknown))}; states: {', '.join(sorted(known))}",
                    loc,
                )
            )
            continue
        try:
            x = node.block.initial_state(node.params, {**dg.scenario.blocks[name].initial, **given})
        except (ValueError, TypeError) as e:
            out.append(Problem("transparency", f"transparency 'initial': block '{name}': {e}", loc))
            continue
        if not all(isinstance(v, float | int) and math.isfinite(v) for v in x):
            out.append(
                Problem(
                    "transparency",
                    f"transparency 'initial': block '{name}': the states must be finite numbers",
                    loc,
                )
            )
    return out


def spec_of(dg: Diagram) -> TransparencySpec:
    spec = dg.scenario.transparency
    if spec is None:
        raise LinearizationError(
            f"{dg.scenario.file}: no 'transparency:' section (the signals f_h, v_m, f_e, v_s "
            "and the excitation; see scenarios/architectures/base.yaml)"
        )
    return spec


def analyse(dg: Diagram, name: str = "", band: tuple[float, float] | None = None) -> Transparency:
    """Z_t, Z_e (and H) of ``dg`` from its linearization, with the metrics over the band."""
    spec = spec_of(dg)
    f0, f1 = band or spec.band
    freqs = np.logspace(math.log10(f0), math.log10(f1), spec.points)
    sig = {k: _names(dg, getattr(spec, k)) for k in ("excitation", "f_h", "v_m", "f_e", "v_s")}
    n = len(sig["f_h"])
    if not all(len(sig[k]) == n for k in ("excitation", "v_m", "f_e", "v_s")):
        sizes = ", ".join(f"{k} {len(v)}" for k, v in sig.items())
        raise LinearizationError(f"transparency: the signals differ in size ({sizes})")
    env = _names(dg, spec.environment_excitation)
    if env and len(env) != n:
        raise LinearizationError(f"transparency: environment_excitation has {len(env)} elements")
    lin = linearize(
        dg,
        sig["excitation"] + env,
        sig["f_h"] + sig["v_m"] + sig["f_e"] + sig["v_s"],
        t=spec.at,
        initial=spec.initial,
        delay_model=spec.delay_model,
    )
    G = np.moveaxis(lin.frequency_response(freqs), 2, 0)  # (freqs, 4n, inputs)
    Gfh, Gvm, Gfe, Gvs = (G[:, k * n : (k + 1) * n, :] for k in range(4))
    op = slice(0, n)

    def ratio(num: np.ndarray, den: np.ndarray, what: str) -> np.ndarray:
        try:
            return num @ np.linalg.inv(den)
        except np.linalg.LinAlgError:
            raise LinearizationError(
                f"transparency: {what} is undefined here: the excitation does not move "
                "that side (is the teleoperator connected?)"
            ) from None

    Zt = ratio(Gfh[:, :, op], Gvm[:, :, op], "Z_t = f_h / v_m")
    Ze = ratio(Gfe[:, :, op], Gvs[:, :, op], "Z_e = f_e / v_s")
    ze_diag = np.abs(diagonal(Ze))
    if not np.all(np.isfinite(ze_diag)) or np.any(ze_diag <= 1e-12 * max(1.0, ze_diag.max())):
        raise LinearizationError(
            "transparency: Z_e is zero at the operating point (free motion: no environment "
            "to compare with); put the operating point in contact (transparency.initial)"
        )
    H = None
    if env:
        top = np.concatenate([Gfh, Gvs], axis=1)  # [f_h; v_s]
        bottom = np.concatenate([Gvm, Gfe], axis=1)  # [v_m; f_e]
        H = ratio(top, bottom, "the hybrid matrix")
    res = Transparency(name or dg.scenario.file, freqs, Zt, Ze, H, notes=list(lin.notes))
    res.llewellyn_signs = spec.llewellyn_signs
    res.metrics = metrics_of(diagonal(Zt), diagonal(Ze))
    if H is not None:
        res.twoport = twoport.summary(freqs, H, signs=spec.llewellyn_signs)
    return res


def without_model(dg: Diagram, name: str, reason: str) -> Transparency:
    """A result with no model (refused with ``reason``), for the estimates from runs."""
    n = len(_names(dg, spec_of(dg).f_h))
    empty = np.zeros((0, n, n), complex)
    return Transparency(name, np.zeros(0), empty, empty.copy(), notes=[f"no model: {reason}"])


def json_of(r: Transparency) -> dict:
    """``transparency.json``'s entry: the metrics, the two-port's summary, the notes, and per
    frequency the two-port's columns per joint and the full 2n x 2n passivity eigenvalue
    (model: ``twoport``; from runs: ``twoport_run``, with the coherences)."""
    out: dict = dict(r.metrics)
    out["summary"] = dict(r.twoport)
    out["notes"] = list(r.notes)

    def columns(freqs: np.ndarray, H: np.ndarray) -> dict:
        n = H.shape[1] // 2
        per = [twoport.columns(H, i, r.llewellyn_signs) for i in range(n)]
        return {
            "freq_hz": freqs.tolist(),
            **{c: [np.asarray(p[c], float).tolist() for p in per] for c in twoport.COLUMNS},
            "passivity_min_eig_full": twoport.passivity_min_eig(H).tolist(),
        }

    if r.H is not None:
        out["twoport"] = columns(r.freqs, r.H)
    if r.run_h is not None:
        est = r.run_h
        out["twoport_run"] = {
            **columns(est.freqs, est.H),
            "coherence": est.coh.T.tolist(),
            "kept": est.kept.astype(int).tolist(),
        }
    return out


def metrics_of(
    zt: np.ndarray, ze: np.ndarray, prefix: str = "", notes: list[str] | None = None
) -> dict[str, float]:
    """RMS of log10|Z_t/Z_e| and of the phase difference (degrees), per joint, from the
    diagonals ``zt``, ``ze`` (shape: frequencies, n), over the frequencies where both are
    finite and non-zero. A joint with no such frequency has no metric (absent, not NaN), and
    ``notes`` says why."""
    out: dict[str, float] = {}
    n = zt.shape[1]
    for i in range(n):
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = zt[:, i] / ze[:, i]
            lg = np.log10(np.abs(ratio))
        ph = np.degrees(np.angle(ratio))
        suffix = "" if n == 1 else f"[{i}]"
        ok = np.isfinite(lg) & np.isfinite(ph)
        if not ok.any():
            if notes is not None:
                why = (
                    "no frequency of the band kept: the excitation's power and its coherence "
                    f"with v_m (>= {MIN_COHERENCE:g}) are too low everywhere in the window "
                    "(an unstable, saturating or unexcited run?)"
                    if not len(lg)
                    else "Z_t or Z_e is zero or not finite at every frequency"
                )
                notes.append(f"{prefix}transparency_*{suffix}: not computed: {why}")
            continue
        lg, ph = lg[ok], ph[ok]
        out[f"{prefix}transparency_log10_rms{suffix}"] = float(np.sqrt(np.mean(lg * lg)))
        out[f"{prefix}transparency_phase_rms_deg{suffix}"] = float(np.sqrt(np.mean(ph * ph)))
    return out


def diagonal(Z: np.ndarray) -> np.ndarray:
    """The diagonals of (frequencies, n, n) matrices, shape (frequencies, n)."""
    return np.diagonal(Z, axis1=1, axis2=2)


def agreement(res: Transparency) -> dict[str, float]:
    """How far the estimate from a run is from the model: the RMS of log10|Z_t,run /
    Z_t,model| and of the phase difference (degrees), at the estimate's frequencies."""
    assert res.estimate is not None
    ef, ezt, _ = res.estimate
    out: dict[str, float] = {}
    n = ezt.shape[1]
    model = diagonal(res.Zt)
    for i in range(n):
        if not len(ef):
            continue
        re = np.interp(ef, res.freqs, model[:, i].real)
        im = np.interp(ef, res.freqs, model[:, i].imag)
        ratio = ezt[:, i] / (re + 1j * im)
        lg = np.log10(np.abs(ratio))
        ph = np.degrees(np.angle(ratio))
        suffix = "" if n == 1 else f"[{i}]"
        out[f"run_vs_model_log10_rms{suffix}"] = float(np.sqrt(np.mean(lg * lg)))
        out[f"run_vs_model_phase_rms_deg{suffix}"] = float(np.sqrt(np.mean(ph * ph)))
    return out


def read_window(
    dg: Diagram, run_dir: Path, keys, notes: list[str] | None = None
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(time, {key: (samples, n)}) of the spec's signals from ``run_dir``/signals.csv, within
    the spec's window. A run that ends inside the window is estimated on the part it has, with
    a note in ``notes``; one with fewer than 64 samples there is refused, naming the window and
    the run's time span."""
    spec = spec_of(dg)
    path = Path(run_dir) / "signals.csv"
    try:
        with open(path, encoding="utf-8") as f:
            header = f.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as e:
        raise LinearizationError(f"cannot read {path}: {e}") from None
    col = {c: i for i, c in enumerate(header)}
    sig = {k: _names(dg, getattr(spec, k)) for k in keys}
    missing = [s for names in sig.values() for s in names if s not in col]
    if missing:
        raise LinearizationError(
            f"{path}: the run did not record {', '.join(missing)} (add them to record:)"
        )
    t = data[:, 0]
    span = f"{t[0]:g} to {t[-1]:g} s" if len(t) else "no samples"
    if spec.window is not None:
        w0, w1 = spec.window
        keep = (t >= w0) & (t <= w1)
        data, t = data[keep], t[keep]
        where = f"the window [{w0:g}, {w1:g}] s (transparency.window; the run spans {span})"
        if len(t) >= 64 and notes is not None and (t[-1] < w1 - 1e-9 or t[0] > w0 + 1e-9):
            notes.append(
                f"{run_dir}: the run ends inside {where}: estimated on [{t[0]:g}, {t[-1]:g}] s "
                "only (coarser frequency resolution; a longer run, or a narrower window)"
            )
    else:
        where = f"the run ({span})"
    if len(t) < 64:
        raise LinearizationError(
            f"{path}: too few samples in {where} for a spectrum: {len(t)}, at least 64 needed "
            "(a longer run, or a transparency.window within it)"
        )
    return t, {k: data[:, [col[s] for s in names]] for k, names in sig.items()}


def estimate_from_run(
    dg: Diagram,
    run_dir: Path,
    band: tuple[float, float] | None = None,
    notes: list[str] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(freqs, Z_t diagonal, Z_e diagonal) estimated from ``run_dir``'s ``signals.csv`` by
    Welch cross-spectra with the excitation, within the band and the spec's time window."""
    from scipy.signal import coherence, csd, welch

    spec = spec_of(dg)
    t, sig = read_window(dg, run_dir, ("excitation", "f_h", "v_m", "f_e", "v_s"), notes)
    fs = 1.0 / float(np.median(np.diff(t)))
    nper = min(len(t), max(256, 2 ** int(math.log2(len(t) / 8))))
    f0, f1 = band or spec.band
    n = sig["f_h"].shape[1]
    zt, ze = [], []
    freqs = None
    sel = None
    for i in range(n):
        e = sig["excitation"][:, i]
        spectra = {}
        for k in ("f_h", "v_m", "f_e", "v_s"):
            freqs, s = csd(e, sig[k][:, i], fs=fs, nperseg=nper)
            spectra[k] = s
        # only where the excitation has power (a chirp: the frequencies it swept within the
        # window; a noise-free run has coherence 1 wherever anything moves) and drives v_m
        _, coh = coherence(e, sig["v_m"][:, i], fs=fs, nperseg=nper)
        _, pee = welch(e, fs=fs, nperseg=nper)
        inband = (freqs >= f0) & (freqs <= f1)
        strong = pee >= MIN_EXCITATION * (pee[inband].max() if inband.any() else 0.0)
        ok = inband & strong & (coh >= MIN_COHERENCE)
        sel = ok if sel is None else sel & ok
        with np.errstate(divide="ignore", invalid="ignore"):
            zt.append(spectra["f_h"] / spectra["v_m"])
            ze.append(spectra["f_e"] / spectra["v_s"])
    assert freqs is not None and sel is not None
    return freqs[sel], np.array(zt).T[sel], np.array(ze).T[sel]


def pair(z: complex) -> list[str]:
    """``|z|`` and its phase (deg), as the CSVs write them."""
    return [repr(float(abs(z))), repr(float(np.degrees(np.angle(z))))]


def twoport_cells(H: np.ndarray, i: int, signs: str = "two_port") -> list[list[str]]:
    """Joint ``i``'s h entries (abs, deg) and the two-port's columns
    (:data:`cosim.analysis.twoport.COLUMNS`), per frequency of ``H``."""
    n = H.shape[1] // 2
    cols = twoport.columns(H, i, signs)
    rows = []
    for k in range(H.shape[0]):
        row: list[str] = []
        for a, b in ((i, i), (i, n + i), (n + i, i), (n + i, n + i)):
            row += pair(H[k, a, b])
        for c in twoport.COLUMNS:
            v = cols[c][k]
            row.append(str(int(v)) if c in ("re_h11_ok", "re_h22_ok", "absolutely_stable")
                       else repr(float(v)))  # fmt: skip
        rows.append(row)
    return rows


H_HEAD = [f"{w}_h{a}{b}" for a in (1, 2) for b in (1, 2) for w in ("abs", "deg")]


def write_table(results: list[Transparency], path: Path) -> None:
    """One CSV in long form, a row per scenario, joint and frequency: |Z_t|, phase Z_t (deg),
    |Z_e|, phase Z_e, and, where the hybrid matrix is known, |h11|, phase h11 ... h22 of that
    joint's two-port and its stability and passivity columns (:mod:`cosim.analysis.twoport`;
    blank otherwise), so scenarios of different sizes share one header."""
    from cosim.results.rundir import write_atomic

    head = ["scenario", "joint", "freq_hz", "abs_Zt", "deg_Zt", "abs_Ze", "deg_Ze"]
    head += H_HEAD + list(twoport.COLUMNS)
    lines = [",".join(head)]
    blank = [""] * (len(H_HEAD) + len(twoport.COLUMNS))
    for r in results:
        n = r.Zt.shape[1]
        for i in range(n):
            cells = twoport_cells(r.H, i, r.llewellyn_signs) if r.H is not None else None
            for k, f in enumerate(r.freqs):
                row = [r.name, str(i), repr(float(f)), *pair(r.Zt[k, i, i]), *pair(r.Ze[k, i, i])]
                row += cells[k] if cells is not None else blank
                lines.append(",".join(row))
    write_atomic(path, "\n".join(lines) + "\n")


def plot(results: list[Transparency], path: Path) -> None:
    """|Z_t| and its phase over frequency for every scenario (lines), their estimates from runs
    (markers) and Z_e (dashed), on one figure per joint pair of panels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cosim.results.rundir import write_png

    n = max(r.Zt.shape[1] for r in results)
    fig, axes = plt.subplots(2, n, figsize=(6.5 * n, 6.0), squeeze=False, sharex=True)
    for i in range(n):
        mag, ph = axes[0][i], axes[1][i]
        drawn_ze: list[np.ndarray] = []
        for r in results:
            if i >= r.Zt.shape[1]:
                continue
            model = len(r.freqs) > 0  # a scenario the model refused: its estimate alone
            (line,) = mag.loglog(r.freqs, np.abs(r.Zt[:, i, i]),
                                 label=f"Z_t {r.name}" if model else None)  # fmt: skip
            ph.semilogx(r.freqs, np.degrees(np.angle(r.Zt[:, i, i])), color=line.get_color())
            if r.estimate is not None:
                ef, ezt, _ = r.estimate
                mag.loglog(ef, np.abs(ezt[:, i]), "o", ms=3, color=line.get_color(), alpha=0.6,
                           label=f"Z_t {r.name} (from the run)")  # fmt: skip
                ph.semilogx(ef, np.degrees(np.angle(ezt[:, i])), "o", ms=3,
                            color=line.get_color(), alpha=0.6)  # fmt: skip
            ze = r.Ze[:, i, i]
            if model and not any(len(z) == len(ze) and np.allclose(z, ze) for z in drawn_ze):
                drawn_ze.append(ze)
                mag.loglog(r.freqs, np.abs(ze), "k--", lw=1.4, zorder=5, label=f"Z_e {r.name}")
                ph.semilogx(r.freqs, np.degrees(np.angle(ze)), "k--", lw=1.4, zorder=5)
        joint = "" if n == 1 else f" [{i}]"
        mag.set_title(f"transmitted impedance Z_t = f_h / v_m{joint}")
        mag.set_ylabel("|Z| (N s/m)")
        ph.set_ylabel("phase (deg)")
        ph.set_xlabel("frequency (Hz)")
        for ax in (mag, ph):
            ax.grid(True, which="both", alpha=0.3)
        mag.legend(fontsize=7)
    fig.tight_layout()
    write_png(fig, path)
