"""An FMU's model description, read and checked before any run: FMI version, interface, ports
grouped from ``q[1]``/``q_1`` names or mapped explicitly, output dependencies (feedthrough),
start values checked against variable names, sizes and types, and ``cosim fmu inspect``.
"""

from __future__ import annotations

import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.errors import FMUError

INDEXED_NAMES = [
    re.compile(r"^(?P<base>.+)\[(?P<i>\d+)\]$"),
    re.compile(r"^(?P<base>.+)_(?P<i>\d+)$"),
]


def platform_folders(fmi_version: int) -> list[str]:
    """Binary folder names this machine can load, for FMI 2 (``linux64``) or 3."""
    import fmpy

    if fmi_version == 2:
        return [fmpy.platform]
    return [fmpy.platform_tuple]


@dataclass
class FMUInfo:
    """What the model description says, reduced to what the master needs."""

    path: Path
    md: Any
    fmi_version: int
    inputs: list[tuple[str, list[Any]]]  # port name, variables in element order
    outputs: list[tuple[str, list[Any]]]
    feedthrough: dict[str, tuple[str, ...] | None]
    can_get_set_state: bool
    variables: dict[str, Any] = field(default_factory=dict)


def _group(
    variables: list[Any],
    explicit: dict[str, list[str]],
    by_name: dict[str, Any],
    problems: list[str],
    causality: str,
) -> list[tuple[str, list[Any]]]:
    taken: set[str] = set()
    ports: list[tuple[str, list[Any]]] = []
    for port, names in explicit.items():
        vs = [v for v in variables if v.name in names]
        if not vs:
            continue
        missing = [n for n in names if n not in by_name]
        if missing:
            continue  # reported by the caller
        order = {n: i for i, n in enumerate(names)}
        ports.append((port, sorted(vs, key=lambda v: order[v.name])))
        taken.update(names)
    groups: dict[str, list[tuple[int, Any]]] = {}
    for v in variables:
        if v.name in taken:
            continue
        for pat in INDEXED_NAMES:
            m = pat.match(v.name)
            if m:
                groups.setdefault(m["base"], []).append((int(m["i"]), v))
                break
        else:
            groups.setdefault(v.name, []).append((0, v))
    for base, items in groups.items():
        name = re.sub(r"\W", "_", base)
        if any(name == p for p, _ in ports):
            problems.append(
                f"{causality} port '{name}' is both mapped and automatic; name the "
                "port differently in 'ports'"
            )
            continue
        ports.append((name, [v for _, v in sorted(items, key=lambda iv: iv[0])]))
    return ports


def read_fmu(path: Path, port_map: dict[str, list[str]] | None = None) -> FMUInfo:
    """Read and check an FMU for co-simulation; raise :class:`FMUError` with what to do."""
    from fmpy import read_model_description

    if not path.is_file():
        raise FMUError(f"FMU file not found: {path}")
    if not zipfile.is_zipfile(path):
        raise FMUError(f"{path} is not an FMU (not a zip archive)")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as e:
        raise FMUError(f"{path}: cannot read modelDescription.xml: {e}") from None
    version = int(str(md.fmiVersion).split(".")[0]) if md.fmiVersion else 0
    if version not in (2, 3):
        raise FMUError(f"{path}: FMI {md.fmiVersion} is not supported (FMI 2.0 and 3.0 are)")
    cs = md.coSimulation
    if cs is None:
        kinds = "Model Exchange" if md.modelExchange is not None else "no interface"
        raise FMUError(
            f"{path}: the FMU offers {kinds} only; teleop-cosim runs co-simulation "
            "FMUs: export it with Co-Simulation (a built-in solver) enabled"
        )
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    folders = platform_folders(version)
    ident = cs.modelIdentifier
    have = sorted(
        {
            n.split("/")[1]
            for n in names
            if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]
        }
    )
    ok = any(
        f"binaries/{f}/{ident}{ext}" in names for f in folders for ext in (".so", ".dylib", ".dll")
    )
    if not ok:
        has_src = any(n.startswith("sources/") for n in names)
        raise FMUError(
            f"{path}: no binary for this platform ({', '.join(folders)}); it has "
            f"{', '.join(have) or 'no binaries'}."
            + (
                " It ships sources: rebuild it for this platform (e.g. fmpy's "
                "compile_platform_binary)."
                if has_src
                else " Export it for this platform."
            )
        )
    by_name = {v.name: v for v in md.modelVariables}
    problems: list[str] = []
    explicit = dict(port_map or {})
    for port, vnames in explicit.items():
        for n in vnames:
            if n not in by_name:
                close = [c for c in by_name if c.lower().startswith(n.lower()[:2])][:5]
                problems.append(
                    f"ports: '{port}' maps variable '{n}', which the FMU does not "
                    f"have; similar: {', '.join(close) or 'none'}"
                )
    ins = [v for v in md.modelVariables if v.causality == "input"]
    outs = [v for v in md.modelVariables if v.causality == "output"]
    real = ("Real", "Float64")
    for v in ins + outs:
        if v.type not in real:
            problems.append(
                f"variable '{v.name}' has type {v.type}; only Real/Float64 ports are supported"
            )
    in_ports = _group(ins, explicit, by_name, problems, "input")
    out_ports = _group(outs, explicit, by_name, problems, "output")
    if problems:
        raise FMUError(f"{path}: " + "; ".join(problems))
    # feedthrough from <ModelStructure>
    port_of_input = {v.name: p for p, vs in in_ports for v in vs}
    deps: dict[str, set[str] | None] = {}
    for unk in md.outputs or []:
        d = unk.dependencies
        deps[unk.variable.name] = None if d is None else {x.name for x in d}
    feed: dict[str, tuple[str, ...] | None] = {}
    for p, vs in out_ports:
        acc: set[str] = set()
        unknown = False
        for v in vs:
            dv = deps.get(v.name)
            if dv is None:
                unknown = True
                break
            acc.update(port_of_input[n] for n in dv if n in port_of_input)
        feed[p] = None if unknown else tuple(sorted(acc))
    can_state = bool(
        getattr(cs, "canGetAndSetFMUstate", False) or getattr(cs, "canGetAndSetFMUState", False)
    )
    return FMUInfo(path, md, version, in_ports, out_ports, feed, can_state, by_name)


def _variables_of(info: FMUInfo, key: str) -> list[Any]:
    groups = dict((*info.inputs, *info.outputs))
    if key in info.variables:
        return [info.variables[key]]
    if key in groups:
        return groups[key]
    vs = [
        v
        for n, v in info.variables.items()
        if any((m := pat.match(n)) and m["base"] == key for pat in INDEXED_NAMES)
    ]
    return sorted(vs, key=lambda v: int(re.findall(r"\d+", v.name)[-1]))


def check_start_values(info: FMUInfo, values: dict[str, Any], what: str) -> list[str]:
    """Names, sizes and types of start values against the model description."""
    problems = []
    for key, value in values.items():
        vs = _variables_of(info, str(key))
        if not vs:
            close = [n for n in info.variables if n.lower().startswith(str(key).lower()[:2])]
            problems.append(
                f"{what}: the FMU has no variable or port '{key}'"
                + (f"; similar: {', '.join(close[:6])}" if close else "")
            )
            continue
        vals = value if isinstance(value, list | tuple) else [value] * len(vs)
        if len(vals) != len(vs):
            problems.append(f"{what}: '{key}' has {len(vs)} element(s), got {len(vals)} values")
            continue
        for v, val in zip(vs, vals):
            if v.causality in ("independent", "calculatedParameter") or (
                v.causality == "output" and v.initial != "exact"
            ):
                problems.append(f"{what}: '{v.name}' ({v.causality}) has no start value to set")
            elif v.type in ("Real", "Float64", "Float32"):
                if isinstance(val, bool) or not isinstance(val, int | float):
                    problems.append(f"{what}: '{v.name}' expects a number, got {val!r:.40}")
            elif v.type in ("Integer", "Int32", "Int64", "Enumeration"):
                if isinstance(val, bool) or not isinstance(val, int) or abs(val) > 2**31 - 1:
                    problems.append(f"{what}: '{v.name}' expects a 32-bit integer, got {val!r:.40}")
            elif v.type == "Boolean" and not isinstance(val, bool):
                problems.append(f"{what}: '{v.name}' expects true or false, got {val!r:.40}")
    return problems


def inspect_fmu(path: Path) -> str:
    """Text for ``cosim fmu inspect``: variables, FMI version, capabilities, ports."""
    info = read_fmu(path)
    md = info.md
    cs = md.coSimulation
    lines = [
        f"{path}",
        f"  FMI {md.fmiVersion}, model '{md.modelName}', generated by {md.generationTool or '?'}",
        f"  interfaces: co-simulation{' + model exchange' if md.modelExchange else ''}",
        f"  can get/set FMU state: {'yes' if info.can_get_set_state else 'no'}; "
        f"serialize: {'yes' if getattr(cs, 'canSerializeFMUstate', False) or getattr(cs, 'canSerializeFMUState', False) else 'no'}",  # noqa: E501
        "",
        f"  {'name':<16} {'causality':<12} {'variability':<12} {'type':<8} {'unit':<10} start",
    ]
    for v in md.modelVariables:
        lines.append(
            f"  {v.name:<16} {v.causality or '':<12} {v.variability or '':<12} "
            f"{v.type:<8} {v.unit or '':<10} "
            f"{v.start if v.start is not None else ''}"
        )
    lines += ["", "  ports:"]
    for n, vs in info.inputs:
        lines.append(f"    input  {n}[{len(vs)}] = {', '.join(v.name for v in vs)}")
    for n, vs in info.outputs:
        ft = info.feedthrough[n]
        fts = "all inputs" if ft is None else (", ".join(ft) or "none")
        lines.append(
            f"    output {n}[{len(vs)}] = {', '.join(v.name for v in vs)}  (feedthrough: {fts})"
        )
    return "\n".join(lines)
