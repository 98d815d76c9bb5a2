"""Run every decision the paper leaves open, default vs alternatives, and tabulate the outcome.

For each decision documented in docs/paper-notes.md this script runs the default (as in
scenarios/paper/printed/proposed.yaml, the printed reading, and the scenarios extending it)
and the alternative(s), on the proposed and conventional schemes and their noisy versions, in
parallel, and writes docs/paper-variants.md: one table per decision with the metrics, the run
status and a few diagnostic numbers that explain the outcome.

Alternatives are ``--set`` overrides or small YAML diffs generated into a temporary directory
(``extends:`` with the absolute path of the scenario); scenarios/paper/*.yaml are not touched.

Usage::

    .venv/bin/python docs/paper_variants.py                 # everything, 2 processes
    .venv/bin/python docs/paper_variants.py --jobs 2 --only ks_star,deadzone_ff
    .venv/bin/python docs/paper_variants.py --list          # the decisions and their runs
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SCENARIOS = {
    "P": ROOT / "scenarios/paper/printed/proposed.yaml",
    "C": ROOT / "scenarios/paper/printed/conventional.yaml",
    "PN": ROOT / "scenarios/paper/printed/proposed_noise.yaml",
    "CN": ROOT / "scenarios/paper/printed/conventional_noise.yaml",
}
SCENARIO_NAMES = {
    "P": "proposed",
    "C": "conventional",
    "PN": "proposed_noise",
    "CN": "conventional_noise",
}
ALL4 = ("P", "C", "PN", "CN")
PROPOSED = ("P", "PN")
CONVENTIONAL = ("C", "CN")
NOISY = ("PN", "CN")
METRICS = ("rmse_q1", "rmse_q2", "rmse_tau1", "rmse_tau2")
MEASURED = ("rmse_tau1_measured", "rmse_tau2_measured")
TABLE3 = {  # the paper's Table 3 (with measurement noise)
    "conventional": (0.2373, 0.2779, 0.4963, 0.6713),
    "proposed": (0.1286, 0.2016, 0.2135, 0.2355),
}


@dataclass(frozen=True)
class Variant:
    """One option of a decision: overrides and/or a YAML diff on top of each scenario."""

    label: str
    overrides: tuple[str, ...] = ()
    yaml: str = ""  # appended to "extends: <scenario>" in a generated file
    scenarios: tuple[str, ...] | None = None  # None: the decision's scenarios
    dz_input: str = "slave_ctrl.v"  # the signal wired to deadzone.v
    default: bool = False


@dataclass(frozen=True)
class Decision:
    key: str
    title: str
    notes: str  # section of docs/paper-notes.md
    scenarios: tuple[str, ...]
    variants: tuple[Variant, ...]
    text: str = ""
    measured: bool = False  # also show the rmse_tau*_measured metrics


@dataclass(frozen=True)
class RunSpec:
    scenario: str
    overrides: tuple[str, ...]
    yaml: str
    dz_input: str

    @property
    def weight(self) -> float:
        """Rough cost, to start the long runs first."""
        w = 2.0 if self.scenario in NOISY else 1.0
        h01 = "solver.step=0.0001" in self.overrides and "solver.stop=2" not in self.overrides
        return w * (10.0 if h01 else 1.0)


FIRST_ORDER_ACC = """
blocks:
  qdd_s_est: {type: first_order, params: {n: 2, T: 0.01, mode: derivative}}
  qdd_m_est: {type: first_order, params: {n: 2, T: 0.01, mode: derivative}}
connections:
  - slave.qd -> qdd_s_est.u
  - qdd_s_est.y -> master_ctrl.qdd_s
  - master.qd -> qdd_m_est.u
  - qdd_m_est.y -> slave_ctrl.qdd_m
"""
ZERO_ACC = """
blocks:
  zero_acc: {type: constant, params: {n: 2, value: 0.0}}
connections:
  - zero_acc.y -> master_ctrl.qdd_s
  - zero_acc.y -> slave_ctrl.qdd_m
"""
REMOVED_ACC = """
connections:
  - {from: null, to: master_ctrl.qdd_s}
  - {from: null, to: slave_ctrl.qdd_m}
"""
# tau_s = DZ(v + C3.y + C5.y): slave_torque now sums before the dead-zone
FF_THROUGH_DZ = """
connections:
  - slave_ctrl.v -> slave_torque.u0
  - slave_torque.y -> deadzone.v
  - deadzone.tau -> slave.tau
"""
Y_M_WIRED = """
connections:
  - master.qdd -> master_ctrl.qdd_m
"""
X_REST_0 = ("operator.x_rest=0", "environment.x_rest=0")
X_REST_MID = ("operator.x_rest=[0.75,1.25]", "environment.x_rest=[0.75,1.25]")
LAMBDA_I = (
    "slave_ctrl.Lambda_ts=[[1,0,1,0],[0,1,0,1]]",
    "slave_ctrl.Lambda_s=[[0,0,1,0],[0,0,0,1]]",
)
NO_MASS = ("operator.mass_term=none", "environment.mass_term=none")
H01 = ("solver.step=0.0001",)
CORIOLIS_PRINTED = tuple(
    f"{b}.coriolis=printed" for b in ("master", "slave", "master_ctrl", "slave_ctrl")
)


def sigma(s: float) -> tuple[str, ...]:
    return (f"tau_h_sensor.sigma={s}", f"tau_e_sensor.sigma={s}")


DEFAULT = Variant("default (proposed.yaml)", default=True)

DECISIONS = (
    Decision(
        "tau_h_star",
        "Exogenous operator torque tau_h*",
        "11",
        ALL4,
        (
            Variant("sin(t) (default; zero crossings every ~3 s as the text says)", default=True),
            Variant("sin(0.1 t) (as printed)", ('tau_h_star.expr=["sin(0.1*t)", "sin(0.1*t)"]',)),
        ),
    ),
    Decision(
        "x_rest",
        "Spring rest positions of operator and environment",
        "10",
        ALL4,
        (
            Variant("x_rest = initial positions (default)", default=True),
            Variant("x_rest = 0", X_REST_0),
            Variant(
                "x_rest = 0, h = 0.1 ms, stop 2 s",
                (*X_REST_0, *H01, "solver.stop=2"),
                scenarios=("P", "C"),
            ),
            Variant(
                "x_rest = 0, no algebraic loop (filtered qdd, mass_term none)",
                (*X_REST_0, *NO_MASS),
                yaml=FIRST_ORDER_ACC,
                scenarios=("P", "C"),
            ),
        ),
    ),
    Decision(
        "mass_term",
        "Do the force sensors see the inertial terms m qdd?",
        "10",
        ALL4,
        (
            Variant("mass_term acceleration (default)", default=True),
            Variant("mass_term none (operator and environment)", NO_MASS),
        ),
    ),
    Decision(
        "acceleration",
        "How the controllers get the other robot's acceleration",
        "10",
        ALL4,
        (
            Variant("true plant qdd in the loop (default)", default=True),
            Variant("filtered: s/(0.01 s + 1) of the other robot's qd", yaml=FIRST_ORDER_ACC),
            Variant("none: constant 0 wired to qdd_s and qdd_m", yaml=ZERO_ACC),
            Variant(
                "none: connections removed (inputs have no default)",
                yaml=REMOVED_ACC,
                scenarios=("P",),
            ),
            Variant("filtered, and mass_term none", NO_MASS, yaml=FIRST_ORDER_ACC),
            Variant("none (constant 0), and mass_term none", NO_MASS, yaml=ZERO_ACC),
        ),
        text="The `loops` column is the run.json `algebraic_loops` entry: number of loops, "
        "loop evaluations per step, Jacobians computed.",
    ),
    Decision(
        "adaptation_regressor",
        "Master adaptation law (12): Y_mr vs Y_m",
        "2",
        ALL4,
        (
            Variant("Y_mr (default)", default=True),
            Variant(
                "Y_m, master.qdd -> master_ctrl.qdd_m",
                ("master_ctrl.adaptation_regressor=Y_m",),
                yaml=Y_M_WIRED,
            ),
            Variant(
                "Y_m, qdd_m left unwired (defaults to 0)",
                ("master_ctrl.adaptation_regressor=Y_m",),
                scenarios=("P",),
            ),
        ),
    ),
    Decision(
        "ks_star",
        "K_s* = 10 I vs 101 I, and the step",
        "3, 4",
        PROPOSED,
        (
            Variant("K_s* = 10 I, h = 1 ms (default)", default=True),
            Variant("K_s* = 101 I, h = 1 ms", ("slave_ctrl.K_s_star=101",)),
            Variant("K_s* = 101 I, h = 0.1 ms", ("slave_ctrl.K_s_star=101", *H01)),
            Variant("K_s* = 10 I, h = 0.1 ms", H01),
        ),
        text="`beta_obs` is max over the run of ||Mdot_s s_eps|| (2-norm), the quantity the "
        "gain condition's beta bounds. The conventional scheme has no K_s*.",
    ),
    Decision(
        "deadzone_ff",
        "Does tau_e + C3 (tau_h - tau_e) of (19) pass through the dead-zone?",
        "5",
        ALL4,
        (
            Variant("no: summed after the dead-zone, as printed (default)", default=True),
            Variant("yes: DZ(v + C3.y + C5.y)", yaml=FF_THROUGH_DZ, dz_input="slave_torque.y"),
        ),
        text="`max|DZ in|` is the dead-zone input: slave_ctrl.v by default, the sum "
        "v + C3.y + C5.y in the alternative.",
    ),
    Decision(
        "conventional",
        'What "conventional adaptive control" means',
        "6",
        CONVENTIONAL,
        (
            Variant("slotine_li (default)", default=True),
            Variant("proposed_frozen", ("slave_ctrl.variant=proposed_frozen",)),
        ),
    ),
    Decision(
        "theta_s0",
        "theta_hat_s(0) with theta_s = theta_s*/m",
        "7",
        PROPOSED,
        (
            Variant("divide_by_m_hat (default)", default=True),
            Variant("as_printed", ("slave_ctrl.theta_s0_mode=as_printed",)),
        ),
    ),
    Decision(
        "lambda",
        "Lambda_ts, Lambda_s",
        "8",
        PROPOSED,
        (
            Variant("as printed, A = [[1,1],[1,1]] (default)", default=True),
            Variant(
                "A = I: Lambda_ts = [[1,0,1,0],[0,1,0,1]], Lambda_s = [[0,0,1,0],[0,0,0,1]]",
                LAMBDA_I,
            ),
        ),
    ),
    Decision(
        "E_s_term",
        "phi_hat E_s: printed vs regressor",
        "9",
        PROPOSED,
        (
            Variant("printed (default)", default=True),
            Variant("regressor", ("slave_ctrl.E_s_term=regressor",)),
        ),
    ),
    Decision(
        "noise",
        "Measurement noise sigma",
        "12",
        NOISY,
        (
            Variant("sigma = 0.1 N m (default)", default=True),
            Variant("sigma = 0.01 N m", sigma(0.01)),
            Variant("sigma = 0.5 N m", sigma(0.5)),
        ),
        measured=True,
        text="rmse_tau* compare the true tau_h, tau_e; rmse_tau*_measured the noisy "
        "measurements the controllers use.",
    ),
    Decision(
        "combinations",
        "Beyond the paper: combinations that let the dead-zone matter",
        "Is Table 3 reproduced?",
        ALL4,
        (
            Variant("default (proposed.yaml)", default=True),
            Variant(
                "A = I, K_s* = 101 I, h = 1 ms",
                ("slave_ctrl.K_s_star=101", *LAMBDA_I),
                scenarios=PROPOSED,
            ),
            Variant(
                "A = I, K_s* = 101 I, h = 0.1 ms",
                ("slave_ctrl.K_s_star=101", *LAMBDA_I, *H01),
                scenarios=PROPOSED,
            ),
            Variant(
                "x_rest = [0.75, 1.25] (the meeting point) for operator and environment",
                X_REST_MID,
                scenarios=("P", "C"),
            ),
            Variant(
                "x_rest = [0.75, 1.25] for both, and DZ(v + C3.y + C5.y)",
                X_REST_MID,
                yaml=FF_THROUGH_DZ,
                dz_input="slave_torque.y",
            ),
        ),
        text="Not readings of the paper: exploratory runs for the question what would have to "
        "change for the dead-zone, and so the difference between the schemes, to show. "
        "A = I, K_s* = 101 I change only the proposed slave law (the conventional rows "
        "are the defaults); x_rest = [0.75, 1.25] puts both springs' rest at the point "
        "where the robots meet, so the interaction torques fall to the size of tau_h*.",
    ),
    Decision(
        "coriolis",
        "Coriolis matrix: derived vs printed (plants and controllers together)",
        "1",
        ALL4,
        (Variant("derived (default)", default=True), Variant("printed", CORIOLIS_PRINTED)),
    ),
)


def specs_of(d: Decision) -> list[tuple[Variant, str, RunSpec]]:
    out = []
    for v in d.variants:
        for sc in v.scenarios or d.scenarios:
            out.append((v, sc, RunSpec(sc, tuple(v.overrides), v.yaml, v.dz_input)))
    return out


# --------------------------------------------------------------------------------------------
# one run (in a worker process)


def _first_line(text: str) -> str:
    return (text or "").strip().splitlines()[0] if (text or "").strip() else ""


def _per_joint(a, fn) -> list[float]:
    import numpy as np

    if a.size == 0:
        return [math.nan] * (a.shape[1] if a.ndim == 2 else 1)
    with np.errstate(all="ignore"):
        return [float(fn(a[:, j])) for j in range(a.shape[1])]


def _diagnostics(res, spec: RunSpec) -> dict:
    import numpy as np

    from blocks.robot import ALPHA_PAPER

    d: dict = {}
    ok = np.all(np.isfinite(res.data), axis=1)
    n = int(np.argmin(ok)) if not ok.all() else len(ok)  # rows before the first non-finite

    def sig(name):
        return res.signal(name)[:n]

    d["dz_pass"] = _per_joint(np.abs(sig("deadzone.tau")) > 0.0, np.mean)
    d["max_dz_in"] = _per_joint(np.abs(sig(spec.dz_input)), np.max)
    d["max_v"] = _per_joint(np.abs(sig("slave_ctrl.v")), np.max)
    if "slave_ctrl.phi_hat[0]" in res:
        d["phi_hat_end"] = float(sig("slave_ctrl.phi_hat")[-1, 0]) if n else math.nan
    d["rms_tau_h"] = _per_joint(sig("operator.tau"), lambda x: np.sqrt(np.mean(x * x)))
    d["tau_h_crossings"] = [
        int(v)
        for v in _per_joint(
            sig("operator.tau"), lambda x: np.count_nonzero(np.diff(np.sign(x)) != 0)
        )
    ]
    d["dq_end"] = _per_joint(sig("master.q") - sig("slave.q"), lambda x: x[-1])
    if "slave_ctrl.s_eps[0]" in res and n:
        q, qd, se = sig("slave.q"), sig("slave.qd"), sig("slave_ctrl.s_eps")
        # Mdot_s = [[0, m], [m, 0]], m = -a2/2 cos(q1 - q2) (qd1 - qd2)
        m12 = -0.5 * ALPHA_PAPER[1] * np.cos(q[:, 0] - q[:, 1]) * (qd[:, 0] - qd[:, 1])
        d["beta_obs"] = float(np.max(np.hypot(m12 * se[:, 1], m12 * se[:, 0])))
    return d


def run_one(spec: RunSpec) -> dict:
    """Run one scenario variant; never raises (a crash is reported with its traceback)."""
    from cosim import api
    from cosim.errors import ScenarioError

    out: dict = {
        "status": "?",
        "error": "",
        "t_end": math.nan,
        "t_stop": math.nan,
        "metrics": {},
        "diag": {},
        "loops": None,
        "wall": 0.0,
        "traceback": "",
    }
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="paper_variants_") as tmp:
            path = SCENARIOS[spec.scenario]
            if spec.yaml:
                path = Path(tmp) / "variant.yaml"
                path.write_text(
                    f"extends: {SCENARIOS[spec.scenario]}\n{spec.yaml}", encoding="utf-8"
                )
            try:
                sc = api.load(path, overrides=list(spec.overrides))
                dg = api.validate(sc)
            except ScenarioError as e:
                out["status"] = "invalid"
                out["error"] = "; ".join(_first_line(pr.message) for pr in e.problems)
                return out
            _, res = api.simulate(dg)
        run = res.run
        out.update(
            status=run["status"],
            error=_first_line(run.get("error") or ""),
            t_end=run["t_end"],
            t_stop=run["t_stop"],
            metrics=dict(res.metrics),
            steps=run["steps"],
        )
        loops = run.get("algebraic_loops") or []
        steps = max(1, run["steps"])
        out["loops"] = [
            (len(lp["loop"]), lp["evaluations"] / steps, lp["jacobians"]) for lp in loops
        ]
        out["diag"] = _diagnostics(res, spec)
    except Exception as e:  # an engine crash, not a clean failed status
        out["status"] = "CRASH"
        out["error"] = f"{type(e).__name__}: {_first_line(str(e))}"
        out["traceback"] = traceback.format_exc()
    finally:
        out["wall"] = time.perf_counter() - t0
    return out


# --------------------------------------------------------------------------------------------
# report


def fmt(x, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, list | tuple):
        return " / ".join(fmt(v, digits) for v in x)
    if isinstance(x, float) and not math.isfinite(x):
        return "nan" if x != x else "inf"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def status_cell(r: dict) -> str:
    if r["status"] == "complete":
        return "complete"
    if r["status"] == "failed":
        return f"failed at t = {fmt(r['t_end'])} s: {r['error']}"
    return f"**{r['status']}**: {r['error']}"


def loops_cell(r: dict) -> str:
    if r["loops"] is None:
        return "-"
    if not r["loops"]:
        return "none"
    return "; ".join(f"{n} blocks, {e:.2f} ev/step, {j} jac" for n, e, j in r["loops"])


def table(d: Decision, results: dict[RunSpec, dict]) -> list[str]:
    mcols = [*METRICS, *(MEASURED if d.measured else ())]
    head = [
        "variant",
        "scenario",
        *mcols,
        "status",
        "DZ passes (j1 / j2)",
        "max\\|DZ in\\|",
        "max\\|v\\|",
        "phi_hat(T)",
        "rms tau_h",
        "tau_h sign changes",
        "dq(T)",
    ]
    if d.key == "ks_star":
        head.append("beta_obs")
    head += ["loops", "wall s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v, sc, spec in specs_of(d):
        r = results[spec]
        dg = r["diag"]
        row = [v.label, SCENARIO_NAMES[sc]]
        row += [fmt(r["metrics"].get(m)) for m in mcols]
        row += [
            status_cell(r),
            fmt(dg.get("dz_pass"), 3),
            fmt(dg.get("max_dz_in"), 3),
            fmt(dg.get("max_v"), 3),
            fmt(dg.get("phi_hat_end")),
            fmt(dg.get("rms_tau_h"), 3),
            fmt(dg.get("tau_h_crossings")),
            fmt(dg.get("dq_end"), 3),
        ]
        if d.key == "ks_star":
            row.append(fmt(dg.get("beta_obs"), 3))
        row += [loops_cell(r), f"{r['wall']:.1f}"]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |")
    return lines


def stability_lines() -> list[str]:
    from blocks.deadzone import dz_bound
    from blocks.slave_controller import stability_condition

    alpha = dz_bound(1.0, 15.0, -15.0)
    lines = [
        "## Gain condition after eq. (20)",
        "",
        "`eig_min(K_s eps + K_s*) >= alpha/m + beta/(2m)`, computed with "
        "`blocks.slave_controller.stability_condition`, `K_s = 10 I`, `eps = 0.1`, "
        f"`m = 1`, `alpha = blocks.deadzone.dz_bound(1, 15, -15) = {alpha:g}`.",
        "",
        "| K_s* | beta | lhs | rhs | margin | holds | largest beta that holds |",
        "|---|---|---|---|---|---|---|",
    ]
    for ks in (10.0, 101.0):
        for beta in (0.0, 1.0):
            c = stability_condition(10.0, ks, 0.1, alpha, beta, 1.0)
            bmax = 2.0 * (c.lhs - alpha)  # m = 1
            lines.append(
                f"| {ks:g} I | {beta:g} | {c.lhs:g} | {c.rhs:g} | {c.margin:g} | "
                f"{c.holds} | {bmax:g} |"
            )
    return lines


def table3_lines(results: dict[RunSpec, dict]) -> list[str]:
    lines = [
        "## Table 3 vs the default noisy scenarios",
        "",
        "| scheme | source | rmse_q1 | rmse_q2 | rmse_tau1 | rmse_tau2 |",
        "|---|---|---|---|---|---|",
    ]
    for name, sc in (("conventional", "CN"), ("proposed", "PN")):
        lines.append(
            f"| {name} | paper Table 3 | " + " | ".join(f"{x:g}" for x in TABLE3[name]) + " |"
        )
        r = results.get(RunSpec(sc, (), "", "slave_ctrl.v"))
        if r:
            lines.append(
                f"| {name} | {SCENARIO_NAMES[sc]}.yaml (this run) | "
                + " | ".join(fmt(r["metrics"].get(m)) for m in METRICS)
                + " |"
            )
    return lines


def code_version() -> str:
    """``git describe``-like id of the engine and block code the runs used."""
    import subprocess

    def git(*args):
        r = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
        return r.stdout.strip() if r.returncode == 0 else "?"

    dirty = git("status", "--porcelain", "--", "cosim", "blocks", "scenarios", "fmus")
    return git("rev-parse", "--short", "HEAD") + (" + uncommitted changes" if dirty else "")


def write_report(
    path: Path, decisions, results: dict[RunSpec, dict], total_wall: float, jobs: int, version: str
) -> None:
    lines = [
        "# Paper variants: every open decision, default vs alternatives",
        "",
        f"Generated by `docs/paper_variants.py` ({len(results)} runs, {total_wall:.0f} s "
        f"wall on {jobs} processes) at commit {version}. Do not edit by hand: rerun the "
        "script. The decisions are discussed in docs/paper-notes.md (section numbers in "
        "each heading).",
        "",
        "All runs: 20 s, h = 1 ms unless the variant says otherwise, the scenario files of "
        "scenarios/paper plus the listed `--set` overrides or a generated YAML diff "
        "(see the script). Metrics are RMSE over the recorded samples (see notes section "
        "13); for a failed run they cover the samples up to the failure.",
        "",
        "Columns: `DZ passes` is the fraction of samples where the dead-zone output is "
        "nonzero (per joint); `max|DZ in|` the largest dead-zone input; `max|v|` the "
        "largest |slave_ctrl.v|; `phi_hat(T)` the final estimate of 1/m (proposed "
        "controller only); `rms tau_h` the RMS operator torque (scale for rmse_tau); "
        "`tau_h sign changes` how often tau_h changes sign (the paper's force zero "
        "crossings); "
        "`dq(T)` the final q_m - q_s; `loops`: algebraic loops the engine solved "
        "(blocks in the loop, loop evaluations per step, Jacobians); `wall s` the "
        "wall time of the run in its worker. Values per joint are `joint 1 / joint 2`.",
        "",
    ]
    lines += [*table3_lines(results), "", *stability_lines(), ""]
    crashes = []
    for d in decisions:
        where = f"section {d.notes}" if d.notes[0].isdigit() else f'"{d.notes}"'
        lines += [f"## {d.title} (paper-notes {where})", ""]
        if d.text:
            lines += [d.text, ""]
        lines += [*table(d, results), ""]
        for v, sc, spec in specs_of(d):
            r = results[spec]
            if r["status"] == "CRASH" and spec not in [c[0] for c in crashes]:
                crashes.append((spec, v, sc, r))
    if crashes:
        lines += ["## Engine crashes (exceptions, not a clean failed status)", ""]
        for _spec, v, sc, r in crashes:
            lines += [
                f"### {v.label} on {SCENARIO_NAMES[sc]}",
                "",
                "```",
                r["traceback"].rstrip(),
                "```",
                "",
            ]
    path.write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")


# --------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--only", default="", help="comma-separated decision keys")
    ap.add_argument("--out", default=str(ROOT / "docs/paper-variants.md"))
    ap.add_argument("--list", action="store_true", help="list decisions and runs, run nothing")
    a = ap.parse_args(argv)
    decisions = [d for d in DECISIONS if not a.only or d.key in a.only.split(",")]
    if a.only and len(decisions) != len(a.only.split(",")):
        ap.error(f"unknown decision in --only; known: {', '.join(d.key for d in DECISIONS)}")
    specs: dict[RunSpec, None] = {}
    for d in decisions:
        for v, sc, spec in specs_of(d):
            if a.list:
                print(f"{d.key:22s} {SCENARIO_NAMES[sc]:20s} {v.label}")
            specs.setdefault(spec)
    print(f"{len(specs)} distinct runs on {a.jobs} processes", flush=True)
    if a.list:
        return 0
    t0 = time.perf_counter()
    version = code_version()
    results: dict[RunSpec, dict] = {}
    order = sorted(specs, key=lambda s: -s.weight)
    with ProcessPoolExecutor(max_workers=a.jobs) as ex:
        futs = {ex.submit(run_one, s): s for s in order}
        for i, f in enumerate(as_completed(futs), 1):
            s = futs[f]
            r = results[s] = f.result()
            print(
                f"[{i}/{len(specs)}] {time.perf_counter() - t0:6.0f} s  "
                f"{SCENARIO_NAMES[s.scenario]:18s} {r['status']:8s} {r['wall']:5.1f} s  "
                f"{' '.join(s.overrides)} {'+yaml' if s.yaml else ''}",
                flush=True,
            )
    if code_version() != version:  # the code changed under the runs
        version = f"{version} (changed to {code_version()} during the runs: rerun)"
        print(f"warning: code changed during the runs: {version}", file=sys.stderr)
    write_report(Path(a.out), decisions, results, time.perf_counter() - t0, a.jobs, version)
    print(f"wrote {a.out} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
