"""``cosim report RUN... --rank METRIC``: any set of runs ranked on named metrics, best first,
with the metrics' units.

Choices:

- **Direction.** A metric's ``better: lower | higher`` in the scenario's ``metrics:``; without
  it, lower for the kinds ``rmse`` and ``max_abs``; the metrics a run adds by itself (the
  transparency metrics, :data:`BUILT_IN`) have theirs. A metric named with ``--rank`` that has
  no direction is an error saying to add ``better:``; ``--rank all`` (the default for runs
  that are not the paper's pair) ranks every metric with a direction that two or more runs
  have, and lists the others as not ranked. Runs whose scenarios give a metric opposite
  directions are an error: their values do not rank on one scale.
- **Units.** A metric's ``unit:`` in the scenario; blank where none is given. Runs whose
  scenarios give different units are ranked with a caution (the values are then not
  comparable as printed).
- **Order.** Best first; values equal to 4 significant digits share a rank. A run
  whose value is null (not finite) is placed last, and a run without the metric is listed
  as absent. Beside each run after the first, how far it is from the best, relative to the
  best's magnitude (left out where that is over 100 times: near a best of 0 a percentage
  means nothing).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from cosim.errors import CosimError
from cosim.results.records import LOWER_IS_BETTER, OPTIONS

#: metrics a run adds by itself (not in the scenario's ``metrics:``): (unit, better)
BUILT_IN: dict[str, tuple[str, str]] = {
    "transparency_log10_rms": ("log10", "lower"),
    "transparency_phase_rms_deg": ("deg", "lower"),
}
_ELEMENT = re.compile(r"\[\d+\]$")


@dataclass(frozen=True)
class MetricInfo:
    """What a run's scenario says of one metric: its kind, unit ("" if none) and direction
    (``lower``, ``higher`` or ``None``: no better direction)."""

    kind: str | None
    unit: str
    better: str | None


def metric_info(d: Path) -> dict[str, MetricInfo]:
    """Metric name -> :class:`MetricInfo`, from the run folder's ``scenario.resolved.yaml``
    (empty where that file is missing or unreadable)."""
    from cosim.scenario.yamlio import load_yaml_file

    try:
        raw = load_yaml_file(d / "scenario.resolved.yaml")
    except (CosimError, OSError):
        return {}
    node = raw.get("metrics") if isinstance(raw, dict) else None
    out: dict[str, MetricInfo] = {}
    for name, spec in (node or {}).items() if isinstance(node, dict) else ():
        if not isinstance(spec, dict):
            continue
        kinds = [k for k in spec if k not in OPTIONS]
        kind = str(kinds[0]) if kinds else None
        unit = spec.get("unit")
        better = spec.get("better")
        if better not in ("lower", "higher"):
            better = "lower" if kind in LOWER_IS_BETTER else None
        out[str(name)] = MetricInfo(kind, unit if isinstance(unit, str) else "", better)
    return out


def info_of(name: str, infos: dict[str, MetricInfo]) -> MetricInfo | None:
    """The info of ``name`` (an element ``m[1]`` takes its metric's), or ``None``."""
    if name in infos:
        return infos[name]
    base = _ELEMENT.sub("", name)
    if base in infos:
        return infos[base]
    if base in BUILT_IN:
        unit, better = BUILT_IN[base]
        return MetricInfo(None, unit, better)
    return None


def fmt_value(v: float | None) -> str:
    """A metric as the tables print it (also what "equal to print precision" means): 4
    decimals, or 3 significant digits for tiny and huge values (5e-11); ``None``: blank."""
    if v is None:
        return ""
    return f"{v:.4f}" if v == 0 or 1e-3 <= abs(v) < 1e6 else f"{v:.3g}"


def _fmt(v: float | None) -> str:
    """A ranked value: 4 significant digits (so 0.0031713 and 0.0031792 do not tie as the
    table's 4 decimals would print them); equal texts share a rank."""
    return "null" if v is None else f"{v:.4g}"


def _direction(name: str, infos: list[MetricInfo | None], labels: list[str]) -> str | None:
    said = {i.better for i in infos if i is not None and i.better is not None}
    if len(said) > 1:
        which = ", ".join(
            f"{lab}: {i.better}" for lab, i in zip(labels, infos) if i is not None and i.better
        )
        raise CosimError(
            f"--rank {name}: the runs' scenarios give opposite directions ({which}); give the "
            "metric one 'better:' in every scenario"
        )
    return next(iter(said)) if said else None


def rank_lines(
    labels: list[str],
    metrics: list[dict[str, float | None]],
    infos: list[dict[str, MetricInfo]],
    names: list[str],
    *,
    markdown: bool = False,
) -> list[str]:
    """The ranking: one line (a table row in markdown) per metric, the runs best first.
    ``names``: the metrics to rank, or ``["all"]``: every metric with a direction that two or
    more runs have. Raises :class:`CosimError` for a named metric no run has or one without a
    direction."""
    every = names == ["all"]
    if every:
        seen: dict[str, int] = {}
        for m in metrics:
            for k in m:
                seen[k] = seen.get(k, 0) + 1
        names = [k for k, n in seen.items() if n >= 2]
    rows: list[tuple[str, str, str, str]] = []
    unranked: list[str] = []
    cautions: list[str] = []
    for name in names:
        have = [i for i, m in enumerate(metrics) if name in m]
        if not have:
            known = sorted({k for m in metrics for k in m})
            raise CosimError(
                f"--rank {name}: no run has this metric (they have: {', '.join(known) or 'none'})"
            )
        mi = [info_of(name, infos[i]) for i in range(len(metrics))]
        better = _direction(name, [mi[i] for i in have], [labels[i] for i in have])
        if better is None:
            if every:
                unranked.append(name)
                continue
            raise CosimError(
                f"--rank {name}: this metric has no better direction (its kind is "
                f"{next((x.kind for x in mi if x and x.kind), 'unknown')}); add 'better: lower' "
                "or 'better: higher' to its definition in the scenario's metrics:"
            )
        units = sorted({mi[i].unit if mi[i] else "" for i in have})
        unit = units[0]
        if len(units) > 1:
            unit = ", ".join(u or "(none)" for u in units)
            cautions.append(f"caution, {name}: the runs' scenarios give different units ({unit})")
        finite = [(metrics[i][name], i) for i in have if metrics[i][name] is not None]
        finite.sort(key=lambda vi: vi[0] if better == "lower" else -vi[0])
        order: list[str] = []
        rank, last = 0, None
        best = finite[0][0] if finite else None
        for k, (v, i) in enumerate(finite):
            if _fmt(v) != last:
                rank, last = k + 1, _fmt(v)
            cell = f"{rank}. {labels[i]} {_fmt(v)}"
            if k and best and _fmt(v) != _fmt(best) and abs(v - best) < 100.0 * abs(best):
                cell += f" ({100.0 * (v - best) / abs(best):+.3g}%)"
            order.append(cell)
        order += [f"-. {labels[i]} null" for i in have if metrics[i][name] is None]
        absent = [labels[i] for i in range(len(metrics)) if i not in have]
        if absent:
            order.append(f"absent: {', '.join(absent)}")
        rows.append((name, unit, f"{better} is better", "; ".join(order)))
    head = "ranked, best first (the difference is relative to the best's magnitude):"
    if markdown:
        lines = [head, "", "| metric | unit | direction | runs, best first |", "|---|---|---|---|"]
        lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
        lines.append("")
    else:
        w = [max([len(r[k]) for r in rows] + [len(h)]) for k, h in enumerate(("metric", "unit"))]
        lines = [head]
        lines += [f"{a:<{w[0]}}  {b:<{w[1]}}  {c:<16}  {d}".rstrip() for a, b, c, d in rows]
    if not rows:
        lines.append("(no metric with a better direction in two or more of these runs)")
    if unranked:
        lines.append(
            f"not ranked (no better direction; add 'better:' to rank): {', '.join(unranked)}"
        )
    return lines + cautions


def ranking_section(
    dirs: list[Path],
    cols: list[tuple[str, dict[str, float | None]]],
    rank: list[str] | None,
    paper: bool,
    markdown: bool,
) -> list[str]:
    """The lines :func:`cosim.results.report.report` adds: the ranking of the runs ``dirs``
    (labels and metrics in ``cols``) on ``rank``; by default (``None``) on every metric with
    a direction for two or more runs that are not the paper's (``paper``), which have their
    own comparison."""
    if rank is None and len(dirs) >= 2 and not paper:
        rank = ["all"]
    if not rank:
        return []
    if len(dirs) < 2:
        return ["", "(one run: nothing to rank)"]
    labels = [c for c, _ in cols]
    metrics = [m for _, m in cols]
    lines = rank_lines(labels, metrics, [metric_info(d) for d in dirs], rank, markdown=markdown)
    return ["", *lines, *span_cautions(dirs, labels)]


def span_cautions(dirs: list[Path], labels: list[str]) -> list[str]:
    """A caution where the ranked runs cover different spans (a run that did not complete,
    or runs that end at different times): their metrics are then over different parts of a
    run, and the ranking compares unlike things."""
    import json

    spans = []
    for d in dirs:
        try:
            run = json.loads((d / "run.json").read_text())
        except (OSError, ValueError):
            run = {}
        spans.append((run.get("status"), run.get("t_end")))
    out = []
    bad = [f"{lab} ({st})" for lab, (st, _) in zip(labels, spans) if st != "complete"]
    if bad:
        out.append(f"caution: not complete, ranked on what they computed: {', '.join(bad)}")
    ends = {t for _, t in spans if isinstance(t, int | float)}
    if len(ends) > 1:
        said = ", ".join(f"{lab} {t:g} s" for lab, (_, t) in zip(labels, spans) if t is not None)
        out.append(f"caution: the runs end at different times ({said}): unlike spans")
    return out


def units_of(dirs: list[Path], names: list[str]) -> dict[str, str]:
    """Metric name -> its unit as the runs' scenarios give it ("" where none does; the units
    joined by ", " where they differ)."""
    infos = [metric_info(d) for d in dirs]
    out: dict[str, str] = {}
    for name in names:
        units = sorted({i.unit for i in (info_of(name, m) for m in infos) if i and i.unit})
        out[name] = ", ".join(units)
    return out
