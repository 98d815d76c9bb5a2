"""A scenario's stability and passivity along its parameters: the boundaries of ``cosim
stability`` and the Z-width region (Colgate and Brown 1994) of the environments it renders.

**The model.** The diagram is linearized about its transparency section's operating point
(``transparency.at`` and ``initial``; without a section, the blocks' initial states at the
solver's start), delayed channels cut (:mod:`cosim.analysis.linearize`). ``delay_model``:
``sampled`` (the default) decides stability on the engine's own step map
(:func:`cosim.analysis.stability.sampled_verdict`: RK4 of h with the blocks' substeps, the
channels as shift registers: what a run computes), and the held continuous model's verdict
(``zoh``) is kept beside it (:attr:`Point.continuous`), so that a boundary of the step map can
be told from one of the loop (:func:`reading`: at a stiff wall the step map loses stability
where the continuous loop does not, a limit of h); ``zoh`` each channel's ``exp(-sT)`` times
its packet hold ``(1 - exp(-s h)) / (s h)`` (a packet sampled at ``t_k`` is held over the
step: about h/2 more delay; on the 20 ms DFR with an undamped wall it moves the stiffness
boundary by 11 %, and the runs follow it, tests/cosim/test_stability_runs.py); ``exact`` the
continuous delay alone. The passivity tests use the held model under ``sampled`` too. The step
map is the monolithic coupling's, with whole-step delays and packets every step; elsewhere
:class:`~cosim.analysis.stability.NoStepMap` says why (``cosim stability`` then falls back to
``zoh`` and says so).

**Passivity.** Two notions, both over the transparency band's frequency grid:

* ``port`` (the passivity boundary): what the operator couples to, the master's port with the
  environment attached, ``Z_t = f_h / v_m``, is passive where the closed loop is stable and
  the Hermitian part of ``Z_t(jw)`` has no negative eigenvalue (``Re Z_t >= 0`` for one joint)
  anywhere in the band. This depends on the environment, so it moves with ``wall.k`` and gives
  the Z-width's passive region.
* ``two-port``: the teleoperator alone, ``[f_h; v_s] = H [v_m; f_e]``, passive where the
  smallest eigenvalue of the Hermitian part of ``diag(1, -1) H`` (the power into it being
  ``v_m f_h - v_s f_e``) is ``>= 0`` over the band, H from
  :func:`cosim.analysis.transparency.analyse`. H does not depend on the terminations (the
  hand, the wall): along an environment parameter it is passive everywhere or nowhere.

A value below ``-PASSIVITY_TOL (1 + max |entry|)`` counts as negative (rounding of a lossless
two-port is not activity).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim.analysis.linearize import LinearizationError, linearize
from cosim.analysis.stability import (
    DelayLoop,
    NoStepMap,
    StabilityError,
    Verdict,
    sampled_verdict,
    search,
    verdict,
)
from cosim.engine.block import ContinuousBlock
from cosim.engine.diagram import Diagram

PASSIVITY_TOL = 1e-9
DELAY_MODELS = ("exact", "zoh", "sampled")


def operating_point(dg: Diagram) -> tuple[float | None, dict]:
    """(t, initial) of the linearization: the transparency section's, else the start."""
    spec = dg.scenario.transparency
    if spec is None:
        return None, {}
    return spec.at, dict(spec.initial)


def _signals(dg: Diagram) -> tuple[list[str], list[str], int]:
    """(inputs, outputs, n): the transparency signals where the scenario has them (the
    excitations; f_h, v_m, f_e, v_s), then every output of every continuous block with states,
    so that a sampled block in any loop is refused, not dropped."""
    spec = dg.scenario.transparency
    ins: list[str] = []
    outs: list[str] = []
    n = 0
    if spec is not None:
        ins = [str(r) for r in spec.excitation + spec.environment_excitation]
        for key in ("f_h", "v_m", "f_e", "v_s"):
            outs += [str(r) for r in getattr(spec, key)]
        n = sum(len(dg.signal_names(r)) for r in spec.f_h)
    for name, node in dg.nodes.items():
        if node.block.has_state and isinstance(node.block, ContinuousBlock):
            outs += [f"{name}.{p}" for p in node.out_sizes]
    return ins, outs, n


@dataclass
class Point:
    """Stability and passivity at one parameter set."""

    verdict: Verdict
    #: with ``delay_model: sampled``: the held continuous model's verdict beside it (zoh),
    #: decided when first asked for (:attr:`continuous_stable`; a Z-width grid does not ask)
    continuous: Verdict | None = None
    port_min_eig: float | None = None  # min over the band of eig Herm(Z_t), N s/m
    port_first_hz: float | None = None  # the first frequency where it is negative
    twoport_min_eig: float | None = None
    twoport_first_hz: float | None = None
    notes: list[str] = field(default_factory=list)
    pending: tuple | None = field(default=None, repr=False)  # (loop, sigma) for continuous

    @property
    def stable(self) -> bool | None:
        return self.verdict.stable

    @property
    def continuous_stable(self) -> bool | None:
        """The continuous-time loop's verdict (the held model): the model's own where it is
        continuous already."""
        if self.continuous is None and self.pending is not None:
            self.continuous = verdict(*self.pending)
            self.pending = None
        return self.verdict.stable if self.continuous is None else self.continuous.stable

    @property
    def port_passive(self) -> bool | None:
        if self.port_min_eig is None:
            return None
        return bool(self.stable) and self.port_first_hz is None

    @property
    def twoport_passive(self) -> bool | None:
        if self.twoport_min_eig is None:
            return None
        return self.twoport_first_hz is None

    def as_dict(self) -> dict:
        def num(v: float | None) -> float | None:
            return v if v is None or math.isfinite(v) else None

        self.continuous_stable  # noqa: B018 (decided now: the entry has it)
        return {
            **self.verdict.as_dict(),
            **({} if self.continuous is None else {"continuous": self.continuous.as_dict()}),
            "port_passive": self.port_passive,
            "port_min_eig": num(self.port_min_eig),
            "port_first_negative_hz": self.port_first_hz,
            "twoport_passive": self.twoport_passive,
            "twoport_min_eig": num(self.twoport_min_eig),
            "twoport_first_negative_hz": self.twoport_first_hz,
            "notes": self.notes,
        }


def _min_eig(M: np.ndarray, freqs: np.ndarray) -> tuple[float, float | None]:
    """min over frequency of the smallest eigenvalue of (M + M^H)/2, and the first frequency
    where it is below the tolerance (None: never)."""
    herm = (M + np.conj(np.swapaxes(M, 1, 2))) / 2
    eig = np.linalg.eigvalsh(herm)[:, 0]
    tol = PASSIVITY_TOL * (1.0 + float(np.max(np.abs(M))))
    neg = np.nonzero(eig < -tol)[0]
    return float(eig.min()), (float(freqs[neg[0]]) if len(neg) else None)


def evaluate(
    dg: Diagram,
    *,
    delay_model: str = "sampled",
    sigma: float | None = None,
    twoport: bool = True,
) -> Point:
    """Stability (module text) and, where the scenario has a transparency section, the port's
    and (``twoport``, with ``environment_excitation``) the two-port's passivity over its band.
    ``sampled``: the step map's verdict, the held model's beside it (:attr:`Point.continuous`);
    :class:`~cosim.analysis.stability.NoStepMap` where the engine's step map cannot be built
    (the co-simulation coupling, delays not whole steps...)."""
    if delay_model not in DELAY_MODELS:
        raise StabilityError(f"delay model {delay_model!r}: expected exact, zoh or sampled")
    t, initial = operating_point(dg)
    ins, outs, n = _signals(dg)
    held = delay_model != "exact"  # sampled: the frequency responses with the hold
    lin = linearize(dg, ins, outs, t=t, initial=initial, delay_model="zoh" if held else "exact")
    loop = DelayLoop.of(lin, hold=held)
    pending = None
    if delay_model == "sampled":
        if lin.coupling != "monolithic":
            raise NoStepMap(
                f"delay model 'sampled' is the monolithic coupling's step map; this diagram "
                f"runs under '{lin.coupling}' (use zoh)"
            )
        v = sampled_verdict(loop, dg.scenario.solver.step, sigma, lin.substeps)
        pending = (loop, sigma)
    else:
        v = verdict(loop, sigma)
    pt = Point(v, notes=list(getattr(lin, "notes", [])), pending=pending)
    spec = dg.scenario.transparency
    if spec is None or not n:
        return pt
    f0, f1 = spec.band
    freqs = np.logspace(math.log10(f0), math.log10(f1), spec.points)
    G = np.moveaxis(lin.frequency_response(freqs), 2, 0)  # (freqs, outputs, inputs)
    Gfh, Gvm = G[:, 0:n, 0:n], G[:, n : 2 * n, 0:n]
    try:
        Zt = Gfh @ np.linalg.inv(Gvm)
    except np.linalg.LinAlgError:
        pt.notes.append("Z_t undefined: the excitation does not move the master")
    else:
        pt.port_min_eig, pt.port_first_hz = _min_eig(Zt, freqs)
    if twoport and spec.environment_excitation:
        from cosim.analysis.transparency import analyse

        want = "zoh" if held else "exact"
        if getattr(spec, "delay_model", want) != want:
            dg.scenario.transparency = dataclasses.replace(spec, delay_model=want)
        try:
            H = analyse(dg).H
        except LinearizationError as e:  # the two-port alone: stability stands without it
            H = None
            pt.notes.append(f"two-port: {e}")
        if H is not None:
            S = np.diag([1.0] * n + [-1.0] * n)
            pt.twoport_min_eig, pt.twoport_first_hz = _min_eig(S[None] @ H, freqs)
    return pt


def parameter_value(dg: Diagram, param: str) -> float:
    """The current value of ``BLOCK.PARAM`` (a number, or a vector of equal numbers)."""
    block, _, name = param.partition(".")
    if not name or block not in dg.nodes:
        raise StabilityError(
            f"parameter {param!r}: expected BLOCK.PARAM with a block of the diagram "
            f"({', '.join(dg.nodes)})"
        )
    node = dg.nodes[block]
    known = {p.name for p in node.block.params}
    if name not in known:
        raise StabilityError(
            f"parameter {param!r}: block '{block}' ({node.block.type_name}) has no parameter "
            f"'{name}'; parameters: {', '.join(sorted(known))}"
        )
    v = getattr(node.params, name)
    vals = list(v) if isinstance(v, list | tuple) else [v]
    if not vals or any(isinstance(x, bool) or not isinstance(x, int | float) for x in vals):
        raise StabilityError(f"parameter {param!r} = {v!r}: not a number")
    if len(set(vals)) != 1:
        raise StabilityError(
            f"parameter {param!r} = {v!r}: a vector of different values; the search sets "
            "every element to one value"
        )
    return float(vals[0])


class Evaluator:
    """``evaluate`` at parameter values, each built by ``build({param: value})`` (memoized, so
    the stability and passivity searches share the scan). A value the model refuses (the
    linearization's error, e.g. an ill-conditioned algebraic loop at an extreme stiffness) is
    undecided there (``stable: None``, the reason in the note), not the end of the search;
    an error of the scenario itself (a bad ``--set``) is raised. A value where the engine's
    step map cannot be built (``sampled``: a delay that is not a whole number of steps) is
    recorded in :attr:`no_step_map` (value key -> reason): :func:`boundaries` then decides the
    whole search on the held continuous model instead, and says so."""

    def __init__(
        self,
        build: Callable[[dict[str, float]], Diagram],
        *,
        delay_model: str = "sampled",
        sigma: float | None = None,
    ):
        self.build, self.delay_model, self.sigma = build, delay_model, sigma
        self.memo: dict[tuple, Point] = {}
        self.no_step_map: dict[tuple, str] = {}

    def __call__(self, values: dict[str, float], twoport: bool = False) -> Point:
        key = (tuple(sorted(values.items())), twoport)
        pt = self.memo.get(key) or (None if twoport else self.memo.get((key[0], True)))
        if pt is None:
            dg = self.build(values)
            try:
                pt = evaluate(dg, delay_model=self.delay_model, sigma=self.sigma,
                              twoport=twoport)  # fmt: skip
            except (LinearizationError, StabilityError) as e:
                if isinstance(e, NoStepMap):
                    self.no_step_map[key[0]] = str(e)
                pt = Point(Verdict(None, None, "none", 0.0, note=str(e)), notes=[str(e)])
            self.memo[key] = pt
        return pt

    def held(self) -> Evaluator:
        """The same evaluator on the held continuous model (``zoh``)."""
        return Evaluator(self.build, delay_model="zoh", sigma=self.sigma)


def _why(ev: Evaluator, param: str, twoport: bool = False) -> Callable[[float], str]:
    """The reason a value is undecided: the verdict's note, else the point's notes."""

    def why(v: float) -> str:
        pt = ev({param: v}, twoport=twoport)
        return pt.verdict.note or "; ".join(pt.notes) or "the test could not say"

    return why


def boundaries(ev: Evaluator, param: str, lo: float, hi: float, *, direction: str = "up") -> dict:
    """The stability, port-passivity and two-port-passivity boundaries along ``param`` over
    ``[lo, hi]`` (:func:`cosim.analysis.stability.search`), as ``stability.json`` holds them.
    Under ``sampled``, where the step map cannot be built at some value the search meets (a
    delay searched: its bisection's values are not whole steps), the whole search is decided
    on the held continuous model (``zoh``) instead, with ``model_note`` saying at which values
    and why: one model along the search, so that no change is an artefact of two models."""
    st = search(lambda v: ev({param: v}).stable, param, lo, hi, direction=direction,
                reason=_why(ev, param))  # fmt: skip
    model_note = ""
    if ev.delay_model == "sampled" and ev.no_step_map:
        where = sorted(float(dict(k)[param]) for k in ev.no_step_map if param in dict(k))
        first = next(iter(ev.no_step_map.values()))
        model_note = (
            f"the engine's step map cannot be built at {len(where)} value(s) of {param} met "
            f"by the search ({', '.join(f'{v:.6g}' for v in where[:4])}"
            f"{', ...' if len(where) > 4 else ''}: {first}): the whole search is decided on the "
            "held continuous model (zoh) instead"
        )
        ev = ev.held()
        st = search(lambda v: ev({param: v}).stable, param, lo, hi, direction=direction,
                    reason=_why(ev, param))  # fmt: skip
    cont = None
    model = getattr(ev, "delay_model", "zoh")
    if model == "sampled":
        cont = search(lambda v: ev({param: v}).continuous_stable, param, lo, hi,
                      direction=direction, reason=_why(ev, param))  # fmt: skip
    port = search(lambda v: ev({param: v}).port_passive, param, lo, hi, direction=direction,
                  reason=_why(ev, param))  # fmt: skip
    two = search(
        lambda v: ev({param: v}, twoport=True).twoport_passive, param, lo, hi,
        direction=direction, reason=_why(ev, param, twoport=True),
    )  # fmt: skip
    out = {"boundary": st.as_dict(), "passivity_boundary": port.as_dict()}
    out["boundary"]["model"] = model
    if model_note:
        out["boundary"]["model_note"] = model_note
    if cont is not None:
        out["continuous_boundary"] = {"model": "zoh", **cont.as_dict()}
        out["boundary"]["reading"] = reading(ev, param, st, cont)
    out["passivity_boundary"]["criterion"] = (
        "port: the loop stable and eig Herm(Z_t(jw)) >= 0 over the band (Z_t = f_h / v_m, the "
        "environment attached)"
    )
    out["twoport_passivity_boundary"] = two.as_dict()
    out["twoport_passivity_boundary"]["criterion"] = (
        "two-port: eig Herm(diag(1, -1) H(jw)) >= 0 over the band, [f_h; v_s] = H [v_m; f_e]"
    )
    for key, b in (("passivity_boundary", port), ("twoport_passivity_boundary", two)):
        if all(ok is None for _, ok in b.scan) and st.holds != "undecided":
            out[key]["value"] = None
            out[key]["note"] = "not computed: the scenario has no transparency section" + (
                " with environment_excitation" if key.startswith("twoport") else ""
            )
    return out


def reading(ev: Evaluator, param: str, st, cont, agree: float = 0.1) -> str:
    """What the step map's boundary ``st`` is, against the continuous-time one ``cont``: the
    loop's own limit where a loss of stability of the continuous loop lies within ``agree``
    (relative) of it; a limit of the integration step where the continuous loop is stable
    just past it (the step map's instability has no continuous counterpart)."""
    if st.value is None:
        if cont.value is None:
            return "neither the step map nor the continuous-time loop has a boundary in the range"
        return (
            f"the continuous-time loop (delays with the packets' hold) loses stability at "
            f"{cont.value:.6g}, the engine's step map not in the range"
        )
    v = st.value
    losses = [c for c, below, above in cont.changes if below != above]
    near = min(losses, key=lambda c: abs(c - v), default=None)
    if near is not None and abs(near - v) <= agree * max(abs(near), 1e-300):
        return (
            f"the step map's boundary and the continuous-time loop's ({near:.6g}) agree to "
            f"{abs(v - near) / max(abs(near), 1e-300):.2%}: the loop's own limit"
        )
    past = v + (agree if st.direction == "up" else -agree) * max(abs(v), 1e-12)
    if ev({param: past}).continuous_stable:
        return (
            f"the engine's step map loses stability at {v:.6g} where the continuous-time loop "
            f"(delays with the packets' hold) is stable: a limit of the integration step (RK4 "
            f"of solver.step h on the loop's fastest mode), not of the teleoperator; a smaller "
            f"solver.step moves it"
        )
    return f"the step map and the continuous-time loop are both unstable past {v:.6g}"


# -- Z-width ----------------------------------------------------------------------------------
@dataclass
class ZWidth:
    """Stable and (port-)passive over a grid of environment stiffness K (N/m) and damping B
    (N s/m): arrays of shape (len(B), len(K)), 1 / 0 / NaN (undecided)."""

    name: str
    params: tuple[str, str]
    K: np.ndarray
    B: np.ndarray
    stable: np.ndarray
    passive: np.ndarray
    nominal: tuple[float, float] | None = None

    def as_dict(self) -> dict:
        def cells(a: np.ndarray) -> list:
            return [[None if math.isnan(v) else bool(v) for v in row] for row in a]

        return {
            "params": list(self.params),
            "K": self.K.tolist(),
            "B": self.B.tolist(),
            "stable": cells(self.stable),
            "passive": cells(self.passive),
            "nominal": list(self.nominal) if self.nominal else None,
        }


def zwidth(
    ev: Evaluator,
    name: str,
    params: tuple[str, str],
    K: Sequence[float],
    B: Sequence[float],
    nominal: tuple[float, float] | None = None,
) -> ZWidth:
    """Every (K, B) of the grid: stable, and passive at the master's port (module text)."""
    K, B = np.asarray(K, float), np.asarray(B, float)
    st = np.full((len(B), len(K)), np.nan)
    ps = np.full((len(B), len(K)), np.nan)
    for i, b in enumerate(B):
        for j, k in enumerate(K):
            pt = ev({params[0]: float(k), params[1]: float(b)})
            if pt.stable is not None:
                st[i, j] = float(pt.stable)
            if pt.port_passive is not None:
                ps[i, j] = float(pt.port_passive)
    return ZWidth(name, params, K, B, st, ps, nominal)


#: the Z-width's classes, drawn in these colours
CLASSES = (
    ("unstable", "#d7301f"),
    ("stable, not passive", "#fdd49e"),
    ("stable and passive", "#31a354"),
    ("undecided", "#bdbdbd"),
)


def classes(r: ZWidth) -> np.ndarray:
    """Per grid point: 0 unstable, 1 stable but not passive, 2 stable and passive, 3 undecided."""
    out = np.full(r.stable.shape, 3, int)
    out[r.stable == 0] = 0
    out[r.stable == 1] = 1
    out[(r.stable == 1) & (r.passive == 1)] = 2
    return out


def _edges(v: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around grid values (geometric midpoints on a log axis)."""
    if len(v) == 1:
        return np.array([v[0] / 2, v[0] * 2]) if log else np.array([v[0] - 0.5, v[0] + 0.5])
    if log:
        lv = np.log10(v)
        mid = (lv[1:] + lv[:-1]) / 2
        return 10 ** np.concatenate([[2 * lv[0] - mid[0]], mid, [2 * lv[-1] - mid[-1]]])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def plot(results: list[ZWidth], path: Path, delay_model: str = "zoh") -> None:
    """``zwidth.png``: :func:`figure` written to ``path``."""
    fig = figure(results, delay_model)  # first: it picks the Agg backend
    from cosim.results.rundir import write_png

    write_png(fig, path)


def figure(results: list[ZWidth], delay_model: str = "zoh"):
    """One panel per scenario over K (log axis, N/m) and B (N s/m): every grid point unstable,
    stable but not passive, or stable and passive (the Z-width), the scenario's own wall
    starred; the ticks at the grid's values (each cell centred on its tick); one legend;
    ``delay_model`` named in the title. A matplotlib figure (close it)."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    n = len(results)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    size = (max(4.6 * cols, 8.0), 3.9 * rows + 0.9)
    fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False, sharey=True)
    cmap = ListedColormap([c for _, c in CLASSES])
    for ax, r in zip(axes.flat, results):
        ax.pcolormesh(_edges(r.K, True), _edges(r.B, False), classes(r), cmap=cmap, vmin=-0.5,
                      vmax=3.5, edgecolors="white", linewidth=0.3)  # fmt: skip
        if r.nominal is not None:
            ax.plot(*r.nominal, marker="*", ms=14, color="white", mec="k", ls="")
        ax.set_xscale("log")
        # ticks at the grid's own values, so each cell reads as the (K, B) it was decided at
        ax.set_yticks(r.B)
        ax.set_yticklabels([f"{b:.3g}" for b in r.B], fontsize=7)
        ax.set_xticks(r.K)
        ax.set_xticklabels([f"{k:.3g}" if j % max(1, len(r.K) // 6) == 0 else ""
                            for j, k in enumerate(r.K)], fontsize=7, rotation=45)  # fmt: skip
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.set_title(r.name)
        ax.set_xlabel(f"stiffness K = {r.params[0]} (N/m, log; ticks at the grid)")
    for ax in axes[:, 0]:
        ax.set_ylabel(f"damping B = {results[0].params[1]} (N s/m; ticks at the grid)")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    handles = [Patch(facecolor=c, edgecolor="grey", label=name) for name, c in CLASSES]
    handles.append(Line2D([], [], marker="*", ms=12, color="white", mec="k", ls="",
                          label="the scenario's own wall"))  # fmt: skip
    ncol = len(handles) if cols > 1 else 3
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=9, frameon=False)
    how = {
        "zoh": "delays with the packets' hold",
        "exact": "delays exp(-sT)",
        "sampled": "stability on the engine's step map",
        "mixed": "stability on the step map or the held model, per scenario",
    }.get(delay_model, delay_model)
    fig.suptitle(f"Z-width: the walls (K, B) each teleoperator renders stably and passively\n"
                 f"(linearized; {how})", fontsize=10 if n == 1 else 12)  # fmt: skip
    fig.tight_layout(rect=(0, 0.07 if cols > 1 else 0.1, 1, 1))
    return fig


__all__ = [
    "Evaluator",
    "LinearizationError",
    "Point",
    "ZWidth",
    "boundaries",
    "evaluate",
    "operating_point",
    "parameter_value",
    "plot",
    "zwidth",
]
