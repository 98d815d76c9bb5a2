"""Events of a Model Exchange FMU block (:mod:`cosim.fmi.model_exchange`).

* **State events**: the event indicators (``fmi2GetEventIndicators`` /
  ``fmi3GetEventIndicators``) changing sign inside a step are located there, to about
  1e-12 s, by :func:`cosim.engine.events.located_step`: under ``coupling: monolithic`` by the
  engine for the whole diagram (the block's ``zero_crossings`` / ``on_event``), under
  ``cosimulation`` by the block's own step (:func:`block_step`, its inputs held).
* **Time events** (``nextEventTime``): the step is split at their time, in both couplings.
* **Step events** (``CompletedIntegratorStep``'s enterEventMode) and an indicator that an
  input moved across zero at the communication point: at the end of the step
  (:meth:`InstanceEvents.after_step`).

Each runs the event iteration (``EnterEventMode``, ``fmi2NewDiscreteStates`` /
``fmi3UpdateDiscreteStates`` until no new discrete states are needed,
``EnterContinuousTimeMode``) and reads the states again where
``valuesOfContinuousStatesChanged``.
"""

from __future__ import annotations

import ctypes
import math
from typing import Any

from cosim.engine import events
from cosim.engine.block import Params, rk4
from cosim.engine.culprits import RunTerminated
from cosim.errors import FMUError
from cosim.fmi.handle import fmu_error

MAX_EVENT_ITERATIONS = 100  # NewDiscreteStates calls of one event before it is an error


class _Stop(Exception):
    """The FMU set terminateSimulation in its event iteration (``since``: the count of its log
    messages when the iteration began, for the reason)."""

    def __init__(self, message: str, since: int):
        super().__init__(message)
        self.since = since


class InstanceEvents:
    """The event calls of a Model Exchange instance (mixed into its ``_Instance``, which
    provides ``fmu``, ``point``, ``outputs``, ``_get_z``, ``_get_x``, ``z``, ``next_event``
    and the handle's log counters).

    A request to end the run (``terminateSimulation``) is not a failure
    (:class:`~cosim.engine.culprits.RunTerminated`), and the run's last row is where
    ``fmpy.simulate_fmu`` records its last point: from ``CompletedIntegratorStep``, the
    point before (fmpy stops before it samples the step's end), raised at once; from the
    event iteration of an event at a communication point (:meth:`after_step`), that point
    with the outputs read before the event iteration (fmpy samples them there, then stops):
    the request is kept (:meth:`terminated`), the row is recorded, and the next call that
    would move the FMU on raises it (:meth:`running`); from an event inside a step (state
    or time event located there), at once: its time is no point of the run's grid, so the
    last row is the step's start."""

    _stop = None  # the request to end the run kept for the next call (RunTerminated)
    _mark = 0  # the FMU's log count after the last event iteration (for a reason)

    def terminated(self) -> RunTerminated | None:
        """The request to end the run this FMU made and the run has not acted on yet."""
        return self._stop

    def running(self) -> None:
        """Raise the kept request to end the run, if any (before the FMU is moved on)."""
        if self._stop is not None:
            raise self._stop

    def indicators(self, t: float, x: list[float], u) -> list[float]:
        """The event indicators at ``t`` (s) with states ``x`` and inputs ``u``."""
        self.point(t, x, u)
        return self._get_z()

    def after_step(self, t: float, x: list[float], u) -> list[float]:
        """``CompletedIntegratorStep`` at ``t`` (s), then the event iteration where a step,
        state or time event is due."""
        self.running()
        try:
            self.point(t, x, u)
            enter, stop = self.fmu.completedIntegratorStep(True)
            if not stop:
                z = self._get_z()
                crossed = events.crossed(self.z, z)
                timed = self.next_event is not None and events.reached(t, self.next_event)
        except Exception as e:  # an FMI status, or fmpy's exception for one
            raise fmu_error(self, f"completing the step at t={t:.6g} s", e) from None
        if stop:  # fmpy stops before it samples this point: the run ends at the step's start
            v = 3 if self.v3 else 2
            flag = f"fmi{v}CompletedIntegratorStep set terminateSimulation"
            raise RunTerminated(self.name, t, self.stop_reason(self._mark, flag))
        if not (enter or crossed or timed):
            self.z = z
            return x
        what = "a step event" if enter else ("a state event" if crossed else "a time event")
        return self.event(t, x, u, f"{what} at t={t:.6g} s", point=False, at_point=True)

    def event(
        self, t: float, x: list[float], u, what: str, point: bool = True, at_point: bool = False
    ) -> list[float]:
        """The event iteration at ``t`` (s) with states ``x`` and inputs ``u``; returns the
        states after it. ``at_point``: ``t`` is a communication point (a request to end the
        run is kept, the outputs before the event iteration held for its row)."""
        self.running()
        try:
            if point:
                self.point(t, x, u)
            before = self.outputs() if at_point else None
            self.fmu.enterEventMode()
            return self._event_iteration(t, x)
        except _Stop as s:
            v = 3 if self.v3 else 2
            fn = "fmi3UpdateDiscreteStates" if v == 3 else "fmi2NewDiscreteStates"
            req = RunTerminated(
                self.name, t, self.stop_reason(s.since, f"{fn} set terminateSimulation")
            )
            if not at_point:
                raise req from None
            self._hold(t, x, u, before, req)
            return list(x)
        except Exception as e:  # an FMI status, or fmpy's exception for one
            raise fmu_error(self, what, e) from None

    def _hold(self, t: float, x: list[float], u, before: tuple, req: RunTerminated) -> None:
        """Keep ``req`` and the point of ``t`` (s): the output pass there reads the outputs
        of before the event iteration and sets nothing (FMI allows the getters only)."""
        self._stop = req
        st = self.stop_buf = (ctypes.c_double * 5)()  # the handle's inputs are set no more
        st[0], st[1] = 1.0, t
        self._at = (t, list(x))
        self._last_in = u
        self._cached = before

    def _event_iteration(self, t: float, x: list[float] | None = None) -> list[float]:
        """In Event Mode: new discrete states until converged, Continuous-Time Mode, the
        states read again where they changed (always after initialization)."""
        f = self.fmu
        changed = x is None
        since = self.n_logged
        for _ in range(MAX_EVENT_ITERATIONS):
            if self.v3:
                more, stop, _, values, timed, te = f.updateDiscreteStates()
            else:
                more, stop, _, values, timed, te = f.newDiscreteStates()
            if stop:
                raise _Stop(f"FMU '{self.name}' asked to terminate at t={t:.6g} s", since)
            changed = changed or bool(values)
            if not more:
                break
        else:
            raise FMUError(
                f"the event iteration at t={t:.6g} s did not converge in "
                f"{MAX_EVENT_ITERATIONS} iterations"
            )
        f.enterContinuousTimeMode()
        self._mark = self.n_logged
        self.next_event = float(te) if timed else None
        if self.next_event is not None and not math.isfinite(self.next_event):
            self.next_event = None
        self._at = None
        self._cached = None
        if changed:
            x = self._get_x()
        self.z = self._get_z()
        return list(x)


def block_step(block: Any, inst: Any, t: float, h: float, x: list, u, p: Params) -> list:
    """The block's own step from ``t`` over ``h`` (s), ``u`` held (``coupling:
    cosimulation``): RK4 with ``p.substeps``, split at its time and state events."""
    end = t + h
    te = inst.next_event
    if inst.nz == 0 and (te is None or events.reached(te, end)):  # no event possible inside
        return rk4(block.derivative, t, h, x, u, p, p.substeps)

    def advance(ts: float, xs: list, hs: float) -> list:
        return rk4(block.derivative, ts, hs, xs, u, p, events.substeps_for(hs, h, p.substeps))

    def indicators(ti: float, xs: list) -> list[float]:
        try:
            return inst.indicators(ti, xs, u)
        except Exception as e:  # an FMI status, or fmpy's exception for one
            raise fmu_error(inst, f"event indicators at t={ti:.6g} s", e) from None

    def handle(ti: float, xs: list, kind: str, which: list[int]) -> list:
        return inst.event(ti, xs, u, f"the {kind} event at t={ti:.6g} s")

    try:
        z0 = indicators(t, x)
        return events.located_step(
            t, h, x, z0, advance, indicators, lambda: inst.next_event, handle
        )
    except events.EventError as e:
        raise fmu_error(inst, f"step from t={t:.6g} s", FMUError(str(e))) from None
