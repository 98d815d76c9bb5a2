"""Who failed: the slow paths that name the block (and the value) behind a failed run, for the
interpreter and the generated code alike (``c`` is the compiled diagram,
:class:`cosim.engine.schedule.Compiled`)."""

from __future__ import annotations

import math
from typing import Any

from cosim.engine.block import ExternalStateBlock
from cosim.errors import CosimError, NonFiniteError


class RunTerminated(CosimError):
    """Block ``block`` (an FMU) asked to end the run at ``t`` (s), for ``reason`` (its log
    message, else the FMI flag): not a failure. The master ends the run cleanly with status
    ``terminated`` (the FMU's last point recorded, as ``fmpy.simulate_fmu`` records it)."""

    def __init__(self, block: str, t: float, reason: str):
        self.block, self.t, self.reason = block, t, reason
        super().__init__(f"block '{block}' (FMU) asked to end the run at t={t:.6g} s: {reason}")

    def record(self) -> dict:
        """``run.json``'s ``terminated``: block, time (s) and reason."""
        return {"block": self.block, "time": self.t, "reason": self.reason}

    @staticmethod
    def pending(holders: list) -> RunTerminated | None:
        """The request to end the run made at the run's last step, which no later step acted
        on, by one of ``holders`` (FMU handles, Model Exchange blocks: their ``terminated()``)."""
        for h in holders:
            req = getattr(h, "terminated", lambda: None)()
            if req is not None:
                return req
        return None


def own_error(c, name: str, t: float) -> CosimError | None:
    """The error a source block raises itself at ``t`` (an ExpressionError naming its
    expression), where generated code raised a bare arithmetic error for it."""
    if name not in c.names:
        return None
    b = c.names.index(name)
    if c.blocks[b].kind != "source":
        return None
    try:
        c.blocks[b].output(t, c.x0[b], [], c.params[b])
    except CosimError as e:
        return e
    except Exception:
        return None
    return None


def find_culprit(c, op: str, t: float, X: list, h: float) -> str:
    """Find which block raises, re-running the phase block by block (slow path)."""
    for b in range(len(c.blocks)):
        try:
            ys = c.blocks[b].output(t, X[b], c.U[b], c.params[b])
            if op == "step" and c.blocks[b].has_state:
                c.blocks[b].step(t, h, X[b], c.U[b], c.params[b])
            del ys
        except Exception:
            return c.names[b]
    return "<unknown>"


def _tainted(c, wires: list, b: int, port: Any, Y: list) -> bool:
    """Whether output ``port`` of block ``b`` depends directly (its feedthrough) on an input
    that a non-finite value reaches over a wire (not delayed) from another output."""
    names = {p.name for p in c.blocks[b].inputs}
    deps = names if port.feedthrough is None else set(port.feedthrough) & names
    order = [p.name for p in c.blocks[b].inputs]
    name = c.names[b]
    src_of = {n: i for i, n in enumerate(c.names)}
    for w in wires:
        if w.dst != name or w.delayed or order[w.dst_port] not in deps:
            continue
        vals = Y[src_of[w.src]][w.src_port]
        picked = vals if w.src_idx is None else [vals[i] for i in w.src_idx]
        if not all(map(math.isfinite, picked)):
            return True
    return False


def raise_nonfinite(c, t: float, X: list, Y: Any = None, wires: list | None = None) -> None:
    """Raise :class:`~cosim.errors.NonFiniteError` for the first non-finite state, then
    output (``Y``, default the diagram's), in block order. With the diagram's ``wires``, the
    output blamed is one that produced the value: a non-finite output that depends directly
    on no non-finite input (a block it reached through a wire only passed it on), of the
    block that steps first in the sweep (a state-only output that the step made non-finite
    from a non-finite input comes later in the sweep than the block that produced it)."""
    Y = c.Y if Y is None else Y
    for b, name in enumerate(c.names):
        blk = c.blocks[b]
        if not isinstance(blk, ExternalStateBlock) and blk.has_state:
            for s, start, n in blk.state_layout(c.params[b]):
                for j in range(n):
                    v = X[b][start + j]
                    if not math.isfinite(v):
                        raise NonFiniteError(name, f"state {s.name}[{j}]", t, v)
    bad = [
        (b, name, o, port, j, v)
        for b, name in enumerate(c.names)
        for o, port in enumerate(c.blocks[b].outputs)
        for j, v in enumerate(Y[b][o])
        if not math.isfinite(v)
    ]
    if wires is not None:  # the producer first: untainted, then earliest in the step's sweep
        sweep = {b: i for i, (b, *_) in enumerate(c.gs_order)}
        bad.sort(key=lambda e: (_tainted(c, wires, e[0], e[3], Y), sweep.get(e[0], len(sweep))))
    for _, name, _, port, j, v in bad[:1]:
        raise NonFiniteError(name, f"output {port.name}[{j}]", t, v)
    # the sum overflowed but every value is finite: nothing to stop for
