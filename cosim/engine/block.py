"""The block interface: a declaration plus pure functions of ``(t, x, u, p)``.

A block type is a class that declares

* ``inputs`` and ``outputs``: :class:`Port` objects (name, size). A size is an ``int`` or the
  name of an ``int`` parameter, so one class serves any dimension.
* ``params``: :class:`Param` objects (name, default, kind; unit in ``doc``).
* ``states``: :class:`State` objects (named slices of the flat state vector, with defaults).
* per output, ``feedthrough``: the inputs it depends on *directly* (at the same instant).
  ``None`` (the default) means "every input", the safe choice.

and implements the maths as methods that return values and change nothing:

* ``output(t, x, u, p) -> tuple`` of port values, one per output, in declaration order;
* ``step(t, h, x, u, p) -> x_next``: advance the state from ``t`` to ``t + h`` with the inputs
  ``u`` held (FMI co-simulation semantics). :class:`ContinuousBlock` implements it by RK4 over
  ``derivative(t, x, u, p)``.

Conventions: ``x`` is a flat list of floats (the engine owns it; ``step`` returns a new one),
``u`` is a sequence with one entry per input port, each a sequence of floats, and ``p`` is a
:class:`Params` namespace (``p.gain``). Port values are always sequences, also for size 1.
Plain Python floats are used on purpose: for 2-vectors numpy's per-call overhead dominates.

An FMU is the stateful exception (:class:`ExternalStateBlock`): its state lives inside the FMU,
``x`` is a handle, and ``get_state``/``set_state`` save and restore it.

Two optional hooks, looked up by name (a block without them costs nothing): a block with a
state may define ``initialize_state(t0, x0, p) -> x``, called once after ``setup`` at the start
time ``t0`` (s) with the declared initial state (a Model Exchange FMU returns its states after
Initialization Mode), and ``after_step(t, x, u, p) -> x``, called by every engine after each
accepted communication step with ``t = t0 + (k + 1) h``, the new state and the inputs the
block last saw (a Model Exchange FMU handles its events there).
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

from cosim.engine.symbolic import TracingError, apply

ALL_INPUTS = None  # feedthrough marker: depends on every input


@dataclass(frozen=True)
class Port:
    """A named vector port. ``size`` is an int or the name of an int parameter.

    ``feedthrough`` (outputs only): names of inputs this output depends on directly; ``None`` =
    all inputs. ``default`` (inputs only): value used when the input is not wired; ``None`` = the
    input must be wired. A scalar default is broadcast to the port size.
    """

    name: str
    size: int | str = 1
    doc: str = ""
    feedthrough: tuple[str, ...] | None = ALL_INPUTS
    default: float | tuple[float, ...] | None = None


@dataclass(frozen=True)
class Param:
    """A block parameter.

    kind: ``float``, ``int``, ``bool``, ``str``, ``choice`` (one of ``choices``), ``vector``
    (list of floats; ``size`` an int or a param name; a scalar is broadcast), ``matrix``
    (list of rows), ``expr`` (a source expression string or list of them), ``any``.
    """

    name: str
    default: Any
    doc: str = ""
    kind: str = "float"
    size: int | str | None = None
    choices: tuple[str, ...] = ()
    minimum: float | None = None


@dataclass(frozen=True)
class State:
    """A named slice of the state vector with its default initial value (broadcast)."""

    name: str
    size: int | str = 1
    default: float | tuple[float, ...] = 0.0
    doc: str = ""


class Params:
    """Attribute namespace of resolved parameter values (``p.K_m``). Treat as read-only."""

    def __init__(self, values: Mapping[str, Any]):
        self.__dict__.update(values)

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)

    def replace(self, **changes: Any) -> Params:
        d = self.as_dict()
        d.update(changes)
        return Params(d)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v!r}" for k, v in self.__dict__.items())
        return f"Params({inner})"


MAX_INT_PARAM = 1_000_000  # sizes, substeps, seeds beyond this are mistakes, not models


class ParamValueError(ValueError):
    """A parameter (or initial state) value of the wrong kind; the message says what was
    expected, ``name`` which parameter or state it is (``None`` if not known)."""

    def __init__(self, message: str, *, name: str | None = None):
        super().__init__(message)
        self.name = name


def _short(v: Any) -> str:
    """A value for an error message, cut to a readable length."""
    return reprlib.repr(v)


def _as_float(v: Any, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ParamValueError(f"{what}: expected a number, got {_short(v)}")
    f = float(v)
    if not math.isfinite(f):
        raise ParamValueError(f"{what}: expected a finite number, got {_short(v)}")
    return f


def as_vector(value: Any, n: int | None, what: str) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats (``n=None``: any length): a number is broadcast, a list
    must hold numbers only. A string is never split into characters nor a nested list
    flattened; the error names ``what`` (``parameter 'k'``, ``initial 'q'``) and the element."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return (_as_float(value, what),) * (1 if n is None else n)
    if not isinstance(value, list | tuple):
        raise ParamValueError(
            f"{what}: expected a number or a list of numbers, got {_short(value)}"
        )
    out = tuple(_as_float(v, f"{what}[{i}]") for i, v in enumerate(value))
    if n is not None and len(out) != n:
        raise ParamValueError(f"{what}: expected {n} numbers, got {len(out)}")
    return out


def coerce_param(spec: Param, value: Any, sizes: Mapping[str, int]) -> Any:
    """Check and convert one parameter value; raise :class:`ParamValueError` if ill-typed."""
    what = f"parameter '{spec.name}'"
    kind = spec.kind
    if kind == "float":
        out = _as_float(value, what)
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ParamValueError(f"{what}: expected an integer, got {_short(value)}")
        out = int(value)
        if abs(out) > MAX_INT_PARAM:
            raise ParamValueError(f"{what}: {out} is out of range (at most {MAX_INT_PARAM:g})")
    elif kind == "bool":
        if not isinstance(value, bool):
            raise ParamValueError(f"{what}: expected true or false, got {_short(value)}")
        out = value
    elif kind == "str":
        if not isinstance(value, str):
            raise ParamValueError(f"{what}: expected a string, got {_short(value)}")
        out = value
    elif kind == "choice":
        if value not in spec.choices:
            raise ParamValueError(
                f"{what}: expected one of {', '.join(map(repr, spec.choices))}, got {_short(value)}"
            )
        out = value
    elif kind == "vector":
        out = as_vector(value, _size_of(spec.size, sizes), what)
    elif kind == "matrix":
        if not isinstance(value, list | tuple) or not all(
            isinstance(r, list | tuple) for r in value
        ):
            raise ParamValueError(f"{what}: expected a list of rows, got {_short(value)}")
        rows = tuple(
            tuple(_as_float(v, f"{what}[{i}][{j}]") for j, v in enumerate(r))
            for i, r in enumerate(value)
        )
        if len({len(r) for r in rows}) > 1:
            raise ParamValueError(f"{what}: rows of unequal length")
        out = rows
    elif kind == "expr":
        if isinstance(value, int | float | str) and not isinstance(value, bool):
            out = (str(value),)
        elif isinstance(value, list | tuple) and all(
            isinstance(v, int | float | str) and not isinstance(v, bool) for v in value
        ):
            out = tuple(str(v) for v in value)
        else:
            raise ParamValueError(f"{what}: expected an expression or a list of them")
    elif kind == "any":
        out = value
    else:  # pragma: no cover - a bug in a block declaration
        raise TypeError(f"unknown parameter kind {kind!r}")
    if spec.minimum is not None and kind in ("float", "int") and out < spec.minimum:
        raise ParamValueError(f"{what}: must be at least {spec.minimum}, got {out!r}")
    return out


def _size_of(size: int | str | None, sizes: Mapping[str, Any]) -> int | None:
    if size is None or isinstance(size, int):
        return size
    return int(sizes[size])


class Block:
    """Base of all block types. Subclass one of the kinds below, not this directly."""

    kind: ClassVar[str] = "block"
    type_name: ClassVar[str] = ""  # registry name, e.g. "deadzone"
    inputs: ClassVar[tuple[Port, ...]] = ()
    outputs: ClassVar[tuple[Port, ...]] = ()
    params: ClassVar[tuple[Param, ...]] = ()
    states: ClassVar[tuple[State, ...]] = ()
    #: parameters the traced maths branch on (a sample period): traced with their values,
    #: so part of the generated program's structure (cosim.compiled.reuse)
    structural_params: ClassVar[tuple[str, ...]] = ()
    #: why the compiled engine keeps this block in Python, not C (a side effect: device
    #: I/O), one sentence after "block 'name'"; empty: none
    python_only: ClassVar[str] = ""

    # -- the maths (pure) -------------------------------------------------------------------
    def output(self, t: float, x: list[float], u: Sequence[Sequence[float]], p: Params) -> tuple:
        """Output values at time ``t`` (s), one sequence per output port."""
        return ()

    def step(
        self, t: float, h: float, x: list[float], u: Sequence[Sequence[float]], p: Params
    ) -> list[float]:
        """State at ``t + h`` from state ``x`` at ``t`` with inputs ``u`` held."""
        return x

    # -- how the compiled engine treats the maths (cosim.compiled) ---------------------------
    def traceable(self, p: Params) -> bool:
        """Whether the compiled engine may trace ``output`` and ``step`` (run them on symbols
        and inline their operations); False: it calls the methods, as the interpreter does
        (for a block whose own errors would be lost in traced arithmetic)."""
        return True

    def traced_step(
        self, t: Any, h: float, x: list[Any], u: Sequence[Sequence[Any]], p: Params
    ) -> list[Any]:
        """``step`` in the form the compiled engine traces: the same operations as
        :meth:`step`, for a block whose step has a fixed sequence of them (the default: step
        itself); :class:`~cosim.engine.symbolic.TracingError` where it has none."""
        return self.step(t, h, x, u, p)

    def key_params(self, p: Params) -> dict[str, Any]:
        """The parameters the generated code of this block depends on, for keeping one
        program per diagram structure (:mod:`cosim.compiled.reuse`): by default all of them;
        a block drops a value derived from others that has no value's ``repr`` (a compiled
        function of an expression string, which stays)."""
        return p.as_dict()

    # -- declarations resolved for given parameters ------------------------------------------
    def param_specs(self) -> dict[str, Param]:
        return {s.name: s for s in self.params}

    def resolve_params(self, given: Mapping[str, Any]) -> tuple[Params, list[str]]:
        """Defaults overlaid with ``given``, each coerced. Returns (params, problems)."""
        specs = self.param_specs()
        problems = [
            f"unknown parameter '{k}'; {self.type_name or type(self).__name__} has: "
            + (", ".join(specs) or "no parameters")
            for k in given
            if k not in specs
        ]
        raw = {name: given.get(name, s.default) for name, s in specs.items()}
        values: dict[str, Any] = {}
        # ints first: vector sizes may refer to them
        order = sorted(specs.values(), key=lambda s: s.kind != "int")
        for s in order:
            try:
                values[s.name] = coerce_param(s, raw[s.name], values)
            except ParamValueError as e:
                problems.append(str(e))
                values[s.name] = s.default
            except (KeyError, TypeError, ValueError):
                problems.append(f"parameter '{s.name}': its size refers to an invalid parameter")
                values[s.name] = s.default
        p = Params(values)
        if not problems:
            problems.extend(self.check_params(p))
        return p, problems

    def check_params(self, p: Params) -> list[str]:
        """Extra cross-parameter checks; return messages (empty = fine)."""
        return []

    def configure(self, name: str, p: Params, base_dir: str) -> list[str]:
        """Called at build time after parameters resolve, before ports are used.

        A block whose ports depend on a file (an FMU) sets ``self.inputs``/``self.outputs``
        here. Returns problems (empty = fine).
        """
        return []

    def port_size(self, port: Port, p: Params) -> int:
        return port.size if isinstance(port.size, int) else int(getattr(p, port.size))

    def feedthrough_of(self, out: Port) -> tuple[str, ...]:
        if out.feedthrough is ALL_INPUTS:
            return tuple(i.name for i in self.inputs)
        return out.feedthrough

    def state_layout(self, p: Params) -> list[tuple[State, int, int]]:
        """(state, start, size) per declared state slice."""
        out, k = [], 0
        for s in self.states:
            n = s.size if isinstance(s.size, int) else int(getattr(p, s.size))
            out.append((s, k, n))
            k += n
        return out

    def initial_state(self, p: Params, given: Mapping[str, Any]) -> list[float]:
        """Initial state from the declared defaults overlaid with ``given`` (by state name):
        per state a number (broadcast) or a list of ``size`` finite numbers; raises
        :class:`ParamValueError` naming the state otherwise."""
        x: list[float] = []
        for s, _, n in self.state_layout(p):
            v = given.get(s.name, self.default_initial(s, p))
            try:
                x.extend(as_vector(v, n, f"initial '{s.name}'"))
            except ParamValueError as e:
                raise ParamValueError(str(e), name=s.name) from None
        return x

    def default_initial(self, s: State, p: Params) -> Any:
        """Default initial value of state slice ``s`` (may depend on parameters)."""
        return s.default

    @property
    def has_state(self) -> bool:
        return bool(self.states)

    # -- lifecycle hooks (FMUs use them) -----------------------------------------------------
    def setup(self, name: str, p: Params, base_dir: str) -> None:
        """Called once before the run (load resources)."""

    def terminate(self, x: Any) -> None:
        """Called once after the run, also when it failed (free resources)."""

    # -- events (optional; cosim.engine.events locates them inside a step) -------------------
    #: whether ``next_event_time`` may name a time event (a Model Exchange FMU's)
    time_events: ClassVar[bool] = False

    def zero_crossing_count(self, p: Params) -> int:
        """How many event indicators :meth:`zero_crossings` returns (0: none, the default)."""
        return 0

    def zero_crossings(
        self, t: float, x: list[float], u: Sequence[Sequence[float]], p: Params
    ) -> list[float]:
        """The event indicators at ``t`` (s): a state event where one changes sign (``> 0``
        on one side only). A continuous block joined to ``coupling: monolithic`` has its
        events located inside the step to about 1e-12 s, and :meth:`on_event` called there."""
        return []

    def next_event_time(self, p: Params) -> float | None:
        """The time (s) of the next time event (None: none); read before each step."""
        return None

    def on_event(
        self, t: float, x: list[float], u: Sequence[Sequence[float]], p: Params, kind: str
    ) -> list[float]:
        """The state after an event at ``t`` (s), ``kind`` ``"state"`` or ``"time"`` (the
        default: unchanged, for an indicator that only marks a switch of the derivative)."""
        return x


def python_only_note(names: Sequence[str], blocks: Sequence[Block], engine: str) -> str:
    """Why ``engine: compiled`` keeps a diagram in Python, not C: the first block with a
    ``python_only`` reason (``block 'dev' does network I/O ...``); empty if none, or for
    another engine."""
    if engine != "compiled":
        return ""
    return next(
        (f"block '{n}' {b.python_only}" for n, b in zip(names, blocks) if b.python_only), ""
    )


class SourceBlock(Block):
    """No inputs; outputs are functions of time (and parameters)."""

    kind = "source"


class StaticBlock(Block):
    """Memoryless: outputs are functions of the inputs at the same instant (feedthrough)."""

    kind = "static"


class ContinuousBlock(Block):
    """State advanced by RK4 over ``derivative(t, x, u, p)`` with ``p.substeps`` substeps.

    Subclasses must declare an ``int`` parameter ``substeps`` (use :data:`SUBSTEPS`).
    A block whose derivative is a function of its inputs alone (not of ``t`` or ``x``: an
    adaptation law ``dtheta/dt = -Gamma Y(u)' s(u)``) sets ``derivative_of_inputs_only``; with
    the inputs held over the step the exact step is then ``x + h f(u)``, one evaluation
    instead of four (RK4 gives the same up to rounding).
    """

    kind = "continuous"
    derivative_of_inputs_only: ClassVar[bool] = False

    def derivative(
        self, t: float, x: list[float], u: Sequence[Sequence[float]], p: Params
    ) -> list[float]:
        """dx/dt at ``t`` (units of the state per second)."""
        raise NotImplementedError

    def step(
        self, t: float, h: float, x: list[float], u: Sequence[Sequence[float]], p: Params
    ) -> list[float]:
        if self.derivative_of_inputs_only:
            return [xi + h * di for xi, di in zip(x, self.derivative(t, x, u, p))]
        return rk4(self.derivative, t, h, x, u, p, p.substeps)


SUBSTEPS = Param(
    "substeps", 1, "RK4 substeps per communication step (integer >= 1)", "int", minimum=1
)


def rk4(
    f: Callable[..., list[float]],
    t: float,
    h: float,
    x: list[float],
    u: Sequence[Sequence[float]],
    p: Params,
    substeps: int,
) -> list[float]:
    """Classic fixed-step RK4 of ``dx/dt = f(t, x, u, p)`` over ``[t, t+h]`` with ``u`` held."""
    dt = h / substeps
    half = 0.5 * dt
    sixth = dt / 6.0
    for i in range(substeps):
        ti = t + i * dt
        k1 = f(ti, x, u, p)
        k2 = f(ti + half, [a + half * b for a, b in zip(x, k1)], u, p)
        k3 = f(ti + half, [a + half * b for a, b in zip(x, k2)], u, p)
        k4 = f(ti + dt, [a + dt * b for a, b in zip(x, k3)], u, p)
        x = [
            a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)
        ]
    return x


class DiscreteBlock(Block):
    """Sampled block: ``update(t, x, u, p)`` is applied at the sample instants.

    The state carries the held values; ``step`` applies ``update`` at every sample instant
    ``k * p.sample_time`` in ``[t, t + h)`` (``sample_time`` 0 = every communication step).
    """

    kind = "discrete"
    structural_params = ("sample_time",)  # how many samples a step holds

    def update(
        self, t: float, x: list[float], u: Sequence[Sequence[float]], p: Params
    ) -> list[float]:
        """State after the sample at instant ``t`` (s)."""
        raise NotImplementedError

    def sample_instants(self, t: float, h: float, p: Params) -> list[float]:
        """Sample instants ``k * p.sample_time`` in ``[t, t + h)``; ``[t]`` if period is 0."""
        ts = p.sample_time
        if ts <= 0.0:
            return [t]
        eps = 1e-9 * max(h, ts)  # the same in only_instant
        k0 = math.ceil((t - eps) / ts)
        out = []
        k = k0
        while k * ts < t + h - eps:
            out.append(k * ts)
            k += 1
        return out

    def step(
        self, t: float, h: float, x: list[float], u: Sequence[Sequence[float]], p: Params
    ) -> list[float]:
        for ti in self.sample_instants(t, h, p):
            x = self.update(ti, x, u, p)
        return x

    def traced_step(
        self, t: Any, h: float, x: list[Any], u: Sequence[Sequence[Any]], p: Params
    ) -> list[Any]:
        """:meth:`step` where every step holds one sample instant (``sample_time`` 0 or the
        communication step): one update, at ``t`` or at :func:`only_instant`, the instant
        :meth:`sample_instants` gives then. Another ``sample_time`` gives a varying number of
        samples per step, which is not traced (the method is called)."""
        ts = p.sample_time
        if ts <= 0.0:
            return self.update(t, x, u, p)
        if ts != h:
            raise TracingError("the number of samples per step varies")
        return self.update(apply(only_instant, t, h, ts), x, u, p)


def only_instant(t: float, h: float, ts: float) -> float:
    """The sample instant of :meth:`DiscreteBlock.sample_instants` in ``[t, t + h)`` when
    ``sample_time == h``: there is exactly one unless rounding of ``t`` exceeds ``1e-9 h``
    (beyond some 10^7 steps), which is refused rather than guessed."""
    eps = 1e-9 * max(h, ts)
    k0 = math.ceil((t - eps) / ts)
    end = t + h - eps
    if not k0 * ts < end <= (k0 + 1) * ts:
        raise ArithmeticError(
            f"not one sample instant in [{t!r}, {t + h!r}): run with solver.engine: interpreted"
        )
    return k0 * ts


class ExternalStateBlock(Block):
    """A block whose state lives outside Python (an FMU). ``x`` is an opaque handle.

    ``output``/``step`` act on the handle; the master saves and restores the state with
    ``get_state``/``set_state`` where it needs to roll back (``can_get_set_state``).
    """

    kind = "external"
    can_get_set_state: bool = False

    def check_initial(self, given: Mapping[str, Any]) -> list[str]:
        """Problems with the ``initial:`` values, before the run (empty = fine)."""
        return []

    def get_state(self, x: Any) -> Any:
        raise NotImplementedError

    def set_state(self, x: Any, state: Any) -> None:
        raise NotImplementedError

    def initial_state(self, p: Params, given: Mapping[str, Any]) -> Any:
        raise NotImplementedError

    @property
    def has_state(self) -> bool:
        return True


@dataclass
class BlockInfo:
    """What ``cosim blocks`` prints for a block type."""

    name: str
    kind: str
    doc: str
    inputs: list[Port] = field(default_factory=list)
    outputs: list[Port] = field(default_factory=list)
    params: list[Param] = field(default_factory=list)
    states: list[State] = field(default_factory=list)
