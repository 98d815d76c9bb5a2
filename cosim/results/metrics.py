"""A run's metrics (``metrics:`` of a scenario) computed over its recorded rows.

Choices:

- **Time, not samples.** ``rmse``, ``mean`` and ``fraction_outside`` are averages over the
  run's time (``weight: time``, the default): ``rmse = sqrt(1/T integral d(t)^2 dt)``, ``mean
  = 1/T integral d(t) dt``, ``fraction_outside`` the share of ``T`` the signal spends strictly
  outside its band. A sum over the samples (eqs 36-37 of the paper, ``1/N sum_j``) is the
  discrete form of the same integral on a uniform grid, but it weighs each recorded sample
  alike, so a transient that a grid samples more densely weighs more: its value then moves
  with the step and ``record_every`` at first order. ``weight: samples`` keeps that form.
- **The quadrature.** The integrand (``d^2`` or ``d``) is integrated exactly as the monotone
  piecewise-cubic Hermite interpolant (PCHIP, Fritsch-Carlson slopes) through its recorded
  samples. In the interior of a smooth record its error is that of the trapezoid rule's end
  correction removed (third to fourth order); it is local (one sample moves the integral
  over its two neighbouring intervals only), never overshoots (a non-negative integrand gives
  a non-negative integral; a kink or a chattering signal falls back to the trapezoid of its
  interval) and takes any grid, uneven ones included. The trapezoid rule's error on a stiff
  start is its end term ``h^2/12 f'(0)``: on the flagship's start (the springs' 1500 N m
  decaying within 10 ms) that is 1.5 % of the whole-run torque RMSE at h = 1 ms.
- **The time fraction.** Outside the band is measured on the piecewise-linear interpolant of
  the samples: each crossing is placed where the chord crosses the band's edge (second
  order in the spacing), not half way between two samples (first order). A segment with an
  infinite end counts half its time outside for each end outside.
- **Windows.** ``window: [t0, t1]`` (``t1`` null: the end) restricts a metric to that part of
  the run; a time-weighted metric is over ``[max(t0, t_first), min(t1, t_last)]`` exactly, the
  interpolant cut at the window's ends; one with no elapsed time (one row) is the samples'
  value. ``max_abs``, ``min``, ``max`` and ``final`` are of the recorded rows in the window.
- **Non-finite values.** A NaN in a metric's part of the run makes it NaN (null in
  ``metrics.json``); an infinite one makes ``rmse`` infinite (null) and is outside any band.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim.engine.spec import MetricSpec

#: kinds that are averages over the run, with a ``weight`` (time or samples)
AVERAGE_KINDS = ("rmse", "mean", "fraction_outside")
WEIGHTS = ("time", "samples")


def pchip_slopes(t: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Per column of ``f`` (rows, k), the slopes of the monotone piecewise-cubic Hermite
    interpolant through ``(t, f)`` (Fritsch-Carlson: the weighted harmonic mean of the two
    secants, 0 where they differ in sign; three-point ends limited to stay monotone; two rows
    give the secant). ``t`` strictly increasing, ``f`` finite."""
    h = np.diff(t)[:, None]
    s = np.diff(f, axis=0) / h
    m = np.zeros_like(f)
    if len(t) == 2:
        m[:] = s[0]
        return m
    w1 = 2 * h[1:] + h[:-1]
    w2 = h[1:] + 2 * h[:-1]
    same = (s[:-1] * s[1:]) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        inner = (w1 + w2) / (w1 / s[:-1] + w2 / s[1:])
    m[1:-1] = np.where(same, inner, 0.0)
    m[0] = _end_slope(h[0], h[1], s[0], s[1])
    m[-1] = _end_slope(h[-1], h[-2], s[-1], s[-2])
    return m


def _end_slope(h0, h1, s0, s1):
    d = ((2 * h0 + h1) * s0 - h0 * s1) / (h0 + h1)
    d = np.where(np.sign(d) != np.sign(s0), 0.0, d)
    return np.where((np.sign(s0) != np.sign(s1)) & (np.abs(d) > 3 * np.abs(s0)), 3 * s0, d)


def _hermite_at(t, f, m, x: float):
    """Value and slope of the Hermite cubic at ``x`` (within ``t[0]..t[-1]``)."""
    j = int(np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2))
    h = t[j + 1] - t[j]
    s = (x - t[j]) / h
    f0, f1, m0, m1 = f[j], f[j + 1], m[j], m[j + 1]
    p = (2 * s**3 - 3 * s**2 + 1) * f0 + (s**3 - 2 * s**2 + s) * h * m0
    p = p + (3 * s**2 - 2 * s**3) * f1 + (s**3 - s**2) * h * m1
    dp = 6 * (s**2 - s) / h * (f0 - f1) + (3 * s**2 - 4 * s + 1) * m0 + (3 * s**2 - 2 * s) * m1
    return p, dp


def _knots(t: np.ndarray, lo: float, hi: float) -> tuple[int, int]:
    """Indices of the rows strictly inside (lo, hi)."""
    return int(np.searchsorted(t, lo, side="right")), int(np.searchsorted(t, hi, side="left"))


def time_integral(t: np.ndarray, f: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Per column of ``f`` (rows, k): the integral over ``[lo, hi]`` (within the record) of
    the monotone piecewise-cubic interpolant of the samples (module docstring). A column
    with a non-finite sample there, or a grid with repeated times, is integrated by the
    trapezoid rule over its rows in ``[lo, hi]`` (NaN and inf carry through)."""
    i0, i1 = _knots(t, lo, hi)
    sub = slice(max(i0 - 2, 0), min(i1 + 2, len(t)))  # the slopes there need two neighbours
    t, f = t[sub], f[sub]
    i0, i1 = _knots(t, lo, hi)
    ok = np.isfinite(f).all(axis=0) & bool((np.diff(t) > 0).all())
    out = np.empty(f.shape[1])
    if not ok.all():
        keep = (t >= lo) & (t <= hi)
        tk, fk = t[keep], f[keep]
        out[:] = np.sum(np.diff(tk)[:, None] * (fk[:-1] + fk[1:]) / 2, axis=0)
        if not ok.any():
            return out
    g = f[:, ok]
    m = pchip_slopes(t, g)
    p_lo, q_lo = _hermite_at(t, g, m, lo)
    p_hi, q_hi = _hermite_at(t, g, m, hi)
    x = np.concatenate([[lo], t[i0:i1], [hi]])
    p = np.vstack([p_lo, g[i0:i1], p_hi])
    q = np.vstack([q_lo, m[i0:i1], q_hi])
    h = np.diff(x)[:, None]
    # the Hermite cubic's exact integral over each interval
    out[ok] = np.sum(h * (p[:-1] + p[1:]) / 2 + h * h * (q[:-1] - q[1:]) / 12, axis=0)
    return out


def time_outside(t: np.ndarray, x: np.ndarray, lo: float, hi: float, a: float, b: float):
    """Per column of ``x`` (rows, k): the time within ``[a, b]`` (within the record) that
    the piecewise-linear interpolant of the samples lies strictly outside ``[lo, hi]``."""
    i0, i1 = _knots(t, a, b)
    ends = [_linear_at(t, x, a), _linear_at(t, x, b)]
    tt = np.concatenate([[a], t[i0:i1], [b]])
    xx = np.vstack([ends[0], x[i0:i1], ends[1]])
    dt = np.diff(tt)[:, None]
    u, v = xx[:-1], xx[1:]
    fin = np.isfinite(u) & np.isfinite(v)
    u0, v0 = np.where(fin, u, 0.0), np.where(fin, v, 0.0)
    top, bottom = np.maximum(u0, v0), np.minimum(u0, v0)
    span = top - bottom
    with np.errstate(divide="ignore", invalid="ignore"):
        above = np.where(span > 0, np.clip((top - hi) / span, 0, 1), 1.0 * (u0 > hi))
        below = np.where(span > 0, np.clip((lo - bottom) / span, 0, 1), 1.0 * (u0 < lo))
    out_u, out_v = (u < lo) | (u > hi), (v < lo) | (v > hi)
    frac = np.where(fin, above + below, (out_u.astype(float) + out_v) / 2)
    return np.sum(dt * frac, axis=0)


def _linear_at(t, x, at: float) -> np.ndarray:
    j = int(np.clip(np.searchsorted(t, at, side="right") - 1, 0, max(len(t) - 2, 0)))
    if len(t) == 1 or t[j + 1] == t[j]:
        return x[j]
    s = (at - t[j]) / (t[j + 1] - t[j])
    with np.errstate(invalid="ignore", over="ignore"):
        v = x[j] + s * (x[j + 1] - x[j])
    return np.where(np.isfinite(v), v, np.where(s < 0.5, x[j], x[j + 1]))


def fraction_outside(
    t: np.ndarray, x: np.ndarray, lo: float, hi: float, *, weight: str = "time"
) -> np.ndarray:
    """Per column of ``x`` (rows, n): the fraction of the run's time, ``t[0]`` to ``t[-1]``,
    during which the signal lies strictly outside ``[lo, hi]`` (``x < lo`` or ``x > hi``),
    each crossing placed by linear interpolation (module docstring); ``weight="samples"``:
    the fraction of the samples. With one row (or no elapsed time) the fraction of the
    samples. A NaN sample makes the value NaN; an infinite one is outside."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float).reshape(len(t), -1)
    if weight == "samples" or len(t) < 2 or not t[-1] > t[0]:
        frac = np.mean((x < lo) | (x > hi), axis=0)
    else:
        frac = time_outside(t, x, lo, hi, t[0], t[-1]) / (t[-1] - t[0])
        frac = np.clip(frac, 0.0, 1.0)
    frac[np.isnan(x).any(axis=0)] = np.nan
    return frac


def _average(m: MetricSpec, time: np.ndarray, d: np.ndarray) -> np.ndarray | None:
    """An ``AVERAGE_KINDS`` metric of ``d`` (rows, k) over its window (module docstring)."""
    w0, w1 = m.window if m.window is not None else (-np.inf, np.inf)
    keep = (time >= w0) & (time <= w1)
    a, b = max(w0, time[0]), min(w1, time[-1])
    if a > b:
        return None  # the window lies outside the record
    if m.weight == "samples" or not b > a:
        rows, tr = d[keep], time[keep]
        if len(rows) == 0:
            return None
        if m.kind == "fraction_outside":
            return fraction_outside(tr, rows, *m.band, weight="samples")
        return np.sqrt(np.mean(rows * rows, axis=0)) if m.kind == "rmse" else np.mean(rows, 0)
    if m.kind == "fraction_outside":
        frac = time_outside(time, d, *m.band, a, b) / (b - a)
        frac = np.clip(frac, 0.0, 1.0)
        frac[np.isnan(d[keep]).any(axis=0)] = np.nan
        return frac
    if m.kind == "rmse":
        return np.sqrt(np.maximum(time_integral(time, d * d, a, b), 0.0) / (b - a))
    return time_integral(time, d, a, b) / (b - a)


def compute_metrics(specs: list[MetricSpec], res: Any) -> dict[str, float]:
    """Per element (``name`` for one element, else ``name[i]``), of a :class:`Results`:
    ``rmse`` of the difference of two signals and ``mean`` of one signal or of a difference
    (time averages, module docstring), ``fraction_outside`` (the share of the time a signal
    spends strictly outside a band), ``max_abs`` of one signal or of a difference, ``min``,
    ``max``, ``final`` (the last value) of one signal. A metric with a ``window`` [t0, t1]
    (s) is over that part of the run only (none recorded there: no value)."""
    out: dict[str, float] = {}
    for m in specs:
        try:
            a = res.signal(m.signals[0])
            b = res.signal(m.signals[1]) if len(m.signals) == 2 else None
        except KeyError:
            continue
        time = np.asarray(res.time, dtype=float)
        if len(time) == 0:
            continue
        with np.errstate(over="ignore", invalid="ignore"):  # huge signals give inf (null)
            d = a - b if b is not None else a
            if m.kind in AVERAGE_KINDS:
                vals = _average(m, time, d)
                if vals is None:
                    continue
            else:
                if m.window is not None:
                    d = d[(time >= m.window[0]) & (time <= m.window[1])]
                if len(d) == 0:
                    continue
                if m.kind == "max_abs":
                    vals = np.max(np.abs(d), axis=0)
                elif m.kind == "min":
                    vals = np.min(d, axis=0)
                elif m.kind == "max":
                    vals = np.max(d, axis=0)
                else:  # final: the last recorded value
                    vals = d[-1]
        if len(vals) == 1:
            out[m.name] = float(vals[0])
        else:
            for i, v in enumerate(vals):
                out[f"{m.name}[{i}]"] = float(v)
    return out
