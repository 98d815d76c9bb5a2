"""SSP 1.0 archives (System Structure and Parameterization) to and from scenarios of FMU blocks.

``cosim ssp export SCENARIO -o X.ssp`` (every block ``type: fmu``; a built-in ``plant:`` is built
to the FMU cache first, as ``cosim validate`` does) writes ``SystemStructure.ssd``: one System,
one Component per block (``source="resources/<block>.fmu"``, the FMU copied there) with a
Connector per input and output variable of its port map, one Connection per wired element (FMU
variable names), the block's ``parameters:`` and ``initial:`` start values as an inline
ParameterSet, and ``ssd:DefaultExperiment`` (startTime, stopTime) whose annotation of type
``org.teleop-cosim.solver`` holds the step (SSP 1.0 has none) and the other solver keys given.
Refused, naming them: blocks that are not FMUs, delayed connections, ``feedthrough:`` overrides.
``record``, ``metrics``, ``plots`` and ``transparency`` have no place in SSP and are left out.

``cosim ssp import X.ssp -o S.yaml`` extracts the FMUs into ``<S's folder>/<S's stem>_ssp/``
(their archive paths kept; ``--fmu-dir`` for another folder) and writes one ``fmu`` block per
Component (non-identifier characters in its name become ``_``) with a ``ports:`` map grouped as
the ``fmu`` block groups (``q[1]``, ``q_1`` into ``q``), wires from the Connections (whole ports
where every element is wired in order), ``parameters:`` from the ParameterBindings (inline or
``.ssv``; on the System as ``Component.variable``), and the solver from the DefaultExperiment:
step from the annotation, else the FMUs' common DefaultExperiment stepSize, else 1 ms; stop from
stopTime, else the FMUs', else 1 s. The scenario is validated before import succeeds. Refused
with a clear error: nested Systems, signal dictionaries, connections to the System's own
connectors, transformations, parameter mappings, sources outside the archive. No unit conversion.
The FMUs are unpacked bounded (:mod:`cosim.fmi.unzip`), nothing written where one is refused.
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any
from urllib.parse import unquote, urlparse

from cosim.errors import CosimError, printable

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "tc": "https://teleop-cosim.org/ssp",
}
SSD = "SystemStructure.ssd"
FMU_TYPE = "application/x-fmu-sharedlibrary"
SSV_TYPE = "application/x-ssp-parameter-set"
SOLVER_ANNOTATION = "org.teleop-cosim.solver"
DEFAULT_STEP = 1e-3  # s, where neither the archive nor the FMUs give one
DEFAULT_STOP = 1.0
MAX_XML_BYTES = 32 * 2**20
CONNECTION_ENDS = ("startElement", "startConnector", "endElement", "endConnector")
SSV_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
UNCARRIED = ("feedthrough", "output_derivatives")  # fmu block options SSP has no place for


class SSPError(CosimError):
    """An SSP archive that cannot be read or written, with what to do."""


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _local(el: ET.Element) -> tuple[str, str]:
    """(namespace prefix or the URI, local name) of an element's tag."""
    tag = el.tag if isinstance(el.tag, str) else ""
    if tag.startswith("{"):
        uri, _, name = tag[1:].partition("}")
        return next((p for p, u in NS.items() if u == uri), uri), name
    return "", tag


# -- export ------------------------------------------------------------------------------------


def _sub(parent: ET.Element, prefix: str, tag: str, **attrs: str) -> ET.Element:
    return ET.SubElement(parent, _q(prefix, tag), {k: v for k, v in attrs.items() if v is not None})


def _xs_double(x: float) -> str:
    x = float(x)
    return "NaN" if x != x else {math.inf: "INF", -math.inf: "-INF"}.get(x) or repr(x)


def _connector_type(t: str) -> str | None:  # an Enumeration would need ssd:Enumerations
    from cosim.fmi.model import FLOAT_TYPES, INT_RANGES

    kinds = {**dict.fromkeys(FLOAT_TYPES, "Real"), **dict.fromkeys(INT_RANGES, "Integer")}
    return {**kinds, "Boolean": "Boolean"}.get(t)


def _ssv_value(v: Any, x: Any, block: str) -> tuple[str, str]:
    """(ssv element, value text) of a start value already converted by ``start_value``."""
    from cosim.fmi.model import FLOAT_TYPES, enum_items

    t = v.type
    if t in FLOAT_TYPES:
        return "Real", _xs_double(x)
    if t == "Boolean":
        return "Boolean", "true" if x else "false"
    if t == "String":
        return "String", x
    if t == "Binary":
        return "Binary", x.hex()
    if t == "Enumeration" and (names := dict(enum_items(v))) and x in names:
        return "Enumeration", names[x]
    if not -(2**31) <= x < 2**31:
        raise SSPError(
            f"block '{block}': start value {x} of '{v.name}' ({t}) does not fit SSP 1.0's "
            "Integer (32 bits)"
        )
    return "Integer", str(x)


def _start_values(info: Any, values: dict, block: str, wires: list) -> dict[str, tuple[Any, Any]]:
    """Variable name -> (variable, typed value) of ``parameters:``/``initial:`` start values
    (keys by variable, port or base name; a list fills the elements), checked at validation;
    FMI 3 arrays a wire or a start value uses are refused (SSP 1.0 has no arrays)."""
    from cosim.fmi.starts import arrays_in_use, start_entries

    if arrays := arrays_in_use(info, block, wires, values):
        raise SSPError(f"block '{block}': FMI 3 arrays ({arrays}) have no SSP 1.0 equivalent")
    pairs = (e for k, x in values.items() for e in start_entries(info, str(k), x)[0])
    return {v.name: (v, x) for v, x in pairs}


def _refusals(sc: Any) -> list[str]:
    others = [f"'{n}' ({b.type})" for n, b in sc.blocks.items() if b.type != "fmu"]
    out = []
    if others:
        out.append(
            f"blocks {', '.join(others)} are not FMUs; an SSP archive holds FMU components only "
            "(export those blocks as FMUs, or leave them out)"
        )
    ft = [n for n, b in sc.blocks.items() if b.type == "fmu" and any(map(b.params.get, UNCARRIED))]
    if ft:
        out.append(
            f"block(s) {', '.join(ft)} use 'feedthrough:' or 'output_derivatives:', which SSP "
            "cannot carry (remove them, or fix the FMU's model description)"
        )
    delayed = [f"{c.src} -> {c.dst}" for c in sc.connections if c.delayed]
    if delayed:
        out.append(f"delayed connections ({', '.join(delayed)}) have no SSP equivalent")
    return out


def _yaml_scalar(x: Any) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return _xs_double(x).replace("INF", ".inf").replace("NaN", ".nan")
    return str(x)


def build_ssd(dg: Any, sc: Any) -> tuple[bytes, dict[str, Path]]:
    """The SystemStructure.ssd text of a validated FMU-only diagram and the FMU file of each
    component (archive name -> file)."""
    solver = dg.scenario.solver
    name = sc.path.stem if sc.path else "scenario"
    for p, uri in NS.items():
        ET.register_namespace(p, uri)
    root = ET.Element(
        _q("ssd", "SystemStructureDescription"),
        {"version": "1.0", "name": name, "generationTool": "teleop-cosim"},
    )
    if sc.description:
        root.set("description", sc.description)
    system = _sub(root, "ssd", "System", name=name)
    elements = _sub(system, "ssd", "Elements")
    files: dict[str, Path] = {}
    for bname, node in dg.nodes.items():
        info = node.block.info
        member = f"resources/{bname}.fmu"
        files[member] = info.path
        comp = _sub(elements, "ssd", "Component", name=bname, type=FMU_TYPE, source=member)
        vars_ = [("input", v) for _, vs in info.inputs for v in vs if v.name not in info.shapes]
        vars_ += [("output", v) for _, vs in info.outputs for v in vs if v.name not in info.shapes]
        if vars_:
            conns = _sub(comp, "ssd", "Connectors")
            for kind, v in vars_:
                c = _sub(conns, "ssd", "Connector", name=v.name, kind=kind)
                if t := _connector_type(v.type):
                    _sub(c, "ssc", t)
        starts = {**dict(node.params.parameters or {}), **dict(sc.blocks[bname].initial or {})}
        values = _start_values(info, starts, bname, dg.wires)  # unused arrays: left out
        if values:
            binding = _sub(_sub(comp, "ssd", "ParameterBindings"), "ssd", "ParameterBinding")
            pset = _sub(_sub(binding, "ssd", "ParameterValues"), "ssv", "ParameterSet")
            pset.set("version", "1.0")
            pset.set("name", bname)
            params = _sub(pset, "ssv", "Parameters")
            for vname, (v, x) in values.items():
                kind, text = _ssv_value(v, x, bname)
                _sub(_sub(params, "ssv", "Parameter", name=vname), "ssv", kind, value=text)
    if dg.wires:
        cons = _sub(system, "ssd", "Connections")
        for w in dg.wires:
            src = dg.nodes[w.src].block.info.outputs[w.src_port][1]
            dst = dg.nodes[w.dst].block.info.inputs[w.dst_port][1]
            si = range(len(src)) if w.src_idx is None else w.src_idx
            for i, j in zip(si, range(len(dst)) if w.dst_idx is None else w.dst_idx):
                ends = (w.src, src[i].name, w.dst, dst[j].name)
                _sub(cons, "ssd", "Connection", **dict(zip(CONNECTION_ENDS, ends)))
    times = {"startTime": _xs_double(solver.start), "stopTime": _xs_double(solver.stop)}
    de = _sub(root, "ssd", "DefaultExperiment", **times)
    ann = _sub(_sub(de, "ssd", "Annotations"), "ssc", "Annotation", type=SOLVER_ANNOTATION)
    tc = _sub(ann, "tc", "Solver", step=_yaml_scalar(solver.step))
    from cosim.api import plain_tree

    for k, v in plain_tree(sc.raw.get("solver") or {}).items():  # what else solver: gives
        if k in ("start", "stop", "step"):
            continue
        if isinstance(v, dict):
            _sub(tc, "tc", "Loops", **{lk: _yaml_scalar(lv) for lk, lv in v.items()})
        else:
            tc.set(k, _yaml_scalar(v))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True), files


def export_ssp(
    scenario: str | Path,
    out: str | Path,
    overrides: list[str] | None = None,
    *,
    allow_extends: list[str | Path] | None = None,
) -> list[str]:
    """Write ``scenario`` (all blocks FMUs) as the SSP archive ``out``; returns notes on what
    the archive leaves out."""
    from cosim import api

    sc = api.load(scenario, overrides, allow_extends=allow_extends)
    refused = _refusals(sc)
    if refused:
        raise SSPError(f"cannot export {scenario} as SSP: " + "; ".join(refused))
    dg = api.validate(sc)
    text, files = build_ssd(dg, sc)
    out = Path(out)
    part = out.with_name(f".{out.name}.{os.getpid()}.part")
    try:
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(SSD, text)
            for member, path in files.items():
                z.write(path, member, compress_type=zipfile.ZIP_STORED)
        os.replace(part, out)
    finally:
        part.unlink(missing_ok=True)
    left = [k for k in ("record", "metrics", "plots", "transparency") if sc.raw.get(k)]
    return [f"not in the archive (SSP has no place for them): {', '.join(left)}"] if left else []


# -- import ------------------------------------------------------------------------------------


@dataclass
class Component:
    name: str
    member: str  # the FMU's name in the archive
    connectors: dict[str, str] = field(default_factory=dict)  # name -> kind
    parameters: dict[str, Any] = field(default_factory=dict)  # variable -> value


@dataclass
class SystemStructure:
    name: str
    description: str
    components: dict[str, Component]
    connections: list[tuple[str, str, str, str]]  # start element/connector, end element/connector
    start: float | None = None
    stop: float | None = None
    solver: dict[str, Any] = field(default_factory=dict)  # from the teleop-cosim annotation


def _parse_xml(data: bytes, where: str) -> ET.Element:
    if len(data) > MAX_XML_BYTES:
        raise SSPError(f"{where}: larger than {MAX_XML_BYTES} bytes")
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise SSPError(f"{where}: document type declarations (DTDs, entities) are not accepted")
    try:
        return ET.fromstring(data)
    except ET.ParseError as e:
        raise SSPError(f"{where}: not well-formed XML ({e})") from None


def _member(source: str | None, where: str) -> str:
    """The archive member a ``source`` URI names (relative to the SSD at the archive root)."""
    if not source:
        raise SSPError(f"{where}: no 'source' attribute")
    u = urlparse(source)
    if u.scheme or u.netloc:
        raise SSPError(
            f"{where}: source {source!r} is outside the archive; only files inside the SSP "
            "archive are supported"
        )
    p = PurePosixPath(unquote(u.path))
    if p.is_absolute() or ".." in p.parts or not p.parts:
        raise SSPError(f"{where}: source {source!r} does not name a file inside the archive")
    return str(p)


def _unsupported(el: ET.Element, where: str) -> SSPError:
    return SSPError(
        f"{where}: <{_local(el)[1]}> is not supported by cosim ssp import: the scenario "
        "needs one flat System of FMU components"
    )


def _double(el: ET.Element, attr: str, where: str) -> float | None:
    if (text := el.get(attr)) is None:
        return None
    try:
        return float(text.strip())
    except ValueError:
        raise SSPError(f"{where}: {attr}={text!r} is not a number") from None


def _parameter_set(el: ET.Element, where: str) -> dict[str, Any]:
    """``ssv:ParameterSet`` -> {name: value} (Real float, Integer int, Boolean bool, the rest
    text: an Enumeration item's name, Binary hex)."""
    if _local(el) != ("ssv", "ParameterSet"):
        raise SSPError(f"{where}: expected an ssv:ParameterSet, found <{_local(el)[1]}>")
    out: dict[str, Any] = {}
    for p in el.findall("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name")
        typed = [c for c in p if _local(c)[0] == "ssv" and _local(c)[1] in SSV_TYPES]
        if not name or not typed:
            raise SSPError(f"{where}: a Parameter without a name or a typed value")
        t, text = _local(typed[0])[1], typed[0].get("value")
        if text is None:
            raise SSPError(f"{where}: parameter '{name}' has no value")
        bools = {"true": True, "1": True, "false": False, "0": False}
        conv = {"Real": float, "Integer": int, "Boolean": bools.__getitem__}.get(t)
        try:
            out[name] = conv(text.strip()) if conv else text  # Enumeration: the item's name
        except (ValueError, KeyError):
            raise SSPError(f"{where}: parameter '{name}': {text!r} is not a {t}") from None
    return out


def _bindings(el: ET.Element, z: zipfile.ZipFile, where: str) -> dict[str, Any]:
    """The parameter values of an element's ParameterBindings (inline or ``.ssv``), a binding's
    ``prefix`` prepended to the names (SSP: ``prefix="A."`` on the System targets component A)."""
    out: dict[str, Any] = {}
    for b in el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        if b.find("ssd:ParameterMapping", NS) is not None:
            raise _unsupported(b.find("ssd:ParameterMapping", NS), where)
        if b.get("type", SSV_TYPE) != SSV_TYPE:
            raise SSPError(f"{where}: parameter binding of type {b.get('type')!r} not supported")
        sets = []
        if b.get("source") is not None:
            m = _member(b.get("source"), f"{where}: ParameterBinding")
            sets.append((_read_member(z, m, where), f"{z.filename}:{m}"))
        for s in b.findall("ssd:ParameterValues", NS):
            sets.extend((c, where) for c in s)
        for pset, w in sets:
            out.update({b.get("prefix", "") + k: v for k, v in _parameter_set(pset, w).items()})
    return out


def _read_member(z: zipfile.ZipFile, member: str, where: str) -> ET.Element:
    try:
        info = z.getinfo(member)
    except KeyError:
        raise SSPError(f"{where}: the archive has no {member}") from None
    if info.file_size > MAX_XML_BYTES:
        raise SSPError(f"{z.filename}:{member}: larger than {MAX_XML_BYTES} bytes")
    return _parse_xml(z.read(member), f"{z.filename}:{member}")


IGNORED = {"ElementGeometry", "SystemGeometry", "GraphicalElements", "Annotations"}


def read_system_structure(z: zipfile.ZipFile) -> SystemStructure:
    """The flat System of FMU components in the archive's SystemStructure.ssd."""
    where = f"{z.filename}:{SSD}"
    root = _read_member(z, SSD, f"{z.filename} is not an SSP archive")
    if _local(root) != ("ssd", "SystemStructureDescription"):
        raise SSPError(
            f"{where}: the root element is <{_local(root)[1]:.40}>, not "
            "<ssd:SystemStructureDescription> (SSP 1.0 namespace)"
        )
    system = root.find("ssd:System", NS)
    if system is None:
        raise SSPError(f"{where}: no <ssd:System>")
    sname = system.get("name", "system")
    ss = SystemStructure(root.get("name") or sname, root.get("description") or "", {}, [])
    where_s = f"{where}: System '{sname}'"
    for child in system:
        tag = _local(child)[1]
        if tag in IGNORED or tag in ("Elements", "Connections", "ParameterBindings"):
            continue
        if tag == "Connectors":
            continue  # the System's own interface; a connection to it is refused below
        raise _unsupported(child, where_s)
    for el in system.findall("ssd:Elements/*", NS):
        if _local(el)[1] != "Component":
            raise _unsupported(el, where_s)
        cname = el.get("name") or ""
        w = f"{where}: Component '{cname}'"
        if el.get("type", FMU_TYPE) != FMU_TYPE:
            raise SSPError(f"{w}: type {el.get('type')!r} is not an FMU ({FMU_TYPE})")
        if cname in ss.components:
            raise SSPError(f"{w}: two components have this name")
        comp = Component(cname, _member(el.get("source"), w))
        for c in el.findall("ssd:Connectors/ssd:Connector", NS):
            comp.connectors[c.get("name") or ""] = c.get("kind") or ""
        comp.parameters = _bindings(el, z, w)
        ss.components[cname] = comp
    for k, v in _bindings(system, z, where_s).items():  # names "Component.variable"
        cname, _, var = k.partition(".")
        if cname not in ss.components or not var:
            raise SSPError(
                f"{where_s}: a parameter binding on the System sets {k!r}; expected "
                f"'<component>.<variable>' with one of: {', '.join(ss.components) or 'none'}"
            )
        ss.components[cname].parameters[var] = v
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        ends = tuple(c.get(a) for a in CONNECTION_ENDS)
        text = " -> ".join(f"{e or '(the System)'}.{n}" for e, n in (ends[:2], ends[2:]))
        if ends[0] is None or ends[2] is None:
            raise SSPError(
                f"{where_s}: connection {text} reaches the System's own connectors; "
                "not supported (a scenario has no outer interface)"
            )
        for t in c:
            if _local(t)[1] not in ("ConnectionGeometry", "Annotations"):
                raise SSPError(
                    f"{where_s}: connection {text} has a <{_local(t)[1]}>; transformations "
                    "on connections are not supported by cosim ssp import"
                )
        ss.connections.append(ends)  # type: ignore[arg-type]
    de = root.find("ssd:DefaultExperiment", NS)
    if de is not None:
        ss.start = _double(de, "startTime", f"{where}: DefaultExperiment")
        ss.stop = _double(de, "stopTime", f"{where}: DefaultExperiment")
        for a in de.findall("ssd:Annotations/ssc:Annotation", NS):
            if a.get("type") == SOLVER_ANNOTATION and (s := a.find("tc:Solver", NS)) is not None:
                ss.solver = _solver_keys(s, where)
    return ss


def _solver_keys(el: ET.Element, where: str) -> dict[str, Any]:
    from cosim.scenario.loader import LOOP_KEYS, SOLVER_KEYS
    from cosim.scenario.yamlio import load_yaml_text

    def typed(attrs: dict[str, str], keys: tuple[str, ...]) -> dict[str, Any]:
        return {k: load_yaml_text(v, where) for k, v in attrs.items() if k in keys}

    out = typed(dict(el.attrib), tuple(k for k in SOLVER_KEYS if k not in ("start", "stop")))
    loops = el.find("tc:Loops", NS)
    if loops is not None:
        out["loops"] = typed(dict(loops.attrib), LOOP_KEYS)
    return out


def _block_name(name: str, taken: set[str]) -> str:
    b = re.sub(r"\W", "_", name, flags=re.ASCII) or "component"
    if not re.match(r"[A-Za-z_]", b):
        b = "c_" + b
    n, k = b, 2
    while n in taken:
        n, k = f"{b}_{k}", k + 1
    taken.add(n)
    return n


def _wires(ss: SystemStructure, ports: dict[str, dict], names: dict[str, str], where: str):
    """Scenario connections from the SSD's element connections: whole ports where every
    element of an output port drives the same element of an input port of the same size."""
    groups: dict[tuple[str, str, str, str], list[tuple[int, int]]] = {}
    for se, sc_, ee, ec in ss.connections:
        ends = []
        for el, con in ((se, sc_), (ee, ec)):
            if el not in ss.components:
                raise SSPError(f"{where}: a connection names component '{el}', which is not there")
            if con not in ports[el]:
                raise SSPError(
                    f"{where}: connection {se}.{sc_} -> {ee}.{ec}: '{con}' is not an input or "
                    f"output variable of component '{el}''s FMU"
                )
            ends.append((el, *ports[el][con]))
        a, b = ends
        if a[4] == "input" and b[4] == "output":
            a, b = b, a
        if (a[4], b[4]) != ("output", "input"):
            raise SSPError(
                f"{where}: connection {se}.{sc_} -> {ee}.{ec} joins two {a[4]}s; a connection "
                "goes from an output to an input"
            )
        key = (names[a[0]], a[1], names[b[0]], b[1])
        groups.setdefault(key, []).append((a[2], b[2], a[3], b[3]))
    out = []
    for (sb, sp, db, dp), pairs in groups.items():
        n_src, n_dst = pairs[0][2], pairs[0][3]
        if n_src == n_dst and sorted(p[:2] for p in pairs) == [(i, i) for i in range(n_src)]:
            out.append(f"{sb}.{sp} -> {db}.{dp}")
            continue
        for i, j, ns, nd in pairs:
            src = f"{sb}.{sp}" + (f"[{i}]" if ns > 1 else "")
            out.append(f"{src} -> {db}.{dp}" + (f"[{j}]" if nd > 1 else ""))
    return out


def import_ssp(ssp: str | Path, out: str | Path, fmu_dir: str | Path | None = None) -> list[str]:
    """Write the scenario ``out`` from the SSP archive ``ssp`` (FMUs extracted into
    ``fmu_dir``, default ``<out folder>/<out stem>_ssp``), validate it; returns notes."""
    import yaml

    from cosim import api
    from cosim.errors import FMUError
    from cosim.fmi.model import default_experiment, read_fmu
    from cosim.fmi.unzip import extract as extract_archive

    ssp, out = Path(ssp), Path(out)
    if not ssp.is_file():
        raise SSPError(f"SSP archive not found: {ssp}")
    if not zipfile.is_zipfile(ssp):
        raise SSPError(f"{ssp} is not an SSP archive (not a zip file)")
    folder = Path(fmu_dir) if fmu_dir is not None else out.parent / f"{out.stem}_ssp"
    notes: list[str] = []
    try:
        with zipfile.ZipFile(ssp) as z:
            ss = read_system_structure(z)
            if not ss.components:
                raise SSPError(f"{ssp}:{SSD}: the System has no components")
            for comp in ss.components.values():
                try:
                    z.getinfo(comp.member)
                except KeyError:
                    raise SSPError(
                        f"{ssp}:{SSD}: component '{comp.name}' references {comp.member}, which "
                        "the archive does not contain"
                    ) from None
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, EOFError) as e:
        raise SSPError(f"{ssp}: cannot read the archive ({e})") from None
    members = list(dict.fromkeys(c.member for c in ss.components.values()))
    try:  # bounded: sizes, ratios and paths checked before a byte is written
        extract_archive(ssp, folder, members=members)
    except FMUError as e:
        raise SSPError(str(e)) from None
    names: set[str] = set()
    block_of = {c: _block_name(c, names) for c in ss.components}
    blocks: dict[str, Any] = {}
    ports: dict[str, dict[str, tuple]] = {}
    infos = []
    for cname, comp in ss.components.items():
        path = folder / comp.member
        try:
            info = read_fmu(path)
        except FMUError as e:
            raise SSPError(f"component '{cname}' ({comp.member}): {e}") from None
        infos.append(info)
        ports[cname] = {
            v.name: (port, i, len(vs), kind)
            for kind, groups in (("input", info.inputs), ("output", info.outputs))
            for port, vs in groups
            for i, v in enumerate(vs)
        }
        for con in comp.connectors:
            if con not in info.variables:
                raise SSPError(
                    f"{ssp}:{SSD}: component '{cname}' declares connector '{con}', which its "
                    f"FMU {comp.member} does not have"
                )
        bad = [k for k in comp.parameters if k not in info.variables]
        if bad:
            raise SSPError(
                f"{ssp}:{SSD}: the parameter values of component '{cname}' set "
                f"{', '.join(repr(b) for b in bad[:5])}, which its FMU does not have"
            )
        rel = Path(os.path.relpath(path, out.parent)).as_posix()
        params: dict[str, Any] = {"path": rel}
        pmap = {p: [v.name for v in vs] for p, vs in (*info.inputs, *info.outputs)}
        if pmap:
            params["ports"] = pmap
        if comp.parameters:
            params["parameters"] = dict(comp.parameters)
        blocks[block_of[cname]] = {"type": "fmu", "params": params}
    connections = _wires(ss, ports, block_of, f"{ssp}:{SSD}")
    solver: dict[str, Any] = {}
    fmu_de = default_experiment(infos)
    if ss.start is not None:
        solver["start"] = ss.start
    defaults = (("step", ss.solver.get("step"), DEFAULT_STEP), ("stop", ss.stop, DEFAULT_STOP))
    for key, given, default in defaults:
        if given is not None:
            solver[key] = given
        elif key in fmu_de:
            solver[key] = fmu_de[key]
            notes.append(f"solver.{key} = {fmu_de[key]:g} s from the FMUs' DefaultExperiment")
        else:
            solver[key] = default
            notes.append(f"solver.{key} = {default:g} s: the archive gives none (a default)")
    solver.update({k: v for k, v in ss.solver.items() if k not in solver})
    doc: dict[str, Any] = {}
    if ss.description:
        doc["description"] = ss.description
    doc.update(blocks=blocks, connections=connections, solver=solver)
    head = f"# imported from {ssp.name} by `cosim ssp import` (system '{ss.name}')\n"
    text = head + yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, default_flow_style=None)
    part = out.with_name(f".{out.name}.{os.getpid()}.part")
    try:
        part.write_text(text, encoding="utf-8")
        os.replace(part, out)
    finally:
        part.unlink(missing_ok=True)
    api.validate(api.load(out))
    return notes


# -- the command line --------------------------------------------------------------------------


def add_ssp_parser(sub: Any) -> None:
    """``cosim ssp export`` and ``cosim ssp import`` on the CLI's subparsers."""
    p = sub.add_parser("ssp", help="SSP archives (System Structure and Parameterization)")
    s = p.add_subparsers(dest="ssp_command", required=True)
    e = s.add_parser("export", help="write a scenario of FMU blocks as an SSP 1.0 archive")
    e.add_argument("scenario")
    e.add_argument("-o", "--output", required=True, help="the .ssp file to write")
    e.add_argument(
        "--set", action="append", default=[], metavar="BLOCK.PARAM=VALUE",
        help="override a parameter (repeatable)",
    )  # fmt: skip
    e.add_argument("--allow-extends", action="append", default=None, metavar="DIR")
    e.set_defaults(fn=cmd_ssp_export)
    i = s.add_parser("import", help="turn an SSP archive into a scenario of FMU blocks")
    i.add_argument("ssp")
    i.add_argument("-o", "--output", required=True, help="the scenario .yaml to write")
    i.add_argument(
        "--fmu-dir", help="folder for the extracted FMUs (default: <output stem>_ssp beside it)"
    )
    i.set_defaults(fn=cmd_ssp_import)


def _report(notes: list[str], done: str) -> int:
    for line in [*(f"note: {n}" for n in notes), done]:
        print(printable(line))
    return 0


def cmd_ssp_export(args: Any) -> int:
    notes = export_ssp(args.scenario, args.output, args.set, allow_extends=args.allow_extends)
    return _report(notes, f"wrote {args.output}")


def cmd_ssp_import(args: Any) -> int:
    return _report(import_ssp(args.ssp, args.output, args.fmu_dir), f"wrote {args.output} (valid)")
