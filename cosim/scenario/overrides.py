"""``--set`` overrides: ``block.param=value``, ``block.initial.state=value``,
``solver.key=value`` and ``transparency.key=value`` applied to a merged scenario tree, each
value read with the scenario files' own YAML schema, each problem with what was expected.

``block.sample_time=Ts`` sets the block-level key ``sample_time`` (the block at its own
rate, :mod:`cosim.engine.rates`) where the block's type has no parameter of that name, so a
controller's rate can be swept; for a type that has one (a discrete block's own
``params.sample_time``) the parameter is set, as before: the parameter wins.
"""

from __future__ import annotations

import difflib

from cosim.errors import Location, Problem, ScenarioError
from cosim.scenario.yamlio import YMap, copy_node, load_yaml_text, ymap


class _Own:
    """The mappings one call of :func:`apply_overrides` has copied (and so may change)."""

    def __init__(self) -> None:
        self.ids: set[int] = set()

    def node(self, node: dict) -> dict:
        """``node`` itself if this call made it, else a (shallow) copy of it this call owns."""
        if id(node) in self.ids:
            return node
        out = copy_node(node) if isinstance(node, YMap) else dict(node)
        self.ids.add(id(out))
        return out

    def child(self, parent: dict, key: str, loc: Location) -> object:
        """``parent[key]`` made this call's own (a new empty mapping where it is missing);
        anything but a mapping is returned as it is, for the caller to refuse."""
        v = parent.get(key) if key in parent else None
        if key not in parent:
            v = ymap({}, loc)
            self.ids.add(id(v))
            parent[key] = v  # where it is missing: no key location (the parent's is used)
        elif isinstance(v, dict):
            v = self.node(v)
            parent[key] = v
        return v


def _has_param(btype: object, name: str) -> bool:
    """Whether block type ``btype`` (a registered type name) has a parameter ``name``; an
    unknown type is taken to have it (the override stays a parameter, refused later)."""
    from cosim.engine.registry import lookup

    cls = lookup(btype) if isinstance(btype, str) else None
    return cls is None or any(p.name == name for p in cls.params)


def apply_overrides(raw: YMap, sets: list[str]) -> YMap:
    """Apply ``--set`` overrides: ``block.param=value``, ``block.initial.state=value``,
    ``solver.key=value`` (``solver.loops.key=value``). Values are YAML (``[1, 2]``, ``1e-3``)."""
    own = _Own()
    raw = own.node(raw)
    problems: list[Problem] = []
    cl = Location("<command line>")
    for s in sets:
        if "=" not in s:
            problems.append(Problem("override", f"'--set {s}': expected NAME.PARAM=VALUE", cl))
            continue
        lhs, rhs = s.split("=", 1)
        try:
            value = load_yaml_text(rhs, "<command line>") if rhs.strip() else None
        except ScenarioError as e:
            problems.append(
                Problem("override", f"'--set {s}': bad value: {e.problems[0].message}", cl)
            )
            continue
        parts = lhs.strip().split(".")
        if len(parts) < 2 or not all(parts):
            problems.append(Problem("override", f"'--set {s}': expected NAME.PARAM=VALUE", cl))
            continue
        if parts[0] in ("solver", "transparency"):  # sections of the scenario, not blocks
            target = own.child(raw, parts[0], cl)
            if not isinstance(target, dict):
                problems.append(Problem("override", f"{parts[0]} is not a mapping", cl))
                continue
            for part in parts[1:-1]:
                if not isinstance(target, YMap):
                    break
                target = own.child(target, part, cl)
            if isinstance(target, YMap):
                target[parts[-1]] = value
                target.key_loc[parts[-1]] = cl
            else:
                problems.append(
                    Problem(
                        "override", f"'--set {s}': '{'.'.join(parts[:-1])}' is not a mapping", cl
                    )
                )
            continue
        blocks = raw.get("blocks")
        if not isinstance(blocks, dict) or parts[0] not in blocks:
            names = list(blocks) if isinstance(blocks, dict) else []
            close = difflib.get_close_matches(parts[0], names, n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            problems.append(
                Problem(
                    "override",
                    f"'--set {s}': no block '{parts[0]}'{hint}; "
                    f"blocks: {', '.join(names) or 'none'}",
                    cl,
                )
            )
            continue
        blk = blocks[parts[0]]
        if not isinstance(blk, YMap):
            problems.append(
                Problem("override", f"'--set {s}': block '{parts[0]}' is not a mapping", cl)
            )
            continue
        blk = own.child(own.child(raw, "blocks", cl), parts[0], cl)
        if parts[1:] == ["sample_time"] and not _has_param(blk.get("type"), "sample_time"):
            blk["sample_time"] = value  # the block-level key: the block at its own rate
            blk.key_loc["sample_time"] = cl
            continue
        section, key = (
            ("initial", parts[2])
            if (len(parts) == 3 and parts[1] == "initial")
            else ("params", ".".join(parts[1:]))
        )
        sec = blk.get(section)
        if isinstance(sec, YMap):
            sec = own.child(blk, section, cl)
        else:
            sec = ymap({} if not isinstance(sec, dict) else dict(sec), cl)
            own.ids.add(id(sec))
            blk[section] = sec
            blk.key_loc[section] = cl
        sec[key] = value
        sec.key_loc[key] = cl
    if problems:
        raise ScenarioError(problems)
    return raw
