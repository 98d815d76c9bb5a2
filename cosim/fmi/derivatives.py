"""The ``fmu`` block's ``output_derivatives`` option: new output ports holding a time
derivative of an output port at the communication point, read with the FMI function
(``fmi2GetRealOutputDerivatives``, ``fmi3GetOutputDerivatives``) where the co-simulation
FMU offers them (``maxOutputDerivativeOrder`` >= the order asked for, in FMI 2 and FMI 3).

``output_derivatives: {qdd: qd}`` makes ``qdd`` (same size as ``qd``) the first derivative
of ``qd`` (unit: ``qd``'s unit per second); ``{qddd: [qd, 2]}`` the second. Feedthrough:
an FMU may compute the derivative at t_k from the inputs set at t_k (a plant's
acceleration from its torque input), so a derivative port depends on every input (the
safe default); ``feedthrough:`` can narrow it per port like any other output.
"""

from __future__ import annotations

from typing import Any

from cosim.fmi.model import FMUInfo
from cosim.fmi.types import FLOAT_TYPES


def max_derivative_order(info: FMUInfo) -> int:
    """``maxOutputDerivativeOrder`` of the FMU's <CoSimulation> element (0 if absent)."""
    cs = info.md.coSimulation
    return int(getattr(cs, "maxOutputDerivativeOrder", 0) or 0) if cs is not None else 0


def apply_output_derivatives(info: FMUInfo, given: dict[str, Any]) -> list[str]:
    """Add the derivative ports of ``given`` (``{port: output port}`` or ``{port: [output
    port, order]}``) to ``info.derivatives`` (feedthrough: all inputs); returns problems
    (unknown output, a clashing name, a non-float output, an order the FMU does not offer)."""
    what = "parameter 'output_derivatives'"
    outs = dict(info.outputs)
    taken = {n for n, _ in (*info.inputs, *info.outputs)}
    top = max_derivative_order(info)
    problems = []
    for port, spec in given.items():
        if isinstance(spec, str):
            src, order = spec, 1
        elif (
            isinstance(spec, list | tuple)
            and len(spec) == 2
            and isinstance(spec[0], str)
            and isinstance(spec[1], int)
            and not isinstance(spec[1], bool)
            and spec[1] >= 1
        ):
            src, order = spec[0], spec[1]
        else:
            problems.append(
                f"{what}: '{port}' expects an output port name or [output port, order >= 1], "
                f"got {spec!r:.40}"
            )
            continue
        if src not in outs:
            problems.append(
                f"{what}: '{port}' is the derivative of '{src}', which is not an output port of "
                f"the FMU; outputs: {', '.join(outs) or 'none'}"
            )
            continue
        if port in taken:
            problems.append(
                f"{what}: the port name '{port}' is taken by a port of the FMU; name the "
                "derivative port differently"
            )
            continue
        if top < order:
            problems.append(
                f"{what}: '{port}' asks for derivative order {order} of '{src}', but the FMU "
                + (
                    "offers no output derivatives (maxOutputDerivativeOrder is 0 or absent in "
                    "<CoSimulation>)"
                    if top == 0
                    else f"offers them up to order {top} only (maxOutputDerivativeOrder)"
                )
            )
            continue
        bad = [v for v in outs[src] if v.type not in FLOAT_TYPES]
        if bad:
            problems.append(
                f"{what}: '{src}' has the variable '{bad[0].name}' of type {bad[0].type}; FMI "
                "gives derivatives of float (Real, Float64, Float32) outputs only"
            )
            continue
        taken.add(port)
        info.derivatives.append((port, src, order))
        info.feedthrough[port] = None
    return problems
