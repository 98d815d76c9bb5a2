"""Real-time pacing of a run (``solver: {real_time: FACTOR}``).

``FACTOR`` is simulated seconds per wall-clock second: 1.0 runs at the wall clock, 2.0 twice
as fast, 0.5 at half speed. The communication point ``t_k = t0 + k h`` is not computed before
its absolute deadline

    d_k = w0 + (t_k - t0) / FACTOR = w0 + k h / FACTOR            (s, CLOCK_MONOTONIC)

where ``w0`` is the wall-clock time at which point ``k = 0`` starts. Before point ``k`` the
loop sleeps (``time.sleep`` here, ``clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`` in the
compiled C loop, :data:`C_SOURCE`) to ``d_k - spin``, then spins on the clock to ``d_k``: a
sleep alone wakes some 50-100 us late, the spin gives the last tens of microseconds.

The *lateness* of point ``k`` is how late its computation starts: ``l_k = max(0, s_k - d_k)``
with ``s_k`` the clock when the wait returns, after the sleep-and-spin (its wake-up overshoot
included) or at once where the work of point ``k - 1`` (output pass, record, step, device I/O)
was still running at ``d_k``. A *miss* (an *overrun*) is a point with ``l_k > tol``, the
tolerance ``tol = min(LATE_TOL_S, LATE_TOL_FRACTION h / FACTOR)`` (:func:`tolerance`: the spin
itself returns a fraction of a microsecond past ``d_k``, which is no miss). Past its deadline
the loop goes on at once, without sleeping; the later deadlines are **not** shifted (absolute
deadlines: one slow step does not delay every later one, and the run catches up if it can).
The alternative, restarting the clock after an overrun (``w0 += lateness``), would hide a
persistent drift; docs/paper-notes.md says why not. A wake-up that comes late counts as a
late start of that point (not, as before, only the remainder charged to the next point).

What a run reports (``run.json`` ``real_time``, :meth:`Pacer.stats`):

* ``factor``; ``steps``: the deadlines checked (points 1..N); ``tolerance_s``: ``tol``;
* ``misses``: points that started more than ``tol`` late; ``late_max_s``, ``late_mean_s``:
  the largest and mean ``l_k`` over all checked points; ``late_p99_s``: the 99th percentile
  (nearest rank) of ``l_k`` with the points within ``tol`` counted as 0, so it is 0 while
  fewer than 1 % of the points miss;
* ``wake_max_s``: the worst wake-up past a deadline of a point that waited (the
  sleep-and-spin's own error; part of that point's lateness, so ``late_max_s >= wake_max_s``);
* ``loop_time_s``: wall-clock seconds from point 0 to the end of the loop (for N steps at
  least ``N h / FACTOR``);
* ``scheduler``: ``fifo 10`` where the loop's thread ran under SCHED_FIFO
  (``solver.real_time_priority``, :data:`PRIORITIES`), else ``normal`` (and
  ``scheduler_note``: why).
"""

from __future__ import annotations

import math
import os
import time
from array import array
from typing import Any

from cosim.errors import CosimError

#: s: the Python loop sleeps to this before each deadline, then spins (time.sleep overshoots
#: by some 50-100 us on Linux)
SPIN_PY_S = 200e-6
#: s: the same in the compiled C loop (clock_nanosleep wakes within a few tens of us)
SPIN_C_S = 50e-6
#: s of wall time between two hand-overs of rows (signals.csv) in a real-time run: short, so
#: that writing them fits in the slack before the next deadline
FLUSH_S = 0.01
#: s: a point that starts at most this (or :data:`LATE_TOL_FRACTION` of the wall period, the
#: smaller) past its deadline is on time (:func:`tolerance`)
LATE_TOL_S = 50e-6
LATE_TOL_FRACTION = 0.1
#: the most lateness values kept for the percentile (a miss each; beyond, p99 is of these)
MAX_KEPT = 1 << 20
#: the fields of the C loop's pacing array (:data:`C_SOURCE`), then the kept latenesses
RT_FIELDS = (
    "factor",
    "h",
    "wall0",
    "spin",
    "misses",
    "late_max",
    "late_sum",
    "steps",
    "wake_max",
    "kept",
    "cap",
    "tol",
)
RT_HEAD = 16  # doubles before the kept latenesses


def tolerance(factor: float, h: float) -> float:
    """s: the lateness up to which a point is on time, ``min(LATE_TOL_S, LATE_TOL_FRACTION h /
    factor)`` (50 us, or a tenth of the wall-clock period where that is shorter)."""
    return min(LATE_TOL_S, LATE_TOL_FRACTION * h / factor)


#: ``solver.real_time_priority``: how the loop's thread is scheduled. auto: SCHED_FIFO where
#: the system allows it (root, CAP_SYS_NICE), else as it was; fifo: SCHED_FIFO or the run
#: fails; normal: as it was
PRIORITIES = ("auto", "fifo", "normal")
FIFO_PRIORITY = 10  # low among the real-time priorities (1..99): above every normal thread

#: the most recent pacer's live figures, for a progress line (None: no real-time run)
LIVE: list[Pacer | None] = [None]


class Pacer:
    """Paces a loop of step ``h`` (s) at ``factor`` simulated seconds per wall second.

    ``wait(k)`` before point ``k``: the first call (``k = 0``) starts the clock; a later one
    sleeps and spins to the deadline ``d_k = w0 + k h / factor`` or, past it, counts a miss.
    """

    def __init__(
        self, factor: float, h: float, spin_s: float = SPIN_PY_S, priority: str = "normal"
    ):
        if not (factor > 0.0 and math.isfinite(factor)):
            raise ValueError(f"real_time must be a positive, finite factor, got {factor!r}")
        self.factor = factor
        self.h = h
        self.spin_s = spin_s
        self.tol = tolerance(factor, h)
        self.wall0: float | None = None
        self.end: float | None = None
        self.steps = 0
        self.misses = 0
        self.late_max = 0.0
        self.late_sum = 0.0
        self.wake_max = 0.0
        self.lates = array("d")  # the lateness of each miss (s)
        self.c_array: Any = None  # the C loop's pacing array, where C runs the loop
        self.priority = priority
        self.scheduler = "normal"  # what the loop ran under (run.json real_time.scheduler)
        self.scheduler_note = ""
        self._previous: tuple[int, Any] | None = None
        LIVE[0] = self

    def enter(self) -> None:
        """Schedule the calling thread (the loop's) as ``priority`` says: SCHED_FIFO at
        :data:`FIFO_PRIORITY` keeps other processes from preempting the loop between its
        deadlines (the kernel's real-time throttling still leaves them 5 % of each core).
        :meth:`finish` restores the thread's policy."""
        if self.priority == "normal":
            return
        try:
            prev = (os.sched_getscheduler(0), os.sched_getparam(0))
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(FIFO_PRIORITY))
        except (OSError, AttributeError) as e:  # no permission, or not Linux
            why = f"SCHED_FIFO refused ({type(e).__name__}: {e})"
            if self.priority == "fifo":
                raise CosimError(
                    f"solver.real_time_priority: fifo: {why}; run with the right to "
                    "(root or CAP_SYS_NICE) or use real_time_priority: auto or normal"
                ) from None
            self.scheduler_note = why + ", the loop ran at normal priority"
            return
        self._previous = prev
        self.scheduler = f"fifo {FIFO_PRIORITY}"

    def wait(self, k: int) -> None:
        """Block until the deadline of point ``k`` (s of CLOCK_MONOTONIC), then charge the
        point its lateness ``l_k = max(0, start - d_k)``, a miss where ``l_k > tol``."""
        now = time.monotonic()
        if self.wall0 is None:
            self.wall0 = now  # point 0 starts the clock
            return
        deadline = self.wall0 + k * self.h / self.factor  # d_k = w0 + (t_k - t0) / FACTOR
        self.steps += 1
        if now <= deadline:  # on time so far: sleep, then spin, to the deadline
            rest = deadline - now - self.spin_s
            if rest > 0.0:
                time.sleep(rest)
            now = time.monotonic()
            while now < deadline:  # the last microseconds: spin
                now = time.monotonic()
            if now - deadline > self.wake_max:
                self.wake_max = now - deadline
        late = now - deadline  # point k starts now: its wake-up or the overrun before it
        self.late_sum += late
        if late > self.late_max:
            self.late_max = late
        if late > self.tol:  # a miss; the deadlines are not shifted
            self.misses += 1
            if len(self.lates) < MAX_KEPT:
                self.lates.append(late)

    def finish(self) -> None:
        """The loop has ended (its last point computed, or a failure): stop the clock; the
        C loop's figures are read back."""
        self.end = time.monotonic()
        if self._previous is not None:
            policy, param = self._previous
            self._previous = None
            os.sched_setscheduler(0, policy, param)
        a = self.c_array
        if a is not None:
            f = dict(zip(RT_FIELDS, a[: len(RT_FIELDS)]))
            if f["wall0"] > 0.0:
                self.wall0 = f["wall0"]
            self.steps = int(f["steps"])
            self.misses = int(f["misses"])
            self.late_max, self.late_sum = f["late_max"], f["late_sum"]
            self.wake_max = f["wake_max"]
            self.lates = array("d", a[RT_HEAD : RT_HEAD + int(f["kept"])])
            self.c_array = None

    def stats(self) -> dict[str, float | int]:
        """The figures of ``run.json`` ``real_time`` (seconds, counts)."""
        n = self.steps
        return {
            "factor": self.factor,
            "steps": n,
            "tolerance_s": self.tol,
            "misses": self.misses,
            "late_max_s": self.late_max,
            "late_p99_s": percentile_with_zeros(self.lates, n, 0.99),
            "late_mean_s": self.late_sum / n if n else 0.0,
            "wake_max_s": self.wake_max,
            "loop_time_s": self.loop_time(),
            "scheduler": self.scheduler,
            **({"scheduler_note": self.scheduler_note} if self.scheduler_note else {}),
        }

    def loop_time(self) -> float:
        """Wall seconds from point 0 to the end of the loop (or to now, while it runs)."""
        if self.wall0 is None:
            return 0.0
        return (self.end if self.end is not None else time.monotonic()) - self.wall0

    def live_text(self) -> str:
        """``misses 3  late max 0.42 ms``: the progress line's part (Python loop; the C
        loop's figures between its chunks)."""
        a = self.c_array
        if a is not None:
            misses, late = int(a[4]), a[5]
        else:
            misses, late = self.misses, self.late_max
        return f"  x{self.factor:g} real time  misses {misses}  late max {1e3 * late:.2f} ms"

    def rows_per_flush(self, record_every: int) -> int:
        """Recorded rows per :data:`FLUSH_S` of wall time (at least 1)."""
        return max(1, int(FLUSH_S * self.factor / (self.h * record_every)))

    # -- the C loop ---------------------------------------------------------------------------
    def c_buffer(self, n_steps: int):
        """The pacing array the C loop fills (:data:`C_SOURCE`): ``RT_FIELDS``, then room for
        the lateness of up to ``min(n_steps, MAX_KEPT)`` misses."""
        import ctypes

        cap = max(1, min(n_steps, MAX_KEPT))
        a = (ctypes.c_double * (RT_HEAD + cap))()
        a[0], a[1], a[3], a[10], a[11] = self.factor, self.h, SPIN_C_S, float(cap), self.tol
        self.spin_s = SPIN_C_S
        self.c_array = a
        return a


def appender(chunks: list, flush: Any, rows: int) -> Any:
    """``chunks.append`` that also calls ``flush()`` once ``rows`` rows wait (the generated
    Python's ``_append`` in a real-time run: smaller hand-overs than its own)."""

    def add(row: bytes) -> None:
        chunks.append(row)
        if len(chunks) >= rows:
            flush()

    return add


def percentile_with_zeros(values: array | list, n: int, q: float) -> float:
    """The ``q`` quantile (nearest rank: the ``ceil(q n)``-th smallest) of ``n`` numbers that
    are ``values`` (the positive latenesses of the misses) and ``n - len(values)`` zeros."""
    if n <= 0 or not values:
        return 0.0
    rank = max(1, math.ceil(q * n))  # 1-based rank in the sorted n numbers
    zeros = n - len(values)
    if rank <= zeros:
        return 0.0
    s = sorted(values)
    return s[min(len(s), rank - zeros) - 1]


#: the C loop's pacing (translated ``_pace(k)``, cosim.compiled.c_translate): per thread a
#: pointer to the pacing array, set by ``cosim_rt_set`` around a run's chunks
C_SOURCE = r"""
#include <time.h>
#include <errno.h>
static __thread double *rt_ = 0;
void cosim_rt_set(double *rt) { rt_ = rt; }
static double rt_now(void) {
    struct timespec ts; clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
/* the deadline of point k: d_k = w0 + k h / factor; its lateness l_k = start - d_k, the
   wake-up included; a miss where l_k > tol = r[11] (cosim/engine/realtime.py) */
static void cosim_pace(long k) {
    double *r = rt_;
    double now = rt_now();
    if (r[2] <= 0.0) { r[2] = now; return; }
    double d = r[2] + (double)k * r[1] / r[0];
    r[7] += 1.0;
    if (now <= d) {
        double w = d - r[3];
        if (w > now) {
            struct timespec ts;
            ts.tv_sec = (time_t)w; ts.tv_nsec = (long)((w - (double)ts.tv_sec) * 1e9);
            if (ts.tv_nsec >= 1000000000L) { ts.tv_sec += 1; ts.tv_nsec -= 1000000000L; }
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, 0) == EINTR) {}
        }
        do { now = rt_now(); } while (now < d);
        if (now - d > r[8]) r[8] = now - d;
    }
    double late = now - d;
    r[6] += late;
    if (late > r[5]) r[5] = late;
    if (late > r[11]) {
        r[4] += 1.0;
        if (r[9] < r[10]) { r[16 + (long)r[9]] = late; r[9] += 1.0; }
    }
}
"""
