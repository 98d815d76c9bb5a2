"""Coupling ``monolithic`` as generated code: the interpreter's step
(:func:`cosim.engine.coupling.step`) on the generator's environment, its RK4 skeleton
(:func:`cosim.engine.coupling.rk4_monolithic`) run on symbols, so that the code performs the
interpreter's operations in its order; the substeps after the first as one loop.
"""

from __future__ import annotations

import re
from typing import Any

from cosim.engine.coupling import rk4_monolithic, rk4_substep

T1_RE = re.compile(r"\bt1\b")


def emit_monolithic_step(gen, t, h: float) -> None:
    """One step of ``coupling: monolithic`` at ``t`` (s) into the program of ``gen`` (a
    :class:`cosim.compiled.generator.Generator`): the interpreter's
    :func:`cosim.engine.coupling.step`, on the environment."""
    mono = gen.m.mono
    before = {b: gen.state_of(b) for b in mono.sampled}
    for b in mono.sampled:
        gen.emit_step(b, t, h)
    after = {b: gen.state_of(b) for b in mono.sampled}
    for b in mono.sampled:
        if b not in mono.held:  # a discrete block's state before its sample, over the stages
            gen.set_state(b, before[b])
    joined = mono.joined

    t1 = gen.sym("t1")  # the stage's time, named as the sweep's of cosimulation

    def stage(ti: Any, xs: list, first: bool) -> list:
        P = gen.P
        now = P.fmt(ti)
        if now != gen.t1_text:  # RK4's third stage has the second's time: t1 stays
            # t1 is a new time now: forget what was shared of the last one (added since)
            for text in P.undo[min(gen._t1_from, len(P.undo)) :]:
                if "t1" in text and T1_RE.search(text):
                    P.cse.pop(text, None)
            gen._t1_from = len(P.undo)
            P.line(f"t1 = {now}")
            gen.t1_text = now
        for b, xb in zip(joined, xs):
            gen.set_state(b, xb)
        if not first:
            gen.pass_phase = "step"
            gen.output_pass(t1, mono.stage_schedule)
            gen.pass_phase = "output"
        return [gen.emit_derivative(b, t1) for b in joined]

    x0 = [gen.state_of(b) for b in joined]
    n = mono.substeps
    if n == 1:
        xs = rk4_monolithic(t, h, 1, x0, stage)
    else:  # the first substep (no output pass at its start), then a loop over the others
        dt = h / n
        xs = rk4_substep(t + 0 * dt, dt, x0, stage, True)
        xs = _substep_loop(gen, joined, xs, dt, n, stage)
    for b, xb in zip(joined, xs):
        gen.set_state(b, xb)
    for b in mono.sampled:
        gen.set_state(b, after[b])


def _substep_loop(gen, joined: list[int], xs: list, dt: float, n: int, stage) -> list:
    """Substeps 1 to n - 1 of a monolithic step as one loop in the generated code (not
    unrolled: n copies of every stage's output pass would make the code n times larger).
    The joined states travel in named variables ``cs<b>_<j>``; what the tracer shared
    inside the loop is forgotten after it (its names hold the last substep's values)."""
    P = gen.P
    names = [[f"cs{b}_{j}" for j in range(len(xb))] for b, xb in zip(joined, xs)]
    flat = [nm for row in names for nm in row]
    vals = [P.fmt(v) for row in xs for v in row]
    P.line(f"{', '.join(flat)}, = {', '.join(vals)},")
    sym = [[gen.sym(nm) for nm in row] for row in names]
    mark = P.mark()
    P.line(f"for _sub in range(1, {n}):")
    P.indent += 1
    ti = P.let(f"t + _sub * {dt!r}", 0)  # the interpreter's t + i * dt
    new = rk4_substep(ti, dt, sym, stage, False)
    P.line(f"{', '.join(flat)}, = {', '.join(P.fmt(v) for row in new for v in row)},")
    P.indent -= 1
    for text in P.undo[mark[1] :]:
        P.cse.pop(text, None)
    return sym
