"""``cosim report RUN_DIR...``: the metrics of several runs side by side, beside the paper's
Table 3 (which is for the runs with measurement noise)."""

from __future__ import annotations

import json
from pathlib import Path

from cosim.errors import CosimError

# Table 3 of the paper ("MSE", evidently RMSE: eqs 36-37), with measurement noise
PAPER_TABLE3 = {
    "paper conventional": {
        "rmse_q1": 0.2373,
        "rmse_q2": 0.2779,
        "rmse_tau1": 0.4963,
        "rmse_tau2": 0.6713,
    },
    "paper proposed": {
        "rmse_q1": 0.1286,
        "rmse_q2": 0.2016,
        "rmse_tau1": 0.2135,
        "rmse_tau2": 0.2355,
    },
}
TABLE3_ROWS = ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2")


def load_run(d: Path) -> tuple[str, dict[str, float], dict]:
    mf, rf = d / "metrics.json", d / "run.json"
    if not mf.is_file() or not rf.is_file():
        raise CosimError(
            f"{d}: not a run folder (needs metrics.json and run.json; make one "
            "with `cosim run SCENARIO --out DIR`)"
        )
    try:
        metrics = json.loads(mf.read_text())
        run = json.loads(rf.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise CosimError(f"{d}: cannot read the run's JSON files: {e}") from None
    if not isinstance(run, dict) or not isinstance(metrics, dict):
        raise CosimError(f"{d}: run.json and metrics.json must each hold a JSON object")
    bad = [
        k
        for k, v in metrics.items()
        if v is not None and (isinstance(v, bool) or not isinstance(v, int | float))
    ]
    if bad:
        raise CosimError(f"{d}/metrics.json: not numbers: {', '.join(bad)}")
    name = Path(run.get("scenario", d.name)).stem
    return name, metrics, run


def _when(run: dict) -> str:
    t = run.get("t_end")
    return f"{t:.6g} s" if isinstance(t, int | float) else "an unknown time"


def report(dirs: list[Path], *, paper: bool = True, markdown: bool = False) -> str:
    """The table as text (or markdown)."""
    cols: list[tuple[str, dict[str, float]]] = []
    notes = []
    for d in dirs:
        name, metrics, run = load_run(d)
        label = name if name not in [c for c, _ in cols] else f"{name} ({d})"
        cols.append((label, metrics))
        if run.get("status") != "complete":
            notes.append(f"{label}: {run.get('status')} at t = {_when(run)}")
    if paper:
        cols += list(PAPER_TABLE3.items())
    rows = list(TABLE3_ROWS) + sorted({k for _, m in cols for k in m} - set(TABLE3_ROWS))

    def cell(m, r):
        v = m.get(r)
        return "" if v is None else f"{v:.4f}"

    if markdown:
        lines = [
            "| metric | " + " | ".join(c for c, _ in cols) + " |",
            "|---|" + "---|" * len(cols),
        ]
        lines += [f"| {r} | " + " | ".join(cell(m, r) for _, m in cols) + " |" for r in rows]
    else:
        w0 = max(len(r) for r in rows)
        ws = [max(len(c), 8) for c, _ in cols]
        lines = [f"{'metric':<{w0}}  " + "  ".join(f"{c:>{w}}" for (c, _), w in zip(cols, ws))]
        lines.append("-" * len(lines[0]))
        for r in rows:
            lines.append(
                f"{r:<{w0}}  " + "  ".join(f"{cell(m, r):>{w}}" for (_, m), w in zip(cols, ws))
            )
    if paper:
        lines.append("")
        lines.append(
            "paper columns: Table 3, runs with measurement noise; see "
            "docs/paper-notes.md for why the numbers differ"
        )
    lines += notes
    return "\n".join(lines)
