"""Regenerate every number and figure of the paper sections of the docs from runs.

One command, rerun after any change to the engine, the blocks, the scenarios or the metrics::

    .venv/bin/python docs/make_numbers.py                  # everything (about 5 min on 2 cores)
    .venv/bin/python docs/make_numbers.py --only flagship,ablations   # some groups
    .venv/bin/python docs/make_numbers.py --list           # the groups and their blocks

Each table is written between ``<!-- numbers:NAME -->`` and ``<!-- /numbers -->`` in the files
of :data:`TARGETS` (docs/ablations.md, docs/sweeps.md, README.md, scenarios/*/README.md): a
rerun replaces the text between the markers and nothing else. A file without a block's
markers is left alone and said so (README.md is merged by hand: its blocks take effect once
the markers are in). The paper report (``cosim paper``) is written to docs/paper-report/.
Sweeps go to ``--work`` (default runs/numbers), one folder each; the same command again runs
only what is missing there (``cosim sweep`` is resumable), so a rerun after an interruption
is cheap, and ``--fresh`` starts them over. tests/scenarios/test_committed_numbers.py checks
the noise-free tables against fresh runs, so they cannot go stale silently.

Why here and not in benchmarks/: the script writes documentation (as docs/paper_variants.py
does) and measures no time; benchmarks/ holds what times the tool.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

PAPER = ROOT / "scenarios" / "paper"
ABL = PAPER / "ablations"
TARGETS = (
    ROOT / "docs" / "ablations.md",
    ROOT / "docs" / "sweeps.md",
    ROOT / "README.md",
    ROOT / "scenarios" / "architectures" / "README.md",
    ROOT / "scenarios" / "delay" / "README.md",
)
BLOCK = re.compile(r"(<!-- numbers:([\w-]+) -->\n)(.*?)(<!-- /numbers -->)", re.S)

#: the ablations: name -> (scenario stem under ablations/ or the flagship's, what it changes)
ABLATIONS: dict[str, tuple[Path, str]] = {
    "proposed": (PAPER / "proposed.yaml", "the flagship: eta = 5, K_s* = 101 I"),
    "no_adaptation": (ABL / "no_adaptation.yaml", "eta = 0 only (phi_hat stays 2), K_s* kept"),
    "no_robust_term": (ABL / "no_robust_term.yaml", "K_s* = 0 only, eta kept"),
    "conventional": (PAPER / "conventional.yaml", "both: eta = 0, K_s* = 0 (phi_hat E_s at 2)"),
    "no_compensation": (
        ABL / "no_compensation.yaml", "conventional without phi_hat E_s (phi_hat = 0)",
    ),
    "conventional_tuned": (ABL / "conventional_tuned.yaml", "conventional with K_s = 500 I"),
    "slotine_li": (ABL / "slotine_li.yaml", "Slotine-Li slave law (printed/ reading's)"),
    "proposed_printed_coriolis": (
        ABL / "proposed_printed_coriolis.yaml", "proposed, printed Coriolis matrix",
    ),
    "conventional_printed_coriolis": (
        ABL / "conventional_printed_coriolis.yaml", "conventional, printed Coriolis matrix",
    ),
}  # fmt: skip
KS_VALUES = ("10", "20", "50", "100", "200", "300", "500", "700", "1000", "2000")
WIDTHS = (("0", "0"), ("5", "-5"), ("10", "-10"), ("15", "-15"), ("20", "-20"), ("30", "-30"))
TABLE3 = {  # the paper's Table 3 (with measurement noise)
    "conventional": {
        "rmse_q1": 0.2373,
        "rmse_q2": 0.2779,
        "rmse_tau1": 0.4963,
        "rmse_tau2": 0.6713,
    },
    "proposed": {
        "rmse_q1": 0.1286,
        "rmse_q2": 0.2016,
        "rmse_tau1": 0.2135,
        "rmse_tau2": 0.2355,
    },
}


def late(m: dict, j: int) -> float | None:
    """Joint ``j``'s torque RMSE after the start-up: ``rmse_tauJ`` where the scenario also has
    the whole run's as ``rmse_tauJ_all`` (issue 21), else ``rmse_tauJ_after_1s``."""
    return m.get(f"rmse_tau{j}") if f"rmse_tau{j}_all" in m else m.get(f"rmse_tau{j}_after_1s")


def whole(m: dict, j: int) -> float | None:
    """Joint ``j``'s torque RMSE over the whole run."""
    legacy = m.get(f"rmse_tau{j}") if f"rmse_tau{j}_after_1s" in m else None
    return m.get(f"rmse_tau{j}_all", legacy)


def late_name(m: dict, j: int) -> str:
    return f"rmse_tau{j}" if f"rmse_tau{j}_all" in m else f"rmse_tau{j}_after_1s"


def fmt(x: float | None, digits: int = 4) -> str:
    if x is None or not isinstance(x, int | float) or not math.isfinite(x):
        return "-"
    if x == 0:
        return "0"
    return f"{x:.{digits}g}"


def pct(x: float | None) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"


def ci(s: dict | None, digits: int = 4, of: int | None = None) -> str:
    """A summary row as ``fmt_interval`` prints it (the mean alone where the interval is of
    zero width at these digits or undefined, ``(n=1)``); ``(n=k)`` also where ``of`` runs were
    planned and only ``k`` completed; ``none completed`` for no row."""
    from cosim.results.sweep_files import fmt_interval

    if s is None:
        return "none completed"
    text = fmt_interval(s, digits)
    if of is not None and 2 <= s["n"] < of:
        text += f" (n={s['n']})"
    return text


# ---------------------------------------------------------------- runs


def single(path: Path, overrides: list[str] | None = None) -> dict:
    """A noise-free run in this process: its metrics and a few diagnostics."""
    from cosim import api

    res = api.run(path, overrides=overrides, plots=False)
    out = {"status": res.status, "metrics": dict(res.metrics)}
    if "slave_ctrl.phi_hat[0]" in res:
        ph = res["slave_ctrl.phi_hat[0]"]
        out["phi_hat"] = (float(ph[0]), float(ph.max()), float(ph[-1]))
    return out


def sweep(
    name: str,
    scenarios: list[Path],
    work: Path,
    *,
    grid=(),
    zipped=(),
    seeds=None,
    workers: int = 2,
) -> list[dict]:
    """``cosim sweep`` through its API into ``work/name``; the summary rows."""
    from cosim import sweep as sw
    from cosim.results.sweep_files import summarise

    specs = sw.plan([str(p) for p in scenarios], list(grid), list(zipped), sw.parse_seeds(seeds))
    t0 = time.monotonic()
    res = sw.execute(specs, work / name, workers=workers)
    failed = sum(r["status"] != "complete" for r in res.rows)
    SWEPT[name] = {"planned": len(specs), "rows": res.rows}
    print(
        f"  sweep {name}: {len(specs)} runs ({res.ran} now, {failed} not complete), "
        f"{time.monotonic() - t0:.0f} s",
        flush=True,
    )
    return summarise(res.rows)


#: per sweep of this process: runs planned and the rows (status, error, point, seed)
SWEPT: dict[str, dict] = {}


def stat(summary: list[dict], scenario: Path | str, metric: str, point: dict | None = None):
    want = json.dumps(point or {}, sort_keys=True)
    for s in summary:
        if s["scenario"] == str(scenario) and s["metric"] == metric and s["point"] == want:
            return s
    return None


def paired(summary, a: Path, b: Path, metric: str, point: dict | None = None):
    return stat(summary, f"{a} - {b}", metric, point)


# ---------------------------------------------------------------- groups


def flagship(ctx: dict) -> dict[str, str]:
    p = single(PAPER / "proposed.yaml")["metrics"]
    c = single(PAPER / "conventional.yaml")["metrics"]
    rows = [
        "| scheme | rmse_q1 (rad) | rmse_q2 (rad) | rmse_tau1 / 2 after 1 s (N m) | "
        "dead-zone active 1 / 2 |",
        "|---|---|---|---|---|",
    ]
    for name, m in (("proposed", p), ("conventional", c)):
        rows.append(
            f"| {name} | {fmt(m['rmse_q1'], 3)} | {fmt(m['rmse_q2'], 3)} | "
            f"{fmt(late(m, 1), 2)} / {fmt(late(m, 2), 2)} | "
            f"{pct(m['deadzone_active1'])} / {pct(m['deadzone_active2'])} |"
        )
    words = (
        f"The whole-run torque RMSEs ({fmt(whole(p, 1), 3)} / {fmt(whole(p, 2), 3)} N m "
        f"proposed, {fmt(whole(c, 1), 3)} / {fmt(whole(c, 2), 3)} conventional) are those "
        "of the first ~50 ms, where the springs' 500-1500 N m meet the robots."
    )
    return {"flagship": "\n".join(rows) + "\n\n" + words + "\n"}


def ablations(ctx: dict) -> dict[str, str]:
    rows = [
        "| variant | scenario | what changes | rmse_q1 (rad) | rmse_q2 (rad) | "
        "rmse_tau1 / 2 after 1 s (N m) | dead-zone active 1 / 2 | phi_hat: start, largest, end |",
        "|---|---|---|---|---|---|---|---|",
    ]
    runs = {}
    for name, (path, what) in ABLATIONS.items():
        r = single(path)
        runs[name] = r
        m = r["metrics"]
        ph = r.get("phi_hat")
        phs = "-" if ph is None else " / ".join(fmt(v, 3) for v in ph)
        rel = path.relative_to(PAPER)
        rows.append(
            f"| {name} | `{rel}` | {what} | {fmt(m['rmse_q1'])} | {fmt(m['rmse_q2'])} | "
            f"{fmt(late(m, 1), 3)} / {fmt(late(m, 2), 3)} | "
            f"{pct(m['deadzone_active1'])} / {pct(m['deadzone_active2'])} | {phs} |"
        )
    ctx["ablation_runs"] = runs
    return {"ablations": "\n".join(rows) + "\n"}


def ks_scan(ctx: dict) -> dict[str, str]:
    summ = sweep(
        "ks_scan",
        [PAPER / "conventional.yaml"],
        ctx["work"],
        grid=[("slave_ctrl.K_s", list(KS_VALUES))],
        workers=ctx["workers"],
    )
    conv = PAPER / "conventional.yaml"
    rows = [
        "| K_s (N m) | rmse_q1 (rad) | rmse_q2 (rad) | rmse_tau1 / 2 after 1 s (N m) | "
        "dead-zone active 1 / 2 |",
        "|---|---|---|---|---|",
    ]
    names = {s["metric"] for s in summ}
    tn = {
        j: f"rmse_tau{j}" if f"rmse_tau{j}_all" in names else f"rmse_tau{j}_after_1s"
        for j in (1, 2)
    }
    for k in KS_VALUES:
        pt = {"slave_ctrl.K_s": k}

        def g(m, pt=pt):
            s = stat(summ, conv, m, pt)
            return None if s is None else s["mean"]

        rows.append(
            f"| {k} | {fmt(g('rmse_q1'))} | {fmt(g('rmse_q2'))} | "
            f"{fmt(g(tn[1]), 3)} / {fmt(g(tn[2]), 3)} | "
            f"{pct(g('deadzone_active1'))} / {pct(g('deadzone_active2'))} |"
        )
    return {"ks_scan": "\n".join(rows) + "\n"}


def ablations_noise(ctx: dict) -> dict[str, str]:
    names = list(ABLATIONS)
    noisy = {
        n: (
            PAPER / "proposed_noise.yaml"
            if n == "proposed"
            else PAPER / "conventional_noise.yaml"
            if n == "conventional"
            else ABL / f"{n}_noise.yaml"
        )
        for n in names
    }
    summ = sweep(
        "ablations_noise",
        [noisy[n] for n in names],
        ctx["work"],
        seeds="0:100",
        workers=ctx["workers"],
    )
    base = noisy["proposed"]
    have = {s["metric"] for s in summ}
    tn = {
        j: f"rmse_tau{j}" if f"rmse_tau{j}_all" in have else f"rmse_tau{j}_after_1s" for j in (1, 2)
    }
    rows = [
        "| variant | rmse_q1 (rad) | rmse_q2 (rad) | rmse_q1: variant - proposed | "
        "rmse_q2: variant - proposed | rmse_tau1 after 1 s (N m) | rmse_tau2 after 1 s (N m) |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in names:
        sc = noisy[n]
        d = {}
        for m in ("rmse_q1", "rmse_q2"):
            s = paired(summ, base, sc, m)
            d[m] = (
                "-"
                if s is None
                else ci(
                    {
                        **s,
                        "mean": -s["mean"],
                        "ci95_low": -s["ci95_high"],
                        "ci95_high": -s["ci95_low"],
                    }
                )
            )
        rows.append(
            f"| {n} | {ci(stat(summ, sc, 'rmse_q1'))} | {ci(stat(summ, sc, 'rmse_q2'))} | "
            f"{d['rmse_q1']} | {d['rmse_q2']} | {ci(stat(summ, sc, tn[1]), 3)} | "
            f"{ci(stat(summ, sc, tn[2]), 3)} |"
        )
    n = stat(summ, base, "rmse_q1")
    head = f"{n['n'] if n else 0} paired seeds (0 to 99), sigma 0.1 N m on both force sensors.\n\n"
    return {"ablations_noise": head + "\n".join(rows) + "\n"}


UNITS = (("rmse_q", "rad"), ("rmse_tau", "N m"), ("deadzone_active", "share of the run"))


def metric_label(scenario: Path, metric: str) -> str:
    """``metric (unit, what part of the run)``, the part read from the scenario's spec (its
    window or band), so that a table says which ``rmse_tau1`` it holds."""
    from cosim import api

    spec = {x.name: x for x in api.load(scenario).metrics}.get(metric)
    unit = next((u for pre, u in UNITS if metric.startswith(pre)), "")
    if spec is None:
        return metric
    if spec.kind == "fraction_outside" and spec.band:
        lo, hi = spec.band
        band = f"±{hi:g}" if lo == -hi else f"[{lo:g}, {hi:g}]"
        return f"{metric} ({unit} with {spec.signals[0]} outside {band})"
    if spec.window:
        t0, t1 = spec.window
        part = f"t ≥ {t0:g} s" if math.isinf(t1) else f"{t0:g} s ≤ t ≤ {t1:g} s"
    else:
        part = "whole run"
    return f"{metric} ({unit}, {part})" if unit else f"{metric} ({part})"


def rel(a: float | None, b: float | None) -> str:
    """``a / b`` as a signed percentage, ``-`` where undefined."""
    if a is None or b is None or not b or not (math.isfinite(a) and math.isfinite(b)):
        return "-"
    return f"{100 * a / b:+.1f} %"


def completed_words(name: str, scenarios: dict[str, Path], points=((None, {}),)) -> str:
    """How many of the planned runs of sweep ``name`` completed, per scheme and point (a
    dead-zone width), and why and when the others failed (their errors' first sentence with
    the numbers as ``#``, and the range of the ``t=`` they name)."""
    sw = SWEPT[name]
    rows = sw["rows"]
    done = sum(r["status"] == "complete" for r in rows)
    if done == sw["planned"]:
        return f"All {sw['planned']} runs completed."
    per = sw["planned"] // (len(scenarios) * len(points))
    parts = []
    for label, sc in scenarios.items():
        by_n: dict[int, list[str]] = {}
        for name_pt, pt in points:
            n = sum(
                r["status"] == "complete" and r["scenario"] == str(sc) and r["point"] == pt
                for r in rows
            )
            by_n.setdefault(n, []).append(str(name_pt))
        if list(by_n) == [per]:
            parts.append(f"{label}: all")
            continue
        parts.append(
            f"{label}: "
            + ", ".join(
                ("all" if n == per else str(n))
                + ("" if None in pts or pts == ["None"] else f" at b = {', '.join(pts)}")
                for n, pts in by_n.items()
            )
        )
    errors: dict[str, list[float]] = {}
    for r in rows:
        if r["status"] != "complete":
            first = (r.get("error") or r["status"]).strip().splitlines()[0]
            first = re.sub(
                r"^algebraic loop .*? did not", "algebraic loop [its blocks] did not", first
            )
            t = re.search(r"\bt=([-+.\deE]+)", first)
            key = re.sub(r"\d+(\.\d+)?([eE][-+]?\d+)?", "#", first.split(". ")[0])
            errors.setdefault(key, []).extend([float(t.group(1).rstrip("."))] if t else [])
    why = "; ".join(
        f'{len(ts) or "some"} with "{e}"'
        + (f" (t from {fmt(min(ts), 2)} to {fmt(max(ts), 2)} s)" if ts else "")
        for e, ts in sorted(errors.items(), key=lambda kv: -len(kv[1]))
    )
    return (
        f"{done} of {sw['planned']} runs completed, of {per} seeds at each point "
        f"({'; '.join(parts)}); the others failed: {why}, # standing for a number."
    )


def _table3(summ, p: Path, c: Path, metrics) -> str:
    rows = [
        "| metric | proposed: mean [95 % CI] | paper | conventional: mean [95 % CI] | paper | "
        "proposed - conventional, paired [95 % CI] | paired / conventional (paper's) |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in metrics:
        tp, tc = TABLE3["proposed"].get(m), TABLE3["conventional"].get(m)
        d, sc = paired(summ, p, c, m), stat(summ, c, m)
        change = (
            "-"
            if m.startswith("deadzone")
            else rel(None if d is None else d["mean"], None if sc is None else sc["mean"])
        )
        if tp is not None and tc is not None:
            change += f" ({rel(tp - tc, tc)})"
        rows.append(
            f"| {metric_label(p, m)} | {ci(stat(summ, p, m))} | {fmt(tp)} | {ci(sc)} | "
            f"{fmt(tc)} | {ci(d)} | {change} |"
        )
    return "\n".join(rows) + "\n"


FLAG_METRICS = (
    "rmse_q1",
    "rmse_q2",
    "rmse_tau1",
    "rmse_tau2",
    "rmse_tau1_all",
    "rmse_tau2_all",
    "deadzone_active1",
    "deadzone_active2",
)
PRINTED_METRICS = (
    "rmse_q1",
    "rmse_q2",
    "rmse_tau1",
    "rmse_tau2",
    "deadzone_active1",
    "deadzone_active2",
)


def sweeps_table3(ctx: dict) -> dict[str, str]:
    out = {}
    for key, folder, metrics in (
        ("flagship", PAPER, FLAG_METRICS),
        ("printed", PAPER / "printed", PRINTED_METRICS),
    ):
        p, c = folder / "proposed_noise.yaml", folder / "conventional_noise.yaml"
        summ = sweep(f"{key}_table3", [p, c], ctx["work"], seeds="0:100", workers=ctx["workers"])
        have = {s["metric"] for s in summ}
        head = completed_words(f"{key}_table3", {"proposed": p, "conventional": c})
        out[f"sweeps-{key}-table3"] = (
            head + "\n\n" + _table3(summ, p, c, [m for m in metrics if m in have])
        )
    return out


#: the dead-zone tables: block -> metrics (a reading's ``sweeps-KEY-deadzone`` and, for the
#: flagship, the whole-run torques and the dead-zone's activity in a second table)
DEADZONE_TABLES = {
    "flagship": {
        "sweeps-flagship-deadzone": ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2"),
        "sweeps-flagship-deadzone-whole": (
            "rmse_tau1_all",
            "rmse_tau2_all",
            "deadzone_active1",
            "deadzone_active2",
        ),
    },
    "printed": {"sweeps-printed-deadzone": ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2")},
}
DEADZONE_SEEDS = 20


def _signs(summ, p: Path, c: Path, metrics) -> str:
    """Per metric, the widths where the paired interval lies below 0, above 0, includes 0."""
    lines = []
    for m in metrics:
        where: dict[str, list[str]] = {}
        for br, bl in WIDTHS:
            d = paired(summ, p, c, m, {"deadzone.b_l": bl, "deadzone.b_r": br})
            if d is None or d["n"] < 2 or not math.isfinite(d["ci95_low"]):
                k = "fewer than 2 paired runs"
            elif d["ci95_high"] < 0:
                k = "below 0"
            elif d["ci95_low"] > 0:
                k = "above 0"
            else:
                k = "includes 0"
            where.setdefault(k, []).append(br)
        order = ("below 0", "above 0", "includes 0", "fewer than 2 paired runs")
        lines.append(
            f"- {m}: " + "; ".join(f"{k} at b = {', '.join(where[k])}" for k in order if k in where)
        )
    return "The paired interval (proposed - conventional), by width:\n\n" + "\n".join(lines) + "\n"


def sweeps_deadzone(ctx: dict) -> dict[str, str]:
    out = {}
    zipped = [("deadzone.b_r", [w[0] for w in WIDTHS]), ("deadzone.b_l", [w[1] for w in WIDTHS])]
    for key, folder in (("flagship", PAPER), ("printed", PAPER / "printed")):
        p, c = folder / "proposed_noise.yaml", folder / "conventional_noise.yaml"
        summ = sweep(
            f"{key}_deadzone",
            [p, c],
            ctx["work"],
            zipped=zipped,
            seeds=f"0:{DEADZONE_SEEDS}",
            workers=ctx["workers"],
        )
        have = {s["metric"] for s in summ}
        points = [(br, {"deadzone.b_r": br, "deadzone.b_l": bl}) for br, bl in WIDTHS]
        head = completed_words(f"{key}_deadzone", {"proposed": p, "conventional": c}, points)
        for i, (block, wanted) in enumerate(DEADZONE_TABLES[key].items()):
            metrics = [m for m in wanted if m in have]
            whole = any(m.endswith("_all") or m.startswith("deadzone") for m in metrics)
            digits = 4 if whole else 3
            rows = [
                "| b | | " + " | ".join(metric_label(p, m) for m in metrics) + " |",
                "|---|---|" + "---|" * len(metrics),
            ]
            for br, bl in WIDTHS:
                pt = {"deadzone.b_l": bl, "deadzone.b_r": br}
                for j, (label, scen) in enumerate(
                    (
                        ("proposed", p),
                        ("conventional", c),
                        ("paired difference", f"{p} - {c}"),
                    )
                ):
                    cells = " | ".join(
                        ci(stat(summ, scen, m, pt), digits, DEADZONE_SEEDS) for m in metrics
                    )
                    rows.append(f"| {br if j == 0 else ''} | {label} | {cells} |")
            text = "\n".join(rows) + "\n\n" + _signs(summ, p, c, metrics)
            out[block] = (head + "\n\n" if i == 0 else "") + text
    return out


def architectures(ctx: dict) -> dict[str, str]:
    arch = ROOT / "scenarios" / "architectures"
    rows = [
        "| run (h = 1 ms) | rmse_position (m) | rmse_force (N) | transparency_log10_rms | "
        "phase RMS (deg) |",
        "|---|---|---|---|---|",
    ]
    for n in ("peb", "dfr", "lawrence_4ch"):
        m = single(arch / f"{n}.yaml")["metrics"]
        rows.append(
            f"| `{n}` | {fmt(m['rmse_position'], 3)} | {fmt(m['rmse_force'], 3)} | "
            f"{fmt(m.get('transparency_log10_rms'), 3)} | "
            f"{fmt(m.get('transparency_phase_rms_deg'), 3)} |"
        )
    return {"architectures": "\n".join(rows) + "\n"}


def transparency_runs(ctx: dict) -> dict[str, str]:
    """The README's table of Z_t: the model against Z_e, and each run's estimate against the
    model (`cosim transparency SCENARIO --from-run RUN`, at the scenarios' own length)."""
    from cosim import api
    from cosim.analysis import transparency as tr

    arch = ROOT / "scenarios" / "architectures"
    rows = [
        "| | Z_t from the model vs Z_e: log10 RMS | phase RMS (deg) | the run's Z_t vs the "
        "model's (log10 RMS, h = 1 ms) |",
        "|---|---|---|---|",
    ]
    for n in ("peb", "dfr", "lawrence_4ch"):
        out = ctx["work"] / "transparency" / n
        sc = api.load(arch / f"{n}.yaml")
        api.run(sc, out_dir=out, plots=False)
        dg = api.validate(api.load(arch / f"{n}.yaml"))
        r = tr.analyse(dg, n)
        r.estimate = tr.estimate_from_run(dg, out)
        a = tr.agreement(r)
        rows.append(
            f"| `{n}` | {fmt(r.metrics['transparency_log10_rms'], 3)} | "
            f"{fmt(r.metrics['transparency_phase_rms_deg'], 3)} | "
            f"{fmt(a.get('run_vs_model_log10_rms'), 2)} |"
        )
    return {"transparency": "\n".join(rows) + "\n"}


DELAY = (
    "dfr_0ms",
    "dfr_20ms",
    "dfr_100ms",
    "wave_20ms",
    "wave_100ms",
    "pc_20ms",
    "pc_100ms",
    "tdpn_20ms",
    "tdpn_100ms",
)


def delay(ctx: dict) -> dict[str, str]:
    d = ROOT / "scenarios" / "delay"
    runs = {n: single(d / f"{n}.yaml")["metrics"] for n in DELAY}
    rows = [
        "| scenario | round trip | rmse_position (m) | rmse_force (N) | energy_min (J) | "
        "position_peak (m) | pc_energy_min (J) |",
        "|---|---|---|---|---|---|---|",
    ]
    for n, m in runs.items():
        rt = n.rsplit("_", 1)[1].replace("ms", " ms").replace("0 ms", "0 ms")
        rt = "0" if rt == "0 ms" else rt
        rows.append(
            f"| `{n}` | {rt} | {fmt(m.get('rmse_position'), 3)} | "
            f"{fmt(m.get('rmse_force'), 3)} | {fmt(m.get('energy_min'), 3)} | "
            f"{fmt(m.get('position_peak'), 3)} | {fmt(m.get('pc_energy_min'), 2)} |"
        )

    def gen(n):  # energy generated: -energy_min, 0 if none
        return max(0.0, -runs[n].get("energy_min", 0.0))

    def fold(a, b):
        at = a.split("_")[1].replace("ms", " ms")
        if gen(b) == 0:
            return f"removes it at {at} (none generated)"
        return f"cuts it {gen(a) / gen(b):.0f}-fold at {at} ({fmt(gen(b), 2)} J left)"

    words = (
        f"plain DFR generates {fmt(gen('dfr_20ms'), 3)} J at 20 ms and {fmt(gen('dfr_100ms'), 2)}"
        f" J at 100 ms; the one-port passivity controller {fold('dfr_20ms', 'pc_20ms')} and "
        f"{fold('dfr_100ms', 'pc_100ms')}; the two-port TDPN generates "
        f"{fmt(gen('tdpn_20ms'), 2)} / {fmt(gen('tdpn_100ms'), 2)} J and tracks within "
        f"{1000 * runs['tdpn_20ms']['rmse_position']:.1f} mm (20 ms) and "
        f"{1000 * runs['tdpn_100ms']['rmse_position']:.1f} mm (100 ms) RMS."
    )
    return {"delay": "\n".join(rows) + "\n", "delay-words": words + "\n"}


def paper_report(ctx: dict) -> dict[str, str]:
    from cosim.paper import run_paper

    out = ctx["work"] / "paper"
    made = run_paper(out)
    dest = ROOT / "docs" / "paper-report"
    dest.mkdir(exist_ok=True)
    for f in [made.report, *sorted(out.glob("*.png"))]:
        shutil.copyfile(f, dest / f.name)
    print(f"  paper report: {dest / made.report.name}", flush=True)
    return {}


GROUPS: dict[str, tuple[Callable[[dict], dict[str, str]], str]] = {
    "flagship": (flagship, "the flagship pair, noise-free (README, docs/ablations.md)"),
    "ablations": (ablations, "the ablations, noise-free (docs/ablations.md)"),
    "ks_scan": (ks_scan, "the conventional law over K_s (docs/ablations.md)"),
    "ablations_noise": (ablations_noise, "the ablations over 100 paired seeds"),
    "sweeps_table3": (sweeps_table3, "Table 3 over 100 seeds, both readings (docs/sweeps.md)"),
    "sweeps_deadzone": (sweeps_deadzone, "RMSE against the dead-zone width (docs/sweeps.md)"),
    "architectures": (architectures, "scenarios/architectures/README.md's first table"),
    "delay": (delay, "scenarios/delay/README.md's table, README's delay sentence"),
    "transparency": (transparency_runs, "README's table of Z_t, model and runs"),
    "paper_report": (paper_report, "docs/paper-report/ (cosim paper)"),
}


def update_blocks(blocks: dict[str, str], targets=TARGETS) -> set[str]:
    """Write each block into every target holding its markers; the names written."""
    written: set[str] = set()
    for path in targets:
        if not path.exists():
            continue
        text = path.read_text(encoding="utf-8")

        def sub(mt: re.Match) -> str:
            name = mt.group(2)
            if name not in blocks:
                return mt.group(0)
            written.add(name)
            return mt.group(1) + blocks[name] + mt.group(4)

        new = BLOCK.sub(sub, text)
        if new != text:
            path.write_text(new, encoding="utf-8")
            print(f"  updated {path}", flush=True)
    return written


def read_block(path: Path, name: str) -> str | None:
    """The text of block ``name`` in ``path`` (for the tests), or None."""
    for mt in BLOCK.finditer(path.read_text(encoding="utf-8")):
        if mt.group(2) == name:
            return mt.group(3)
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", help="comma-separated groups (default: all)")
    ap.add_argument("--list", action="store_true", help="list the groups")
    ap.add_argument("--work", default=str(ROOT / "runs" / "numbers"), help="sweep folders")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fresh", action="store_true", help="remove the sweep folders first")
    ap.add_argument("--print", action="store_true", help="print every block")
    args = ap.parse_args(argv)
    if args.list:
        for k, (_, what) in GROUPS.items():
            print(f"{k}: {what}")
        return 0
    names = args.only.split(",") if args.only else list(GROUPS)
    unknown = [n for n in names if n not in GROUPS]
    if unknown:
        ap.error(f"unknown group(s) {', '.join(unknown)}; --list shows them")
    work = Path(args.work)
    if args.fresh and work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    ctx = {"work": work, "workers": args.workers}
    blocks: dict[str, str] = {}
    for n in names:
        t0 = time.monotonic()
        print(f"{n}: {GROUPS[n][1]}", flush=True)
        blocks.update(GROUPS[n][0](ctx))
        print(f"  {time.monotonic() - t0:.0f} s", flush=True)
    written = update_blocks(blocks)
    for b in sorted(set(blocks) - written):
        print(
            f"no <!-- numbers:{b} --> markers in {', '.join(p.name for p in TARGETS)}: "
            "not written (--print shows it)"
        )
    if args.print:
        for b, text in blocks.items():
            print(f"\n<!-- numbers:{b} -->\n{text}<!-- /numbers -->")
    return 0


if __name__ == "__main__":
    sys.exit(main())
