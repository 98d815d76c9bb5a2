"""Block type ``fmu_model_exchange``: an FMI 2.0 or 3.0 Model Exchange FMU whose continuous
state the engine owns and integrates.

The block is a :class:`~cosim.engine.block.ContinuousBlock`: its state vector ``x`` is the
FMU's continuous states (plain floats, in the order of ``<Derivatives>`` /
``<ContinuousStateDerivative>``), and

* ``derivative(t, x, u, p)`` sets time, states and inputs (``fmi2SetTime`` /
  ``fmi3SetTime``, ``fmi2SetContinuousStates`` / ``fmi3SetContinuousStates``, the typed
  setters) and reads the state derivatives (``fmi2GetDerivatives`` /
  ``fmi3GetContinuousStateDerivatives``), in units of the state per second;
* ``output(t, x, u, p)`` does the same and reads the outputs, plus the derivative ports.

So it joins ``solver.coupling: monolithic`` (one RK4 of the whole native ODE, the block's
inputs following the stages) as a native plant does, and under ``cosimulation`` it is
stepped alone by RK4 with ``substeps`` and its inputs held. With ``integrator: cvode`` it
integrates itself by CVode (``rtol``, ``atol``; :mod:`cosim.fmi.me_cvode`) over each
communication step with its inputs held, under both couplings (not joined to the RK4). It is
never traced: the compiled engine calls its methods (the diagram runs as generated Python).

Ports: inputs and outputs as the ``fmu`` block makes them (:func:`cosim.fmi.model.read_fmu`:
``q[1]``/``q_1`` grouping, ``ports:`` map, ``feedthrough:`` override), plus the state
derivatives: the whole vector as ``der`` (renamed by ``der_port``), its feedthrough from the
``<Derivatives>`` dependencies (all inputs where they are not given), ports of named
derivative variables by ``ports:`` (``ports: {acc: ["der(qd[1])", "der(qd[2])"]}``), and
automatic ports of the derivative variables named ``der(...)`` that are no input, output or
``ports:`` entry (:func:`derivative_groups`): ``der(h)`` is the port ``der_h``,
``der(q[1])``, ``der(q[2])`` (or ``der(q_1)``, ``der(q_2)``) the port ``der_q`` of 2, each
with its feedthrough from ``<Derivatives>``; a name another port has already is not made
again (those derivatives are in the whole vector only).

Events (:mod:`cosim.fmi.me_events`): state events (an event indicator changing sign) are
located inside the step to about 1e-12 s and time events (``nextEventTime``) handled at
their time, under ``monolithic`` by the engine for the whole diagram (the block's
``zero_crossings``, ``next_event_time``, ``on_event``), under ``cosimulation`` by the
block's own step; step events (``CompletedIntegratorStep``) after every accepted step (the
engine's ``after_step`` hook). A FMU without continuous states (a counter of time events, a
pure feedthrough) is a block of zero states: its outputs and events all the same.

Initialization: at ``solver.start``, as the ``fmu`` block's handle does
(:meth:`~cosim.fmi.handle.FMUHandle.initialize`), FMI 3 structural parameters are set in
Configuration Mode (``fmi3EnterConfigurationMode`` ... ``fmi3ExitConfigurationMode``), then
the FMU enters and leaves Initialization Mode with the other start values of
``parameters:`` and ``initial:`` (by port or variable name) set, runs the event iteration,
and its continuous states become the engine's initial ``x``. The FMU is terminated and
freed at the end of the run, also when the run failed.

FMI 3 arrays: inputs and outputs as in the ``fmu`` block (sized by the structural
parameters' values in ``parameters:``, one setter or getter call with ``nValues``
elements); array states are refused at validation (the states are scalars).
"""

from __future__ import annotations

import ctypes
import dataclasses
import re
import zipfile
from pathlib import Path
from typing import Any

from cosim.engine import heartbeat
from cosim.engine.block import (
    SUBSTEPS,
    ContinuousBlock,
    Param,
    Params,
    ParamValueError,
    Port,
    State,
)
from cosim.engine.culprits import RunTerminated
from cosim.engine.registry import register
from cosim.errors import FMUError
from cosim.fmi.block import FMUBlock, build_builtin
from cosim.fmi.handle import FMUHandle, _checked, _extract, _typed, fmu_error, split_structural
from cosim.fmi.me_cvode import CVodeFailure, CVodeStepper, tolerance_problems
from cosim.fmi.me_events import InstanceEvents, block_step
from cosim.fmi.model import (
    INDEXED_NAMES,
    FMUInfo,
    apply_feedthrough,
    clocks_problem,
    platform_folders,
    read_fmu,
    variables_of,
)
from cosim.fmi.starts import check_start_values, input_ports
from cosim.fmi.types import start_float

#: the options of ``type: fmu`` that apply here, with its declarations and checks
SHARED = ("path", "plant", "fmi_version", "parameters", "ports", "feedthrough")
_DER_NAME = re.compile(r"^der\((?P<inner>.+)\)$")  # a state derivative named der(x)


@register("fmu_model_exchange")
class ModelExchangeBlock(ContinuousBlock):
    """An FMI 2.0 / 3.0 Model Exchange FMU integrated by the engine (RK4, ``substeps``).

    Give ``path`` (relative to the scenario file) or ``plant`` (a built-in plant, built on
    first use; ``fmi_version`` 2 or 3). ``parameters``, ``ports``, ``feedthrough`` and
    ``initial`` as for ``type: fmu``; ``der_port`` names the output port of the state
    derivatives (default ``der``), and derivatives named ``der(q[1])``, ``der(q[2])`` are
    also the port ``der_q``. The block's state is the FMU's continuous states.
    """

    time_events = True  # nextEventTime, read before every step (None for a built-in plant)
    params = (
        *(s for s in FMUBlock.params if s.name in SHARED),
        Param("der_port", "der", "name of the output port of the state derivatives", "str"),
        SUBSTEPS,
        Param(
            "integrator",
            "rk4",
            "rk4: the engine's RK4 (joins the monolithic step); cvode: SUNDIALS CVode "
            "(variable-step BDF, for stiff models) over each communication step, inputs held",
            "choice",
            choices=("rk4", "cvode"),
        ),
        Param("rtol", 1e-8, "integrator cvode: relative tolerance (1)"),
        Param("atol", 1e-12, "integrator cvode: absolute tolerance (the states' units)"),
    )

    def __init__(self) -> None:
        self.info: FMUInfo | None = None
        self.inputs = ()
        self.outputs = ()
        self.states = ()
        self.inst: _Instance | None = None
        self.initial_names: set[str] = set()
        self.state_vars: list[Any] = []  # the state variables, in the state vector's order
        self._initial: dict[str, Any] = {}
        self._n_plain = 0  # outputs read from the FMU; then the derivative ports
        self._der_ports: list[tuple[int, ...]] = []  # indices into the derivative vector

    # -- build time -----------------------------------------------------------------------------
    def check_params(self, p: Params) -> list[str]:
        # the same rules for the shared options (those of fmu's other options pass)
        out = FMUBlock.check_params(self, p.replace(output_derivatives=None))
        if not p.der_port.isidentifier():
            out.append(
                f"parameter 'der_port': expected a port name (letters, digits, _), "
                f"got {p.der_port!r:.40}"
            )
        return out + tolerance_problems(p.rtol, p.atol)

    def configure(self, name: str, p: Params, base_dir: str) -> list[str]:
        self.name = name
        try:
            path = (
                build_builtin(p.plant, p.fmi_version)
                if p.plant
                else (Path(base_dir) / p.path).resolve()
            )
            info = read_fmu(
                path,
                p.ports,
                parameters=dict(p.parameters or {}),
                interface="model exchange",
            )
            me_problem = _model_exchange_problem(path, info, dict(p.parameters or {}))
        except FMUError as e:
            return [str(e)]
        if me_problem:
            return [me_problem]
        md = info.md
        ders = [d.variable for d in md.derivatives]
        states = [v.derivative for v in ders]
        if None in states:
            v = ders[states.index(None)]
            return [f"{path}: the state derivative '{v.name}' names no state (derivative=)"]
        taken = {n for n, _ in (*info.inputs, *info.outputs)}
        io_vars = {v.name for _, vs in (*info.inputs, *info.outputs) for v in vs}
        problems = []
        # derivative ports: the whole vector, and ports: entries naming derivative variables
        der_ports: list[tuple[str, list[Any], tuple[int, ...]]] = []
        index = {v.name: i for i, v in enumerate(ders)}
        for port, names in dict(p.ports or {}).items():
            is_der = [n in index and n not in io_vars for n in names]
            if not any(is_der):
                if port not in taken and names:
                    problems.append(
                        f"ports: '{port}' maps '{names[0]}', which is no input, output or "
                        "state derivative of the FMU"
                    )
                continue
            if not all(is_der):
                other = names[is_der.index(False)]
                problems.append(
                    f"ports: '{port}' mixes state derivatives with '{other}', which is not "
                    "one; map derivatives and other variables to separate ports"
                )
                continue
            der_ports.append(
                (port, [ders[index[n]] for n in names], tuple(index[n] for n in names))
            )
        if p.der_port in taken or any(p.der_port == n for n, _, _ in der_ports):
            problems.append(
                f"parameter 'der_port': the FMU already has a port '{p.der_port}'; give the "
                "derivatives' port another name (der_port: ...)"
            )
        der_ports.insert(0, (p.der_port, ders, tuple(range(len(ders)))))
        if problems:
            return problems
        # der(q[1]), der(q[2]) -> der_q: the derivatives that are no port yet, by name
        used = {n for n, _, _ in der_ports} | taken
        mapped = io_vars | {v.name for _, vs, _ in der_ports[1:] for v in vs}
        for port, idx in derivative_groups(ders, mapped):
            if port not in used:  # a port of that name exists: in the whole vector only
                der_ports.append((port, [ders[i] for i in idx], idx))
        # feedthrough of the derivative ports from <Derivatives>, then the user's override
        port_of_input = {v.name: n for n, vs in info.inputs for v in vs}
        deps = {d.variable.name: d.dependencies for d in md.derivatives}
        feed = dict(info.feedthrough)
        for port, vs, _ in der_ports:
            acc: set[str] = set()
            for v in vs:
                if deps.get(v.name) is None:
                    acc = None
                    break
                acc.update(port_of_input[x.name] for x in deps[v.name] if x.name in port_of_input)
            feed[port] = None if acc is None else tuple(sorted(acc))
        full = dataclasses.replace(
            info, outputs=[*info.outputs, *((n, vs) for n, vs, _ in der_ports)], feedthrough=feed
        )
        bad = apply_feedthrough(full, dict(p.feedthrough or {}))
        if bad:
            return bad
        self.info = info
        self.time_events = not p.plant  # the built-in plants define no time events
        self._n_plain = len(info.outputs)
        self._der_ports = [idx for _, _, idx in der_ports]
        self.inputs = input_ports(info, dict(p.parameters or {}))  # unwired: their starts
        self.outputs = tuple(
            Port(n, info.port_size(vs), _labels(info, vs), feedthrough=full.feedthrough[n])
            for n, vs in full.outputs
        )
        self.state_vars = states
        self.states = (State("x", len(states), doc=", ".join(v.name for v in states)),)
        self.initial_names = {"x", *info.variables, *(n for n, _ in full.outputs), *taken}
        return check_start_values(info, dict(p.parameters or {}), "parameters")

    def traceable(self, p: Params) -> bool:
        return False  # every call goes to the FMU

    def initial_state(self, p: Params, given: dict[str, Any]) -> list[float]:
        """The state variables' start values, overlaid with ``initial:`` (by port or variable
        name; checked against the model description). At the run's start the FMU's own
        states after Initialization Mode replace them (:meth:`initialize_state`)."""
        given = dict(given or {})
        bad = check_start_values(self.info, {k: v for k, v in given.items() if k != "x"}, "initial")
        if bad:
            raise ParamValueError("; ".join(bad), name=next(iter(given), None))
        x = [start_float(v) or 0.0 for v in self.state_vars]
        where = {v.name: i for i, v in enumerate(self.state_vars)}
        for key, value in given.items():
            vs = self.state_vars if key == "x" else variables_of(self.info, str(key))
            if not any(v.name in where for v in vs):
                continue  # no state (an FMI 3 array among them): a start value only
            vals = value if isinstance(value, list | tuple) else [value] * len(vs)
            if len(vals) != len(vs):
                raise ParamValueError(
                    f"initial '{key}': expected {len(vs)} numbers, got {len(vals)}", name=key
                )
            for v, val in zip(vs, vals):
                if v.name in where:
                    x[where[v.name]] = float(val)
        self._initial = {k: v for k, v in given.items() if k != "x"}
        if "x" in given:  # the state vector itself: the start values of the state variables
            self._initial.update({v.name: xi for v, xi in zip(self.state_vars, x)})
        # an unwired input holds the start value given for it (initial: over parameters:)
        self.inputs = input_ports(self.info, {**(p.parameters or {}), **self._initial})
        return x

    # -- the run -----------------------------------------------------------------------------------
    def setup(self, name: str, p: Params, base_dir: str) -> None:
        """Instantiate the FMU (its Initialization Mode comes at :meth:`initialize_state`)."""
        if self.inst is not None:
            self.inst.close()
            self.inst = None
        try:
            self.inst = _Instance(self.info, name, p, self._initial)
        except FMUError:
            raise
        except Exception as e:
            what = f"instantiation of {self.info.path.name}"
            raise fmu_error(None, what, e, name=name) from None

    def initialize_state(self, t0: float, x0: list[float], p: Params) -> list[float]:
        """Initialization Mode at ``t0`` (s, ``solver.start``) and the event iteration; the
        FMU's continuous states (``fmi2GetContinuousStates``) are the initial state."""
        return self._live().initialize(t0)

    def derivative(self, t, x, u, p) -> list[float]:
        inst = self._live()
        inst.running()
        try:
            inst.point(t, x, u)
            return inst.derivatives()
        except FMUError as e:
            raise fmu_error(inst, f"derivatives at t={t:.6g} s", e) from None

    def output(self, t, x, u, p) -> tuple:
        inst = self._live()
        try:
            inst.point(t, x, u)
            outs = inst.outputs()
            d = inst.derivatives()
        except FMUError as e:
            raise fmu_error(inst, f"reading outputs at t={t:.6g} s", e) from None
        return (*outs, *(tuple(d[i] for i in idx) for idx in self._der_ports))

    def step(self, t, h, x, u, p) -> list[float]:
        """From ``t`` to ``t + h`` (s) with ``u`` held: RK4 with ``p.substeps`` substeps split
        at the time and state events inside (:func:`cosim.fmi.me_events.block_step`), or
        (``integrator: cvode``) CVode (:class:`cosim.fmi.me_cvode.CVodeStepper`)."""
        inst = self._live()
        inst.running()
        if p.integrator != "cvode" or not self.state_vars:  # no states: nothing to integrate
            return block_step(self, inst, t, h, x, u, p)
        try:
            if inst.cvode is None:
                inst.cvode = CVodeStepper(inst, len(self.state_vars), inst.nz, p.rtol, p.atol)
            return inst.cvode.step(t, h, list(x), u)
        except CVodeFailure as e:
            raise fmu_error(inst, f"step from t={t:.6g} s", e) from None
        except (FMUError, RunTerminated):
            raise
        except Exception as e:  # an FMI status, or fmpy's exception for one
            raise fmu_error(inst, f"step from t={t:.6g} s", e) from None

    def steps_alone(self, p: Params) -> bool:
        """Whether the block integrates itself over a communication step (``integrator:
        cvode``): it does not join the monolithic RK4 (:func:`cosim.engine.coupling.plan`)."""
        return p.integrator == "cvode"

    # -- events inside a monolithic step (cosim.engine.events, through cosim.engine.coupling)
    def zero_crossing_count(self, p: Params) -> int:
        return event_indicator_count(self.info) if self.info is not None else 0

    def zero_crossings(self, t, x, u, p) -> list[float]:
        inst = self._live()
        inst.running()
        try:
            return inst.indicators(t, x, u)
        except Exception as e:  # an FMI status, or fmpy's exception for one
            raise fmu_error(inst, f"event indicators at t={t:.6g} s", e) from None

    def next_event_time(self, p: Params) -> float | None:
        return self._live().next_event

    def on_event(self, t, x, u, p, kind: str) -> list[float]:
        return self._live().event(t, x, u, f"the {kind} event at t={t:.6g} s")

    def after_step(self, t, x, u, p) -> list[float]:
        """The end of an accepted step at ``t`` (s): step, state and time events, and their
        event iteration; returns the states (new ones where the event changed them)."""
        return self._live().after_step(t, x, u)

    def terminated(self) -> RunTerminated | None:
        """The FMU's request to end the run, made at the last communication point and not
        acted on yet (the master's check after the last step), or None."""
        return None if self.inst is None else self.inst.terminated()

    def terminate(self, x: Any) -> None:
        if self.inst is not None:
            inst, self.inst = self.inst, None
            inst.close()

    def _live(self) -> _Instance:
        if self.inst is None:
            raise FMUError(
                f"FMU block '{getattr(self, 'name', '?')}': the Model Exchange FMU is not "
                "instantiated (it runs inside a run of the master only)"
            )
        return self.inst


def derivative_groups(ders: list[Any], skip: set[str]) -> list[tuple[str, tuple[int, ...]]]:
    """The automatic ports of the state derivatives named ``der(x)``: ``der(h)`` makes
    ``der_h``, ``der(q[1])``, ``der(q[2])`` (or ``der(q_1)``, ``der(q_2)``) make ``der_q``
    in index order (the base's non-word characters as ``_``, as the output ports are
    grouped); ``(port, indices into ders)``. Variables named in ``skip`` (inputs, outputs,
    ``ports:`` entries) and derivatives not named ``der(...)`` are left out."""
    groups: dict[str, list[tuple[int, int]]] = {}
    for k, v in enumerate(ders):
        m = _DER_NAME.match(v.name)
        if v.name in skip or m is None:
            continue
        inner = m["inner"].strip()
        for pat in INDEXED_NAMES:
            mi = pat.match(inner)
            if mi:
                base, i = mi["base"], int(mi["i"])
                break
        else:
            base, i = inner, 0
        groups.setdefault("der_" + re.sub(r"\W", "_", base), []).append((i, k))
    return [(port, tuple(k for _, k in sorted(items))) for port, items in groups.items()]


def event_indicator_count(info: FMUInfo) -> int:
    """The number of event indicator values (``nEventIndicators`` of
    ``fmi3GetEventIndicators``): FMI 2's ``numberOfEventIndicators``; FMI 3's
    ``<EventIndicator>`` variables, an array at its size resolved from the scenario's
    structural parameters (fmpy's own count takes their start values)."""
    if info.fmi_version == 3:
        return sum(info.size(e.variable) for e in info.md.eventIndicators)
    return int(info.md.numberOfEventIndicators or 0)


def _nothing() -> None:
    """A call skipped (``fmi2SetContinuousStates`` of a model without states)."""


def _labels(info: FMUInfo, vs: list[Any]) -> str:
    """A port's variables for its doc: ``q[1], q[2]``, an FMI 3 array as ``u[3]``."""
    return ", ".join(info.label(v) for v in vs)


def _model_exchange_problem(
    path: Path, info: FMUInfo, parameters: dict[str, Any] | None = None
) -> str | None:
    """Why the FMU cannot run as a Model Exchange block (with what to do), or None.

    FMI 3.0 Model Exchange is ODE only; an FMU of the FMI-LS-DAE layered standard
    (``extra/org.fmi-standard.fmi-ls-dae/fmi-ls-manifest.xml``) is one too unless the
    structural parameter its manifest names (``<EnableDAEParameter valueReference=...>``,
    :func:`_dae_mode`) is true (``parameters``, else its start): then it has algebraic
    variables and residuals that the importer must solve, which this block does not (it
    would integrate its derivatives as an ODE, silently wrong)."""
    md = info.md
    with zipfile.ZipFile(path) as z:
        manifest = "extra/org.fmi-standard.fmi-ls-dae/fmi-ls-manifest.xml"
        text = z.read(manifest) if manifest in z.namelist() else None
    if text is not None:
        why, var = _dae_mode(text, md, dict(parameters or {}))
        if why is not None:
            return (
                f"{path}: the FMU is an FMI-LS-DAE Model Exchange FMU and {why}: its "
                "algebraic equations are residuals for the importer to solve, which "
                "fmu_model_exchange does not (it integrates ODEs); run it in ODE mode"
                + (f" ('{var.name}: false' in parameters:)" if var is not None else "")
            )
    clocks = [v.name for v in md.modelVariables if v.type == "Clock"]
    if clocks:  # before the interfaces: type fmu refuses a clocked FMU as well
        return clocks_problem(path, md, clocks)
    if md.modelExchange is None:
        return (
            f"{path}: the FMU offers no Model Exchange interface (co-simulation only): use type fmu"
        )
    arrays = [d.variable.name for d in md.derivatives if getattr(d.variable, "dimensions", None)]
    if arrays:
        return (
            f"{path}: the state derivative(s) {', '.join(arrays[:6])} are FMI 3 arrays; "
            "fmu_model_exchange takes scalar states only: export the states as scalars, or "
            "use the co-simulation interface (type fmu)"
        )
    ident = md.modelExchange.modelIdentifier
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    folders = platform_folders(info.fmi_version)
    if not any(
        f"binaries/{f}/{ident}{x}" in names for f in folders for x in (".so", ".dylib", ".dll")
    ):
        return (
            f"{path}: no Model Exchange binary '{ident}' for this platform "
            f"({', '.join(folders)}): export it for this platform"
        )
    return None


def _dae_mode(text: bytes, md: Any, given: dict[str, Any]) -> tuple[str | None, Any]:
    """Whether an FMI-LS-DAE manifest puts the FMU in DAE mode: ``(why, variable)``,
    ``why`` None in ODE mode. The manifest (FMI-LS-DAE 1.0.0-alpha, schema
    ``fmi3LayeredStandardDaeManifest.xsd``) is ``<fmiDAEManifest>`` whose
    ``<EnableDAEParameter valueReference="..."/>`` names the Boolean structural parameter
    that switches DAE mode on (its start, default false, is ODE mode); its value is the
    scenario's ``parameters:`` entry, else its start."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        return f"its manifest is no XML ({e})", None
    enable = next(
        (e for e in root.iter() if e.tag.split("}")[-1] in ("EnableDAEParameter", "EnableDAE")),
        None,
    )
    attrs = {} if enable is None else enable.attrib  # valueReference, namespaced or not
    ref = next((v for k, v in attrs.items() if k.split("}")[-1] == "valueReference"), None)
    if ref is None:
        return "its manifest names no <EnableDAEParameter valueReference=...>", None
    var = next(
        (
            v
            for v in md.modelVariables
            if str(v.valueReference) == ref.strip() and v.causality == "structuralParameter"
        ),
        None,
    )
    if var is None:
        return (
            f"its manifest's EnableDAEParameter (value reference {ref}) is no structural "
            "parameter of the FMU",
            None,
        )
    on = given.get(var.name, var.start)
    if str(on).strip().lower() in ("true", "1", "1.0"):
        return f"its DAE mode is on (structural parameter '{var.name}' = {on})", var
    return None, var


class _Instance(InstanceEvents, FMUHandle):
    """A running Model Exchange instance: the ``fmu`` block's handle (typed input and output
    buffers, start values, log, close) with the Model Exchange calls and the event state
    (the event indicators after the last step, ``nextEventTime``)."""

    def __init__(self, info: FMUInfo, name: str, p: Params, initial: dict[str, Any]):
        from fmpy.fmi2 import FMU2Model, fmi2CallbackFunctions
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE as AllocT
        from fmpy.fmi2 import fmi2CallbackFreeMemoryTYPE as FreeT
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE as LoggerT
        from fmpy.fmi3 import FMU3Model

        self.info, self.name, self.log = info, name, []
        self.fmu, self.instantiated, self.pending = None, False, True
        self.beat = heartbeat.beat()  # the supervisor's record (FMUHandle), or None
        md = info.md
        v3 = self.v3 = info.fmi_version == 3
        # an FMU instantiable once per process: a copy of the library of its own (handle.py)
        once = bool(getattr(md.modelExchange, "canBeInstantiatedOnlyOncePerProcess", False))
        self._unzip_key, unzip = _extract(info.path, private=once)
        try:
            self.fmu = (FMU3Model if v3 else FMU2Model)(
                guid=md.instantiationToken if v3 else md.guid,
                unzipDirectory=unzip,
                modelIdentifier=md.modelExchange.modelIdentifier,
                instanceName=name,
            )
        except BaseException:
            self._release_folder()
            raise
        f = self.fmu
        try:
            if v3:
                f.instantiate(loggingOn=True, logMessage=lambda env, s, c, m: self._log(s, c, m))
            else:
                import fmpy.fmi2 as f2

                cb = fmi2CallbackFunctions()
                cb.logger = LoggerT(lambda env, inst, s, c, m: self._log(s, c, m))
                cb.allocateMemory = AllocT(f2.calloc)
                cb.freeMemory = FreeT(f2.free)
                self._callbacks = cb  # kept alive with the instance (see FMUHandle)
                f.instantiate(callbacks=cb, loggingOn=True)
            self.instantiated = True
            # FMI 3 structural parameters go in Configuration Mode (FMUHandle.initialize)
            self._config, self._starts = split_structural(info, self._start_values(p, initial))
        except BaseException:
            self.close()
            raise
        # value buffers: FMI 3 arrays at their resolved sizes (structural parameters)
        sizes = {v.name: info.size(v) for _, vs in (*info.inputs, *info.outputs) for v in vs}
        self.n_out = sum(info.port_size(vs) for _, vs in info.outputs)
        self.out_slices, k = [], 0
        for _, vs in info.outputs:
            self.out_slices.append((k, k + info.port_size(vs)))
            k += info.port_size(vs)
        self._in_typed = _typed(f, v3, info.inputs, True, sizes, name)
        self._out_typed = _typed(f, v3, info.outputs, False, sizes, name)
        self._last_in = self._cached = None
        self._derivs = None  # FMUHandle's output derivatives (co-simulation only)
        # the Model Exchange hot path: raw functions, status checked, preallocated buffers
        nx = self.nx = len(md.derivatives)
        nz = self.nz = event_indicator_count(info)
        fns, comp = f._functions, f.component
        pre = "fmi3" if v3 else "fmi2"
        der_name = "fmi3GetContinuousStateDerivatives" if v3 else "fmi2GetDerivatives"
        set_time = _checked(f"{pre}SetTime", fns[f"{pre}SetTime"], name)
        set_x = _checked(f"{pre}SetContinuousStates", fns[f"{pre}SetContinuousStates"], name)
        get_dx = _checked(der_name, fns[der_name], name)
        get_x = _checked(f"{pre}GetContinuousStates", fns[f"{pre}GetContinuousStates"], name)
        get_z = _checked(f"{pre}GetEventIndicators", fns[f"{pre}GetEventIndicators"], name)
        xb, dxb = (ctypes.c_double * max(nx, 1))(), (ctypes.c_double * max(nx, 1))()
        zb = (ctypes.c_double * max(nz, 1))()
        self._xb = xb
        self._set_time = lambda t: set_time(comp, t)
        # no continuous states (a discrete or event-only model): no state calls at all
        self._set_x = (lambda: set_x(comp, xb, nx)) if nx else _nothing
        self._get_dx = (lambda: (get_dx(comp, dxb, nx), dxb[:nx])[1]) if nx else list
        self._get_x = (lambda: (get_x(comp, xb, nx), xb[:nx])[1]) if nx else list
        self._get_z = (lambda: (get_z(comp, zb, nz), zb[:nz])[1]) if nz else list
        self._at: tuple | None = None  # (t, x) last set on the FMU
        self.z: list[float] = []
        self.next_event: float | None = None
        self.cvode: CVodeStepper | None = None  # integrator: cvode, made at the first step
        # the tolerance the FMU is told at initialization (FMUHandle.initialize): cvode's
        self.tolerance = p.rtol if p.integrator == "cvode" else None

    def initialize(self, t0: float) -> list[float]:
        """The co-simulation handle's initialization at ``t0`` (s): FMI 3 structural
        parameters in Configuration Mode (``fmi3EnterConfigurationMode`` ...
        ``fmi3ExitConfigurationMode``), the other start values in Initialization Mode; then
        the event iteration (the FMU leaves Initialization Mode into Event Mode). Returns
        the continuous states."""
        FMUHandle.initialize(self, t0)
        try:
            return self._event_iteration(t0)
        except Exception as e:  # an FMI status, or fmpy's exception for one
            raise fmu_error(self, f"the event iteration at t={t0:.6g} s", e) from None

    def point(self, t: float, x: list[float], u) -> None:
        """Make ``t``, ``x`` and ``u`` the FMU's time, states and inputs (calls skipped for
        what it holds already)."""
        if self.beat is not None:  # supervised: the time of the calls that follow
            self.beat[heartbeat.TIME] = t
        if self._at is None or self._at[0] != t or self._at[1] != x:
            self.running()  # after a request to end the run: the getters of its point only
            self._set_time(t)
            self._xb[: self.nx] = x
            self._set_x()
            self._at = (t, list(x))
            self._cached = None
        self.set_inputs(u)

    def derivatives(self) -> list[float]:
        return self._get_dx()

    def close(self) -> None:
        """Free CVode (``integrator: cvode``), then the instance (:meth:`FMUHandle.close`)."""
        cv, self.cvode = getattr(self, "cvode", None), None
        if cv is not None:
            cv.close()
        FMUHandle.close(self)
