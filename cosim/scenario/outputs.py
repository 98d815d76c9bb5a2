"""What a run reports, parsed from a scenario: the recorded signals (``record:``), metrics,
plots and the ``transparency:`` analysis.
"""

from __future__ import annotations

import math
import re
import reprlib

from cosim.engine.spec import (
    MetricSpec,
    PlotSpec,
    SignalRef,
    TransparencySpec,
)
from cosim.errors import Problem
from cosim.scenario.checks import is_number, signal_ref, unknown_keys
from cosim.scenario.yamlio import YList, YMap, ymap

PLOT_KEYS = ("signals", "error", "title", "ylabel", "elements", "ylim_after")


METRIC_KINDS = ("rmse", "mean", "max_abs", "min", "max", "final", "fraction_outside")
# kinds of one signal (or the difference of two): min, max, final value, max_abs, mean
SINGLE_SIGNAL_KINDS = ("max_abs", "mean", "min", "max", "final")
# averages over the run, over its time (default) or its samples: {rmse: [a, b], weight: samples}
AVERAGE_KINDS = ("rmse", "mean", "fraction_outside")
WEIGHTS = ("time", "samples")
METRIC_OPTIONS = ("window", "weight", "unit", "better")
#: which way a metric is better (``cosim report`` ranks by it); default from its kind
BETTER = ("lower", "higher")
# kinds of one signal against a band [lo, hi]: {signal: a, band: [lo, hi]}
BAND_KINDS = ("fraction_outside",)
BAND_KEYS = ("signal", "band")


def parse_record(raw: YMap, problems: list[Problem]):
    node = raw.get("record", "all")
    if node == "all" or node is None:
        return None
    if not isinstance(node, YList):
        problems.append(
            Problem("record", "'record' must be 'all' or a list of signals", raw.where("record"))
        )
        return None
    out = []
    for i, r in enumerate(node):
        ref = signal_ref(r, node.where(i), "recorded signal", problems)
        if ref:
            out.append((ref, node.where(i)))
    return out


def parse_metrics(raw: YMap, problems: list[Problem]) -> list[MetricSpec]:
    node = raw.get("metrics")
    if node is None:
        return []
    if not isinstance(node, YMap):
        problems.append(
            Problem(
                "metric",
                "'metrics' must be a mapping of name -> {rmse: [a, b]}",
                raw.where("metrics"),
            )
        )
        return []
    out = []
    for name, spec in node.items():
        loc = node.where(name)
        if not str(name) or not str(name).isprintable():
            problems.append(
                Problem(
                    "metric",
                    f"metric name {str(name)!r}: use printable characters (it names a value "
                    "in metrics.json and a line of `cosim run`'s output)",
                    loc,
                )
            )
            continue
        window, weight, kinds = None, "time", spec
        if isinstance(spec, dict) and any(k in spec for k in METRIC_OPTIONS):
            n_before = len(problems)
            if "window" in spec:
                window = _window(str(name), spec, loc, problems)
            if "weight" in spec:
                weight = _weight(str(name), spec, loc, problems)
            _unit_and_better(str(name), spec, loc, problems)
            kinds = {k: v for k, v in spec.items() if k not in METRIC_OPTIONS}
            if len(problems) > n_before:
                continue
        if not isinstance(spec, dict) or len(kinds) != 1 or next(iter(kinds)) not in METRIC_KINDS:
            problems.append(
                Problem(
                    "metric",
                    f"metric '{name}': expected one of rmse: [a, b], mean: a or [a, b], "
                    "max_abs: [a, b] or a, min: a, max: a, final: a, fraction_outside: "
                    "{signal: a, band: [lo, hi]} (a, b signals), and optionally window: "
                    "[t0, t1] (s; t1 null: the end), unit: TEXT, better: lower or higher, "
                    "and, for rmse, mean and fraction_outside, weight: time (the default) or "
                    "samples",
                    loc,
                )
            )
            continue
        if weight != "time" and next(iter(kinds)) not in AVERAGE_KINDS:
            problems.append(
                Problem(
                    "metric",
                    f"metric '{name}': 'weight' is for rmse, mean and fraction_outside (averages "
                    f"over the run); {next(iter(kinds))} is of the recorded samples",
                    spec.where("weight") if isinstance(spec, YMap) else loc,
                )
            )
            continue
        kind, sigs = next(iter(kinds.items()))
        if kind in BAND_KINDS:
            kloc = spec.where(kind) if isinstance(spec, YMap) else loc
            band_metric = _band_metric(str(name), kind, sigs, kloc, problems)
            if band_metric is not None:
                band_metric.window, band_metric.weight = window, weight
                out.append(band_metric)
            continue
        if kind in SINGLE_SIGNAL_KINDS and not isinstance(sigs, list):
            sigs = [sigs]
        pair = kind in ("max_abs", "mean") and isinstance(sigs, list) and len(sigs) == 2
        two = kind == "rmse" or pair
        if not isinstance(sigs, list) or len(sigs) != (2 if two else 1):
            what = "a list of two signals [a, b]" if kind == "rmse" else "one signal (or [a, b])"
            if kind in ("min", "max", "final"):
                what = "one signal"
            problems.append(Problem("metric", f"metric '{name}': {kind} takes {what}", loc))
            continue
        refs = [signal_ref(v, loc, f"metric '{name}' signal", problems) for v in sigs]
        if all(refs):
            out.append(MetricSpec(str(name), kind, refs, loc, window=window, weight=weight))
    return out


def _window(name: str, spec, loc, problems: list[Problem]) -> tuple[float, float] | None:
    """A metric's ``window: [t0, t1]`` (s, finite, t0 < t1; t1 null: to the end of the run,
    kept as inf), or None with a problem."""
    w = spec["window"]
    wloc = spec.where("window") if isinstance(spec, YMap) else loc
    ok = (
        isinstance(w, list)
        and len(w) == 2
        and is_number(w[0])
        and math.isfinite(w[0])
        and (w[1] is None or (is_number(w[1]) and math.isfinite(w[1]) and w[0] < w[1]))
    )
    if not ok:
        problems.append(
            Problem(
                "metric",
                f"metric '{name}': 'window' must be [t0, t1], two finite times in s with "
                f"t0 < t1 (the part of the run the metric is over; t1 null: to the end), "
                f"got {reprlib.repr(w)}",
                wloc,
            )
        )
        return None
    return (float(w[0]), math.inf if w[1] is None else float(w[1]))


def _unit_and_better(name: str, spec, loc, problems: list[Problem]) -> None:
    """A metric's ``unit`` (text shown beside its values, e.g. ``m``, ``N s/m``) and
    ``better`` (``lower`` or ``higher``: the direction ``cosim report`` ranks runs in; by
    default lower for rmse and max_abs, none for the other kinds)."""
    where = spec.where if isinstance(spec, YMap) else (lambda _k: loc)
    if "unit" in spec:
        u = spec["unit"]
        if not isinstance(u, str) or not u.isprintable() or len(u) > 24:
            problems.append(
                Problem(
                    "metric",
                    f"metric '{name}': 'unit' must be a short text (at most 24 printable "
                    f"characters, e.g. m, N, N s/m, J), got {u!r}",
                    where("unit"),
                )
            )
    if "better" in spec and spec["better"] not in BETTER:
        problems.append(
            Problem(
                "metric",
                f"metric '{name}': 'better' must be lower or higher (the direction in which "
                f"`cosim report` ranks runs), got {spec['better']!r}",
                where("better"),
            )
        )


def _weight(name: str, spec, loc, problems: list[Problem]) -> str:
    """A metric's ``weight``: ``time`` (an average over the run's time) or ``samples`` (over
    its recorded samples, each alike)."""
    w = spec["weight"]
    if w not in WEIGHTS:
        problems.append(
            Problem(
                "metric",
                f"metric '{name}': 'weight' must be time (an integral over the run's time, the "
                f"default) or samples (a mean over the recorded samples), got {reprlib.repr(w)}",
                spec.where("weight") if isinstance(spec, YMap) else loc,
            )
        )
    return str(w)


def _band_metric(name: str, kind: str, body, loc, problems: list[Problem]) -> MetricSpec | None:
    """``kind: {signal: a, band: [lo, hi]}`` with finite numbers lo <= hi; every problem is
    reported, each at the line of the key it is about."""
    usage = f"{kind} takes {{signal: a, band: [lo, hi]}} (lo <= hi, finite numbers)"
    if isinstance(body, dict) and not isinstance(body, YMap):
        body = ymap(body, loc)  # built in code, not read from a file
    if not isinstance(body, YMap):
        problems.append(
            Problem("metric", f"metric '{name}': {usage}, got {reprlib.repr(body)}", loc)
        )
        return None
    n_before = len(problems)
    unknown_keys(body, BAND_KEYS, f"metric '{name}'", problems)
    for key in BAND_KEYS:
        if key not in body:
            problems.append(Problem("metric", f"metric '{name}': '{key}' is missing; {usage}", loc))
    ref = None
    if "signal" in body:
        ref = signal_ref(body["signal"], body.where("signal"), f"metric '{name}' signal", problems)
    band = body.get("band")
    if "band" in body:
        if (
            not isinstance(band, list)
            or len(band) != 2
            or not all(is_number(v) and math.isfinite(v) for v in band)
        ):
            problems.append(
                Problem(
                    "metric",
                    f"metric '{name}': 'band' must be [lo, hi], two finite numbers, got "
                    f"{reprlib.repr(band)}",
                    body.where("band"),
                )
            )
        elif band[0] > band[1]:
            problems.append(
                Problem(
                    "metric",
                    f"metric '{name}': 'band' [lo, hi] needs lo <= hi, got {list(band)} "
                    f"(write [{band[1]}, {band[0]}])",
                    body.where("band"),
                )
            )
    if len(problems) > n_before or ref is None:
        return None
    return MetricSpec(name, kind, [ref], loc, (float(band[0]), float(band[1])))


TRANSPARENCY_KEYS = (
    "excitation",
    "environment_excitation",
    "f_h",
    "v_m",
    "f_e",
    "v_s",
    "band",
    "points",
    "at",
    "initial",
    "window",
    "delay_model",
    "llewellyn_signs",
)


def parse_transparency(raw: YMap, problems: list[Problem]) -> TransparencySpec | None:
    """The ``transparency:`` section (see :class:`~cosim.engine.spec.TransparencySpec`)."""
    node = raw.get("transparency")
    if node is None:
        return None
    loc = raw.where("transparency")
    if not isinstance(node, YMap):
        problems.append(
            Problem("transparency", "'transparency' must be a mapping (f_h: ..., v_m: ...)", loc)
        )
        return None
    unknown_keys(node, TRANSPARENCY_KEYS, "transparency", problems)
    n_before = len(problems)

    def signals(key: str, required: bool = True) -> list[SignalRef]:
        v = node.get(key)
        if v is None:
            if required:
                problems.append(
                    Problem("transparency", f"transparency: '{key}' is required (a signal)", loc)
                )
            return []
        items = v if isinstance(v, list) else [v]
        refs = [signal_ref(x, node.where(key), f"transparency '{key}'", problems) for x in items]
        return [r for r in refs if r is not None]

    sigs = {k: signals(k) for k in ("excitation", "f_h", "v_m", "f_e", "v_s")}
    env = signals("environment_excitation", required=False)

    def pair(key: str, default):
        v = node.get(key, default)
        if v is None:
            return None
        if (
            not isinstance(v, list)
            or len(v) != 2
            or not all(is_number(x) and math.isfinite(x) for x in v)
            or not 0 <= v[0] < v[1]
        ):
            problems.append(
                Problem(
                    "transparency",
                    f"transparency '{key}': expected [low, high] with 0 <= low < high, got "
                    f"{reprlib.repr(v)}",
                    node.where(key),
                )
            )
            return default
        return (float(v[0]), float(v[1]))

    band = pair("band", [0.1, 100.0])
    if band is not None and band[0] <= 0.0:
        problems.append(
            Problem(
                "transparency",
                "transparency 'band': frequencies (Hz) must be > 0 (a log axis)",
                node.where("band"),
            )
        )
    window = pair("window", None)
    points = node.get("points", 200)
    if not isinstance(points, int) or isinstance(points, bool) or not 2 <= points <= 100_000:
        problems.append(
            Problem(
                "transparency",
                f"transparency 'points': expected an integer from 2 to 100000, got {points!r}",
                node.where("points"),
            )
        )
        points = 200
    at = node.get("at")
    if at is not None and not (is_number(at) and math.isfinite(at)):
        problems.append(
            Problem(
                "transparency",
                f"transparency 'at': expected a time (s), got {at!r}",
                node.where("at"),
            )
        )
        at = None
    delay_model = node.get("delay_model", "exact")
    if delay_model not in ("exact", "zoh"):
        problems.append(
            Problem(
                "transparency",
                f"transparency 'delay_model': expected exact (a channel is exp(-s T)) or zoh "
                f"(times its sample-and-hold), got {delay_model!r}",
                node.where("delay_model"),
            )
        )
    signs = node.get("llewellyn_signs", "two_port")
    if signs not in ("two_port", "as_written"):
        problems.append(
            Problem(
                "transparency",
                "transparency 'llewellyn_signs': expected two_port (Llewellyn's criterion on "
                "diag(1,-1) H, the standard two-port's signs) or as_written (the formula on "
                f"the CSV's h as they are), got {signs!r}",
                node.where("llewellyn_signs"),
            )
        )
    initial = node.get("initial", {})
    if not isinstance(initial, dict) or not all(isinstance(v, dict) for v in initial.values()):
        problems.append(
            Problem(
                "transparency",
                "transparency 'initial': expected {block: {state: value}} (the operating point)",
                node.where("initial"),
            )
        )
        initial = {}
    if len(problems) > n_before:
        return None
    return TransparencySpec(
        sigs["excitation"], sigs["f_h"], sigs["v_m"], sigs["f_e"], sigs["v_s"], env,
        tuple(band), points, None if at is None else float(at),
        {str(k): dict(v) for k, v in initial.items()}, window, loc, str(delay_model),
        str(signs),
    )  # fmt: skip


def parse_plots(raw: YMap, problems: list[Problem]) -> list[PlotSpec]:
    node = raw.get("plots")
    if node is None:
        return []
    if not isinstance(node, YMap):
        problems.append(
            Problem(
                "plot", "'plots' must be a mapping of name -> {signals: [...]}", raw.where("plots")
            )
        )
        return []
    out = []
    for name, spec in node.items():
        loc = node.where(name)
        if not isinstance(name, str) or not re.match(r"^[A-Za-z0-9_.-]+$", name):
            problems.append(Problem("plot", f"plot name {name!r}: use letters, digits, _ . -", loc))
            continue
        if (
            not isinstance(spec, YMap)
            or not isinstance(spec.get("signals"), list)
            or not spec["signals"]
        ):
            problems.append(Problem("plot", f"plot '{name}' needs 'signals: [a, b, ...]'", loc))
            continue
        unknown_keys(spec, PLOT_KEYS, f"plot '{name}'", problems)
        refs = [signal_ref(v, loc, f"plot '{name}' signal", problems) for v in spec["signals"]]
        err = spec.get("error", False)
        if not isinstance(err, bool):
            problems.append(Problem("plot", f"plot '{name}': 'error' must be true or false", loc))
            err = False
        title = spec.get("title", name)
        ylabel = spec.get("ylabel", "")
        elements = spec.get("elements", "element")
        if not isinstance(elements, str) or not elements.strip():
            problems.append(
                Problem("plot", f"plot '{name}': 'elements' must be a word such as joint", loc)
            )
            elements = "element"
        after = spec.get("ylim_after")
        if after is not None and not (
            isinstance(after, int | float) and not isinstance(after, bool) and math.isfinite(after)
        ):
            problems.append(
                Problem("plot", f"plot '{name}': 'ylim_after' must be a time in s, e.g. 1.0", loc)
            )
            after = None
        if all(refs):
            out.append(
                PlotSpec(name, refs, err, str(title), str(ylabel), loc, elements,
                         None if after is None else float(after))
            )  # fmt: skip
    return out
