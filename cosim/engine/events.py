"""State and time events located inside a step: one routine for every engine and coupling.

A step from ``t`` over ``h`` (s) of an ODE whose right-hand side switches is split where it
switches:

* a **time event** (a block's ``next_event_time``) strictly inside the step: the step is
  integrated to its time, the event handled there (the block's ``on_event``), the rest of the
  step integrated from the new states;
* a **state event** (an event indicator ``z_i``, a block's ``zero_crossings``, changing sign
  over a segment: ``z_i > 0`` at one end and not at the other): its time is found by the
  Illinois method (regula falsi whose retained end's value is halved when it is kept twice)
  on the indicators of the state *re-integrated from the segment's start* to each trial time
  (the engine owns the state, so it rolls back: RK4 has no interpolant of its own order, and
  a re-integration is exactly the step the run would take to that time), bracketed to
  :data:`TOL` s; the event is handled at the bracket's right end (the indicator has crossed
  there, as the FMU expects), and the segment goes on from it.

``advance(ts, xs, hs)`` is the integrator (the monolithic RK4 of the joined blocks, or one
block's RK4 with its inputs held), ``indicators(ti, x)`` the indicators after it, ``handle``
the event iteration: the caller's, so that every engine runs this same code on floats.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from cosim.errors import CosimError

TOL = 1e-12  # s: the width of the bracket an event time is located to
MAX_ITERATIONS = 200  # trial integrations of one state event before it is an error
MAX_EVENTS = 100  # events of one step before it is an error (a Zeno model)

Advance = Callable[[float, list, float], list]
Indicators = Callable[[float, list], list[float]]
#: ``handle(t, x, kind, which)``: the states after the event iteration at ``t``, ``kind``
#: ``"state"`` (``which``: the indicators that crossed) or ``"time"``
Handle = Callable[[float, list, str, list[int]], list]


class EventError(CosimError):
    """An event that cannot be located or handled (Zeno behaviour, no convergence)."""


def reached(t: float, te: float) -> bool:
    """Whether time ``t`` (s) has reached the event time ``te`` (up to rounding of ``t``)."""
    return t >= te - 1e-12 * max(1.0, abs(te))


def crossed(z0: Sequence[float], z1: Sequence[float]) -> list[int]:
    """The indicators whose sign changed from ``z0`` to ``z1`` (``> 0`` on one side only)."""
    return [i for i, (a, b) in enumerate(zip(z0, z1)) if (a > 0.0) != (b > 0.0)]


def substeps_for(hs: float, h: float, n: int) -> int:
    """RK4 substeps of a segment of ``hs`` (s) of a step ``h`` with ``n`` substeps: no
    substep longer than the step's own (``n`` for the whole step)."""
    if hs >= h:
        return n
    return max(1, math.ceil(n * hs / h - 1e-9))


def located_step(
    t: float,
    h: float,
    x: list,
    z0: list[float],
    advance: Advance,
    indicators: Indicators,
    next_time: Callable[[], float | None],
    handle: Handle,
    *,
    first: tuple[list, list[float]] | None = None,
) -> list:
    """The state at ``t + h`` (s) from ``x`` at ``t``, the step split at its time and state
    events (module doc). ``z0``: the indicators at ``t``; ``first``: the plain step's
    ``(x, z)`` at ``t + h`` where the caller has it (no time event inside)."""
    end = t + h
    ts, xs, zs = t, x, z0
    events = 0
    while True:
        te = next_time()
        if te is not None and te <= ts and ts < end and not reached(ts, end):
            timed, seg = True, ts  # due now (an event iteration asked for its own time)
        elif te is not None and te > ts and not reached(te, end):
            timed, seg = True, te
        else:
            timed, seg = False, end
        if first is not None and ts == t and not timed:
            xe, ze = first
        elif seg > ts:
            xe = advance(ts, xs, seg - ts)
            ze = indicators(seg, xe)
        else:
            xe, ze = xs, zs
        first = None
        which = crossed(zs, ze)
        if which or timed:
            events += 1
            if events > MAX_EVENTS:
                raise EventError(
                    f"more than {MAX_EVENTS} events in the step from t={t:.6g} s (at "
                    f"t={ts:.12g} s): the model chatters (Zeno); reduce the restitution or "
                    "stop it at rest"
                )
        if which:
            tr, xr, zr = _root(ts, xs, zs, seg, xe, ze, advance, indicators)
            xs = handle(tr, xr, "state", crossed(zs, zr))
            ts = tr
        elif timed:
            xs = handle(seg, xe, "time", [])
            ts = seg
        else:
            return xe
        zs = indicators(ts, xs)


def _root(
    ts: float,
    xs: list,
    zs: list[float],
    tr: float,
    xr: list,
    zr: list[float],
    advance: Advance,
    indicators: Indicators,
) -> tuple[float, list, list[float]]:
    """The first sign change of the indicators over ``[ts, tr]`` (s): ``(t, x, z)`` at the
    right end of a bracket of :data:`TOL` s (Illinois; bisection after 50 trials)."""
    tl, zl = ts, zs
    fl = fr = 1.0  # Illinois' weights of the retained ends
    side = 0
    for it in range(MAX_ITERATIONS):
        width = tr - tl
        if width <= max(TOL, 4.0 * math.ulp(tr)):
            return tr, xr, zr
        ti = math.inf
        if it < 50:
            for i in crossed(zl, zr):
                a, b = fl * zl[i], fr * zr[i]
                if a != b and math.isfinite(a) and math.isfinite(b):
                    ti = min(ti, tl + width * (a / (a - b)))
        if not math.isfinite(ti):
            ti = tl + 0.5 * width
        margin = 0.25 * max(TOL, 4.0 * math.ulp(tr))
        ti = min(max(ti, tl + margin), tr - margin)
        xi = advance(ts, xs, ti - ts)
        zi = indicators(ti, xi)
        if crossed(zl, zi):  # the first crossing is in [tl, ti]
            tr, xr, zr, fr = ti, xi, zi, 1.0
            if side == -1:
                fl *= 0.5
            side = -1
        else:
            tl, zl, fl = ti, zi, 1.0
            if side == 1:
                fr *= 0.5
            side = 1
    raise EventError(
        f"a state event between t={tl:.12g} s and t={tr:.12g} s was not located to "
        f"{TOL:g} s in {MAX_ITERATIONS} trial integrations"
    )
