"""Build plant FMUs (FMI 2.0 or 3.0, Model Exchange + Co-Simulation) from C with gcc.

A plant is a folder ``fmus/<plant>/`` holding ``model.c`` (the equations) and
``plant.toml`` (model identifier, states, units and the variable table).  For a build
this module

1. merges the parameter overrides ``params`` into the variable table,
2. generates ``model_config.h`` and ``model_variables.c`` (the C variable table) and
   ``modelDescription.xml`` (plus ``sources/buildDescription.xml`` for FMI 3.0),
3. compiles ``fmus/src/*.c`` for the FMI version and the plant's C files with
   ``$CC``/``gcc``/``cc -shared -fPIC -O2 -std=c99`` against the FMI headers shipped
   with fmpy,
4. zips everything into ``<cache>/<plant>_fmi<N>_<key>.fmu``.

The cache key hashes every input that changes the result: the C sources, ``plant.toml``,
this file, the FMI headers, the FMI version, the effective parameter values and the
compiler's identity.  A second call with the same inputs returns the cached file without
compiling (``BuildResult.rebuilt`` is False; the logger ``fmus.build`` says which).

Default cache folder: ``$TELEOP_COSIM_CACHE`` or ``~/.cache/teleop-cosim/fmus``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
import numbers
import os
import re
import shlex
import shutil
import subprocess
import tempfile
import threading
import tomllib
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

__all__ = [
    "BuildResult",
    "CompilerNotFoundError",
    "FMUBuildError",
    "FMUParameterError",
    "Plant",
    "Variable",
    "build",
    "build_fmu",
    "default_cache_dir",
    "find_compiler",
    "list_plants",
    "load_plant",
    "plant_parameters",
]

log = logging.getLogger(__name__)

PACKAGE_DIR = Path(__file__).resolve().parent
SRC_DIR = PACKAGE_DIR / "src"

#: bump when the generated files change in a way the hashed inputs do not show
GENERATOR_VERSION = "1"

CFLAGS = (
    "-shared",
    "-fPIC",
    "-O2",
    "-std=c99",
    "-ffp-contract=off",
    "-fvisibility=hidden",
    "-Wall",
    "-Wextra",
    "-Wno-unused-parameter",
)
LIBS = ("-lm",)

COMMON_HEADERS = ("model.h",)
FMI_SOURCES = {
    2: ("model_runtime.c", "fmi2_functions.c"),
    3: ("model_runtime.c", "fmi3_functions.c"),
}
FMI_HEADERS = {
    2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}
GENERATED_HEADER = "model_config.h"
GENERATED_TABLE = "model_variables.c"

TIME_VR = 0
NO_COMPILER_MESSAGE = "no C compiler found (looked for $CC, gcc, cc): install gcc or set CC"


class FMUBuildError(RuntimeError):
    """Compiling or packaging an FMU failed (the message holds the compiler's stderr)."""


class CompilerNotFoundError(RuntimeError):
    """No C compiler was found (``$CC``, ``gcc`` and ``cc`` were tried)."""


class FMUParameterError(ValueError):
    """Unknown parameter name or invalid parameter value passed to :func:`build_fmu`."""


# ---- plant description ----------------------------------------------------------------

_TYPES = ("Float64", "Int32")
_CAUSALITIES = ("parameter", "input", "output")
_VARIABILITIES = ("fixed", "tunable", "continuous")
_INITIALS = ("exact", "calculated")


@dataclass(frozen=True)
class Variable:
    """One row of a plant's variable table (see ``plant.toml``)."""

    name: str
    vr: int
    type: str
    causality: str
    variability: str
    initial: str | None
    start: float | int | None
    unit: str | None = None
    min: float | int | None = None
    max: float | int | None = None
    description: str | None = None
    dependencies: tuple[str, ...] | None = None

    @property
    def c_name(self) -> str:
        return _c_identifier(self.name)


@dataclass(frozen=True)
class Plant:
    """A plant folder: equations in ``model.c`` plus the parsed ``plant.toml``."""

    name: str
    directory: Path
    model_name: str
    model_identifier: str
    description: str
    states: tuple[tuple[str, str], ...]  # (state, derivative) pairs
    variables: tuple[Variable, ...]
    units: dict[str, dict[str, int]]
    default_experiment: dict[str, float]
    c_sources: tuple[str, ...]
    c_headers: tuple[str, ...]

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)

    @property
    def parameters(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.causality == "parameter")


def _c_identifier(name: str) -> str:
    ident = re.sub(r"\W+", "_", name).strip("_")
    if not ident or ident[0].isdigit():
        ident = "v_" + ident
    return ident


def _plant_dir(plant: str) -> Path:
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", plant or ""):
        raise ValueError(f"invalid plant name {plant!r}")
    directory = PACKAGE_DIR / plant
    if not (directory / "plant.toml").is_file():
        raise ValueError(f"unknown plant {plant!r}; available plants: {', '.join(list_plants())}")
    return directory


def list_plants() -> list[str]:
    """Names of the plants that can be built (folders of ``fmus`` with a ``plant.toml``)."""
    return sorted(p.parent.name for p in PACKAGE_DIR.glob("*/plant.toml"))


def load_plant(plant: str = "robot2dof") -> Plant:
    """Parse and check ``fmus/<plant>/plant.toml``."""
    directory = _plant_dir(plant)
    path = directory / "plant.toml"
    with open(path, "rb") as f:
        raw = tomllib.load(f)

    def bad(msg: str) -> FMUBuildError:
        return FMUBuildError(f"{path}: {msg}")

    variables = []
    for entry in raw.get("variables", []):
        entry = dict(entry)
        try:
            name = entry.pop("name")
            var = Variable(
                name=name,
                vr=int(entry.pop("vr")),
                type=entry.pop("type"),
                causality=entry.pop("causality"),
                variability=entry.pop("variability"),
                initial=entry.pop("initial", None),
                start=entry.pop("start", None),
                unit=entry.pop("unit", None),
                min=entry.pop("min", None),
                max=entry.pop("max", None),
                description=entry.pop("description", None),
                dependencies=(
                    tuple(entry.pop("dependencies")) if "dependencies" in entry else None
                ),
            )
        except KeyError as e:
            raise bad(f"variable entry misses {e}") from None
        if entry:
            raise bad(f"variable {name!r}: unknown keys {sorted(entry)}")
        if var.type not in _TYPES:
            raise bad(f"variable {name!r}: type must be one of {_TYPES}")
        if var.causality not in _CAUSALITIES:
            raise bad(f"variable {name!r}: causality must be one of {_CAUSALITIES}")
        if var.variability not in _VARIABILITIES:
            raise bad(f"variable {name!r}: variability must be one of {_VARIABILITIES}")
        if var.causality == "parameter" and var.initial is None:
            var = dataclasses.replace(var, initial="exact")
        if var.causality == "input":
            if var.initial is not None:
                raise bad(f"input {name!r} must not have 'initial'")
        elif var.initial not in _INITIALS:
            raise bad(f"variable {name!r}: initial must be one of {_INITIALS}")
        if var.causality == "parameter" and var.initial != "exact":
            raise bad(f'parameter {name!r} needs initial = "exact"')
        if (var.initial == "calculated") != (var.start is None):
            raise bad(
                f"variable {name!r}: a start value is required unless initial is "
                '"calculated", where it is forbidden'
            )
        if var.type == "Int32" and var.variability == "continuous":
            raise bad(f"Int32 variable {name!r} cannot be continuous")
        if var.vr == TIME_VR:
            raise bad(f"variable {name!r}: value reference {TIME_VR} is reserved for time")
        variables.append(var)

    names = [v.name for v in variables]
    vrs = [v.vr for v in variables]
    if len(set(names)) != len(names):
        raise bad("duplicate variable names")
    if len(set(vrs)) != len(vrs):
        raise bad("duplicate value references")
    c_names = [v.c_name for v in variables]
    if len(set(c_names)) != len(c_names):
        raise bad("variable names collide after conversion to C identifiers")
    variables.sort(key=lambda v: v.vr)
    by_name = {v.name: v for v in variables}

    states = tuple((s["state"], s["derivative"]) for s in raw.get("states", []))
    for state, der in states:
        for n in (state, der):
            if n not in by_name or by_name[n].type != "Float64":
                raise bad(f"state/derivative {n!r} is not a Float64 variable")
    for v in variables:
        for d in v.dependencies or ():
            if d not in by_name:
                raise bad(f"variable {v.name!r} depends on unknown variable {d!r}")
    units = {str(k): dict(val) for k, val in raw.get("units", {}).items()}
    for v in variables:
        if v.unit is not None and v.unit not in units:
            raise bad(f"variable {v.name!r}: unit {v.unit!r} is not in [units]")

    model_identifier = raw.get("model_identifier", plant)
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", model_identifier):
        raise bad("model_identifier must be a C identifier")

    return Plant(
        name=plant,
        directory=directory,
        model_name=raw.get("model_name", plant),
        model_identifier=model_identifier,
        description=raw.get("description", ""),
        states=states,
        variables=tuple(variables),
        units=units,
        default_experiment=dict(raw.get("default_experiment", {})),
        c_sources=tuple(sorted(p.name for p in directory.glob("*.c"))),
        c_headers=tuple(sorted(p.name for p in directory.glob("*.h"))),
    )


def plant_parameters(plant: str = "robot2dof") -> dict[str, float | int]:
    """Parameter names of ``plant`` and their default (start) values."""
    return {v.name: v.start for v in load_plant(plant).parameters}


def _resolve_params(plant: Plant, params: dict | None) -> dict[str, float | int]:
    """Defaults merged with ``params``, checked and normalised (float / int)."""
    values: dict[str, float | int] = {v.name: v.start for v in plant.parameters}
    known = {v.name: v for v in plant.parameters}
    for name, value in (params or {}).items():
        if name not in known:
            listing = ", ".join(f"{n} (default {d!r})" for n, d in values.items())
            raise FMUParameterError(
                f"unknown parameter {name!r} for plant {plant.name!r}; "
                f"its parameters are: {listing}"
            )
        var = known[name]
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise FMUParameterError(
                f"parameter {name!r} of plant {plant.name!r} must be a number, got {value!r}"
            )
        if not math.isfinite(float(value)):
            raise FMUParameterError(
                f"parameter {name!r} of plant {plant.name!r} must be finite, got {value!r}"
            )
        if var.type == "Int32":
            if float(value) != int(value):
                raise FMUParameterError(
                    f"parameter {name!r} of plant {plant.name!r} is an integer, got {value!r}"
                )
            value = int(value)
            if not -(2**31) <= value < 2**31:
                raise FMUParameterError(
                    f"parameter {name!r} of plant {plant.name!r} is a 32-bit integer, got {value!r}"
                )
        else:
            value = float(value)
        if (var.min is not None and value < var.min) or (var.max is not None and value > var.max):
            raise FMUParameterError(
                f"parameter {name!r} of plant {plant.name!r} must lie in "
                f"[{var.min}, {var.max}], got {value!r}"
            )
        values[name] = value
    return values


# ---- compiler --------------------------------------------------------------------------


def find_compiler() -> list[str]:
    """Command of the C compiler: ``$CC`` (may hold arguments), else ``gcc``, else ``cc``."""
    candidates: list[list[str]] = []
    cc = os.environ.get("CC", "").strip()
    if cc:
        try:
            candidates.append(shlex.split(cc))
        except ValueError:
            candidates.append([cc])
    candidates += [["gcc"], ["cc"]]
    for cmd in candidates:
        if not cmd:
            continue
        exe = shutil.which(cmd[0])
        if exe:
            return [exe, *cmd[1:]]
    raise CompilerNotFoundError(NO_COMPILER_MESSAGE)


_compiler_ids: dict[tuple, str] = {}


def _compiler_identity(cc: list[str]) -> str:
    exe = Path(cc[0])
    try:
        stat = exe.stat()
        stamp = (stat.st_mtime_ns, stat.st_size)
    except OSError:
        stamp = None
    cache_key = (tuple(cc), stamp)
    if cache_key not in _compiler_ids:
        parts = []
        for arg in ("--version", "-dumpmachine"):
            try:
                out = subprocess.run([*cc, arg], capture_output=True, text=True, timeout=60)
                parts.append(out.stdout.strip())
            except (OSError, subprocess.SubprocessError) as e:
                raise CompilerNotFoundError(
                    f"{NO_COMPILER_MESSAGE} ({shlex.join(cc)} could not be run: {e})"
                ) from e
        _compiler_ids[cache_key] = "\n".join([shlex.join(cc), *parts])
    return _compiler_ids[cache_key]


def _fmi_header_dir() -> Path:
    import fmpy

    return Path(os.path.dirname(fmpy.__file__)) / "c-code"


def _platform_folder(fmi_version: int) -> tuple[str, str]:
    """(binaries/ sub-folder, shared library suffix) for this machine."""
    import fmpy

    folder = fmpy.platform if fmi_version == 2 else fmpy.platform_tuple
    return folder, fmpy.sharedLibraryExtension


# ---- generated files -------------------------------------------------------------------


def _fmt(value: float | int, type_: str) -> str:
    if type_ == "Int32":
        return str(int(value))
    return repr(float(value))


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _generate_config_h(plant: Plant, token: str, fmi_version: int) -> str:
    floats = [v for v in plant.variables if v.type == "Float64"]
    ints = [v for v in plant.variables if v.type == "Int32"]
    lines = [
        f"/* Generated by fmus/build.py from {plant.name}/plant.toml -- do not edit. */",
        "#ifndef MODEL_CONFIG_H",
        "#define MODEL_CONFIG_H",
        "",
        f"#define MODEL_IDENTIFIER {_c_string(plant.model_identifier)}",
        f"#define MODEL_INSTANTIATION_TOKEN {_c_string(token)}",
        f"#define MODEL_FMI_VERSION {fmi_version}",
        f"#define MODEL_N_VARIABLES {len(plant.variables)}",
        f"#define MODEL_N_FLOAT64 {len(floats)}",
        f"#define MODEL_N_INT32 {len(ints)}",
        f"#define MODEL_N_STATES {len(plant.states)}",
        f"#define MODEL_VR_TIME {TIME_VR}u",
        "",
    ]
    if floats:
        lines.append("/* slots in ModelInstance.f */")
        lines.append("enum {")
        lines += [f"    F_{v.c_name} = {k}," for k, v in enumerate(floats)]
        lines.append("};")
    if ints:
        lines.append("/* slots in ModelInstance.i */")
        lines.append("enum {")
        lines += [f"    I_{v.c_name} = {k}," for k, v in enumerate(ints)]
        lines.append("};")
    lines.append("/* value references */")
    lines.append("enum {")
    lines += [f"    VR_{v.c_name} = {v.vr}," for v in plant.variables]
    lines.append("};")
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def _generate_table_c(plant: Plant, values: dict[str, float | int]) -> str:
    caus = {"parameter": "CAUS_PARAMETER", "input": "CAUS_INPUT", "output": "CAUS_OUTPUT"}
    varia = {"fixed": "VAR_FIXED", "tunable": "VAR_TUNABLE", "continuous": "VAR_CONTINUOUS"}
    init = {"exact": "INIT_EXACT", "calculated": "INIT_CALCULATED", None: "INIT_EXACT"}

    def bound(x, default):
        return default if x is None else repr(float(x))

    rows = []
    for v in plant.variables:
        start = values.get(v.name, v.start)
        prefix = "F_" if v.type == "Float64" else "I_"
        rows.append(
            "    {"
            + ", ".join(
                [
                    f"{v.vr}u",
                    _c_string(v.name),
                    "VT_FLOAT64" if v.type == "Float64" else "VT_INT32",
                    caus[v.causality],
                    varia[v.variability],
                    init[v.initial],
                    prefix + v.c_name,
                    "0.0" if start is None else repr(float(start)),
                    bound(v.min, "-HUGE_VAL"),
                    bound(v.max, "HUGE_VAL"),
                ]
            )
            + "},"
        )
    state_slots = ", ".join("F_" + _c_identifier(s) for s, _ in plant.states)
    der_slots = ", ".join("F_" + _c_identifier(d) for _, d in plant.states)
    return "\n".join(
        [
            f"/* Generated by fmus/build.py from {plant.name}/plant.toml -- do not edit. */",
            "#include <math.h>",
            "",
            '#include "model.h"',
            "",
            "const ModelVariable model_variables[MODEL_N_VARIABLES] = {",
            "    /* vr, name, type, causality, variability, initial, slot, start, min, max */",
            *rows,
            "};",
            "",
            f"const int model_state_slots[MODEL_N_STATES] = {{{state_slots}}};",
            f"const int model_derivative_slots[MODEL_N_STATES] = {{{der_slots}}};",
            "",
        ]
    )


def _sub(parent: ET.Element, tag: str, **attrs) -> ET.Element:
    return ET.SubElement(parent, tag, {k: str(v) for k, v in attrs.items() if v is not None})


def _xml_bytes(root: ET.Element) -> bytes:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def _unit_definitions(parent: ET.Element, plant: Plant) -> None:
    if not plant.units:
        return
    defs = _sub(parent, "UnitDefinitions")
    for name, base in plant.units.items():
        unit = _sub(defs, "Unit", name=name)
        _sub(unit, "BaseUnit", **{k: int(e) for k, e in base.items()})


def _log_categories(parent: ET.Element) -> None:
    cats = _sub(parent, "LogCategories")
    _sub(cats, "Category", name="logEvents", description="life-cycle and event messages")
    _sub(cats, "Category", name="logStatusWarning", description="warnings")
    _sub(cats, "Category", name="logStatusError", description="errors")


def _default_experiment(parent: ET.Element, plant: Plant) -> None:
    de = plant.default_experiment
    if de:
        _sub(
            parent,
            "DefaultExperiment",
            startTime=_opt(de.get("start_time")),
            stopTime=_opt(de.get("stop_time")),
            stepSize=_opt(de.get("step_size")),
        )


def _opt(x):
    return None if x is None else repr(float(x))


def _derivative_of(plant: Plant) -> dict[str, str]:
    """derivative variable name -> state it is the derivative of"""
    return {d: s for s, d in plant.states}


def _generate_md2(plant: Plant, values: dict, token: str, sources: list[str]) -> bytes:
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": plant.model_name,
            "guid": token,
            "description": plant.description,
            "generationTool": "teleop-cosim fmus.build",
            "variableNamingConvention": "structured",
            "numberOfEventIndicators": "0",
        },
    )
    common = {
        "modelIdentifier": plant.model_identifier,
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false",
    }
    me = _sub(root, "ModelExchange", **common, completedIntegratorStepNotNeeded="true")
    cs = _sub(
        root,
        "CoSimulation",
        **common,
        canHandleVariableCommunicationStepSize="true",
        canInterpolateInputs="false",
        maxOutputDerivativeOrder="0",
    )
    for el in (me, cs):
        files = _sub(el, "SourceFiles")
        for s in sources:
            _sub(files, "File", name=s)
    _unit_definitions(root, plant)
    _log_categories(root)
    _default_experiment(root, plant)

    index = {v.name: k + 1 for k, v in enumerate(plant.variables)}
    der_of = _derivative_of(plant)
    mvs = _sub(root, "ModelVariables")
    for v in plant.variables:
        sv = _sub(
            mvs,
            "ScalarVariable",
            name=v.name,
            valueReference=v.vr,
            description=v.description,
            causality=v.causality,
            variability=v.variability,
            initial=v.initial if v.causality != "input" else None,
        )
        start = values.get(v.name, v.start)
        if v.type == "Float64":
            _sub(
                sv,
                "Real",
                unit=v.unit,
                min=_opt(v.min),
                max=_opt(v.max),
                start=None if start is None else _fmt(start, v.type),
                derivative=index[der_of[v.name]] if v.name in der_of else None,
            )
        else:
            _sub(
                sv,
                "Integer",
                min=v.min,
                max=v.max,
                start=None if start is None else _fmt(start, v.type),
            )

    ms = _sub(root, "ModelStructure")

    def deps(v: Variable) -> str | None:
        return _dependencies(v, index)

    outputs = _sub(ms, "Outputs")
    for v in plant.variables:
        if v.causality == "output":
            _sub(outputs, "Unknown", index=index[v.name], dependencies=deps(v))
    derivatives = _sub(ms, "Derivatives")
    for _, d in plant.states:
        _sub(derivatives, "Unknown", index=index[d], dependencies=deps(plant.variable(d)))
    initial = _initial_unknowns(plant)
    if initial:
        iu = _sub(ms, "InitialUnknowns")
        for v in initial:
            _sub(iu, "Unknown", index=index[v.name])
    return _xml_bytes(root)


def _dependencies(v: Variable, number: dict[str, int]) -> str | None:
    """``dependencies`` attribute: the variables ``v`` depends on, by their number (FMI 2:
    1-based index, FMI 3: value reference); ``None`` when unknown (= all)."""
    if v.dependencies is None:
        return None
    return " ".join(str(number[d]) for d in sorted(v.dependencies, key=number.get))


def _initial_unknowns(plant: Plant) -> list[Variable]:
    wanted = set()
    for v in plant.variables:
        if v.causality == "output" and v.initial in ("approx", "calculated"):
            wanted.add(v.name)
    for s, d in plant.states:
        for n in (s, d):
            if plant.variable(n).initial in ("approx", "calculated"):
                wanted.add(n)
    return [v for v in plant.variables if v.name in wanted]


def _generate_md3(plant: Plant, values: dict, token: str) -> bytes:
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "3.0",
            "modelName": plant.model_name,
            "instantiationToken": token,
            "description": plant.description,
            "generationTool": "teleop-cosim fmus.build",
            "variableNamingConvention": "structured",
        },
    )
    common = {
        "modelIdentifier": plant.model_identifier,
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "false",
    }
    _sub(root, "ModelExchange", **common, needsCompletedIntegratorStep="false")
    _sub(
        root,
        "CoSimulation",
        **common,
        canHandleVariableCommunicationStepSize="true",
        maxOutputDerivativeOrder="0",
        providesIntermediateUpdate="false",
        mightReturnEarlyFromDoStep="false",
        hasEventMode="false",
    )
    _unit_definitions(root, plant)
    _log_categories(root)
    _default_experiment(root, plant)

    der_of = _derivative_of(plant)
    mvs = _sub(root, "ModelVariables")
    _sub(
        mvs,
        "Float64",
        name="time",
        valueReference=TIME_VR,
        causality="independent",
        variability="continuous",
        description="simulation time",
    )
    for v in plant.variables:
        start = values.get(v.name, v.start)
        attrs = dict(
            name=v.name,
            valueReference=v.vr,
            description=v.description,
            causality=v.causality,
            variability=v.variability,
            initial=v.initial if v.causality != "input" else None,
        )
        if v.type == "Float64":
            attrs.update(
                unit=v.unit,
                min=_opt(v.min),
                max=_opt(v.max),
                start=None if start is None else _fmt(start, v.type),
                derivative=plant.variable(der_of[v.name]).vr if v.name in der_of else None,
            )
        else:
            attrs.update(min=v.min, max=v.max, start=None if start is None else _fmt(start, v.type))
        _sub(mvs, v.type, **attrs)

    vr_of = {v.name: v.vr for v in plant.variables}

    def deps(v: Variable) -> str | None:
        return _dependencies(v, vr_of)

    ms = _sub(root, "ModelStructure")
    for v in plant.variables:
        if v.causality == "output":
            _sub(ms, "Output", valueReference=v.vr, dependencies=deps(v))
    for _, d in plant.states:
        _sub(
            ms,
            "ContinuousStateDerivative",
            valueReference=vr_of[d],
            dependencies=deps(plant.variable(d)),
        )
    for v in _initial_unknowns(plant):
        _sub(ms, "InitialUnknown", valueReference=v.vr)
    return _xml_bytes(root)


def _generate_build_description(plant: Plant, sources: list[str]) -> bytes:
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    bc = _sub(root, "BuildConfiguration", modelIdentifier=plant.model_identifier)
    sfs = _sub(bc, "SourceFileSet", language="C99")
    for s in sources:
        _sub(sfs, "SourceFile", name=s)
    _sub(sfs, "IncludeDirectory", name=".")
    _sub(bc, "Library", name="m", external="true", description="C math library (-lm)")
    return _xml_bytes(root)


# ---- build -----------------------------------------------------------------------------


@dataclass(frozen=True)
class BuildResult:
    """Outcome of :func:`build`."""

    path: Path
    rebuilt: bool
    key: str
    plant: str
    fmi_version: int
    model_identifier: str
    instantiation_token: str
    params: dict[str, float | int] = field(default_factory=dict)


def default_cache_dir() -> Path:
    """``$TELEOP_COSIM_CACHE`` if set, else ``~/.cache/teleop-cosim/fmus``."""
    env = os.environ.get("TELEOP_COSIM_CACHE")
    if env:
        return Path(env).expanduser()
    return Path.home() / ".cache" / "teleop-cosim" / "fmus"


def _source_files(plant: Plant, fmi_version: int) -> list[tuple[str, Path]]:
    """(name in sources/, path) of the hand-written C files for this build."""
    files = [(n, SRC_DIR / n) for n in (*COMMON_HEADERS, *FMI_SOURCES[fmi_version])]
    files += [(n, plant.directory / n) for n in (*plant.c_headers, *plant.c_sources)]
    names = [n for n, _ in files]
    if len(set(names)) != len(names) or {GENERATED_HEADER, GENERATED_TABLE} & set(names):
        raise FMUBuildError(f"plant {plant.name!r}: C file names collide with the runtime's")
    return files


def build(
    plant: str = "robot2dof",
    *,
    fmi_version: int = 2,
    params: dict[str, float] | None = None,
    out_dir: Path | None = None,
    cache_dir: Path | None = None,
) -> BuildResult:
    """Build (or fetch from the cache) the FMU of ``plant``; see :func:`build_fmu`."""
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    p = load_plant(plant)
    values = _resolve_params(p, params)
    files = _source_files(p, fmi_version)
    header_dir = _fmi_header_dir()
    headers = [header_dir / h for h in FMI_HEADERS[fmi_version]]
    missing = [str(h) for h in headers if not h.is_file()]
    if missing:
        raise FMUBuildError(f"FMI headers not found: {', '.join(missing)}")

    cc = find_compiler()

    # identity of the model (sources, parameters, generator): instantiation token
    model_hash = hashlib.sha256()
    for part in (GENERATOR_VERSION, str(fmi_version), p.name, json.dumps(values, sort_keys=True)):
        model_hash.update(part.encode() + b"\0")
    for name, path in [
        *files,
        ("plant.toml", p.directory / "plant.toml"),
        ("build.py", Path(__file__)),
    ]:
        model_hash.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    token = "{" + str(uuid.UUID(bytes=model_hash.digest()[:16])) + "}"

    # everything else that changes the binary: compiler, flags, FMI headers, platform
    folder, suffix = _platform_folder(fmi_version)
    key_hash = hashlib.sha256(model_hash.digest())
    for part in (_compiler_identity(cc), " ".join(CFLAGS + LIBS), folder, suffix):
        key_hash.update(part.encode() + b"\0")
    for h in headers:
        key_hash.update(h.read_bytes())
    key = key_hash.hexdigest()[:20]

    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    fmu_name = f"{p.name}_fmi{fmi_version}_{key}.fmu"
    cached = cache / fmu_name

    result_kw = dict(
        key=key,
        plant=p.name,
        fmi_version=fmi_version,
        model_identifier=p.model_identifier,
        instantiation_token=token,
        params=dict(values),
    )
    rebuilt = False
    if cached.is_file() and zipfile.is_zipfile(cached):
        log.info("using cached FMU %s", cached)
    else:
        log.info("building %s (FMI %d.0) with %s", fmu_name, fmi_version, cc[0])
        cache.mkdir(parents=True, exist_ok=True)
        _compile_and_package(
            p, fmi_version, values, token, files, cc, header_dir, folder, suffix, cached
        )
        rebuilt = True

    path = cached
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        path = out / fmu_name
        if rebuilt or not path.is_file() or path.stat().st_size != cached.stat().st_size:
            tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
            try:
                shutil.copyfile(cached, tmp)
                os.replace(tmp, path)
            finally:
                tmp.unlink(missing_ok=True)  # a failed copy leaves nothing behind
    return BuildResult(path=path, rebuilt=rebuilt, **result_kw)


def build_fmu(
    plant: str = "robot2dof",
    *,
    fmi_version: int = 2,
    params: dict[str, float] | None = None,
    out_dir: Path | None = None,
    cache_dir: Path | None = None,
) -> Path:
    """Build the FMU of ``plant`` and return the path of the ``.fmu`` file.

    Parameters:
        plant:        plant folder name (see :func:`list_plants`)
        fmi_version:  2 or 3; the FMU supports Model Exchange and Co-Simulation
        params:       start values overriding the plant's parameter defaults, e.g.
                      ``{"alpha1": 0.07, "substeps": 4, "ext_sign": -1}``; they are written
                      into modelDescription.xml and compiled in as the FMU's defaults
        out_dir:      copy the FMU there (the return value is then that copy)
        cache_dir:    cache folder (default :func:`default_cache_dir`)

    Raises:
        FMUParameterError:      unknown parameter name or invalid value
        CompilerNotFoundError:  no C compiler found
        FMUBuildError:          the compiler failed (message holds its stderr)
    """
    return build(
        plant, fmi_version=fmi_version, params=params, out_dir=out_dir, cache_dir=cache_dir
    ).path


def _compile_and_package(
    plant: Plant,
    fmi_version: int,
    values: dict,
    token: str,
    files: list[tuple[str, Path]],
    cc: list[str],
    header_dir: Path,
    folder: str,
    suffix: str,
    target: Path,
) -> None:
    with tempfile.TemporaryDirectory(prefix=f"{plant.name}_fmi{fmi_version}_") as tmpdir:
        tmp = Path(tmpdir)
        src = tmp / "sources"
        src.mkdir()
        for name, path in files:
            shutil.copyfile(path, src / name)
        (src / GENERATED_HEADER).write_text(_generate_config_h(plant, token, fmi_version))
        (src / GENERATED_TABLE).write_text(_generate_table_c(plant, values))

        c_files = [*FMI_SOURCES[fmi_version], *plant.c_sources, GENERATED_TABLE]
        if fmi_version == 2:
            md = _generate_md2(plant, values, token, c_files)
        else:
            md = _generate_md3(plant, values, token)
            (src / "buildDescription.xml").write_bytes(_generate_build_description(plant, c_files))

        lib = tmp / (plant.model_identifier + suffix)
        cmd = [
            *cc,
            *CFLAGS,
            f"-I{src}",
            f"-I{header_dir}",
            *[str(src / c) for c in c_files],
            "-o",
            str(lib),
            *LIBS,
        ]
        log.debug("compiling: %s", shlex.join(cmd))
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        except OSError as e:
            raise CompilerNotFoundError(f"{NO_COMPILER_MESSAGE} ({cc[0]}: {e})") from e
        except subprocess.TimeoutExpired as e:
            raise FMUBuildError(f"compiler timed out: {shlex.join(cmd)}") from e
        if proc.returncode != 0 or not lib.is_file():
            raise FMUBuildError(
                f"compiling {plant.name} (FMI {fmi_version}.0) failed with exit code "
                f"{proc.returncode}\ncommand: {shlex.join(cmd)}\n{proc.stderr}"
            )
        if proc.stderr.strip():
            log.warning("compiler warnings for %s:\n%s", plant.name, proc.stderr)

        part = target.with_name(f"{target.name}.part{os.getpid()}.{threading.get_ident()}")
        try:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
                _zip_write(zf, "modelDescription.xml", md)
                _zip_write(zf, f"binaries/{folder}/{lib.name}", lib.read_bytes())
                for f in sorted(src.iterdir()):
                    _zip_write(zf, f"sources/{f.name}", f.read_bytes())
            os.replace(part, target)
        finally:
            if part.exists():
                part.unlink()


def _zip_write(zf: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, date_time=(2000, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    zf.writestr(info, data)
