"""A built-in plant: its folder ``fmus/<plant>/`` with ``plant.toml`` (the variable table:
names, value references, types, causality, variability, start values, states and their
derivatives) and ``model.c`` (the equations), parsed and checked; parameter values for a build
checked against it.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


TIME_VR = 0


class FMUBuildError(RuntimeError):
    """Compiling or packaging an FMU failed (the message holds the compiler's stderr)."""


class FMUParameterError(ValueError):
    """Unknown parameter name or invalid parameter value passed to :func:`build_fmu`."""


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
        return c_identifier(self.name)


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


def c_identifier(name: str) -> str:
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


def resolve_params(plant: Plant, params: dict | None) -> dict[str, float | int]:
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
