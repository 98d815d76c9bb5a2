"""Signals that end a run: Ctrl-C (SIGINT), SIGTERM and SIGHUP all end it the same way.

A signal becomes :class:`RunSignal` (a :class:`KeyboardInterrupt`, so that a ``finally``
anywhere still runs and nothing that catches :class:`Exception` swallows it). The master turns
it into a failed run that keeps what was computed (``run.json``: ``status: failed``, ``error:
interrupted ...`` or ``terminated by SIGTERM ...``). While rows are being handed to the
results and the CSV file, :class:`InterruptGuard` defers the signal, so that no row is ever
half delivered.

Handlers can be installed only in the main thread (Python delivers signals there alone); in
another thread the guard does nothing and the process's own handlers stay.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from types import FrameType

#: the signals that end a run like Ctrl-C (SIGHUP: the terminal went away)
ENDING_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


class RunSignal(KeyboardInterrupt):
    """A signal that ends the run; ``signum`` says which."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    def describe(self, t: float) -> str:
        """``interrupted at t=... s`` for Ctrl-C, ``terminated by SIGTERM at t=... s`` else."""
        if self.signum == signal.SIGINT:
            return f"interrupted at t={t:.6g} s"
        return f"terminated by {self.name} at t={t:.6g} s"


def describe_interrupt(e: KeyboardInterrupt, t: float) -> str:
    """The run's error for an interrupt ``e`` at time ``t`` (a plain KeyboardInterrupt, e.g.
    raised by Python's own SIGINT handler, reads as Ctrl-C)."""
    return e.describe(t) if isinstance(e, RunSignal) else f"interrupted at t={t:.6g} s"


def _raise(signum: int, frame: FrameType | None) -> None:
    raise RunSignal(signum)


class InterruptGuard:
    """Turns the ending signals into :class:`RunSignal` while the run lasts, and defers them
    while its ``with`` block runs (rows being delivered). :meth:`close` restores the previous
    handlers."""

    def __init__(self) -> None:
        self.inside = False
        self.deferred: int | None = None
        self.closing = False  # the run is ending: a deferred signal is not raised any more
        self.previous: dict[int, object] = {}
        if threading.current_thread() is threading.main_thread():
            for s in ENDING_SIGNALS:
                with contextlib.suppress(ValueError, OSError):  # not the main interpreter
                    self.previous[s] = signal.signal(s, self._handler)

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        if self.inside:
            if self.deferred is None:
                self.deferred = signum
            return
        raise RunSignal(signum)

    def __enter__(self) -> None:
        self.inside = True

    def __exit__(self, *exc: object) -> None:
        self.inside = False
        if self.deferred is not None and exc[0] is None and not self.closing:
            signum, self.deferred = self.deferred, None
            raise RunSignal(signum)

    def close(self) -> None:
        for s, prev in self.previous.items():
            signal.signal(s, prev)  # type: ignore[arg-type]
        self.previous = {}


class ending_signals_raise:
    """``with ending_signals_raise():`` SIGTERM and SIGHUP raise :class:`RunSignal` (as
    SIGINT raises KeyboardInterrupt) for the whole command, so that one arriving before or
    after the simulation proper (validation, plots) still ends it through ``finally`` blocks
    and leaves a truthful ``run.json``. Main thread only; a no-op elsewhere."""

    def __enter__(self) -> ending_signals_raise:
        self.previous: dict[int, object] = {}
        if threading.current_thread() is threading.main_thread():
            for s in ENDING_SIGNALS:
                if s != signal.SIGINT:
                    self.previous[s] = signal.signal(s, _raise)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, prev in self.previous.items():
            signal.signal(s, prev)  # type: ignore[arg-type]
