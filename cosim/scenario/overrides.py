"""``--set`` overrides: ``block.param=value``, ``block.initial.state=value``,
``solver.key=value`` and ``transparency.key=value`` applied to a merged scenario tree, each
value read with the scenario files' own YAML schema, each problem with what was expected.
"""

from __future__ import annotations

import difflib

from cosim.errors import Location, Problem, ScenarioError
from cosim.scenario.yamlio import YMap, copy_tree, load_yaml_text, ymap


def apply_overrides(raw: YMap, sets: list[str]) -> YMap:
    """Apply ``--set`` overrides: ``block.param=value``, ``block.initial.state=value``,
    ``solver.key=value`` (``solver.loops.key=value``). Values are YAML (``[1, 2]``, ``1e-3``)."""
    raw = copy_tree(raw)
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
            target = raw.setdefault(parts[0], ymap({}, cl))
            if not isinstance(target, dict):
                problems.append(Problem("override", f"{parts[0]} is not a mapping", cl))
                continue
            for part in parts[1:-1]:
                target = target.setdefault(part, ymap({}, cl))
                if not isinstance(target, dict):
                    break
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
        section, key = (
            ("initial", parts[2])
            if (len(parts) == 3 and parts[1] == "initial")
            else ("params", ".".join(parts[1:]))
        )
        sec = blk.get(section)
        if not isinstance(sec, YMap):
            sec = ymap({} if not isinstance(sec, dict) else dict(sec), cl)
            blk[section] = sec
            blk.key_loc[section] = cl
        sec[key] = value
        sec.key_loc[key] = cl
    if problems:
        raise ScenarioError(problems)
    return raw
