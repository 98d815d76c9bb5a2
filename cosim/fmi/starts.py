"""Start values of an FMU block (``parameters:`` and ``initial:``), by variable, port or
base name, split over a port's variables and FMI 3 arrays and converted for the typed
setters: checked at validation (:func:`check_start_values`) and the same rules again when
the instance sets them (:func:`start_entries`)."""

from __future__ import annotations

from typing import Any

from cosim.fmi.model import FMUInfo, dimension_parameters, variables_of
from cosim.fmi.types import array_start, start_value


def start_entries(info: FMUInfo, key: str, value: Any) -> tuple[list[tuple[Any, Any]], list[str]]:
    """``(variable, value for its typed setter)`` pairs of one start value (an array's
    value is the list of all its elements, row-major), and the problems found (without a
    prefix). A list fills a port's variables in element order (an array takes as many
    values as it has); a single number fills every scalar of a port, never an array."""
    vs = variables_of(info, key)
    if not vs:
        close = [n for n in info.variables if n.lower().startswith(key.lower()[:2])]
        return [], [
            f"the FMU has no variable or port '{key}'"
            + (f"; similar: {', '.join(close[:6])}" if close else "")
        ]
    arrays = [v for v in vs if v.name in info.shapes]
    if len(vs) == 1:
        vals = [value]
    elif isinstance(value, list | tuple):
        total = info.port_size(vs)
        if len(value) != total:
            return [], [f"'{key}' has {total} element(s), got {len(value)} values"]
        vals, k = [], 0
        for v in vs:
            n = info.size(v)
            vals.append(list(value[k : k + n]) if v.name in info.shapes else value[k])
            k += n
    elif arrays:
        return [], [
            f"'{key}' holds the array(s) {', '.join(info.label(v) for v in arrays)}: give a "
            f"list of its {info.port_size(vs)} values"
        ]
    else:
        vals = [value] * len(vs)
    out, problems = [], []
    for v, val in zip(vs, vals):
        if v.causality in ("independent", "calculatedParameter") or (
            v.causality == "output" and v.initial != "exact"
        ):
            problems.append(f"'{v.name}' ({v.causality}) has no start value to set")
            continue
        try:
            if v.name in info.shapes:
                out.append((v, array_start(v, info.fmi_version, val, info.shapes[v.name])))
            else:
                out.append((v, start_value(v, info.fmi_version, val)))
        except ValueError as e:
            problems.append(f"'{v.name}' {e} ({v.type}), got {val!r:.40}")
    return out, problems


def check_start_values(info: FMUInfo, values: dict[str, Any], what: str) -> list[str]:
    """Names, sizes, shapes and types of start values against the model description
    (``what``: ``parameters`` or ``initial``, the messages' prefix). A structural parameter
    that sizes an array belongs in ``parameters`` (the ports' sizes are fixed from it)."""
    problems = []
    sizing = dimension_parameters(info.md) if what != "parameters" else {}
    for key, value in values.items():
        if str(key) in sizing:
            problems.append(
                f"{what}: '{key}' sets the dimension of an array; give it in the block's "
                "'parameters' (the ports' sizes are fixed from them)"
            )
            continue
        problems += [f"{what}: {p}" for p in start_entries(info, str(key), value)[1]]
    return problems


def arrays_in_use(info: FMUInfo, block: str, wires: list, starts: dict[str, Any]) -> str:
    """The FMI 3 arrays of ``block`` that a wire (``src``/``dst`` block, ``src_port`` /
    ``dst_port`` index) or a start value uses, as ``A[2,3], x[3]`` ('' for none): for
    formats without arrays (SSP 1.0)."""
    used = [
        vs
        for k, (_, vs) in enumerate(info.inputs)
        if (block, k) in {(w.dst, w.dst_port) for w in wires}
    ]
    used += [
        vs
        for k, (_, vs) in enumerate(info.outputs)
        if (block, k) in {(w.src, w.src_port) for w in wires}
    ]
    used += [variables_of(info, str(key)) for key in starts]
    return ", ".join(sorted({info.label(v) for vs in used for v in vs if v.name in info.shapes}))
