"""An FMU's model description, read and checked before any run: FMI version, interface, ports
grouped from ``q[1]``/``q_1`` names or mapped explicitly (FMI 3 arrays with their resolved
sizes), output dependencies (feedthrough), and ``cosim fmu inspect``. The archive is checked
first, as running it would unpack it (:mod:`cosim.fmi.unzip`: total size, compression ratio,
entries, paths), so an FMU that could not be unpacked is refused at validation and by
``cosim fmu inspect``.

Variable types. The diagram carries floats (Python ``float``, IEEE double); every numeric
scalar FMI type is a port and a parameter:

- FMI 2 Real, FMI 3 Float64: as they are.
- FMI 3 Float32: an output is widened to a double exactly; an input (or start value) is
  rounded to the nearest float32 (round to nearest even), and a finite value that overflows
  float32 (beyond +-3.4028235e38) is refused. Inf and NaN pass.
- FMI 2 Integer, FMI 3 Int8 ... Int64 and UInt8 ... UInt64: read and set with the type's own
  getter and setter (``fmi2GetInteger``, ``fmi3GetInt8``, ...). An output becomes the float of
  the same value; a 64-bit value beyond 2**53 that a double cannot hold exactly is an error,
  never rounded. An input must be an exact integer (2.0, not 2.5, not NaN) in the type's
  range (Int8: [-128, 127], ...); anything else is an :class:`FMUError` naming the block, the
  port, the value and the range, never a wrap-around.
- Boolean: an output is 0.0 or 1.0 (any non-zero fmi2Boolean is 1.0); an input must be 0 or
  1. A start value is ``true``/``false`` (or 0/1).
- Enumeration (FMI 2: ``fmi2GetInteger``; FMI 3: ``fmi3GetInt64``): as an integer, and an
  input or start value must be one of the declared items' values where the model
  description lists them (a start value may also name the item).
- String and FMI 3 Binary: parameters only (start values; a Binary start value is given as a
  hex string such as ``"0a1b"``). As inputs or outputs they are left out of the ports; naming
  one in ``ports`` is an error.

Start values (``parameters:`` and ``initial:``) of every type are checked here, at
validation (type and range, with the same rules as inputs), and set with the type's setter:
never dropped (:mod:`cosim.fmi.starts`; the conversions live in :mod:`cosim.fmi.types`).

FMI 3 arrays (variables with ``<Dimension>``): a numeric array input or output is a port
of its total size, its elements in row-major order (as FMI 3 flattens them), read and set
with one typed getter/setter call (``fmi3GetFloat64(inst, vrs, nvr, values, nValues)``),
each element converted by the rules above. Its start value in a scenario is a flat list of
all its values or a nested list of its shape (``[[1, 2, 3], [4, 5, 6]]`` for ``[2,3]``),
never a single number; the model description's start (a space-separated list) is the
default of an unwired array input. A dimension given by a structural parameter
(``<Dimension valueReference=...>``) takes the scenario's value of it in ``parameters:``
(an integer >= 1; not ``initial:``), else its start; FMI 3 structural parameters are set in
Configuration Mode, before Initialization Mode (see :mod:`cosim.fmi.handle`).
"""

from __future__ import annotations

import math
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.errors import FMUError
from cosim.fmi.types import (  # noqa: F401  (re-exported: the conversions' old home)
    FLOAT_TYPES,
    INT_RANGES,
    NUMERIC_TYPES,
    PARAMETER_ONLY_TYPES,
    allowed,
    array_start,
    enum_items,
    fmi_suffix,
    int_range,
    shape_text,
    start_float,
    start_floats,
    start_value,
    to_fmi,
)
from cosim.fmi.unzip import check as check_archive
from cosim.fmi.unzip import extract as extract_archive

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
    # FMI 3 arrays: variable name -> shape, dimensions given by a structural parameter
    # resolved from the scenario's value of it or its start
    shapes: dict[str, tuple[int, ...]] = field(default_factory=dict)
    # output derivative ports: (port, output port it is the derivative of, order)
    derivatives: list[tuple[str, str, int]] = field(default_factory=list)

    def size(self, v: Any) -> int:
        """Number of values of variable ``v``: 1 for a scalar, the product of an array's
        resolved dimensions."""
        shape = self.shapes.get(v.name)
        return 1 if shape is None else math.prod(shape)

    def port_size(self, vs: list[Any]) -> int:
        """Number of values of a port made of the variables ``vs``."""
        return sum(self.size(v) for v in vs)

    def label(self, v: Any) -> str:
        """``A[2,3]`` for an array, the name for a scalar."""
        shape = self.shapes.get(v.name)
        return v.name if shape is None else v.name + shape_text(shape)


def dimension_parameters(md: Any) -> dict[str, Any]:
    """Name -> variable of every variable that gives an array's dimension
    (``<Dimension valueReference=...>``: a structural parameter or a constant)."""
    by_vr = {v.valueReference: v for v in md.modelVariables}
    out = {}
    for v in md.modelVariables:
        for d in getattr(v, "dimensions", None) or []:
            sp = d.variable if d.variable is not None else by_vr.get(d.valueReference)
            if d.start is None and sp is not None:
                out[sp.name] = sp
    return out


def _shapes(md: Any, given: dict[str, Any], problems: list[str]) -> dict[str, tuple[int, ...]]:
    """Shapes of the FMI 3 arrays; a dimension a structural parameter gives takes the
    scenario's value of it (``parameters:``), else its start in the model description."""
    by_vr = {v.valueReference: v for v in md.modelVariables}
    out: dict[str, tuple[int, ...]] = {}
    bad: set[str] = set()
    for v in md.modelVariables:
        shape = []
        for d in getattr(v, "dimensions", None) or []:
            if d.start is not None:
                shape.append(int(d.start))
                continue
            sp = d.variable if d.variable is not None else by_vr.get(d.valueReference)
            if sp is None:
                problems.append(
                    f"array '{v.name}': its <Dimension> refers to value reference "
                    f"{d.valueReference}, which no variable has (fix the model description)"
                )
                break
            if sp.name in bad:
                break  # reported with the first array it sizes
            val, src = (given[sp.name], "parameters") if sp.name in given else (sp.start, "start")
            if isinstance(val, str) and src == "start":
                val = int(val) if val.strip().isdigit() else val
            if isinstance(val, bool) or not isinstance(val, int) or val < 1:
                problems.append(
                    f"array '{v.name}': its dimension '{sp.name}' ({src}) must be an integer "
                    f">= 1, got {val!r:.40}"
                )
                bad.add(sp.name)
                break
            shape.append(val)
        else:
            if shape:
                out[v.name] = tuple(shape)
    return out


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


def _open(path: Path) -> tuple[Any, int, list[str]]:
    """(model description, FMI major version, archive names) of ``path``, or FMUError."""
    from fmpy import read_model_description

    if not path.exists():
        raise FMUError(f"FMU file not found: {path}")
    if not path.is_file():  # a folder, a FIFO (reading it would hang), a device
        raise FMUError(f"{path} is not a regular file, so not an FMU (a .fmu zip archive)")
    if not zipfile.is_zipfile(path):
        raise FMUError(f"{path} is not an FMU (not a zip archive)")
    check_archive(path)  # what running it would unpack: refused here, before any run
    try:
        md = read_model_description(str(path), validate=False)
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
    except Exception as e:
        raise FMUError(f"{path}: cannot read modelDescription.xml: {_why(path, e)}") from None
    version = int(str(md.fmiVersion).split(".")[0]) if md.fmiVersion else 0
    if version not in (2, 3):
        raise FMUError(f"{path}: FMI {md.fmiVersion} is not supported (FMI 2.0 and 3.0 are)")
    return md, version, names


def _why(path: Path, e: Exception) -> str:
    """What is wrong with a model description fmpy could not read, in FMI's terms."""
    import xml.etree.ElementTree as ET

    try:
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
    except KeyError:
        return "the archive has no modelDescription.xml"
    except Exception as xe:
        return f"not well-formed XML ({xe})"
    if root.tag != "fmiModelDescription":
        return f"the root element is <{root.tag:.40}>, not <fmiModelDescription>"
    if root.find("ModelVariables") is None:
        return "it has no <ModelVariables> element (FMI requires one, even an empty one)"
    return str(e) or type(e).__name__


def _interface_problem(path: Path, md: Any) -> str | None:
    """Why the FMU cannot run as a co-simulation block (no CS interface, Clocks), or None."""
    clocks = [v.name for v in md.modelVariables if v.type == "Clock"]
    if md.coSimulation is None:
        kinds = [
            k
            for k, i in (
                ("Model Exchange", md.modelExchange),
                ("Scheduled Execution", md.scheduledExecution),
            )
            if i is not None
        ]
        if not kinds:
            return (
                f"{path}: the model description declares no interface (no <CoSimulation>, "
                "<ModelExchange> or <ScheduledExecution> element): it cannot be run"
            )
        return (
            f"{path}: the FMU offers {' and '.join(kinds)} only; teleop-cosim runs "
            "co-simulation FMUs: export it with Co-Simulation (a built-in solver) enabled"
            + (" and without Clocks" if clocks else "")
            + (
                "; or use type fmu_model_exchange (the engine integrates it)"
                if md.modelExchange is not None and not clocks
                else ""
            )
        )
    if clocks:
        return clocks_problem(path, md, clocks)
    return None


def clocks_problem(path: Path, md: Any, clocks: list[str]) -> str:
    """The refusal of an FMI 3 FMU with Clocks, as ``fmu`` or ``fmu_model_exchange``: neither
    runs clocked FMUs; it names the clocks and the interfaces the FMU offers."""
    kinds = [
        k
        for k, i in (
            ("Co-Simulation", md.coSimulation),
            ("Model Exchange", md.modelExchange),
            ("Scheduled Execution", md.scheduledExecution),
        )
        if i is not None
    ]
    return (
        f"{path}: the FMU has FMI 3 Clocks ({', '.join(clocks[:6])}"
        f"{', ...' if len(clocks) > 6 else ''}); teleop-cosim does not run clocked FMUs "
        "(Scheduled Execution, clocked co-simulation or clocked Model Exchange; type fmu and "
        f"fmu_model_exchange alike), and it offers {' and '.join(kinds) or 'no interface'}: "
        "export it without clocks"
    )


def _binary_problem(path: Path, md: Any, version: int, names: list[str]) -> str | None:
    """Why there is no loadable binary for this platform (with what to do), or None."""
    folders = platform_folders(version)
    ident = md.coSimulation.modelIdentifier
    if any(f"binaries/{f}/{ident}{x}" in names for f in folders for x in (".so", ".dylib", ".dll")):
        return None
    have = sorted(
        {n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2} - {""}
    )
    if any(n.startswith("sources/") and not n.endswith("/") for n in names):
        hint = (
            f" It ships sources: build the binary with `cosim fmu compile {path}` "
            "(fmpy's fmpy.build.build_platform_binary; needs cmake and a C compiler)."
        )
    else:
        hint = " Export it for this platform."
    return (
        f"{path}: no binary for this platform ({', '.join(folders)}); it has "
        f"{', '.join(have) or 'no binaries'}." + hint
    )


def read_fmu(
    path: Path,
    port_map: dict[str, list[str]] | None = None,
    *,
    parameters: dict[str, Any] | None = None,
    interface: str = "co-simulation",
) -> FMUInfo:
    """Read and check an FMU for co-simulation; raise :class:`FMUError` with what to do.
    ``parameters`` (the scenario's start values by name) give the structural parameters
    that size FMI 3 arrays; the others take their start. ``interface="model exchange"``
    leaves the interface and binary checks to the caller (cosim.fmi.model_exchange)."""
    md, version, names = _open(path)
    me = interface == "model exchange"
    problem = (
        None if me else _interface_problem(path, md) or _binary_problem(path, md, version, names)
    )
    if problem:
        raise FMUError(problem)
    cs = md.modelExchange if me else md.coSimulation
    by_name = {v.name: v for v in md.modelVariables}
    problems: list[str] = []
    shapes = _shapes(md, dict(parameters or {}), problems)
    explicit = dict(port_map or {})
    for port, vnames in explicit.items():
        for n in vnames:
            if n not in by_name:
                close = [c for c in by_name if c.lower().startswith(n.lower()[:2])][:5]
                problems.append(
                    f"ports: '{port}' maps variable '{n}', which the FMU does not "
                    f"have; similar: {', '.join(close) or 'none'}"
                )
    mapped = {n for names in explicit.values() for n in names}
    ins, outs = [], []
    for v in md.modelVariables:
        if v.causality not in ("input", "output"):
            continue
        if v.type in NUMERIC_TYPES:
            (ins if v.causality == "input" else outs).append(v)
        elif v.name in mapped:
            problems.append(_not_a_port(v))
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
    return FMUInfo(path, md, version, in_ports, out_ports, feed, can_state, by_name, shapes)


def _not_a_port(v: Any) -> str:
    return (
        f"ports: variable '{v.name}' has type {v.type}; the diagram carries numbers, so "
        f"{v.type} variables are parameters only (leave it out of 'ports')"
    )


def variables_of(info: FMUInfo, key: str) -> list[Any]:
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


def apply_feedthrough(info: FMUInfo, given: dict[str, Any]) -> list[str]:
    """Replace the model description's dependencies of the outputs named in ``given``
    (``{output port: [input port, ...]}``, ``[]`` for none); outputs left out keep theirs.
    Returns problems (unknown output or input ports, a non-list value). Output derivative
    ports (already in ``info.derivatives``) are outputs here too."""
    outs = [n for n, _ in info.outputs] + [n for n, _, _ in info.derivatives]
    ins = [n for n, _ in info.inputs]
    problems = []
    for out, deps in given.items():
        if out not in outs:
            problems.append(
                f"parameter 'feedthrough': '{out}' is not an output port of the FMU; "
                f"outputs: {', '.join(outs) or 'none'}"
            )
            continue
        if not isinstance(deps, list) or not all(isinstance(d, str) for d in deps):
            problems.append(
                f"parameter 'feedthrough': '{out}' expects a list of input ports ([] for none), "
                f"got {deps!r:.40}"
            )
            continue
        bad = [d for d in deps if d not in ins]
        if bad:
            problems.append(
                f"parameter 'feedthrough': output '{out}' lists '{bad[0]}', which is not an "
                f"input port of the FMU; inputs: {', '.join(ins) or 'none'}"
            )
            continue
        info.feedthrough[out] = tuple(sorted(set(deps), key=ins.index))
    return problems


EXPERIMENT_KEYS = (("start", "startTime"), ("stop", "stopTime"), ("step", "stepSize"))


def default_experiment(infos: list[FMUInfo]) -> dict[str, float]:
    """``solver`` defaults from the FMUs' <DefaultExperiment>: each of start, stop and step
    that every FMU gives, with the same value (a key one FMU leaves out or on which two
    disagree is not taken). The scenario's own ``solver`` values always win over these."""
    out: dict[str, float] = {}
    if not infos:
        return out
    for key, attr in EXPERIMENT_KEYS:
        values = set()
        for info in infos:
            de = info.md.defaultExperiment
            v = getattr(de, attr, None) if de is not None else None
            try:
                values.add(float(v) if v is not None else None)
            except (TypeError, ValueError):
                values.add(None)
        if len(values) == 1 and None not in values:
            out[key] = values.pop()
    return out


def compile_fmu(path: Path, out: Path | None = None) -> Path:
    """Build the platform binary of a source FMU with fmpy's own routine
    (``fmpy.build.build_platform_binary``: cmake and the C compiler) and write the FMU with
    it to ``out`` (default: replace ``path``). Returns the written path."""
    import os
    import shutil
    import subprocess
    import tempfile

    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive

    md, version, names = _open(path)
    if not any(n.startswith("sources/") and not n.endswith("/") for n in names):
        raise FMUError(f"{path}: the FMU has no sources/ folder: there is nothing to compile")
    if not md.buildConfigurations:
        raise FMUError(
            f"{path}: the FMU lists no source files (FMI 2: <SourceFiles> in the "
            "interface element; FMI 3: sources/buildDescription.xml): fmpy cannot compile it"
        )
    if shutil.which("cmake") is None:
        raise FMUError("cosim fmu compile needs cmake (fmpy builds with it): install cmake")
    target = Path(out) if out is not None else path
    with tempfile.TemporaryDirectory(prefix="teleop-cosim-compile-") as tmp:
        unzip, build = Path(tmp) / "fmu", Path(tmp) / "build"
        build.mkdir()
        extract_archive(path, unzip)
        try:
            build_platform_binary(unzip, build_dir=build)
        except subprocess.CalledProcessError as e:
            raise FMUError(
                f"{path}: compiling the sources failed ({' '.join(map(str, e.cmd[:2]))} "
                f"exit code {e.returncode}; cmake's output is above)"
            ) from None
        except Exception as e:
            raise FMUError(f"{path}: fmpy could not compile the sources: {e}") from None
        part = target.with_name(f".{target.name}.{os.getpid()}.part")
        try:
            create_zip_archive(str(part), str(unzip))
            os.replace(part, target)
        finally:
            part.unlink(missing_ok=True)
    problem = _binary_problem(target, md, version, _open(target)[2]) if md.coSimulation else None
    if problem:
        raise FMUError(f"compiled, but: {problem}")
    return target


def _dims(v: Any, shapes: dict[str, tuple[int, ...]] | None = None) -> str:
    """``[2,3]`` for an FMI 3 array; a dimension a structural parameter gives is shown as
    ``n=4``, its resolved value (with ``shapes``, else the parameter's start)."""
    dims = getattr(v, "dimensions", None) or []
    if not dims:
        return ""
    shape = (shapes or {}).get(v.name)
    parts = []
    for i, d in enumerate(dims):
        if d.start is not None:
            parts.append(str(d.start))
            continue
        name = d.variable.name if d.variable is not None else f"vr{d.valueReference}"
        val = shape[i] if shape else (d.variable.start if d.variable is not None else "?")
        parts.append(f"{name}={val}")
    return "[" + ",".join(parts) + "]"


def inspect_fmu(path: Path) -> str:
    """Text for ``cosim fmu inspect``: FMI version, interfaces, capabilities, every variable
    (causality, variability, type, dimensions, unit, start), then the ports the ``fmu`` block
    would have, or why it cannot run this FMU."""
    md = _open(path)[0]
    ifaces = [
        n
        for n, i in (
            ("co-simulation", md.coSimulation),
            ("model exchange", md.modelExchange),
            ("scheduled execution", md.scheduledExecution),
        )
        if i is not None
    ]
    cs = md.coSimulation
    lines = [
        f"{path}",
        f"  FMI {md.fmiVersion}, model '{md.modelName}', generated by {md.generationTool or '?'}",
        f"  interfaces: {' + '.join(ifaces) or 'none'}",
    ]
    if cs is not None:
        state = getattr(cs, "canGetAndSetFMUstate", False) or getattr(
            cs, "canGetAndSetFMUState", False
        )
        ser = getattr(cs, "canSerializeFMUstate", False) or getattr(
            cs, "canSerializeFMUState", False
        )
        lines.append(
            f"  can get/set FMU state: {'yes' if state else 'no'}; "
            f"serialize: {'yes' if ser else 'no'}"
        )
    de = md.defaultExperiment
    if de is not None:
        lines.append(
            "  default experiment: "
            + ", ".join(f"{k} {getattr(de, a)}" for k, a in EXPERIMENT_KEYS if getattr(de, a))
        )
    try:
        info, why = read_fmu(path), ""
    except FMUError as e:
        info, why = None, str(e).removeprefix(f"{path}: ")
    shapes = info.shapes if info is not None else {}
    lines += [
        "",
        f"  {'name':<16} {'causality':<19} {'variability':<12} {'type':<11} {'dims':<6} "
        f"{'unit':<10} start",
    ]
    for v in md.modelVariables:
        unit = getattr(v, "unit", None) or (
            v.declaredType.unit if getattr(v, "declaredType", None) is not None else None
        )
        lines.append(
            f"  {v.name:<16} {v.causality or '':<19} {v.variability or '':<12} "
            f"{v.type or '?':<11} {_dims(v, shapes):<6} {unit or '':<10} "
            f"{v.start if v.start is not None else ''}"
        )
    if not md.modelVariables:
        lines.append("  (no variables)")
    if info is None:
        lines += ["", f"  not usable as an fmu block: {why}"]
        return "\n".join(lines)
    lines += ["", "  ports (arrays at their structural parameters' start values):"]
    for n, vs in info.inputs:
        names = ", ".join(info.label(v) for v in vs)
        lines.append(f"    input  {n}[{info.port_size(vs)}] = {names}")
    for n, vs in info.outputs:
        ft = info.feedthrough[n]
        fts = "all inputs" if ft is None else (", ".join(ft) or "none")
        names = ", ".join(info.label(v) for v in vs)
        lines.append(f"    output {n}[{info.port_size(vs)}] = {names}  (feedthrough: {fts})")
    cs = md.coSimulation
    order = int(getattr(cs, "maxOutputDerivativeOrder", 0) or 0) if cs is not None else 0
    if order:
        lines.append(f"  output derivatives: up to order {order} (option 'output_derivatives')")
    if not info.inputs and not info.outputs:
        lines.append("    (none)")
    return "\n".join(lines)
