"""Probing a co-simulation FMU's output dependencies at its first communication point.

Many exporters (Simulink, pythonfmu, ...) leave ``<ModelStructure>`` output dependencies out,
and such an FMU is taken as "every output depends on every input" (:mod:`cosim.fmi.model`).
A co-simulation FMU's outputs at a communication point are those of its last ``doStep``
unless they depend on the inputs directly, so the dependency shows there: an output that
changes when an input is set, before any step, depends on it (STYLE 9a: check what can be
derived). :func:`probe_dependencies` instantiates a short-lived instance of the block's FMU,
initializes it at the run's start time with the block's start values, sets each input
element away from its start value (up and down), reads every output and compares the values
bit for bit, then sets the inputs back and checks that the outputs come back. The instance
is freed whatever happens; nothing of it reaches the run.

What a probe cannot see: a dependency that vanishes at the probed point (an output
``x * u`` with ``x = 0`` there, a saturation the perturbation does not leave). So its result
is evidence, not a declaration: the master refuses a loop built on a refuted assumption
(:mod:`cosim.engine.assumed`), and takes the probe as the declaration only where the block
says ``probe_feedthrough: true``.
"""

from __future__ import annotations

from typing import Any

from cosim.errors import FMUError
from cosim.fmi.model import FMUInfo

#: ``(path, mtime, size, start values, start time, ports)`` -> dependencies: a scenario
#: validated twice (``api.run`` after ``api.validate``) probes its FMU once
_CACHE: dict[tuple, dict[str, tuple[str, ...]]] = {}


def _steps(x: float, typ: str) -> list[float]:
    """Values to set an input element to, away from ``x``: up and down."""
    if typ == "Boolean":
        return [1.0 - x] if x in (0.0, 1.0) else []
    if typ in ("Real", "Float64", "Float32"):
        d = 0.1 * max(1.0, abs(x))
        return [x + d, x - d]
    return [x + 1.0, x - 1.0]  # integer types; one outside the range is skipped (FMUError)


def probe_dependencies(
    info: FMUInfo, name: str, p: Any, initial: dict[str, Any], t0: float, inputs: tuple
) -> dict[str, tuple[str, ...]]:
    """Per output port, the input ports it changes with at the first communication point
    ``t0`` (the block's ``inputs`` at their defaults, unwired ones 0). Raises
    :class:`~cosim.errors.FMUError` with the reason where the FMU cannot be probed: it
    fails to instantiate or initialize, or its outputs do not come back when the inputs are
    set back (a probe would then be no evidence)."""
    from cosim.fmi.handle import FMUHandle

    try:
        st = info.path.stat()
        key = (
            str(info.path),
            st.st_mtime_ns,
            st.st_size,
            repr(p),
            repr(sorted(initial.items())),
            t0,
            repr(info.inputs),
            repr(info.outputs),
            repr(info.derivatives),
        )
    except (OSError, TypeError):
        key = None
    if key is not None and key in _CACHE:
        return dict(_CACHE[key])
    base = [
        tuple(float(v) for v in (port.default or (0.0,) * len(vs)))
        for port, (_, vs) in zip(inputs, info.inputs)
    ]
    types = [[v.type for v in vs for _ in range(info.size(v))] for _, vs in info.inputs]
    outs = [n for n, _ in info.outputs] + [n for n, _, _ in info.derivatives]
    found: dict[str, set[str]] = {n: set() for n in outs}
    h = FMUHandle(info, name, p, dict(initial))
    try:
        h.initialize(t0)
        h.set_inputs(list(base))
        y0 = h.outputs()
        for i, port in enumerate(inputs):
            for k, x in enumerate(base[i]):
                for v in _steps(x, types[i][k]):
                    u = list(base)
                    u[i] = (*base[i][:k], v, *base[i][k + 1 :])
                    try:
                        h.set_inputs(u)
                    except FMUError:  # outside the variable's range: not this direction
                        continue
                    y = h.outputs()
                    for o, n in enumerate(outs):
                        if y[o] != y0[o]:
                            found[n].add(port.name)
        h.set_inputs(list(base))
        if h.outputs() != y0:
            raise FMUError(
                "its outputs did not come back when the inputs were set back to their start "
                "values, so a probe shows nothing"
            )
    finally:
        h.close()
    names = [pt.name for pt in inputs]
    result = {n: tuple(i for i in names if i in found[n]) for n in outs}
    if key is not None:
        _CACHE[key] = dict(result)
    return result
