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

import math
from typing import Any

from cosim.engine import events
from cosim.engine.block import Params, rk4
from cosim.errors import FMUError
from cosim.fmi.handle import fmu_error

MAX_EVENT_ITERATIONS = 100  # NewDiscreteStates calls of one event before it is an error


class InstanceEvents:
    """The event calls of a Model Exchange instance (mixed into its ``_Instance``, which
    provides ``fmu``, ``point``, ``_get_z``, ``_get_x``, ``z``, ``next_event``)."""

    def indicators(self, t: float, x: list[float], u) -> list[float]:
        """The event indicators at ``t`` (s) with states ``x`` and inputs ``u``."""
        self.point(t, x, u)
        return self._get_z()

    def after_step(self, t: float, x: list[float], u) -> list[float]:
        """``CompletedIntegratorStep`` at ``t`` (s), then the event iteration where a step,
        state or time event is due."""
        try:
            self.point(t, x, u)
            enter, stop = self.fmu.completedIntegratorStep(True)
            if stop:
                raise FMUError(f"FMU '{self.name}' asked to terminate at t={t:.6g} s")
            z = self._get_z()
            crossed = events.crossed(self.z, z)
            timed = self.next_event is not None and events.reached(t, self.next_event)
        except Exception as e:  # an FMI status, or fmpy's exception for one
            raise fmu_error(self, f"completing the step at t={t:.6g} s", e) from None
        if not (enter or crossed or timed):
            self.z = z
            return x
        what = "a step event" if enter else ("a state event" if crossed else "a time event")
        return self.event(t, x, u, f"{what} at t={t:.6g} s", point=False)

    def event(self, t: float, x: list[float], u, what: str, point: bool = True) -> list[float]:
        """The event iteration at ``t`` (s) with states ``x`` and inputs ``u``; returns the
        states after it."""
        try:
            if point:
                self.point(t, x, u)
            self.fmu.enterEventMode()
            return self._event_iteration(t, x)
        except Exception as e:  # an FMI status, or fmpy's exception for one
            raise fmu_error(self, what, e) from None

    def _event_iteration(self, t: float, x: list[float] | None = None) -> list[float]:
        """In Event Mode: new discrete states until converged, Continuous-Time Mode, the
        states read again where they changed (always after initialization)."""
        f = self.fmu
        changed = x is None
        for _ in range(MAX_EVENT_ITERATIONS):
            if self.v3:
                more, stop, _, values, timed, te = f.updateDiscreteStates()
            else:
                more, stop, _, values, timed, te = f.newDiscreteStates()
            if stop:
                raise FMUError(f"FMU '{self.name}' asked to terminate at t={t:.6g} s")
            changed = changed or bool(values)
            if not more:
                break
        else:
            raise FMUError(
                f"the event iteration at t={t:.6g} s did not converge in "
                f"{MAX_EVENT_ITERATIONS} iterations"
            )
        f.enterContinuousTimeMode()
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
