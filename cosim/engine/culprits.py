"""Who failed: the slow paths that name the block (and the value) behind a failed run, for the
interpreter and the generated code alike (``c`` is the compiled diagram,
:class:`cosim.engine.schedule.Compiled`)."""

from __future__ import annotations

import math
from typing import Any

from cosim.engine.block import ExternalStateBlock
from cosim.errors import CosimError, NonFiniteError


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


def raise_nonfinite(c, t: float, X: list, Y: Any = None) -> None:
    """Raise :class:`~cosim.errors.NonFiniteError` for the first non-finite state, then
    output (``Y``, default the diagram's), in block order."""
    Y = c.Y if Y is None else Y
    for b, name in enumerate(c.names):
        blk = c.blocks[b]
        if not isinstance(blk, ExternalStateBlock) and blk.has_state:
            for s, start, n in blk.state_layout(c.params[b]):
                for j in range(n):
                    v = X[b][start + j]
                    if not math.isfinite(v):
                        raise NonFiniteError(name, f"state {s.name}[{j}]", t, v)
    for b, name in enumerate(c.names):
        for o, port in enumerate(c.blocks[b].outputs):
            for j, v in enumerate(Y[b][o]):
                if not math.isfinite(v):
                    raise NonFiniteError(name, f"output {port.name}[{j}]", t, v)
    # the sum overflowed but every value is finite: nothing to stop for
