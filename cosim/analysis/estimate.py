"""The two-port estimated from simulated runs, with no linear model: for delayed, sampled and
nonlinear scenarios as for linear ones.

**Two experiments.** The hybrid matrix ``[f_h; v_s] = H [v_m; f_e]`` has two inputs; one
excitation moves them together (``v_m`` and ``f_e`` fully coherent), so ``H`` needs two
experiments with independent excitations: the scenario as it is, excited at the operator
(its ``excitation``, e.g. the base's chirp force), and the same scenario excited at the
environment (its ``environment_excitation`` made a chirp of the operator's sweep, the
operator's excitation held at its offset): :func:`experiments` gives both scenarios.

**H1 estimator** (Bendat and Piersol, *Random data*, ch. 7: multiple inputs). With the
cross-spectral matrices (Welch: Hann windows, 50 % overlap, as ``scipy.signal.csd``; segments
of a quarter of the window, ``SEGMENTS``: a chirp excites each frequency once, and shorter
segments bias the estimate near the closed loop's resonances by leakage:
tests/cosim/test_estimate.py) of the
inputs ``x = [v_m; f_e]`` and outputs ``y = [f_h; v_s]`` summed over the experiments (which
is what two uncorrelated excitations applied together give),

    S_xx = sum_e S_xx^(e),  S_yx = sum_e S_yx^(e),   H1 = S_yx S_xx^-1,

and the multiple coherence of each output with both inputs,

    gamma_i^2 = (S_yx S_xx^-1 S_xy)_ii / S_yy,ii     (1: y_i is a linear function of x)

reported per frequency (``coh_f_h``, ``coh_v_s``). Frequencies where either excitation has
less than ``MIN_EXCITATION`` of its largest power density in the band, or a coherence is
below ``MIN_COHERENCE``, are marked not kept (``kept`` 0). A time-varying or nonlinear
teleoperator (a passivity controller, a wall left and hit again) lowers the coherence: the
estimate is then the best linear fit, the coherence says how good. One joint (n = 1): the
CSV's two-port; several joints use the same experiments per joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.analysis.linearize import LinearizationError
from cosim.engine.diagram import Diagram
from cosim.engine.spec import Scenario
from cosim.errors import CosimError
from cosim.scenario.loader import parse
from cosim.scenario.yamlio import copy_node, ymap

MIN_COHERENCE = 0.97
MIN_EXCITATION = 0.1
SEGMENTS = 4  # Welch segments: the window / SEGMENTS, rounded down to a power of 2 samples
CHIRP_KEYS = ("f0", "f1", "duration", "amplitude")


@dataclass
class RunH:
    """H estimated from two runs: ``freqs`` (Hz, the band's Welch bins), ``H`` (frequencies,
    2, 2) per joint stacked as (frequencies, 2n, 2n) with no cross-joint terms, the multiple
    coherences ``coh`` (frequencies, 2n: f_h then v_s per joint) and ``kept`` (frequencies)."""

    freqs: np.ndarray
    H: np.ndarray
    coh: np.ndarray
    kept: np.ndarray


def _block_of(sc: Scenario, refs, what: str) -> list[str]:
    names = []
    for r in refs:
        if r.block not in sc.blocks:
            raise LinearizationError(f"transparency '{what}': no block '{r.block}'")
        names.append(r.block)
    return list(dict.fromkeys(names))


def experiments(sc: Scenario, amplitude: float | None = None) -> tuple[Scenario, Scenario]:
    """The operator-excited experiment (``sc`` itself) and the environment-excited one: each
    ``environment_excitation`` block made a ``chirp`` with the operator excitation's sweep
    (``f0``, ``f1``, ``duration``; ``amplitude``, N, default the operator's), each
    ``excitation`` block a ``constant`` at its ``offset`` (0 if it has none)."""
    spec = sc.transparency
    if spec is None or not spec.environment_excitation:
        raise LinearizationError(
            f"{sc.path}: the estimate of H needs transparency.environment_excitation (a signal "
            "where the environment side can be excited)"
        )
    exc = _block_of(sc, spec.excitation, "excitation")
    env = _block_of(sc, spec.environment_excitation, "environment_excitation")
    src = sc.blocks[exc[0]]
    if src.type != "chirp":
        raise LinearizationError(
            f"transparency 'excitation': block '{exc[0]}' is a {src.type}; the environment's "
            "excitation copies the operator's chirp: make it a chirp"
        )
    sweep = {k: src.params[k] for k in CHIRP_KEYS if k in src.params}
    if amplitude is not None:
        sweep["amplitude"] = float(amplitude)
    raw = copy_node(sc.raw)
    blocks = copy_node(raw["blocks"])
    raw["blocks"] = blocks
    for name in env:
        b = sc.blocks[name]
        n = len(b.params["value"]) if isinstance(b.params.get("value"), list) else 1
        blocks[name] = ymap({"type": "chirp", "params": ymap({"n": n, **sweep}, b.loc)}, b.loc)
    for name in exc:
        b = sc.blocks[name]
        n = int(b.params.get("n", 1))
        offset = float(b.params.get("offset", 0.0))
        value = offset if n == 1 else [offset] * n
        blocks[name] = ymap({"type": "constant", "params": ymap({"value": value}, b.loc)}, b.loc)
    return sc, parse(raw, sc.path)


def plain_tree(v):
    """A scenario tree as plain dicts and lists (the file positions dropped), as
    ``scenario.resolved.yaml`` holds it."""
    if isinstance(v, dict):
        return {str(k): plain_tree(x) for k, x in v.items()}
    if isinstance(v, list):
        return [plain_tree(x) for x in v]
    return v


def _first_difference(a, b, at: str = "") -> str | None:
    """The first key (dotted) where two plain YAML trees differ, None where they are equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                return f"{at}{k}"
            d = _first_difference(a[k], b[k], f"{at}{k}.")
            if d is not None:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            d = _first_difference(x, y, f"{at}{i}.")
            if d is not None:
                return d
        return None
    return None if a == b else at.rstrip(".") or "(the whole scenario)"


#: keys of a run's scenario that may differ from the scenario analysed (besides the excitation
#: blocks): what is written and how long it runs, not what the teleoperator is
FREE_KEYS = ("description", "record", "plots", "metrics", "transparency", "solver.stop",
             "solver.engine")  # fmt: skip


def check_run(sc: Scenario, dg: Diagram, run_dir: Path, side: str) -> None:
    """Refuse ``run_dir`` as the experiment excited at ``side`` ('operator' or 'environment')
    of the scenario ``sc`` as analysed (its ``--set`` applied): its ``scenario.resolved.yaml``
    must equal ``sc`` in everything but the excitation blocks (``transparency.excitation`` and
    ``environment_excitation``) and :data:`FREE_KEYS` (the first differing key is named), and
    the side's excitation signal must move within the window (a run excited at the other
    side, or not at all, is refused)."""
    import yaml

    from cosim.analysis import transparency as tr
    from cosim.scenario.yamlio import load_yaml_file

    opt = "--from-run" if side == "operator" else "--from-env-run"
    spec = tr.spec_of(dg)
    try:
        ran = plain_tree(load_yaml_file(Path(run_dir) / "scenario.resolved.yaml"))
    except (OSError, CosimError) as e:  # a missing or unreadable file
        raise LinearizationError(
            f"{opt} {run_dir}: cannot read its scenario.resolved.yaml ({e}): give the --out "
            "folder of `cosim run`"
        ) from None
    here = yaml.safe_load(yaml.safe_dump(plain_tree(sc.raw), sort_keys=False))
    free = {r.block for r in spec.excitation + spec.environment_excitation}
    for tree in (ran, here):
        if isinstance(tree, dict):
            for key in FREE_KEYS:
                head, _, tail = key.partition(".")
                node = tree.get(head) if tail else tree
                if isinstance(node, dict):
                    node.pop(tail or head, None)
            for name in free:
                if isinstance(tree.get("blocks"), dict):
                    tree["blocks"].pop(name, None)
    diff = _first_difference(here, ran)
    if diff is not None:
        raise LinearizationError(
            f"{opt} {run_dir}: the run's scenario differs from {sc.path} as analysed (with its "
            f"--set) at '{diff}': an estimate from it would be of another teleoperator; rerun "
            "it with the same scenario and --set (only the excitation blocks, record, plots, "
            "metrics and solver.stop may differ)"
        )
    key = "excitation" if side == "operator" else "environment_excitation"
    _, sig = tr.read_window(dg, run_dir, (key,))
    x = sig[key]
    moves = np.ptp(x, axis=0) > 1e-9 * (1.0 + np.max(np.abs(x), axis=0))
    if not moves.all():
        other = "the environment" if side == "operator" else "the operator"
        raise LinearizationError(
            f"{opt} {run_dir}: the run does not excite the {side} side: its {key} "
            f"({', '.join(str(r) for r in getattr(spec, key))}) is constant in the window; is "
            f"it the run excited at {other} (swapped), or unexcited? (--simulate runs both)"
        )


def estimate_h(
    dg_op: Diagram,
    run_op: Path,
    dg_env: Diagram,
    run_env: Path,
    band: tuple[float, float] | None = None,
    segments: int = SEGMENTS,
    notes: list[str] | None = None,
) -> RunH:
    """H1 from the operator-excited run ``run_op`` (of ``dg_op``) and the environment-excited
    ``run_env`` (of ``dg_env``), within the band (default the spec's) and window."""
    from scipy.signal import csd, welch

    from cosim.analysis.transparency import spec_of

    keys = ("f_h", "v_m", "f_e", "v_s")
    spec = spec_of(dg_op)
    f0, f1 = band or spec.band
    from cosim.analysis.transparency import read_window

    t1, s1 = read_window(dg_op, run_op, ("excitation", *keys), notes)
    t2, s2 = read_window(dg_env, run_env, ("environment_excitation", *keys), notes)
    n_samples = min(len(t1), len(t2))
    fs = 1.0 / float(np.median(np.diff(t1)))
    fs2 = 1.0 / float(np.median(np.diff(t2)))
    if not math.isclose(fs, fs2, rel_tol=1e-9):
        raise LinearizationError(f"the two runs are sampled differently ({fs:g}, {fs2:g} Hz)")
    nper = min(n_samples, max(256, 2 ** int(math.log2(n_samples / segments))))
    n = s1["f_h"].shape[1]
    Hs, cohs, keeps, freqs = [], [], None, None
    for i in range(n):
        Sxx = Syx = Syy = 0.0
        strong = None
        for sig, ref in ((s1, "excitation"), (s2, "environment_excitation")):
            x = [sig["v_m"][:, i], sig["f_e"][:, i]]
            y = [sig["f_h"][:, i], sig["v_s"][:, i]]

            def S(a, b):
                return csd(a, b, fs=fs, nperseg=nper)[1]  # E[conj(A) B]

            # S_xx[a, b] = E[x_a conj(x_b)] = csd(x_b, x_a)
            Sxx = Sxx + np.array([[S(xb, xa) for xb in x] for xa in x])
            Syx = Syx + np.array([[S(xb, ya) for xb in x] for ya in y])
            Syy = Syy + np.array([S(ya, ya).real for ya in y])
            freqs, pee = welch(sig[ref][:, i], fs=fs, nperseg=nper)
            inband = (freqs >= f0) & (freqs <= f1)
            ok = pee >= MIN_EXCITATION * (pee[inband].max() if inband.any() else 0.0)
            strong = ok if strong is None else strong & ok
        Sxx = np.moveaxis(Sxx, 2, 0)  # (freqs, 2, 2)
        Syx = np.moveaxis(Syx, 2, 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            H = Syx @ np.linalg.pinv(Sxx)
            fit = np.einsum("fij,fjk,fik->fi", Syx, np.linalg.pinv(Sxx), np.conj(Syx)).real
            coh = fit / Syy.T
        sel = (freqs >= f0) & (freqs <= f1)
        Hs.append(H[sel])
        cohs.append(coh[sel])
        ok = strong[sel] & np.all(coh[sel] >= MIN_COHERENCE, axis=1)
        keeps = ok if keeps is None else keeps & ok
    assert freqs is not None and keeps is not None
    fsel = freqs[(freqs >= f0) & (freqs <= f1)]
    big = np.zeros((len(fsel), 2 * n, 2 * n), complex)
    coh = np.zeros((len(fsel), 2 * n))
    for i in range(n):
        idx = [i, n + i]
        big[:, idx[0], idx[0]], big[:, idx[0], idx[1]] = Hs[i][:, 0, 0], Hs[i][:, 0, 1]
        big[:, idx[1], idx[0]], big[:, idx[1], idx[1]] = Hs[i][:, 1, 0], Hs[i][:, 1, 1]
        coh[:, idx] = cohs[i]
    return RunH(fsel, big, coh, keeps)


def write_table(
    rows: list[tuple[str, RunH]], path: Path, signs: dict[str, str] | None = None
) -> None:
    """``transparency_run.csv``: per scenario, joint and Welch frequency in the band, the
    estimated h (abs, deg), the two-port's columns (:mod:`cosim.analysis.twoport`), the
    multiple coherences ``coh_f_h``, ``coh_v_s`` and ``kept`` (1: excitation and coherence
    high enough; the summary uses these only)."""
    from cosim.analysis.transparency import H_HEAD, twoport_cells
    from cosim.analysis.twoport import COLUMNS
    from cosim.results.rundir import write_atomic

    head = ["scenario", "joint", "freq_hz", *H_HEAD, *COLUMNS, "coh_f_h", "coh_v_s", "kept"]
    lines = [",".join(head)]
    for name, est in rows:
        n = est.H.shape[1] // 2
        for i in range(n):
            sg = (signs or {}).get(name, "two_port")
            cells = twoport_cells(est.H, i, sg) if len(est.freqs) else []
            for k, f in enumerate(est.freqs):
                coh = [repr(float(est.coh[k, i])), repr(float(est.coh[k, n + i]))]
                lines.append(
                    ",".join([name, str(i), repr(float(f)), *cells[k], *coh, str(int(est.kept[k]))])
                )
    write_atomic(path, "\n".join(lines) + "\n")
