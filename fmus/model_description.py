"""The model descriptions of the built-in plant FMUs, generated from the plant's variable table:
``modelDescription.xml`` for FMI 2.0 and FMI 3.0 (units, log categories, default experiment,
output dependencies and initial unknowns) and the FMI 3 ``buildDescription.xml``.
"""

from __future__ import annotations

from xml.etree import ElementTree as ET

from fmus.c_sources import format_value
from fmus.plant import TIME_VR, Plant, Variable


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


def model_description_2(plant: Plant, values: dict, token: str, sources: list[str]) -> bytes:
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
                start=None if start is None else format_value(start, v.type),
                derivative=index[der_of[v.name]] if v.name in der_of else None,
            )
        else:
            _sub(
                sv,
                "Integer",
                min=v.min,
                max=v.max,
                start=None if start is None else format_value(start, v.type),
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


def model_description_3(plant: Plant, values: dict, token: str) -> bytes:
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
                start=None if start is None else format_value(start, v.type),
                derivative=plant.variable(der_of[v.name]).vr if v.name in der_of else None,
            )
        else:
            attrs.update(
                min=v.min, max=v.max, start=None if start is None else format_value(start, v.type)
            )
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


def build_description(plant: Plant, sources: list[str]) -> bytes:
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    bc = _sub(root, "BuildConfiguration", modelIdentifier=plant.model_identifier)
    sfs = _sub(bc, "SourceFileSet", language="C99")
    for s in sources:
        _sub(sfs, "SourceFile", name=s)
    _sub(sfs, "IncludeDirectory", name=".")
    _sub(bc, "Library", name="m", external="true", description="C math library (-lm)")
    return _xml_bytes(root)
