"""Start values of an FMU block (``parameters:`` and ``initial:``), by variable, port or
base name, split over a port's variables and FMI 3 arrays and converted for the typed
setters: checked at validation (:func:`check_start_values`) and the same rules again when
the instance sets them (:func:`start_entries`). A start value given for an input is also the
value that input holds while no wire drives it (:func:`input_ports`), in every engine, as
FMI has it and as other tools read the same start values (SSP export, ``fmpy``)."""

from __future__ import annotations

import re
from typing import Any

from cosim.engine.block import Port
from cosim.fmi.model import INDEXED_NAMES, FMUInfo, dimension_parameters, variables_of
from cosim.fmi.types import array_start, start_floats, start_value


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
            problems.append(
                f"'{v.name}' ({v.causality}) has no start value to set" + _set_by(info, v)
            )
            continue
        try:
            if v.name in info.shapes:
                typed = array_start(v, info.fmi_version, val, info.shapes[v.name])
            else:
                typed = start_value(v, info.fmi_version, val)
        except ValueError as e:
            problems.append(f"'{v.name}' {e} ({v.type}), got {val!r:.40}")
            continue
        if v.causality == "structuralParameter" and (bad := _out_of_range(v, typed)):
            problems.append(bad)
            continue
        out.append((v, typed))
    return out, problems


_INIT_WORDS = re.compile(r"0|start|init", re.IGNORECASE)
_PARAMETERS = ("parameter", "structuralParameter")


def _set_by(info: FMUInfo, v: Any) -> str:
    """Where a variable with no start value of its own (an output the FMU calculates) gets its
    initial value, as a hint: the parameters its ``<InitialUnknowns>`` entry depends on,
    where the model description gives them, else the parameters whose name holds the
    variable's (or its base's) name and ``0``, ``start`` or ``init`` (``q1_0``, ``q_start``)."""
    for unk in getattr(info.md, "initialUnknowns", None) or []:
        if unk.variable is v and unk.dependencies is not None:
            deps = [d.name for d in unk.dependencies if d.causality in _PARAMETERS]
            if deps:
                return (
                    f"; its initial value is calculated from {', '.join(deps[:8])} "
                    "(<InitialUnknowns>): set that in 'parameters' instead"
                )
            break
    base = next((m["base"] for pat in INDEXED_NAMES if (m := pat.match(v.name))), v.name)
    keys = {v.name.lower(), re.sub(r"\W", "", v.name).lower(), base.lower()}
    names = [
        n
        for n, w in info.variables.items()
        if w.causality in _PARAMETERS
        and any(k in n.lower() for k in keys)
        and _INIT_WORDS.search(n.lower().replace(base.lower(), "", 1))
    ]
    if not names:
        return ""
    return (
        f"; parameters that may set its initial value (by name): {', '.join(names[:8])}: "
        "set one of those in 'parameters' instead"
    )


def input_ports(info: FMUInfo, starts: dict[str, Any]) -> tuple[Port, ...]:
    """The FMU's input ports, each with the value it holds while no wire drives it (its
    ``default``): per variable, the last of ``starts`` (the block's ``parameters:`` then
    ``initial:``, by variable, port or base name) that sets it, else the model
    description's start (an FMI 3 array's elements as many as its resolved size); a port
    with a variable that has neither has no default (it must be wired). Values in the
    variables' own units, as the diagram's floats (a Boolean 0.0/1.0, an Enumeration its
    item's value). Start values that do not fit are left to :func:`check_start_values`."""
    given: dict[str, list[float]] = {}
    for key, value in starts.items():
        for v, val in start_entries(info, str(key), value)[0]:
            if v.causality == "input":
                given[v.name] = [float(x) for x in (val if isinstance(val, list) else [val])]

    def default(vs: list[Any]) -> tuple[float, ...] | None:
        vals = [given[v.name] if v.name in given else start_floats(v, info.size(v)) for v in vs]
        return None if any(s is None for s in vals) else tuple(x for s in vals for x in s)

    return tuple(
        Port(n, info.port_size(vs), ", ".join(info.label(v) for v in vs), default=default(vs))
        for n, vs in info.inputs
    )


def _bound(v: Any, key: str) -> float | None:
    """``v``'s ``min`` or ``max`` (its own, else its declared type's) as a float, or None."""
    x = getattr(v, key, None)
    if x is None:
        x = getattr(getattr(v, "declaredType", None), key, None)
    try:
        return None if x is None else float(x)
    except (TypeError, ValueError):
        return None


def _out_of_range(v: Any, typed: Any) -> str | None:
    """Why the (converted) start value of structural parameter ``v`` is outside its
    ``min``/``max`` (FMI 3; the FMU would refuse it in Configuration Mode), or None."""
    lo, hi = _bound(v, "min"), _bound(v, "max")
    if lo is None and hi is None:
        return None
    vals = typed if isinstance(typed, list) else [typed]
    for i, x in enumerate(vals):
        if isinstance(x, int | float) and not ((lo is None or x >= lo) and (hi is None or x <= hi)):
            where = f"[{i}] " if isinstance(typed, list) else ""
            return (
                f"structural parameter '{v.name}' {where}must be in "
                f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
                f" (its min/max), got {x!r}"
            )
    return None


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
