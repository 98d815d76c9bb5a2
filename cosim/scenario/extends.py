"""``extends``: a scenario file loaded with the files it builds on, merged.

``extends`` merges mappings recursively (the extending file wins; ``null`` deletes a key; a
block given another ``type`` is replaced whole, its parameters starting afresh), and
merges ``connections`` by destination: a connection to the same ``to`` replaces the base's,
``{to: x.u, from: null}`` removes it. Everything keeps its file and line for error messages.

``extends`` reads only files under the folder of the scenario that was loaded (its subfolders
included), under the project's shipped ``scenarios/`` folder, and under the folders given as
``allow_extends``: every path is resolved (symlinks followed, ``..`` applied) before it is
checked, and a file outside them is refused unread. A relative name is looked for beside the
file first, then in the shipped ``scenarios/`` (``extends: architectures/base.yaml`` works
from any folder).

Loading is bounded as each file is (:mod:`cosim.scenario.yamlio`): at most
:data:`MAX_EXTENDS_FILES` files in all (a list of bases counts each, a base extended twice
twice), merging does at most :data:`~cosim.scenario.yamlio.MAX_VALUES` steps (a part two
trees share through an alias is merged once, and shared in the result), and the merged tree
holds at most ``MAX_VALUES`` values with its aliases expanded. The tree returned remembers
the folders it was allowed to read from (``trusted_roots``), for the loader's notes on FMUs
loaded from elsewhere.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from cosim.errors import Location, Problem, ScenarioError
from cosim.scenario.yamlio import (
    BOUNDED_VALUES,
    MAX_VALUES,
    YList,
    YMap,
    load_yaml_file,
    load_yaml_text,
    tree_size_problem,
    where,
    ymap,
)

MAX_EXTENDS_DEPTH = 10
#: files one scenario may be merged from (itself and every base, each time it is extended)
MAX_EXTENDS_FILES = 50
# the project's shipped scenarios (and their fragments), which any scenario may extend
SHIPPED_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def extends_roots(
    top_dir: str | Path, allow_extends: list[str | Path] | None = None
) -> tuple[Path, ...]:
    """The folders ``extends`` may read from, resolved: ``top_dir`` (the folder of the scenario
    that was loaded), the shipped :data:`SHIPPED_SCENARIOS` and each of ``allow_extends``
    (one folder given alone, not in a list, is one folder: never split into characters)."""
    extra = [allow_extends] if isinstance(allow_extends, str | Path) else list(allow_extends or ())
    roots = [Path(top_dir), SHIPPED_SCENARIOS, *(Path(a) for a in extra)]
    return tuple(dict.fromkeys(Path(_real(r, "a folder extends may read from")) for r in roots))


def _real(path: str | Path, what: str) -> str:
    """``path`` resolved (symlinks followed, ``..`` applied); a :class:`ScenarioError` for a
    name no file can have (a NUL in it)."""
    try:
        return os.path.realpath(path)
    except (OSError, ValueError) as e:
        raise ScenarioError(
            [
                Problem(
                    "file", f"{what}: {str(path)!r} is not a usable path ({e})", Location(str(path))
                )
            ]
        ) from None


class _Budget:
    """What one load may still do: files to read, merge steps to take."""

    def __init__(self) -> None:
        self.files = MAX_EXTENDS_FILES
        self.merge_steps = MAX_VALUES

    def read(self, path: Path, loc: Location) -> None:
        """Count one more file read; refuse past :data:`MAX_EXTENDS_FILES`."""
        self.files -= 1
        if self.files < 0:
            raise ScenarioError(
                [
                    Problem(
                        "extends",
                        f"reading {path} would make more than {MAX_EXTENDS_FILES} files merged "
                        "into one scenario (each base counts each time it is extended): "
                        "extend fewer bases",
                        loc,
                    )
                ]
            )


def _finished(tree: YMap, roots: tuple[Path, ...], top: str) -> YMap:
    """The merged ``tree`` of file ``top``, checked for its size with aliases expanded,
    knowing its roots."""
    bad = tree_size_problem(tree, "the scenario merged with its bases", Location(top, 1))
    if bad is not None:
        raise ScenarioError([bad])
    tree.trusted_roots = roots
    return tree


def load_raw(path: str | Path, *, allow_extends: list[str | Path] | None = None) -> YMap:
    """Load ``path`` and everything it ``extends``, merged (no parsing beyond that). Bases are
    read only from :func:`extends_roots` of ``path``'s folder and ``allow_extends``."""
    path = Path(path)
    roots = extends_roots(path.parent, allow_extends)
    tree = _load_raw(path, roots, 0, (), _Budget(), Location(str(path)))
    return _finished(tree, roots, str(path))


def load_raw_text(
    text: str,
    filename: str = "<scenario>",
    base_dir: str = ".",
    *,
    allow_extends: list[str | Path] | None = None,
) -> YMap:
    """Like :func:`load_raw` for a YAML string; ``extends`` is relative to, and rooted at,
    ``base_dir``."""
    doc = load_yaml_text(text, filename)
    roots = extends_roots(base_dir, allow_extends)
    budget = _Budget()
    budget.read(Path(filename), Location(filename))
    tree = _resolve_extends(doc, Path(base_dir), filename, roots, 0, (), budget)
    return _finished(tree, roots, filename)


def _load_raw(
    path: Path,
    roots: tuple[Path, ...],
    depth: int,
    seen: tuple[str, ...],
    budget: _Budget,
    loc: Location,
) -> YMap:
    key = _real(path, "scenario file")
    if key in seen:
        chain = " -> ".join([*seen, key])
        raise ScenarioError([Problem("extends", f"circular extends: {chain}", Location(str(path)))])
    if depth > MAX_EXTENDS_DEPTH:
        raise ScenarioError(
            [
                Problem(
                    "extends",
                    f"extends nested deeper than {MAX_EXTENDS_DEPTH}",
                    Location(str(path)),
                )
            ]
        )
    budget.read(path, loc)
    doc = load_yaml_file(path)
    return _resolve_extends(doc, path.parent, str(path), roots, depth, (*seen, key), budget)


def _extends_problem(b: str, bp: Path, roots: tuple[Path, ...], loc: Location) -> Problem | None:
    """Why base ``b`` (at ``bp``) may not be read, or ``None``; it is resolved, not opened."""
    try:
        real = Path(os.path.realpath(bp))
    except (OSError, ValueError) as e:  # a NUL in the name, a name too long
        return Problem("extends", f"base scenario {b!r}: not a usable path ({e})", loc)
    if any(real == r or r in real.parents for r in roots):
        return None
    return Problem(
        "extends",
        f"base scenario {b!r} resolves to {real}, outside the folders a scenario may extend "
        f"from ({', '.join(map(str, roots))}); it was not read. Move it under the scenario's "
        "folder, or allow its folder with --allow-extends DIR (allow_extends=[DIR] in the "
        "Python API)",
        loc,
    )


def _resolve_extends(
    doc: Any,
    base_dir: Path,
    filename: str,
    roots: tuple[Path, ...],
    depth: int,
    seen: tuple[str, ...],
    budget: _Budget,
) -> YMap:
    if doc is None:
        doc = ymap({}, Location(filename, 1))
    if not isinstance(doc, YMap):
        raise ScenarioError(
            [
                Problem(
                    "structure",
                    "a scenario file must be a mapping (keys blocks, connections, solver, ...)",
                    where(doc) if isinstance(doc, YList) else Location(filename, 1),
                )
            ]
        )
    ext = doc.get("extends")
    if ext is None:
        return doc
    bases = ext if isinstance(ext, list) else [ext]
    merged: YMap | None = None
    for b in bases:
        if not isinstance(b, str):
            raise ScenarioError(
                [
                    Problem(
                        "extends",
                        "extends must be a file name or a list of file names",
                        doc.where("extends"),
                    )
                ]
            )
        bp = base_dir / b
        refused = _extends_problem(b, bp, roots, doc.where("extends"))
        if refused is not None:
            raise ScenarioError([refused])
        looked = [bp]
        if not _exists(bp) and not Path(b).is_absolute():
            # a relative name not beside the file: the shipped scenarios' (a copied variant
            # extends architectures/base.yaml from anywhere)
            shipped = SHIPPED_SCENARIOS / b
            if _extends_problem(b, shipped, roots, doc.where("extends")) is None:
                looked.append(shipped)
                if _exists(shipped):
                    bp = shipped
        if not _exists(bp):
            raise ScenarioError(
                [
                    Problem(
                        "extends",
                        f"base scenario '{b}' not found (looked for "
                        + " and ".join(map(str, looked))
                        + ")",
                        doc.where("extends"),
                    )
                ]
            )
        base = _load_raw(bp, roots, depth + 1, seen, budget, doc.where("extends"))
        merged = base if merged is None else _merge(merged, base, budget, doc.where("extends"))
    child = YMap({k: v for k, v in doc.items() if k != "extends"})
    child.loc, child.key_loc = doc.loc, dict(doc.key_loc)
    return _merge(merged, child, budget, doc.where("extends"))


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except (OSError, ValueError):  # a name too long for the file system
        return False


def merge(base: Any, over: Any, path: tuple = ()) -> Any:
    """Merge ``over`` onto ``base`` (both raw YAML trees); see the module docstring. Neither
    is changed; the result shares what it does not change with them."""
    return _Merger(MAX_VALUES).merge(base, over, path)


def _merge(base: Any, over: Any, budget: _Budget, loc: Location) -> Any:
    """:func:`merge` within ``budget``'s merge steps (a :class:`ScenarioError` at ``loc``,
    the ``extends`` that asked for it, past them)."""
    m = _Merger(budget.merge_steps)
    try:
        return m.merge(base, over, ())
    except _OutOfSteps:
        raise ScenarioError(
            [
                Problem(
                    "extends",
                    f"merging the bases takes more than {MAX_VALUES:,} steps (keys merged, "
                    f"with aliases expanded): {BOUNDED_VALUES}, or extend smaller bases",
                    loc,
                )
            ]
        ) from None
    finally:
        budget.merge_steps = m.steps


class _OutOfSteps(Exception):
    pass


class _Merger:
    """One :func:`merge`, counting its steps (a key of ``over`` merged is one, and so is a
    connection of either side when the two lists are merged by destination). Two mappings
    merged once are not merged again where the trees share them (aliases): the result is
    remembered by the pair and the part of the path the rules read (its first key, its last
    and whether it has 0, 1 or more keys), and shared."""

    def __init__(self, steps: int):
        self.steps = steps
        self.done: dict[tuple, Any] = {}

    def merge(self, base: Any, over: Any, path: tuple) -> Any:
        if not (isinstance(base, YMap) and isinstance(over, YMap)):
            return over
        memo = (id(base), id(over), min(len(path), 2), path[:1], path[-1:])
        done = self.done.get(memo)
        if done is not None:
            return done
        self.steps -= len(over)
        if self.steps < 0:
            raise _OutOfSteps
        out = YMap(base)
        out.loc, out.key_loc = base.loc, dict(base.key_loc)
        for k, v in over.items():
            if v is None and path and path[0] in ("blocks", "metrics", "plots"):
                out.pop(k, None)
                out.key_loc.pop(k, None)
                continue
            if path == () and k == "connections":
                for side in (base.get(k), v):
                    self.steps -= len(side) if isinstance(side, list) else 0
                if self.steps < 0:
                    raise _OutOfSteps
                out[k] = _merge_connections(base.get(k), v)
            elif (
                path == ("blocks",)
                and isinstance(v, YMap)
                and isinstance(out.get(k), YMap)
                and "type" in v
                and v["type"] != out[k].get("type")
            ):
                out[k] = v  # a block of another type: its parameters start afresh
            elif (
                k in out
                and isinstance(out[k], YMap)
                and isinstance(v, YMap)
                and not (path[-1:] == ("params",) or path[-1:] == ("initial",))
            ):
                out[k] = self.merge(out[k], v, (*path, k))
            else:
                out[k] = v
            out.key_loc[k] = over.where(k)
        self.done[memo] = out
        return out


def _conn_dest(c: Any) -> str | None:
    if isinstance(c, str) and "->" in c:
        return c.split("->", 1)[1].strip()
    if isinstance(c, dict) and isinstance(c.get("to"), str):
        return c["to"].replace(" ", "")
    return None


def _merge_connections(base: Any, over: Any) -> Any:
    if not isinstance(base, YList) or not isinstance(over, YList):
        return over
    out = YList()
    out.loc = over.loc
    out.item_loc = []
    by_dest = {}
    for i, c in enumerate(base):
        d = _conn_dest(c)
        by_dest[d] = len(out)
        out.append(c)
        out.item_loc.append(base.where(i))
    removed = set()
    for i, c in enumerate(over):
        d = _conn_dest(c)
        is_removal = isinstance(c, dict) and "from" in c and c["from"] is None
        if d is not None and d in by_dest and by_dest[d] not in removed:
            j = by_dest[d]
            if is_removal:
                removed.add(j)
            else:
                out[j] = c
                out.item_loc[j] = over.where(i)
            continue
        if is_removal:
            continue  # removing something the base does not have: nothing to do
        out.append(c)
        out.item_loc.append(over.where(i))
    keep = [j for j in range(len(out)) if j not in removed]
    res = YList(out[j] for j in keep)
    res.loc, res.item_loc = out.loc, [out.item_loc[j] for j in keep]
    return res


# --------------------------------------------------------------------------------------------
# command-line overrides
