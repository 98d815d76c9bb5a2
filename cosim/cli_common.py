"""What the ``cosim`` commands share: the ``--set`` options, argument types, the checks on
output and run folders, and escaping for the terminal."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from cosim.errors import CosimError, printable


def add_set(p: argparse.ArgumentParser) -> None:
    """``--set`` and ``--allow-extends``, as every command that reads a scenario takes them."""
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="BLOCK.PARAM=VALUE",
        help="override a parameter (repeatable); also solver.step=..., BLOCK.initial.STATE=...",
    )
    p.add_argument(
        "--allow-extends",
        action="append",
        default=None,
        metavar="DIR",
        help="let extends: read files under DIR too (repeatable); by default only the "
        "scenario's own folder tree and the shipped scenarios/",
    )


def band_arg(text: str) -> tuple[float, float]:
    """``--band F0:F1`` (Hz); an argparse type, so a bad one is a usage error (exit 2)."""
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected F0:F1 in Hz, e.g. 0.1:100, got {text!r}"
        ) from None
    if not (0.0 < lo < hi and math.isfinite(hi)):
        raise argparse.ArgumentTypeError(f"expected 0 < F0 < F1 (Hz), got {text!r}")
    return lo, hi


def not_a_run_folder(path: Path, what: str) -> None:
    from cosim.results.rundir import is_run_folder

    if is_run_folder(path):
        raise CosimError(
            f"{what} {path} is a run folder: it holds one run's files only; choose another"
        )


def run_of(run_dir: Path, scenario: str) -> None:
    """``run_dir`` is a run (``run.json``) of ``scenario``: an estimate from another
    scenario's run would be drawn as this one's."""
    from cosim.results.rundir import read_run_json

    run = read_run_json(run_dir / "run.json")
    if run is None or "scenario" not in run:
        raise CosimError(
            f"--from-run {run_dir}: not a run folder (no readable run.json); give the --out "
            "folder of `cosim run`"
        )
    recorded = str(run["scenario"])
    if Path(recorded).resolve() != Path(scenario).resolve():
        raise CosimError(
            f"--from-run {run_dir} is a run of {recorded}, not of {scenario}: give the runs in "
            "the scenarios' order"
        )


def unique_names(paths: list[str]) -> list[str]:
    """Scenario labels: the file stems, or the parent folder too where stems collide."""
    stems = [Path(p).stem for p in paths]
    out = []
    for p, stem in zip(paths, stems):
        label = stem if stems.count(stem) == 1 else f"{Path(p).parent.name}/{stem}"
        while label in out:
            label += "'"
        out.append(label)
    return out


def terminal_safe(text: str) -> str:
    """``text`` with every character that could drive a terminal escaped (``\\x1b``), line
    by line (:func:`cosim.errors.printable`): nothing from a scenario file or an FMU reaches
    the terminal raw."""
    return "\n".join(printable(line) for line in text.split("\n"))
