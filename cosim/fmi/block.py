"""Block type ``fmu``: any FMI 2.0 or 3.0 co-simulation FMU, through fmpy.

The FMU is the stateful exception of the block interface (:class:`ExternalStateBlock`): its
state lives inside the FMU and ``x`` is a handle. Ports come from the model description:
inputs and outputs by causality, vector ports grouped from names like ``q[1]``, ``q[2]`` or
``q_1``, ``q_2`` (element order by index), or named explicitly with ``ports: {tau: [tau1,
tau2]}``. Feedthrough comes from ``<ModelStructure>`` output dependencies where the FMU gives
them, else every output depends on every input (the safe default); ``feedthrough:`` overrides
or supplies them per output port.

Variable types: every numeric scalar FMI 2 and FMI 3 type is a port and a parameter, read
and set with its own typed getter and setter, converted to and from the diagram's floats by
the checked rules in :mod:`cosim.fmi.model` (an integer input that is not an exact integer
in range is an error naming the block, port, value and range); String and Binary are
parameters only (a String or Binary input or output is no port; mapping one is an error).
An FMI 3 array is a port of its total size (row-major), set and read in one typed call;
its start value is a flat list or a nested list of its shape; a dimension given by a
structural parameter takes the parameter's value in ``parameters:`` (else its start), and
structural parameters are set in Configuration Mode, before Initialization Mode.

Output derivatives: ``output_derivatives: {qdd: qd}`` adds the output port ``qdd``, the
first time derivative of output port ``qd`` at the communication point, read with
``fmi2GetRealOutputDerivatives`` / ``fmi3GetOutputDerivatives`` (``{q3: [qd, 2]}`` for the
second), where the FMU offers the order (``maxOutputDerivativeOrder``); its feedthrough is
every input (an FMU may compute it from the inputs set at that point), unless
``feedthrough:`` says otherwise.

Start time: the FMU is initialized (``fmi2SetupExperiment``/``fmi3EnterInitializationMode``
with its start values set in Initialization Mode) at the time of the first call the master
makes on it, ``solver.start``, so it is stepped from where it was initialized.

Parameters::

    fmu:  {path: plant.fmu}                       # relative to the scenario file
    fmu:  {plant: robot2dof, fmi_version: 3}      # a built-in plant, built on first use
          parameters: {alpha1: 0.07, b: [0, 0]}   # start values (vectors fill q[1], q[2], ...)
          ports: {tau: [tau1, tau2]}              # explicit port map
          feedthrough: {q: [], qdd: [tau]}        # output port -> input ports it depends on
          output_derivatives: {qdd: qd}           # new port: d(qd)/dt from the FMU
    initial: {q: [0.5, 1.5]}                      # start values by port name

Every FMI call goes through fmpy's checked functions; a non-OK status raises
:class:`~cosim.errors.FMUError` with the FMU's own log messages. Every FMU is terminated and
freed, also when the run fails.

Algebraic loops: the master iterates a loop at one communication point by setting inputs and
reading outputs, never by stepping, so it does not need to roll an FMU back.
``get_state``/``set_state`` (FMI get/set FMU state) are there for algorithms that do, and say
so clearly when the FMU cannot.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cosim.engine.block import ExternalStateBlock, Param, Params, Port
from cosim.engine.culprits import RunTerminated
from cosim.engine.heartbeat import TIME
from cosim.engine.registry import register
from cosim.errors import FMUError
from cosim.fmi.derivatives import apply_output_derivatives
from cosim.fmi.handle import FMUHandle, fmu_error
from cosim.fmi.model import FMUInfo, apply_feedthrough, read_fmu
from cosim.fmi.starts import check_start_values, input_ports


@register("fmu")
class FMUBlock(ExternalStateBlock):
    """An FMI 2.0 / 3.0 co-simulation FMU (ports from its model description).

    Give ``path`` (relative to the scenario file) or ``plant`` (a built-in plant, built with
    gcc on first use; ``fmi_version`` 2 or 3). ``parameters`` sets start values by variable
    name (a list fills ``name[1]``, ``name[2]``, ...); ``ports`` maps port names to variable
    lists; ``feedthrough`` gives, per output port, the input ports it depends on (``[]`` for
    none), for FMUs whose model description leaves them out or gets them wrong. ``initial``
    (beside ``params`` in the scenario) sets start values by port name. The FMU starts at
    ``solver.start``.
    """

    params = (
        Param("path", "", "FMU file, relative to the scenario file", "str"),
        Param(
            "plant", "", "built-in plant to build and use instead of a path (e.g. robot2dof)", "str"
        ),
        Param("fmi_version", 2, "FMI version of the built-in plant (2 or 3)", "int"),
        Param("parameters", None, "start values by variable name (mapping)", "any"),
        Param("ports", None, "explicit port map {port: [variable, ...]}", "any"),
        Param(
            "feedthrough",
            None,
            "per output port, the input ports it depends on ([] for none); overrides or "
            "supplies the model description's dependencies (mapping)",
            "any",
        ),
        Param(
            "output_derivatives",
            None,
            "new output ports holding a time derivative of an output port, read with "
            "fmi2GetRealOutputDerivatives / fmi3GetOutputDerivatives: {port: output} (first "
            "derivative, unit of the output per s) or {port: [output, order]} (mapping)",
            "any",
        ),
        Param(
            "probe_feedthrough",
            False,
            "take the output dependencies the model description leaves out from a probe at "
            "the first communication point (an output that changes with an input set before "
            "any step depends on it); feedthrough: still wins",
            "bool",
        ),
        Param(
            "tolerance",
            None,
            "relative tolerance (1) the FMU's own solver is told at initialization "
            "(fmi2SetupExperiment / fmi3EnterInitializationMode, toleranceDefined); null: "
            "solver.tolerance, and none where that is null too",
            "any",
        ),
    )

    def __init__(self) -> None:
        self.info: FMUInfo | None = None
        self.inputs = ()
        self.outputs = ()
        self._parameters: dict[str, Any] = {}  # parameters: (start values), by name
        #: output ports whose dependencies the FMU leaves out and feedthrough: does not give:
        #: taken as every input (cosim.engine.assumed probes them where that makes a loop)
        self.assumed: tuple[str, ...] = ()

    def check_params(self, p: Params) -> list[str]:
        out = []
        if bool(p.path) == bool(p.plant):
            out.append(
                "parameters 'path' / 'plant': give exactly one (an FMU file, or a built-in "
                "plant such as robot2dof)"
            )
        if p.fmi_version not in (2, 3):
            out.append(f"parameter 'fmi_version': expected 2 or 3, got {p.fmi_version}")
        tol = getattr(p, "tolerance", None)  # (the Model Exchange block shares this check)
        if tol is not None and not (
            isinstance(tol, int | float) and not isinstance(tol, bool) and 0 < tol < 1
        ):
            out.append(f"parameter 'tolerance': expected a number in (0, 1) or null, got {tol!r}")
        if p.parameters is not None and not isinstance(p.parameters, dict):
            out.append("parameter 'parameters': expected a mapping of variable name -> value")
        if p.ports is not None and not (
            isinstance(p.ports, dict)
            and all(
                isinstance(v, list) and all(isinstance(n, str) for n in v) for v in p.ports.values()
            )
        ):
            out.append("parameter 'ports': expected a mapping {port: [variable, ...]}")
        if p.feedthrough is not None and not isinstance(p.feedthrough, dict):
            out.append(
                "parameter 'feedthrough': expected a mapping {output: [input, ...]} "
                "([] for an output that depends on no input)"
            )
        if p.output_derivatives is not None and not isinstance(p.output_derivatives, dict):
            out.append(
                "parameter 'output_derivatives': expected a mapping {port: output port} or "
                "{port: [output port, order]}"
            )
        return out

    def configure(self, name: str, p: Params, base_dir: str) -> list[str]:
        try:
            if p.plant:
                path = build_builtin(p.plant, p.fmi_version)
            else:
                path = (Path(base_dir) / p.path).resolve()
            self.info = info = read_fmu(path, p.ports, parameters=dict(p.parameters or {}))
        except FMUError as e:
            return [str(e)]
        bad = apply_output_derivatives(info, dict(p.output_derivatives or {}))
        bad += apply_feedthrough(info, dict(p.feedthrough or {}))
        if bad:
            return bad
        self.assumed = tuple(n for n, ft in info.feedthrough.items() if ft is None)
        self.name = name

        # an unwired input holds its start value: the scenario's, else the model description's
        self._parameters = dict(p.parameters or {})
        self.inputs = input_ports(info, self._parameters)

        self._make_outputs()
        self.can_get_set_state = self.info.can_get_set_state
        return check_start_values(self.info, dict(p.parameters or {}), "parameters")

    def _make_outputs(self) -> None:
        """The output ports, with their feedthrough from ``info.feedthrough``."""
        info = self.info

        def names(vs):
            return ", ".join(info.label(v) for v in vs)

        outs = dict(info.outputs)
        self.outputs = tuple(
            Port(n, info.port_size(vs), names(vs), feedthrough=info.feedthrough[n])
            for n, vs in info.outputs
        ) + tuple(
            Port(
                n,
                info.port_size(outs[src]),
                f"d{'^' + str(k) if k > 1 else ''}/dt{'^' + str(k) if k > 1 else ''} of {src}",
                feedthrough=info.feedthrough[n],
            )
            for n, src, k in info.derivatives
        )

    def probe(self, p: Params, given: dict[str, Any], t0: float) -> dict[str, tuple[str, ...]]:
        """The inputs each output port changes with at the first communication point ``t0``,
        from a short-lived instance (:func:`cosim.fmi.probe.probe_dependencies`); raises
        :class:`~cosim.errors.FMUError` where the FMU cannot be probed."""
        from cosim.fmi.probe import probe_dependencies

        try:
            return probe_dependencies(self.info, self.name, p, dict(given or {}), t0, self.inputs)
        except FMUError:
            raise
        except Exception as e:  # an instantiation that fmpy refuses, a crash of the FMU
            raise FMUError(f"{type(e).__name__}: {e}") from None

    def declare(self, deps: dict[str, tuple[str, ...]]) -> None:
        """Take ``deps`` (output port -> input ports) as the dependencies of the outputs
        that had none declared (``probe_feedthrough: true``)."""
        for n in self.assumed:
            if n in deps:
                self.info.feedthrough[n] = tuple(deps[n])
        self.assumed = tuple(n for n in self.assumed if n not in deps)
        self._make_outputs()

    def check_initial(self, given: dict[str, Any]) -> list[str]:
        """Problems with ``initial:`` start values (by port or variable name). Those of
        inputs become the inputs' defaults too (over ``parameters:``, as the handle sets
        them in that order), so an unwired input holds the value given for it."""
        if not self.info:
            return []
        problems = check_start_values(self.info, given, "initial")
        self.inputs = input_ports(self.info, {**self._parameters, **given})
        return problems

    def initial_state(self, p: Params, given: dict[str, Any]) -> FMUHandle:
        try:
            handle = FMUHandle(self.info, self.name, p, dict(given or {}))
            handle.tolerance = p.tolerance  # told at initialization (FMUHandle.initialize)
            return handle
        except FMUError:
            raise
        except Exception as e:
            what = f"instantiation of {self.info.path.name}"
            raise fmu_error(None, what, e, name=self.name) from None

    def output(self, t, x: FMUHandle, u, p):
        if x.pending:
            x.initialize(t)
        if x.beat is not None:  # supervised (solver.isolation: process): the call's time
            x.beat[TIME] = t
        try:
            x.set_inputs(u)
            return x.outputs()
        except Exception as e:
            raise fmu_error(x, f"reading outputs at t={t:.6g} s", e) from None

    def step(self, t, h, x: FMUHandle, u, p):
        if x.pending:
            x.initialize(t)
        if x.beat is not None:
            x.beat[TIME] = t
        try:
            x.set_inputs(u)
            x.do_step(t, h)
        except RunTerminated:  # the FMU asked to end the run: no failure
            raise
        except Exception as e:
            raise fmu_error(x, f"doStep from t={t:.6g} s", e) from None
        return x

    def get_state(self, x: FMUHandle):
        if not self.can_get_set_state:
            raise FMUError(
                f"FMU '{x.name}' cannot get and set its state "
                "(canGetAndSetFMUstate is false): the master cannot roll it back"
            )
        return x.fmu.getFMUState() if x.info.fmi_version == 3 else x.fmu.getFMUstate()

    def set_state(self, x: FMUHandle, state) -> None:
        x._cached = None
        x._last_in = None
        if x.info.fmi_version == 3:
            x.fmu.setFMUState(state)
        else:
            x.fmu.setFMUstate(state)

    def terminate(self, x) -> None:
        if isinstance(x, FMUHandle):
            x.close()


def build_builtin(plant: str, fmi_version: int) -> Path:
    """Build (or take from the cache) a built-in plant FMU; clear errors for a missing gcc."""
    try:
        from fmus import build as fb
    except ImportError as e:  # pragma: no cover - packaging problem
        raise FMUError(f"the built-in FMU sources are missing ({e})") from None
    if plant not in fb.list_plants():
        raise FMUError(
            f"unknown built-in plant '{plant}'; available: {', '.join(fb.list_plants())}"
        )
    try:
        return fb.build(plant, fmi_version=fmi_version).path
    except fb.CompilerNotFoundError as e:
        raise FMUError(str(e)) from None
    except (fb.FMUBuildError, fb.FMUParameterError) as e:
        raise FMUError(f"building the {plant} FMU failed: {e}") from None
