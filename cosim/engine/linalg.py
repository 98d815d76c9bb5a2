"""Small dense linear algebra of the loop solver, in plain floats added left to right (the
compiled engine runs the same operations): the inverse of a Jacobian by Gauss-Jordan and
Broyden's update of an inverse Jacobian.
"""

from __future__ import annotations

import math

from cosim.engine.symbolic import dot, total


def solve_inverse(J: list[list[float]]) -> list[list[float]] | None:
    """Inverse of a small dense matrix by Gauss-Jordan with partial pivoting; None if singular."""
    n = len(J)
    A = [row[:] + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(J)]
    scale = max((abs(v) for row in J for v in row), default=0.0) or 1.0
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(A[r][c]))
        if abs(A[p][c]) <= 1e-14 * scale:
            return None
        A[c], A[p] = A[p], A[c]
        piv = A[c][c]
        A[c] = [v / piv for v in A[c]]
        for r in range(n):
            if r != c and A[r][c] != 0.0:
                f = A[r][c]
                A[r] = [a - f * b for a, b in zip(A[r], A[c])]
    return [row[n:] for row in A]


def broyden_update(Ji: list[list[float]], dz: list[float], dr: list[float]) -> list[list[float]]:
    """Broyden's ("good") update of an inverse Jacobian after the step ``dz`` changed the
    residual by ``dr`` (Sherman-Morrison): ``Ji + (dz - Ji dr) dz' Ji / (dz' Ji dr)``."""
    Jdr = [dot(row, dr) for row in Ji]
    n = len(dz)
    dzJ = [total(dz[i] * Ji[i][j] for i in range(n)) for j in range(n)]
    den = dot(dz, Jdr)
    if den == 0.0 or not math.isfinite(den):
        return Ji
    u = [(a - b) / den for a, b in zip(dz, Jdr)]
    return [[Ji[i][j] + u[i] * dzJ[j] for j in range(n)] for i in range(n)]


def fd_column(gp: list[float], zp: list[float], g: list[float], r: list[float], dz: float,
              j: int) -> list[float]:  # fmt: skip
    """Column ``j`` of the finite-difference Jacobian of the loop residual ``G(z) - z``:
    ``((G(zp) - zp) - r) / dz`` for the step ``dz`` in unknown ``j``, where ``r`` is the
    residual at the base point and ``g`` its ``G``. Where ``G`` did not move at all (bit for
    bit: the loop's outputs do not depend on that unknown, as a co-simulation FMU's outputs
    at a communication point do not on its inputs), the column is exactly ``-e_j``."""
    if gp == g:
        return [-1.0 if i == j else 0.0 for i in range(len(g))]
    return [((a - zi) - b) / dz for a, zi, b in zip(gp, zp, r)]


def newton_point(Ji: list[list[float]], z: list[float], dz: list[float], g: list[float]) -> list:
    """The next iterate ``z + dz`` of the Newton step ``dz = -Ji r``; where ``Ji`` is exactly
    ``-I`` (``G`` does not move with ``z``: a loop that is not there) the step lands on ``G(z)``
    and ``G(z)`` itself is taken, bit for bit, not ``z + (G(z) - z)`` rounded: iterating a
    false loop then gives the values of the run without it."""
    n = len(z)
    if all(Ji[i][k] == (-1.0 if i == k else 0.0) for i in range(n) for k in range(n)):
        return list(g)
    return [zi + d for zi, d in zip(z, dz)]
