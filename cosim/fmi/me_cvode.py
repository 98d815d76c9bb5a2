"""``integrator: cvode``: a Model Exchange FMU integrated alone by SUNDIALS CVode (variable-step
BDF, Newton iteration with a dense difference-quotient Jacobian) over each communication
step, its inputs held, as a co-simulation FMU with a stiff solver inside would step.

The block does not join the monolithic RK4 (:func:`cosim.engine.coupling.plan` samples it as
an FMU: it steps from ``t_k`` with the inputs of ``t_k``, its outputs held over the stages);
under both couplings :meth:`CVodeStepper.step` takes it from ``t`` to ``t + h`` (s):

* **tolerances**: ``rtol`` (relative) and ``atol`` (absolute, in the states' units) of the
  block's parameters, CVode's weighted RMS local error test ``|e_i| <= rtol |x_i| + atol``;
* **time events** (``nextEventTime`` inside the step) are CVode stop times
  (``CVodeSetStopTime``): the integration ends exactly there, the event iteration runs, and
  CVode restarts (``CVodeReInit``) from the new states;
* **state events**: the event indicators are CVode's root functions (``CVodeRootInit``);
  at a root (``CV_ROOT_RETURN``, the time where the indicator has changed sign) the block's
  event iteration (:meth:`cosim.fmi.me_events.InstanceEvents.event`) runs and CVode restarts;
* a step that starts where the last one ended (same time, states and inputs) continues
  CVode's history; anything else (an event changed the states, new inputs) restarts it.

Step events (``CompletedIntegratorStep``) and events at the communication point itself come
after the step, in the block's ``after_step``, as for ``integrator: rk4``.

Why fmpy's bindings (``fmpy.sundials``: SUNDIALS 7 ``cvode``, ``nvector_serial``,
``sunmatrix_dense``, ``sunlinsol_dense``) and not scikit-sundae: fmpy is already a dependency
and ships the libraries for every platform it supports, and it is the referee the tests
compare with (``fmpy.simulate_fmu`` with CVode), so no new package and one SUNDIALS build.
"""

from __future__ import annotations

import ctypes
import math
from typing import Any

from cosim.engine import events
from cosim.errors import FMUError

MAX_STEPS = 100_000  # CVode's internal steps per call before it gives up (CVodeSetMaxNumSteps)
MAX_EVENTS = events.MAX_EVENTS  # events inside one communication step (a Zeno model)


class CVodeFailure(FMUError):
    """CVode itself failed (setup, too many steps, error test or convergence failures)."""


class CVodeStepper:
    """CVode over one Model Exchange instance ``inst`` (``point``, ``derivatives``,
    ``_get_z``, ``event``, ``next_event``) of ``nx`` > 0 states and ``nz`` indicators."""

    def __init__(self, inst: Any, nx: int, nz: int, rtol: float, atol: float):
        from fmpy import sundials as sd

        self.sd, self.inst, self.nx, self.nz = sd, inst, nx, nz
        self.u: Any = None
        self.error: BaseException | None = None  # what a callback raised
        self.error_info: tuple | None = None  # CVode's own error message
        self._last: tuple | None = None  # (t, x, u) where the last step ended
        self.ctx = sd.SUNContext()
        self._ok(sd.SUNContext_Create(sd.SUN_COMM_NULL, ctypes.byref(self.ctx)), "SUNContext")
        self.y = sd.N_VNew_Serial(nx, self.ctx)
        self.abstol = sd.N_VNew_Serial(nx, self.ctx)
        self.py = sd.NV_DATA_S(self.y)
        pa = sd.NV_DATA_S(self.abstol)
        for i in range(nx):
            pa[i] = atol
        self.mem = sd.CVodeCreate(sd.CV_BDF, self.ctx)
        # kept as members: CVode holds these pointers while the stepper lives
        self._f = sd.CVRhsFn(self._rhs)
        self._g = sd.CVRootFn(self._roots)
        self._eh = sd.SUNErrHandlerFn(self._on_error)
        self._ok(sd.CVodeInit(self.mem, self._f, 0.0, self.y), "CVodeInit")
        self._ok(sd.CVodeSVtolerances(self.mem, rtol, self.abstol), "CVodeSVtolerances")
        if nz:
            self._ok(sd.CVodeRootInit(self.mem, nz, self._g), "CVodeRootInit")
            self._ok(sd.CVodeSetNoInactiveRootWarn(self.mem), "CVodeSetNoInactiveRootWarn")
        self.A = sd.SUNDenseMatrix(nx, nx, self.ctx)
        self.LS = sd.SUNLinSol_Dense(self.y, self.A, self.ctx)
        self._ok(sd.CVodeSetLinearSolver(self.mem, self.LS, self.A), "CVodeSetLinearSolver")
        self._ok(sd.CVodeSetMaxNumSteps(self.mem, MAX_STEPS), "CVodeSetMaxNumSteps")
        self._ok(sd.SUNContext_PushErrHandler(self.ctx, self._eh, None), "PushErrHandler")
        stop = sd.libraries.sundials_cvode.CVodeSetStopTime
        stop.argtypes, stop.restype = [ctypes.c_void_p, sd.sunrealtype], ctypes.c_int
        self._set_stop = stop

    # -- CVode's callbacks (exceptions kept: raised again after CVode returns) ---------------
    def _rhs(self, t: float, y, ydot, user_data) -> int:
        try:
            py, nx = self.sd.NV_DATA_S(y), self.nx
            self.inst.point(t, py[:nx], self.u)
            pd = self.sd.NV_DATA_S(ydot)
            for i, v in enumerate(self.inst.derivatives()):
                pd[i] = v
            return 0
        except BaseException as e:  # an FMI error, a request to stop, Ctrl-C
            self.error = e
            return -1  # unrecoverable: CVode returns CV_RHSFUNC_FAIL

    def _roots(self, t: float, y, gout, user_data) -> int:
        try:
            self.inst.point(t, self.sd.NV_DATA_S(y)[: self.nx], self.u)
            for i, v in enumerate(self.inst._get_z()):
                gout[i] = v
            return 0
        except BaseException as e:
            self.error = e
            return -1

    def _on_error(self, line, func, file, msg, code, user_data, ctx) -> None:
        def s(b: Any) -> str:
            return b.decode("utf-8", "replace") if isinstance(b, bytes) else str(b)

        self.error_info = (int(code), s(func), s(msg))

    def _ok(self, flag: int, what: str) -> None:
        if flag < 0:
            raise CVodeFailure(f"CVode setup failed: {what} returned {flag}")

    # -- the step ----------------------------------------------------------------------------
    def _restart(self, t: float, x: list[float]) -> None:
        for i, v in enumerate(x):
            self.py[i] = v
        self._ok(self.sd.CVodeReInit(self.mem, t, self.y), "CVodeReInit")

    def step(self, t: float, h: float, x: list[float], u: Any) -> list[float]:
        """The states at ``t + h`` (s) from ``x`` at ``t``, the inputs ``u`` held; time and
        state events inside handled by the instance's event iteration (module doc)."""
        inst, sd = self.inst, self.sd
        end = t + h
        self.u = u
        if self._last is None or self._last != (t, x, u):
            self._restart(t, x)
        ts, n_events = t, 0
        tret = sd.sunrealtype(0.0)
        while True:
            te = inst.next_event
            timed = te is not None and te > ts and not events.reached(te, end)
            stop = te if timed else end
            self._ok(self._set_stop(self.mem, stop), "CVodeSetStopTime")
            self.error = self.error_info = None
            flag = sd.CVode(self.mem, stop, self.y, ctypes.byref(tret), sd.CV_NORMAL)
            if self.error is not None:
                err, self.error = self.error, None
                raise err
            if flag < 0:
                why = self.error_info[2] if self.error_info else f"flag {flag}"
                raise CVodeFailure(
                    f"CVode failed in the step from t={t:.6g} s (at t={tret.value:.12g} s): "
                    f"{why}; loosen rtol/atol or check the model"
                )
            y = self.py[: self.nx]
            root = flag == sd.CV_ROOT_RETURN
            if not root and not timed:
                self._last = (end, list(y), u)
                return list(y)
            n_events += 1
            if n_events > MAX_EVENTS:
                raise CVodeFailure(
                    f"more than {MAX_EVENTS} events in the step from t={t:.6g} s (at "
                    f"t={tret.value:.12g} s): the model chatters (Zeno)"
                )
            ts = tret.value if root else stop
            kind = "state" if root else "time"
            xs = inst.event(ts, list(y), u, f"the {kind} event at t={ts:.6g} s")
            self._restart(ts, xs)

    def close(self) -> None:
        """Free CVode's memory (idempotent)."""
        sd = self.sd
        if getattr(self, "mem", None) is not None:
            mem, self.mem = ctypes.c_void_p(self.mem), None
            sd.CVodeFree(ctypes.byref(mem))


def tolerance_problems(rtol: float, atol: float) -> list[str]:
    """What is wrong with the ``rtol`` / ``atol`` parameters (both > 0, finite)."""
    out = []
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0.0):
            out.append(f"parameter '{name}': expected a number > 0, got {v!r:.40}")
    if not out and rtol >= 1.0:
        out.append(f"parameter 'rtol': expected a relative tolerance < 1, got {rtol!r}")
    return out
