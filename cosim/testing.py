"""Helpers to exercise one block on its own, without building a diagram."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from cosim.engine.block import Block, Params
from cosim.errors import CosimError


def make_params(block: Block, **given: Any) -> Params:
    """Resolve ``given`` against the block's declared parameters; raise on any problem."""
    p, problems = block.resolve_params(given)
    if problems:
        raise CosimError("; ".join(problems))
    return p


def inputs_for(block: Block, p: Params, values: Mapping[str, Sequence[float] | float]) -> list:
    """Input tuple in port order from a name -> value mapping (defaults fill the rest)."""
    u = []
    for port in block.inputs:
        n = block.port_size(port, p)
        v = values.get(port.name, port.default)
        if v is None:
            raise CosimError(f"input '{port.name}' needs a value")
        if isinstance(v, int | float):
            v = (float(v),) * n
        v = tuple(float(e) for e in v)
        if len(v) != n:
            raise CosimError(f"input '{port.name}': expected {n} values, got {len(v)}")
        u.append(v)
    return u


def outputs_by_name(block: Block, ys: Sequence[Sequence[float]]) -> dict[str, list[float]]:
    return {port.name: list(v) for port, v in zip(block.outputs, ys)}


def run_block(
    block: Block,
    *,
    t: float = 0.0,
    x: Sequence[float] | None = None,
    inputs: Mapping[str, Sequence[float] | float] | None = None,
    **params: Any,
) -> dict[str, list[float]]:
    """Outputs of ``block`` at one instant, by port name."""
    p = make_params(block, **params)
    xs = list(x) if x is not None else block.initial_state(p, {})
    u = inputs_for(block, p, inputs or {})
    return outputs_by_name(block, block.output(t, xs, u, p))


def simulate_block(
    block: Block,
    *,
    h: float,
    steps: int,
    inputs: Mapping[str, Sequence[float] | float] | None = None,
    x0: Sequence[float] | None = None,
    **params: Any,
) -> list[list[float]]:
    """States ``x_0 .. x_steps`` of one block stepped with constant inputs."""
    p = make_params(block, **params)
    x = list(x0) if x0 is not None else block.initial_state(p, {})
    u = inputs_for(block, p, inputs or {})
    xs = [x]
    for k in range(steps):
        x = block.step(k * h, h, x, u, p)
        xs.append(x)
    return xs


def traced_block(block: Block, *, h: float = 1e-3, **params: Any):
    """``block``'s maths as the compiled engine runs them
    (:func:`cosim.compiled.trace.trace_block`):
    ``.output(t, x, u)`` and ``.step(t, h, x, u)``, ``None`` where the block is called, not
    traced. Compare them with ``block.output``/``block.step`` to check a block compiles to the
    same floats."""
    from cosim.compiled.trace import trace_block

    p = make_params(block, **params)
    block.configure("test", p, ".")
    sizes = [block.port_size(port, p) for port in block.inputs]
    n_x = len(block.initial_state(p, {})) if block.has_state else 0
    return trace_block(block, p, sizes, n_x, h), p
