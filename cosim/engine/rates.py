"""Blocks at their own rate: the block-level key ``sample_time: Ts`` (s) of a scenario.

Any block (a source, a static function, a continuous block, a discrete one, a co-simulation
FMU) may run at its own sample time ``Ts = N h``, a whole multiple ``N >= 2`` of the
communication step ``h``, with a zero-order hold on its outputs, as a sampled controller on
a faster plant does. With the sample instants ``t_k = t0 + k Ts``:

* at ``t_k`` (a communication point) the block's inputs are sampled, ``u[k] = u(t_k)``, and
  its outputs computed in the output pass as usual, ``y[k] = g(t_k, x[k], u[k])``: an output
  the block declares feedthrough for uses that instant's inputs (a 1 kHz PD on a 10 kHz
  plant: its torque at ``t_k`` uses the plant's ``q(t_k)``);
* from ``t_k`` to ``t_k + Ts`` the outputs hold ``y[k]`` (zero-order hold), whatever the
  inputs do: between samples a sampled block has no feedthrough;
* its state advances once per sample, ``x[k+1] = step(t_k, Ts, x[k], u[k])`` with ``u[k]``
  held over ``[t_k, t_k + Ts)``: a continuous block by its own RK4 with step ``Ts`` (it
  behaves as a co-simulation slave of macro step ``Ts``; under ``coupling: monolithic`` it
  leaves the joint RK4 and steps alone, its outputs held over the stages, as an FMU's are),
  a discrete block by one ``update``, an FMU by ``doStep(Ts)``.

So a unit delay at ``Ts`` outputs ``u(t_{k-1})`` over ``[t_k, t_{k+1})``: one sample late.
Under ``gauss-seidel`` a sampled block steps first, on the inputs of ``t_k``, as discrete
blocks do, and passes nothing on at ``t_k + h`` (its outputs hold).

``sample_time`` equal to ``h`` is the default, every communication step, bit for bit as
without the key (a continuous block then stays in the monolithic RK4). A discrete block's own
``sample_time`` parameter must be 0 (every time the block runs) or equal to the block-level
``Ts``. ``sample_offset`` is not offered: every block samples at ``t0``.

How: :func:`wrap` replaces each such block of a diagram by a :class:`Sampled` (or, for an
FMU, :class:`SampledExternal`) around it, whose state is the block's own followed by the held
outputs and the phase ``j mod N`` of the communication point. It is written once for floats
and symbols (:func:`_when`: the interpreter evaluates the sample only at a sample instant;
the compiled engine evaluates it at every point and selects, the same operations on the same
operands), so the generated Python and C give the interpreter's bits.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from cosim.engine.block import Block, DiscreteBlock, ExternalStateBlock, Params, State
from cosim.engine.symbolic import select
from cosim.errors import Problem

#: relative tolerance of "a whole multiple of the step"
MULTIPLE_RTOL = 1e-9


def steps_per_sample(ts: float, h: float) -> int | None:
    """``N`` with ``ts = N h`` to :data:`MULTIPLE_RTOL` relative (``N >= 1``), else None."""
    n = round(ts / h)
    return n if n >= 1 and abs(ts - n * h) <= MULTIPLE_RTOL * ts else None


def _multiples_text(ts: float, h: float) -> str:
    lo = max(1, math.floor(ts / h))
    near = sorted({lo, lo + 1} if ts > h else {1})
    return " and ".join(f"{n * h:.12g} s ({n} step{'s' if n > 1 else ''})" for n in near)


def problems(sc: Any, nodes: dict[str, Any]) -> list[Problem]:
    """Problems with the blocks' ``sample_time`` keys of scenario ``sc`` (``nodes``: the
    diagram's resolved blocks): not a whole multiple of ``solver.step`` (the nearest ones
    named), a discrete block's own ``sample_time`` parameter that disagrees, or a block
    whose events run per communication step (a Model Exchange FMU)."""
    out: list[Problem] = []
    h = sc.solver.step
    for name, bs in sc.blocks.items():
        ts = bs.sample_time
        node = nodes.get(name)
        if ts is None or node is None or not h > 0:
            continue
        loc = bs.sample_loc or bs.loc
        head = f"block '{name}' ({bs.type}): sample_time {ts:g} s"
        if steps_per_sample(ts, h) is None:
            out.append(
                Problem(
                    "sample-time",
                    f"{head} is not a whole multiple of the communication step solver.step = "
                    f"{h:g} s; the nearest multiples are {_multiples_text(ts, h)}: use one, "
                    "or change solver.step",
                    loc,
                )
            )
            continue
        blk, p = node.block, node.params
        own = getattr(p, "sample_time", None)
        discrete = isinstance(blk, DiscreteBlock) and isinstance(own, float) and own > 0.0
        if discrete and abs(own - ts) > MULTIPLE_RTOL * ts:
            out.append(
                Problem(
                    "sample-time",
                    f"{head} contradicts its parameter sample_time = {own:g} s: give one of "
                    "them (the parameter 0 means every time the block runs)",
                    bs.param_loc.get("sample_time", loc),
                )
            )
        hooks = [k for k in ("after_step", "initialize_state") if hasattr(blk, k)]
        if hooks and steps_per_sample(ts, h) != 1:
            out.append(
                Problem(
                    "sample-time",
                    f"{head}: a block with its own {' and '.join(hooks)} hook (a Model "
                    "Exchange FMU's events) runs at every communication step; remove "
                    "sample_time, or use a co-simulation FMU (type: fmu) at that rate",
                    loc,
                )
            )
    return out


def wrap(dg: Any) -> None:
    """Replace, in diagram ``dg``, each block with a ``sample_time`` of ``N >= 2`` steps by
    its sampled form (its node's block and initial state; ports and parameters unchanged)."""
    h = dg.scenario.solver.step
    for name, node in dg.nodes.items():
        ts = dg.scenario.blocks[name].sample_time
        n = None if ts is None else steps_per_sample(ts, h)
        if n is None or n < 2:
            continue
        sizes = [node.out_sizes[pt.name] for pt in node.block.outputs]
        if isinstance(node.block, ExternalStateBlock):
            node.block = SampledExternal(node.block, n, ts, sizes)
        else:
            x0 = list(node.x0 or [])
            node.block = Sampled(node.block, n, ts, sizes, len(x0))
            node.x0 = [*x0, *([0.0] * sum(sizes)), 0.0]


def sampled(dg: Any) -> dict[str, tuple[int, float]]:
    """The sampled blocks of diagram ``dg``: name -> (steps per sample ``N``, ``Ts`` in s).
    What an analysis asks before it models a block as continuous (a held output is not)."""
    return {
        name: (node.block.n, node.block.ts)
        for name, node in dg.nodes.items()
        if isinstance(node.block, Sampled | SampledExternal)
    }


def _flat(ys: Sequence[Sequence[Any]]) -> list[Any]:
    return [v for y in ys for v in y]


def _split(vals: list[Any], sizes: list[int]) -> tuple:
    out, k = [], 0
    for n in sizes:
        out.append(vals[k : k + n])
        k += n
    return tuple(out)


def _when(at_sample: Any, fresh: Callable[[], list], held: list) -> list:
    """``fresh()`` at a sample instant, else ``held``: on floats ``at_sample`` is a bool and
    ``fresh`` is called only when it is true (the interpreter); on symbols (the compiled
    engine) ``fresh`` is traced always and each value selected, ``a if c else b``, which
    gives the same floats."""
    if at_sample.__class__ is bool:
        return fresh() if at_sample else held
    return [select(at_sample, a, b) for a, b in zip(fresh(), held)]


class Sampled(Block):
    """A native block run every ``n`` communication steps (``ts`` s) with its outputs held.

    State: the block's own ``x`` (``nx`` values), the held outputs ``y[k]`` (flat), and the
    phase ``j mod n`` of communication point ``j`` (0 at a sample instant). The parameters
    ``p`` are the block's own.
    """

    kind = "sampled"

    def __init__(self, inner: Block, n: int, ts: float, sizes: list[int], nx: int):
        self.inner, self.n, self.ts, self.sizes, self.nx = inner, n, ts, sizes, nx
        self.type_name = inner.type_name
        self.inputs, self.outputs, self.params = inner.inputs, inner.outputs, inner.params
        self.structural_params = inner.structural_params
        self.python_only = getattr(inner, "python_only", "")
        self.states = (
            *inner.states,
            State("held", sum(sizes), 0.0, "outputs held since the last sample"),
            State("phase", 1, 0.0, "communication points since the last sample"),
        )

    @property
    def has_state(self) -> bool:
        return True

    def __getattr__(self, name: str) -> Any:
        """What the wrapper does not define is the block's own (an FMU's ``info``)."""
        if name.startswith("__") or name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def steps_alone(self, p: Params) -> bool:
        """Under ``coupling: monolithic``: stepped alone, outputs held over the stages."""
        return True

    def traceable(self, p: Params) -> bool:
        return self.inner.traceable(p)

    def key_params(self, p: Params) -> dict[str, Any]:
        inner = type(self.inner)
        key = (inner.__module__, inner.__qualname__, self.n, self.ts, self.nx)
        return {**self.inner.key_params(p), "(sampled)": key}

    def check_params(self, p: Params) -> list[str]:
        return self.inner.check_params(p)

    def default_initial(self, s: State, p: Params) -> Any:
        return self.inner.default_initial(s, p) if s in self.inner.states else s.default

    def setup(self, name: str, p: Params, base_dir: str) -> None:
        self.inner.setup(name, p, base_dir)

    def terminate(self, x: Any) -> None:
        self.inner.terminate(x[: self.nx])

    def output(self, t, x, u, p):
        """``y[k] = g(t_k, x[k], u(t_k))`` at a sample instant, else the held ``y[k]``."""
        nx = self.nx

        def fresh() -> list:
            return _flat(self.inner.output(t, x[:nx], u, p))

        return _split(_when(x[-1] < 0.5, fresh, list(x[nx:-1])), self.sizes)

    def step(self, t, h, x, u, p):
        return self._advance(t, x, u, p, self.inner.step)

    def traced_step(self, t, h, x, u, p):
        return self._advance(t, x, u, p, self.inner.traced_step)

    def _advance(self, t, x, u, p, inner_step) -> list:
        """At a sample instant ``t_k``: hold ``y[k]``, ``x[k+1] = step(t_k, Ts, x[k], u[k])``;
        else unchanged. Then the phase ``(j + 1) mod n``."""
        nx = self.nx
        xi = list(x[:nx])

        def sample() -> list:
            y = _flat(self.inner.output(t, xi, u, p))
            return [*inner_step(t, self.ts, xi, u, p), *y]

        new = _when(x[-1] < 0.5, sample, list(x[:-1]))
        nxt = x[-1] + 1.0
        return [*new, select(nxt < self.n - 0.5, nxt, 0.0)]


class SampledExternal(ExternalStateBlock):
    """An FMU run every ``n`` communication steps (``ts`` s, ``doStep(ts)``) with its outputs
    held. Its state stays the FMU's handle; the held outputs and the phase live here (an FMU
    is the stateful exception), saved with the FMU's state by ``get_state``."""

    kind = "sampled"

    def __init__(self, inner: ExternalStateBlock, n: int, ts: float, sizes: list[int]):
        self.inner, self.n, self.ts, self.sizes = inner, n, ts, sizes
        self.type_name = inner.type_name
        self.inputs, self.outputs, self.params = inner.inputs, inner.outputs, inner.params
        self.can_get_set_state = inner.can_get_set_state
        self.phase, self.held = 0, ()
        self.python_only = (
            f"runs at its own sample_time of {ts:g} s: the generated Python calls it, C does "
            "not drive an FMU at its own rate"
        )

    def __getattr__(self, name: str) -> Any:
        """What the wrapper does not define is the block's own (an FMU's ``info``)."""
        if name.startswith("__") or name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def steps_alone(self, p: Params) -> bool:
        return True

    def check_initial(self, given):
        return self.inner.check_initial(given)

    def initial_state(self, p, given):
        self.phase, self.held = 0, ()
        return self.inner.initial_state(p, given)

    def setup(self, name: str, p: Params, base_dir: str) -> None:
        self.inner.setup(name, p, base_dir)

    def terminate(self, x: Any) -> None:
        self.inner.terminate(x)

    def output(self, t, x, u, p):
        return self.inner.output(t, x, u, p) if self.phase == 0 else self.held

    def step(self, t, h, x, u, p):
        if self.phase == 0:
            self.held = tuple(tuple(y) for y in self.inner.output(t, x, u, p))
            x = self.inner.step(t, self.ts, x, u, p)
        self.phase = (self.phase + 1) % self.n
        return x

    def get_state(self, x):
        return (self.inner.get_state(x), self.phase, self.held)

    def set_state(self, x, state) -> None:
        inner, self.phase, self.held = state
        self.inner.set_state(x, inner)
