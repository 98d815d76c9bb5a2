"""How one communication step advances the blocks: ``solver.coupling``.

``cosimulation``
    Every block advances on its own with its inputs held over the step (FMI co-simulation
    semantics), in the order of ``solver.algorithm``. Each continuous block integrates with
    RK4, but the diagram as a whole is first order in the step ``h``: a block's inputs are
    its neighbours' outputs at ``t_k``, not along the step.

``monolithic``
    The native continuous blocks are integrated together as one ODE by classic RK4 over each
    step. Each RK stage sets their states to the stage's values and evaluates the output pass
    (algebraic loops solved) at the stage's time, so their inputs follow the stage: the
    diagram of native blocks reaches RK4's fourth order, as Simulink or python-control
    integrate a block diagram. The substep count is the largest ``substeps`` of the joined
    blocks. What does not join:

    * **discrete (sampled) blocks** take their sample at ``t_k`` with the inputs of ``t_k``
      (as under both algorithms of ``cosimulation``); over the step, their outputs are
      evaluated at every stage with the state held from before the sample, so a unit delay
      holds ``u(t_{k-1})`` over ``[t_k, t_{k+1})`` and a noise block adds its held sample to
      an input that follows the stage (``y = u(t) + w``);
    * **FMUs** (:class:`~cosim.engine.block.ExternalStateBlock`) step from ``t_k`` with the
      inputs of ``t_k`` (whichever ``algorithm``), and their outputs are held at their
      ``t_k`` values over the stages. An FMU inside an algebraic loop cannot be held so, and
      ``monolithic`` is refused for such a diagram.

``auto`` (the default)
    ``monolithic`` where no block is an FMU, ``cosimulation`` otherwise.

A Model Exchange FMU (``fmu_model_exchange``) is a continuous block whose state the engine
owns: it joins the monolithic RK4 as a native plant does (``auto`` counts it as native), and
steps alone by RK4 under ``cosimulation``. With ``integrator: cvode`` it integrates itself
(CVode, :mod:`cosim.fmi.me_cvode`) in both couplings: under ``monolithic`` it is sampled
and held as an FMU (:func:`steps_alone`). Events (:mod:`cosim.engine.events`): under
``monolithic`` the step of the whole ODE is split at a joined block's time events
(``next_event_time``) and state events (``zero_crossings`` changing sign, located by
re-integrating the joined blocks from the step's start, the stages' output passes included,
to about 1e-12 s): every joined block is integrated to the event, the event handled
(``on_event``), then the rest of the step; under ``cosimulation`` the block splits its own
step. Step events come after the step (``after_step``, called by the master for both
couplings).

Both engines call :func:`rk4_monolithic`, the interpreter with floats and the code generator
with symbols, so the generated code performs the interpreter's operations in its order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from cosim.engine import events as _events
from cosim.engine.block import ContinuousBlock, ExternalStateBlock


def resolve(requested: str, blocks: Sequence[Any]) -> str:
    """The coupling a run uses: ``requested``, with ``auto`` resolved for ``blocks``."""
    if requested != "auto":
        return requested
    external = any(isinstance(b, ExternalStateBlock) for b in blocks)
    return "cosimulation" if external else "monolithic"


@dataclass
class MonolithicPlan:
    """Which blocks do what in a monolithic step (block indices of the compiled diagram)."""

    joined: list[int]  # continuous native blocks: one ODE, integrated by RK4 together
    sampled: list[int]  # discrete blocks and FMUs: step at t_k with the inputs of t_k
    held: set[int]  # FMUs: outputs held over the stages (not evaluated in them)
    stage_schedule: list[Any]  # the output pass at a stage: the schedule without ``held``
    substeps: int  # RK4 substeps per communication step
    crossing: list[int] = field(default_factory=list)  # joined blocks with event indicators
    timed: list[int] = field(default_factory=list)  # joined blocks that may have time events


def plan(
    blocks: Sequence[Any], params: Sequence[Any], stepping: Sequence[int], schedule
) -> MonolithicPlan:
    """The monolithic plan of a compiled diagram (``stepping``: the blocks with a state, in
    the interpreter's order; ``schedule``: the output pass)."""
    alone = {b for b in stepping if steps_alone(blocks[b], params[b])}
    joined = [b for b in stepping if isinstance(blocks[b], ContinuousBlock) and b not in alone]
    sampled = [b for b in stepping if b not in joined]  # discrete blocks, FMUs
    held = {b for b in sampled if isinstance(blocks[b], ExternalStateBlock) or b in alone}
    stage_schedule = [it for it in schedule if not (it.__class__ is int and it in held)]
    substeps = max((int(getattr(params[b], "substeps", 1)) for b in joined), default=1)
    crossing = [b for b in joined if blocks[b].zero_crossing_count(params[b]) > 0]
    timed = [b for b in joined if blocks[b].time_events]
    return MonolithicPlan(joined, sampled, held, stage_schedule, substeps, crossing, timed)


def steps_alone(block: Any, p: Any) -> bool:
    """Whether a continuous ``block`` with parameters ``p`` integrates itself over a
    communication step (a Model Exchange FMU with ``integrator: cvode``): under
    ``monolithic`` it is sampled and held as an FMU is, not joined to the RK4."""
    alone = getattr(block, "steps_alone", None)
    return bool(alone(p)) if alone is not None else False


def held_in_loop(dg) -> list[str]:
    """Names of the FMUs inside algebraic loops of diagram ``dg`` (monolithic cannot hold
    them), the Model Exchange FMUs that step alone included. A native block at its own
    ``sample_time`` (``kind == "sampled"``, not an FMU) is not one: holding its outputs over
    the stages is its zero-order hold, and the loop is solved at each communication point."""
    out = []
    for loop in dg.loops:
        for name, _ in loop:
            node = dg.nodes[name]
            native_sampled = getattr(node.block, "kind", "") == "sampled" and not isinstance(
                node.block, ExternalStateBlock
            )
            held = isinstance(node.block, ExternalStateBlock) or (
                steps_alone(node.block, node.params) and not native_sampled
            )
            if held and name not in out:
                out.append(name)
    return out


Stage = Callable[[Any, list, bool], list]


def step(
    c,
    h: float,
    t: float,
    X: list,
    mono: MonolithicPlan,
    output_pass: Callable[[float, list, list], None],
    at: Callable[[int | None, float], None],
) -> None:
    """One monolithic step of the compiled diagram ``c`` from ``t`` to ``t + h`` (s), on the
    states ``X`` in place (the interpreter's; the code generator emits the same): the sampled
    blocks step with the inputs of ``t``; the joined blocks advance together by RK4, each
    stage evaluating ``output_pass`` with the stage's states (the discrete blocks' states
    held from before their sample, the FMUs' outputs held). ``at(b)`` is told which block is
    being computed (None: the stage's output pass), for an error's culprit."""
    blocks, params, U = c.blocks, c.params, c.U
    after = {}
    for b in mono.sampled:
        at(b, t)
        after[b] = blocks[b].step(t, h, X[b], U[b], params[b])
    for b in mono.held:  # an FMU's handle: its state has moved on inside it
        X[b] = after[b]
    joined = mono.joined
    derivs = [blocks[b].derivative for b in joined]
    stage_schedule = mono.stage_schedule

    def stage(ti: float, xs: list, first: bool) -> list:
        for b, xb in zip(joined, xs):
            X[b] = xb
        if not first:
            at(None, ti)
            output_pass(ti, X, stage_schedule)
        out = []
        for b, f in zip(joined, derivs):
            at(b, ti)
            out.append(f(ti, X[b], U[b], params[b]))
        return out

    x0 = [X[b] for b in joined]
    if mono.crossing or mono.timed:
        xs = _located(c, h, t, X, mono, x0, stage, at)
    else:
        xs = rk4_monolithic(t, h, mono.substeps, x0, stage)
    for b, xb in zip(joined, xs):
        X[b] = xb
    for b in mono.sampled:
        X[b] = after[b]


def _located(c, h: float, t: float, X: list, mono: MonolithicPlan, x0: list, stage, at) -> list:
    """The joined blocks' states at ``t + h`` (s), the step split at their events
    (:func:`cosim.engine.events.located_step`; the plain step where none is inside)."""
    blocks, params, U = c.blocks, c.params, c.U
    joined = mono.joined
    pos = {b: j for j, b in enumerate(joined)}
    slots: list[tuple[int, int]] = []  # per indicator: (block, its index in the block)
    for b in mono.crossing:
        slots += [(b, i) for i in range(blocks[b].zero_crossing_count(params[b]))]

    def indicators(ti: float, xs: list) -> list[float]:
        z: list[float] = []
        for b in mono.crossing:
            at(b, ti)
            z.extend(blocks[b].zero_crossings(ti, xs[pos[b]], U[b], params[b]))
        return z

    def next_time() -> float | None:
        ts = [te for b in mono.timed if (te := blocks[b].next_event_time(params[b])) is not None]
        return min(ts, default=None)

    def advance(ts: float, xs: list, hs: float) -> list:
        n = _events.substeps_for(hs, h, mono.substeps)
        return rk4_monolithic(ts, hs, n, xs, lambda ti, xv, first: stage(ti, xv, False))

    def handle(te: float, xs: list, kind: str, which: list[int]) -> list:
        xs = list(xs)
        for b, xb in zip(joined, xs):  # the event's instant: every joined block there
            X[b] = xb
        if kind == "state":
            due = {slots[i][0] for i in which}
        else:
            due = {
                b
                for b in mono.timed
                if (tb := blocks[b].next_event_time(params[b])) is not None
                and _events.reached(te, tb)
            }
        for b in joined:
            if b in due:
                at(b, te)
                xs[pos[b]] = blocks[b].on_event(te, xs[pos[b]], U[b], params[b], kind)
        return xs

    z0 = indicators(t, x0)
    te = next_time()
    first = None
    if te is None or _events.reached(te, t + h):  # no time event inside: the plain step first
        xe = rk4_monolithic(t, h, mono.substeps, x0, stage)
        ze = indicators(t + h, xe)
        if not _events.crossed(z0, ze):
            return xe
        first = (xe, ze)
    return _events.located_step(t, h, x0, z0, advance, indicators, next_time, handle, first=first)


def rk4_monolithic(t: Any, h: float, n: int, x: list, stage: Stage) -> list:
    """Classic RK4 of the joined blocks' ODE over ``[t, t + h]`` in ``n`` substeps.

    ``x``: per joined block its state (a list of floats, or of symbols when the code
    generator calls this). ``stage(ti, xs, first)`` makes ``xs`` the joined blocks' states,
    evaluates the diagram's output pass at time ``ti`` (except where ``first``: the output
    pass of ``t`` has been evaluated with these states already) and returns per joined block
    its derivative. Returns the states at ``t + h``. The same operations in the same order as
    :func:`cosim.engine.block.rk4`, applied to every joined block at once.
    """
    dt = h / n
    for i in range(n):
        x = rk4_substep(t + i * dt, dt, x, stage, i == 0)
    return x


def rk4_substep(ti: Any, dt: float, x: list, stage: Stage, first: bool) -> list:
    """One RK4 step of ``dt`` from ``ti`` (s) of :func:`rk4_monolithic`: the generator emits
    its substeps after the first as a loop over this one."""
    half = 0.5 * dt
    sixth = dt / 6.0
    k1 = stage(ti, x, first)
    k2 = stage(ti + half, _axpy(x, half, k1), False)
    k3 = stage(ti + half, _axpy(x, half, k2), False)
    k4 = stage(ti + dt, _axpy(x, dt, k3), False)
    return [
        [
            a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(xb, k1b, k2b, k3b, k4b)
        ]
        for xb, k1b, k2b, k3b, k4b in zip(x, k1, k2, k3, k4)
    ]


def _axpy(x: list, a: float, k: list) -> list:
    """``x + a k`` per block (RK4's stage states)."""
    return [[xi + a * ki for xi, ki in zip(xb, kb)] for xb, kb in zip(x, k)]
