"""The description of a diagram that the engine runs: blocks, connections, solver settings,
recorded signals, metrics and plots, each with the file and line it came from.

:mod:`cosim.scenario.loader` makes one from a YAML file (merged, overridden, checked);
:func:`cosim.engine.diagram.build_diagram` resolves and validates it into a diagram. A test or
a script may also build one directly.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.errors import Location

ALGORITHMS = ("gauss-seidel", "jacobi")
ENGINES = ("compiled", "python", "interpreted")
#: how continuous native blocks are integrated over a step (:mod:`cosim.engine.coupling`):
#: auto = monolithic where no block is an FMU, else cosimulation
COUPLINGS = ("auto", "monolithic", "cosimulation")
#: where a run's simulation runs (cosim.engine.supervise): process = a forked process a
#: supervisor watches (an FMU's crash or hang fails the run, not the program); none = here
ISOLATIONS = ("auto", "process", "none")
MAX_OUTPUT_BYTES = 2e9  # default solver.max_output_bytes: the recorded CSV a run may write

_REF = re.compile(
    r"^\s*([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\s*"
    r"(?:\[\s*(\d+)\s*(?::\s*(\d+)\s*)?\])?\s*$"
)


@dataclass(frozen=True)
class SignalRef:
    """``block.port`` with an optional element selection ``[i]`` or ``[a:b]`` (0-based)."""

    block: str
    port: str
    start: int | None = None
    stop: int | None = None

    def __str__(self) -> str:
        if self.start is None:
            return f"{self.block}.{self.port}"
        if self.stop == self.start + 1:
            return f"{self.block}.{self.port}[{self.start}]"
        return f"{self.block}.{self.port}[{self.start}:{self.stop}]"

    def indices(self, size: int) -> list[int]:
        if self.start is None:
            return list(range(size))
        return list(range(self.start, self.stop))


def parse_ref(text: Any) -> SignalRef | None:
    """Parse ``block.port``, ``block.port[i]`` or ``block.port[a:b]``; ``None`` if malformed."""
    if not isinstance(text, str):
        return None
    m = _REF.match(text)
    if not m:
        return None
    blk, port, a, b = m.groups()
    if a is None:
        return SignalRef(blk, port)
    start = int(a)
    stop = int(b) if b is not None else start + 1
    if stop <= start:
        return None
    return SignalRef(blk, port, start, stop)


@dataclass
class BlockSpec:
    name: str
    type: str
    params: dict[str, Any]
    initial: dict[str, Any]
    loc: Location
    param_loc: dict[str, Location] = field(default_factory=dict)
    initial_loc: dict[str, Location] = field(default_factory=dict)
    #: s, or None: the block runs at ``t0 + k sample_time`` only, its outputs held in
    #: between (:mod:`cosim.engine.rates`); None = every communication step
    sample_time: float | None = None
    sample_loc: Location | None = None  # where ``sample_time`` was given


@dataclass
class ConnectionSpec:
    src: SignalRef
    dst: SignalRef
    delayed: bool
    initial: Any
    loc: Location


@dataclass
class LoopSettings:
    mode: str = "error"  # error | iterate
    method: str = "newton"  # newton | fixed_point
    tolerance: float = 1e-10
    max_iterations: int = 50
    relaxation: float = 1.0


@dataclass
class SolverSpec:
    step: float = 1e-3
    stop: float = 1.0
    start: float = 0.0
    algorithm: str = "gauss-seidel"
    engine: str = "compiled"  # compiled (cosim.compiled) | interpreted (cosim.engine.master)
    coupling: str = "auto"  # one of COUPLINGS; the master resolves auto
    record_every: int = 1
    loops: LoopSettings = field(default_factory=LoopSettings)
    loc: Location = field(default_factory=Location)
    max_output_bytes: float = MAX_OUTPUT_BYTES  # of recorded CSV; checked by build_diagram
    key_loc: dict[str, Location] = field(default_factory=dict)  # where each key was given
    #: one of ISOLATIONS: where the simulation runs (cosim.engine.supervise); auto = in a
    #: supervised process of its own where the diagram has FMU blocks, else in this one
    isolation: str = "auto"
    #: s, or None: the longest an FMU call may take under isolation before the run fails
    fmu_timeout: float | None = None
    #: 1, or None: the relative tolerance FMUs are told at initialization (toleranceDefined)
    tolerance: float | None = None
    #: simulated seconds per wall-clock second, or None: as fast as it computes
    #: (cosim.engine.realtime paces every communication step to an absolute deadline)
    real_time: float | None = None
    #: one of realtime.PRIORITIES: SCHED_FIFO for the paced loop (auto: where allowed)
    real_time_priority: str = "auto"

    def where(self, key: str) -> Location:
        """Location of ``solver.<key>``, or of the solver section where not given."""
        return self.key_loc.get(key, self.loc)


@dataclass
class MetricSpec:
    name: str
    kind: str
    signals: list[SignalRef]
    loc: Location
    band: tuple[float, float] | None = None  # fraction_outside: [lo, hi] (signal's units)
    window: tuple[float, float] | None = None  # s: t0 <= t <= t1 (t1 inf: to the end)
    weight: str = "time"  # rmse, mean, fraction_outside: over time, or "samples" (sum / N)


@dataclass
class PlotSpec:
    name: str
    signals: list[SignalRef]
    error: bool
    title: str
    ylabel: str
    loc: Location
    elements: str = "element"  # what a vector's elements are called in titles ("joint": 1, 2)
    ylim_after: float | None = None  # s: y-limits from the samples at t >= this (a transient)


@dataclass
class TransparencySpec:
    """What ``cosim transparency`` (and a run's transparency metrics) analyse: the two-port
    between the operator and the environment (:mod:`cosim.analysis.transparency`).

    Signals (``block.port``, n elements each for n joints): ``f_h`` the force the operator
    applies to the master, ``v_m`` the master's velocity, ``f_e`` the force the slave applies
    to the environment, ``v_s`` the slave's velocity; ``excitation`` where the analysis excites
    the operator side (and a run's chirp enters), ``environment_excitation`` the environment
    side (optional: it gives the hybrid matrix).
    """

    excitation: list[SignalRef]
    f_h: list[SignalRef]
    v_m: list[SignalRef]
    f_e: list[SignalRef]
    v_s: list[SignalRef]
    environment_excitation: list[SignalRef] = field(default_factory=list)
    band: tuple[float, float] = (0.1, 100.0)  # Hz
    points: int = 200
    at: float | None = None  # s: the operating point's time (default: solver.start)
    initial: dict[str, dict[str, Any]] = field(default_factory=dict)  # operating point states
    window: tuple[float, float] | None = None  # s: the part of a run the estimate uses
    loc: Location = field(default_factory=Location)
    delay_model: str = "exact"  # a delayed channel: exp(-sT) ('exact') or with its hold ('zoh')
    llewellyn_signs: str = "two_port"  # Llewellyn's eta on J H ('two_port') or 'as_written'


@dataclass
class Scenario:
    """A parsed scenario: the raw merged tree plus the checked pieces."""

    path: Path | None
    raw: dict[str, Any]  # the merged YAML tree (a YMap: its items know their file and line)
    description: str
    blocks: dict[str, BlockSpec]
    connections: list[ConnectionSpec]
    solver: SolverSpec
    record: list[tuple[SignalRef, Location]] | None  # None = all outputs
    metrics: list[MetricSpec]
    plots: list[PlotSpec]
    transparency: TransparencySpec | None = None
    # solver keys the scenario leaves out, taken from its FMUs' DefaultExperiment (cosim.api)
    solver_from_fmus: dict[str, float] = field(default_factory=dict)
    #: what the user should know that is not a problem (an FMU loading native code from
    #: outside the scenario's folder): one line each, printed by ``cosim validate``
    notes: list[str] = field(default_factory=list)

    @property
    def base_dir(self) -> str:
        return str(self.path.parent) if self.path else "."

    @property
    def file(self) -> str:
        return str(self.path) if self.path else "<scenario>"
