"""Continuous linear time-invariant blocks: a transfer function and a state-space model.

Both integrate a state-space realization ``(A, B, C, D)`` like any continuous block (RK4 over
the derivative, the input held over the communication step)::

    dx/dt = A x + B u
    y     = C x + D u

``transfer_function`` takes numerator and denominator coefficients (highest power of ``s``
first) and converts them once, at validation, with python-control (``control.tf`` then
``control.ss``); ``state_space`` takes the matrices themselves. ``y`` has feedthrough from ``u``
only where ``D`` has a nonzero entry, so a strictly proper block breaks an algebraic loop and a
biproper one closes it.

:func:`as_control` gives a block's realization as a ``control.StateSpace`` (for linearizing a
diagram from its exact linear blocks). python-control is imported where it is used, not at
module import, to keep the block library light.
"""

from __future__ import annotations

from typing import Any

from cosim.engine.block import (
    SUBSTEPS,
    ContinuousBlock,
    Param,
    Params,
    ParamValueError,
    Port,
    State,
    as_vector,
)
from cosim.engine.registry import register
from cosim.engine.symbolic import dot

Matrix = tuple[tuple[float, ...], ...]


def as_control(p: Params):
    """The realization ``(A, B, C, D)`` of a ``transfer_function`` or ``state_space`` block's
    resolved parameters ``p`` as a ``control.StateSpace`` (continuous time)."""
    import control
    import numpy as np

    return control.ss(
        np.array(p.A, dtype=float).reshape(p.n_x, p.n_x),
        np.array(p.B, dtype=float).reshape(p.n_x, p.n_u),
        np.array(p.C, dtype=float).reshape(p.n_y, p.n_x),
        np.array(p.D, dtype=float).reshape(p.n_y, p.n_u),
    )


def has_feedthrough(D: Matrix) -> bool:
    """Whether ``y`` depends on ``u`` directly: some entry of ``D`` is nonzero."""
    return any(v != 0.0 for row in D for v in row)


def zeros(rows: int, cols: int) -> Matrix:
    return tuple((0.0,) * cols for _ in range(rows))


def placeholder(p: Params, n_x: int, n_u: int, n_y: int) -> Params:
    """``p`` with a zero realization of the given sizes: where the parameters have problems,
    the wiring can still be checked against the sizes they give."""
    return realization_params(p, zeros(n_x, n_x), zeros(n_x, n_u), zeros(n_y, n_x), zeros(n_y, n_u))


def realization_params(p: Params, A, B, C, D) -> Params:
    """``p`` with the realization and its sizes ``n_x`` (states), ``n_u`` (inputs), ``n_y``
    (outputs), and ``has_D`` (feedthrough)."""
    return p.replace(
        A=A,
        B=B,
        C=C,
        D=D,
        n_x=len(A),
        n_u=len(D[0]),
        n_y=len(D),
        has_D=has_feedthrough(D),
    )


class _LTI(ContinuousBlock):
    """Shared maths: ``dx/dt = A x + B u``, ``y = C x + D u``; the subclasses differ in how
    their parameters give ``(A, B, C, D)``."""

    inputs = (Port("u", "n_u", "input vector"),)
    outputs = (Port("y", "n_y", "output vector y = C x + D u"),)
    states = (State("x", "n_x", 0.0, "state of the realization (A, B, C, D)"),)

    def configure(self, name, p, base_dir):
        ft = ("u",) if p.has_D else ()  # y = C x + D u: from u only through a nonzero D
        self.outputs = (Port("y", "n_y", "output vector y = C x + D u", feedthrough=ft),)
        if p.n_x == 0:  # a constant G(s) = D: a static block, no state to step
            self.states = ()
        return []

    def output(self, t, x, u, p):
        if p.has_D:
            return ([dot(Ci, x) + dot(Di, u[0]) for Ci, Di in zip(p.C, p.D)],)  # y = C x + D u
        return ([dot(Ci, x) for Ci in p.C],)  # y = C x (D = 0: u not read)

    def derivative(self, t, x, u, p):
        return [dot(Ai, x) + dot(Bi, u[0]) for Ai, Bi in zip(p.A, p.B)]  # dx/dt = A x + B u


# -- transfer_function -------------------------------------------------------------------------


def _coefficients(value: Any, what: str) -> tuple[float, ...]:
    """A polynomial's coefficients (highest power first) with leading zeros dropped; ``()``
    for the zero polynomial. A number is a constant polynomial."""
    c = as_vector(value, None, what)
    if not c:
        raise ParamValueError(f"{what}: expected at least one coefficient, got an empty list")
    k = 0
    while k < len(c) and c[k] == 0.0:
        k += 1
    return c[k:]


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _table(value: Any, name: str) -> list[list[tuple[float, ...]]]:
    """``num`` or ``den`` as a table ``[output][input] -> coefficients``: a list of numbers (or
    a number) is SISO, a list of rows of lists of numbers is MIMO."""
    what = f"parameter '{name}'"
    if _is_number(value) or (isinstance(value, list | tuple) and all(_is_number(v) for v in value)):
        return [[_coefficients(value, what)]]
    form = (
        "expected a list of coefficients, highest power of s first ([1, 3, 2] is "
        "s^2 + 3 s + 2), or for several inputs and outputs one list per output of one list of "
        "coefficients per input ([[[1], [1, 0]], [[2], [1]]])"
    )
    if not isinstance(value, list | tuple) or not value:
        raise ParamValueError(f"{what}: {form}, got {value!r}")
    table = []
    for i, row in enumerate(value):
        if not isinstance(row, list | tuple) or not row:
            raise ParamValueError(f"{what}: {form}; {name}[{i}] is {row!r}, not a list of lists")
        entries = []
        for j, entry in enumerate(row):
            if not isinstance(entry, list | tuple):
                raise ParamValueError(
                    f"{what}: {form}; {name}[{i}][{j}] is {entry!r}, not a list of "
                    f"coefficients (write [{entry!r}] for a constant)"
                )
            entries.append(_coefficients(entry, f"{what} element [{i}][{j}]"))
        table.append(entries)
    widths = {len(r) for r in table}
    if len(widths) > 1:
        raise ParamValueError(
            f"{what}: every output needs the same number of inputs, got rows of "
            f"{', '.join(str(len(r)) for r in table)} entries"
        )
    return table


def _check_tables(num, den) -> list[str]:
    """Problems with the shapes and degrees of the ``num``, ``den`` tables."""
    shape_n, shape_d = (len(num), len(num[0])), (len(den), len(den[0]))
    if shape_n != shape_d:
        return [
            f"parameters 'num', 'den': expected the same shape [outputs][inputs], got num "
            f"{shape_n[0]} x {shape_n[1]} and den {shape_d[0]} x {shape_d[1]}"
        ]
    problems = []
    siso = shape_n == (1, 1)
    for i, (nrow, drow) in enumerate(zip(num, den)):
        for j, (nc, dc) in enumerate(zip(nrow, drow)):
            at = "" if siso else f" element [{i}][{j}]"
            if not dc:
                problems.append(f"parameter 'den'{at}: the denominator is zero")
            elif len(nc) > len(dc):
                problems.append(
                    f"parameter 'num'{at}: improper transfer function (numerator degree "
                    f"{len(nc) - 1} > denominator degree {len(dc) - 1}), which would need "
                    "derivatives of the input; expected a numerator of degree at most "
                    f"{len(dc) - 1} (add poles, e.g. a filter 1/(T s + 1))"
                )
    return problems


def realize(num, den) -> tuple[Matrix, Matrix, Matrix, Matrix]:
    """``(A, B, C, D)`` of the transfer-function table ``[output][input] -> (num, den)``.

    Each element ``G_ij`` is realized by python-control (``control.ss(control.tf(...))``, the
    controllable canonical form for a SISO element, no state for a constant or zero one); the
    elements are stacked output-major (``G_00, G_01, ..., G_10, ...``, ``control.append``), each
    driven by input ``j`` and summed into output ``i``. For one input and one output that is
    python-control's realization itself; with several it is not minimal where elements share
    poles (a minimal MIMO realization needs Slycot).
    """
    import control
    import numpy as np

    n_y, n_u = len(num), len(num[0])
    elements = [
        control.ss(control.tf(list(nc or (0.0,)), list(dc)))
        for nrow, drow in zip(num, den)
        for nc, dc in zip(nrow, drow)
    ]
    g = control.append(*elements)
    into = np.zeros((n_y * n_u, n_u))  # element (i, j) reads input j
    out = np.zeros((n_y, n_y * n_u))  # and adds to output i
    for i in range(n_y):
        for j in range(n_u):
            into[i * n_u + j, j] = 1.0
            out[i, i * n_u + j] = 1.0
    n_x = g.nstates

    def matrix(M, rows, cols) -> Matrix:
        return tuple(tuple(float(v) for v in r) for r in np.asarray(M).reshape(rows, cols))

    return (
        matrix(g.A, n_x, n_x),
        matrix(g.B @ into, n_x, n_u),
        matrix(out @ g.C, n_y, n_x),
        matrix(out @ g.D @ into, n_y, n_u),
    )


@register("transfer_function")
class TransferFunction(_LTI):
    """``Y(s) = G(s) U(s)`` with ``G = num(s) / den(s)`` (units of y per unit of u).

    SISO: ``num: [1, 2]``, ``den: [1, 3, 2]`` is ``(s + 2) / (s^2 + 3 s + 2)`` (coefficients
    highest power first). MIMO: ``num`` and ``den`` nested ``[output][input][coefficients]``,
    as python-control's ``tf`` (``y_i = sum_j G_ij u_j``). Converted once to the realization
    ``dx/dt = A x + B u``, ``y = C x + D u`` (:func:`realize`: python-control's for SISO,
    the elements stacked output-major for MIMO); state ``x`` (zero unless ``initial: {x:
    [...]}``) is that realization's. An improper ``G`` (numerator degree above the
    denominator's) is refused. ``y`` has feedthrough from ``u`` iff ``G`` is biproper
    somewhere (``D != 0``).
    """

    params = (
        Param(
            "num",
            [1.0],
            "numerator coefficients, highest power of s first; MIMO [output][input][coeffs]",
            "any",
        ),
        Param(
            "den",
            [1.0, 1.0],
            "denominator coefficients, highest power of s first; MIMO [output][input][coeffs]",
            "any",
        ),
        SUBSTEPS,
    )

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        try:
            num, den = _table(p.num, "num"), _table(p.den, "den")
        except ParamValueError as e:
            problems.append(str(e))
            return placeholder(p, 0, 1, 1), problems
        more = _check_tables(num, den)
        if problems or more:
            return placeholder(p, 0, len(num[0]), len(num)), problems + more
        return realization_params(p, *realize(num, den)), problems


# -- state_space -------------------------------------------------------------------------------


def _shape(M: Matrix) -> tuple[int, int]:
    return len(M), (len(M[0]) if M else 0)


def check_state_space(A: Matrix, B: Matrix, C: Matrix, D: Matrix) -> list[str]:
    """Problems with the shapes of ``A`` (n x n), ``B`` (n x m), ``C`` (p x n), ``D`` (p x m,
    or empty for zeros)."""
    (ra, ca), (rb, cb), (rc, cc), (rd, cd) = map(_shape, (A, B, C, D))
    problems = []
    if ra == 0 or ra != ca:
        problems.append(
            f"parameter 'A': expected a square matrix (n x n, n >= 1 states), got {ra} x {ca}"
        )
        return problems
    if rb != ra or cb == 0:
        problems.append(
            f"parameter 'B': expected {ra} rows (one per state, as A is {ra} x {ra}) and at "
            f"least one column (one per input), got {rb} x {cb}"
        )
    if cc != ra or rc == 0:
        problems.append(
            f"parameter 'C': expected {ra} columns (one per state, as A is {ra} x {ra}) and at "
            f"least one row (one per output), got {rc} x {cc}"
        )
    if D and not problems and (rd, cd) != (rc, cb):
        problems.append(
            f"parameter 'D': expected {rc} x {cb} (outputs of C x inputs of B), got {rd} x {cd}"
        )
    return problems


@register("state_space")
class StateSpace(_LTI):
    """``dx/dt = A x + B u``, ``y = C x + D u`` (units: those of x, u, y; A in 1/s).

    ``A`` (n x n), ``B`` (n x m), ``C`` (p x n) and ``D`` (p x m, omitted or ``[]``: zeros) are
    lists of rows; ``u`` has size m, ``y`` size p, the state ``x`` size n (zero unless
    ``initial: {x: [...]}``). ``y`` has feedthrough from ``u`` iff ``D`` has a nonzero entry.
    """

    params = (
        Param("A", [[-1.0]], "state matrix A (n x n, 1/s)", "matrix"),
        Param("B", [[1.0]], "input matrix B (n x m)", "matrix"),
        Param("C", [[1.0]], "output matrix C (p x n)", "matrix"),
        Param("D", [], "feedthrough matrix D (p x m); [] or omitted: zeros", "matrix"),
        SUBSTEPS,
    )

    def check_params(self, p: Params) -> list[str]:
        return check_state_space(p.A, p.B, p.C, p.D)

    def resolve_params(self, given):
        p, problems = super().resolve_params(given)
        if problems:  # the sizes as far as they can be read
            n_u, n_y = max(_shape(p.B)[1], 1), max(len(p.C), 1)
            return placeholder(p, len(p.A), n_u, n_y), problems
        D = p.D or zeros(len(p.C), len(p.B[0]))
        return realization_params(p, p.A, p.B, p.C, D), problems
