"""The layout is part of the design: no import cycle between modules, and a lower room never
imports a higher one. Imports are read from the source (every ``import`` statement, also those
inside functions), so a lazy import cannot hide a cycle."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("cosim", "blocks", "fmus")

#: rooms from the bottom up; a module may import its own room and the rooms below it
ROOMS: list[tuple[str, tuple[str, ...]]] = [
    ("base", ("cosim.errors", "cosim._version", "=cosim")),  # =: the package __init__ alone
    ("fmu build", ("fmus",)),
    ("engine", ("cosim.engine",)),
    ("scenario files", ("cosim.scenario",)),
    ("block library", ("blocks",)),
    ("FMI", ("cosim.fmi",)),
    ("compiled engine", ("cosim.compiled",)),
    ("results", ("cosim.results",)),
    ("analysis", ("cosim.analysis",)),
    (
        "API and CLI",
        (
            "cosim.api",
            "cosim.cli",
            "cosim.cli_common",
            "cosim.cli_analysis",
            "cosim.describe",
            "cosim.testing",
            "cosim.sweep",
            "cosim.ssp",
            "cosim.paper",
            "cosim.__main__",
        ),
    ),
]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    found = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            found[module_name(f)] = f
    return found


def imports_of(path: Path, name: str, known: set[str]) -> set[str]:
    """The project modules ``path`` imports (``from a.b import c`` is ``a.b.c`` where that is
    a module, else ``a.b``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                up = up[: len(up) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
            ]
        else:
            continue
        for t in targets:
            while t and t not in known:  # import a.b.c of a package: the deepest known module
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def room_of(module: str) -> int:
    best, rank = -1, -1
    for r, (_, prefixes) in enumerate(ROOMS):
        for p in prefixes:
            if p.startswith("="):  # this module only, not its subpackages
                if module == p[1:]:
                    return r
                continue
            if (module == p or module.startswith(p + ".")) and len(p) > best:
                best, rank = len(p), r
    assert rank >= 0, f"module {module} belongs to no room: add it to ROOMS"
    return rank


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {m: imports_of(p, m, known) for m, p in mods.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (the engine's own SCC
    finder, which also finds the diagrams' algebraic loops)."""
    from cosim.engine.diagram import strongly_connected

    full = {v: set(ws) for v, ws in edges.items()}
    for ws in edges.values():
        for w in ws:
            full.setdefault(w, set())
    return sorted(sorted(c) for c in strongly_connected(full) if len(c) > 1)


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_between_modules():
    assert cycles(graph()) == []


def test_a_lower_room_never_imports_a_higher_one():
    wrong = [
        f"{m} ({ROOMS[room_of(m)][0]}) imports {d} ({ROOMS[room_of(d)][0]})"
        for m, deps in graph().items()
        for d in sorted(deps)
        if room_of(d) > room_of(m)
    ]
    assert wrong == []


@pytest.mark.parametrize("folder", ["cosim", "blocks", "fmus"])
def test_no_module_over_about_600_lines(folder):
    long = {
        module_name(f): n
        for f in (ROOT / folder).rglob("*.py")
        if (n := len(f.read_text(encoding="utf-8").splitlines())) > 650
    }
    assert long == {}


def test_block_maths_have_one_code_path():
    """No block tests for a traced value (``x.__class__ is Sym``) to run a second copy of its
    branches: the branch is written once, in a form floats and the tracer both accept."""
    offenders = [
        f"{f.relative_to(ROOT)}:{node.lineno}"
        for f in sorted((ROOT / "blocks").rglob("*.py"))
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8")))
        if isinstance(node, ast.Name) and node.id == "Sym"
    ]
    assert offenders == []


@pytest.mark.parametrize(
    "module", ["cosim.errors", "cosim.engine.master", "cosim.scenario.loader", "cosim.fmi.model"]
)
def test_importing_a_room_loads_no_room_above_it(module):
    """What Python really loads (package __init__ files included), not only what the module's
    own imports say: a lower room must be usable without the rooms above it."""
    import subprocess
    import sys

    code = f"import sys, {module}; print('\\n'.join(sorted(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    ).stdout.split()
    mine = room_of(module)
    known = set(modules())
    above = [m for m in out if m in known and room_of(m) > mine]
    assert above == []
