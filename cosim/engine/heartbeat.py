"""Which block is inside which FMI call, since which call and at what simulation time: a few
doubles in shared memory that a supervising process reads while the simulation runs in
another (:mod:`cosim.engine.supervise`, ``solver.isolation: process``).

The record is created before the fork, so both processes see the same page. The simulation
side writes it around each FMI call (:func:`cosim.fmi.handle._checked` in Python, the
generated C glue of :mod:`cosim.compiled.fmu_code` through a pointer): a call count, the
block, the function, and the time the block was called at. The supervisor reads it after the
simulation died (which call crashed) or while it hangs (which call has not returned, the call
count unchanged since the watchdog first saw it). Block and function are small integers,
indices into tables fixed before the fork (:attr:`Heartbeat.blocks`, :data:`FUNCTIONS`), so
the two processes agree on them without talking.

Without a supervisor, :data:`ACTIVE` is None and the FMU code paths are the plain ones.
"""

from __future__ import annotations

import ctypes
import mmap

#: the record's doubles
SEQ, BLOCK, FUNC, TIME = 0, 1, 2, 3
_SIZE = 8  # doubles in the record

_TYPES2 = ("Real", "Integer", "Boolean", "String")
_TYPES3 = (
    "Float64",
    "Float32",
    *(f"{u}Int{b}" for u in ("", "U") for b in (8, 16, 32, 64)),
    "Boolean",
    "String",
    "Binary",
)
_CALLS = (
    "DoStep",
    "SetTime",
    "SetContinuousStates",
    "GetContinuousStates",
    "GetEventIndicators",
    "CompletedIntegratorStep",
    "EnterEventMode",
    "EnterContinuousTimeMode",
    "NewDiscreteStates",
    "UpdateDiscreteStates",
    "GetDerivatives",
    "GetContinuousStateDerivatives",
    "GetRealOutputDerivatives",
    "GetOutputDerivatives",
    "GetNominalsOfContinuousStates",
)
#: the functions and phases a record can name (code = index; 0 = outside any FMI call)
FUNCTIONS: tuple[str, ...] = (
    "",
    *(f"fmi2{sg}{t}" for sg in ("Set", "Get") for t in _TYPES2),
    *(f"fmi3{sg}{t}" for sg in ("Set", "Get") for t in _TYPES3),
    *(f"fmi{v}{c}" for v in (2, 3) for c in _CALLS),
    "fmi2Set* (typed inputs)",
    "fmi2Get* (typed outputs)",
    "fmi3Set* (typed inputs)",
    "fmi3Get* (typed outputs)",
    "instantiation",
    "initialization",
    "termination",
    "an FMI call",
)
_CODE = {name: i for i, name in enumerate(FUNCTIONS)}


def function_code(name: str) -> int:
    """The code of FMI function (or phase) ``name`` (an unlisted one: "an FMI call")."""
    return _CODE.get(name, _CODE["an FMI call"])


class Heartbeat:
    """The shared record (anonymous shared memory, inherited by a forked child) and the
    block names its codes stand for."""

    def __init__(self, blocks: list[str]):
        self.blocks = list(blocks)
        self._mem = mmap.mmap(-1, _SIZE * 8)  # MAP_SHARED | MAP_ANONYMOUS
        self.view = memoryview(self._mem).cast("d")  # the record, as Python writes it
        self._c: ctypes.Array | None = None

    @property
    def address(self) -> int:
        """The record's address, for C (``double *``)."""
        if self._c is None:
            self._c = (ctypes.c_double * _SIZE).from_buffer(self._mem)
        return ctypes.addressof(self._c)

    def block_code(self, name: str) -> float:
        """The code of block ``name`` (0: a block the table does not know)."""
        try:
            return float(self.blocks.index(name) + 1)
        except ValueError:
            return 0.0

    def enter(self, block: str, function: str, t: float | None = None) -> None:
        """Say that ``block`` is inside ``function`` (at time ``t``, if given)."""
        v = self.view
        v[SEQ] += 1.0
        v[BLOCK] = self.block_code(block)
        v[FUNC] = function_code(function)
        if t is not None:
            v[TIME] = t

    def leave(self) -> None:
        self.view[FUNC] = 0.0

    def read(self) -> tuple[int, str | None, str | None, float]:
        """(call count, block, function or None outside a call, time in s)."""
        v = self.view
        b, f = int(v[BLOCK]), int(v[FUNC])
        block = self.blocks[b - 1] if 0 < b <= len(self.blocks) else None
        func = FUNCTIONS[f] if 0 < f < len(FUNCTIONS) else None
        return int(v[SEQ]), block, func, v[TIME]


#: the record of this process's run, set in the supervised simulation process; None: no
#: supervisor (the FMU calls are not wrapped)
ACTIVE: Heartbeat | None = None


def beat() -> memoryview | None:
    """The active record's view (for the hot path to write the time), or None."""
    return ACTIVE.view if ACTIVE is not None else None
