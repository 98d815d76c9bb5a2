"""Spatial algebra on plain floats (and traced symbols), for the URDF robot's dynamics.

Everything here is written for :mod:`cosim.engine.symbolic`: lists and tuples of floats, the
four arithmetic operations and the traceable ``sin``/``cos``; no numpy, no branch on a value.
The model's constants (axes, origins, masses) are Python floats, the state is floats or
symbols. :func:`mul`, :func:`add` and :func:`sub` drop a term whose *constant* factor is an
exact zero, so a joint about ``z`` or an identity origin costs only the operations its
non-zero entries need, in the interpreter and in the generated code alike (the same Python
runs in both, so both perform the same operations: bit-identical).

Conventions (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, ch. 2):

* a spatial motion vector is ``(w, v)``: angular velocity (rad/s) then the linear velocity
  (m/s) of the body point at the frame's origin; a spatial force is ``(n, f)``: moment (N m)
  about the origin, then force (N);
* a pose ``(R, p)`` is the child frame in parent coordinates: ``x_parent = R x_child + p``;
* a spatial inertia (or an articulated-body inertia) is the 6x6 symmetric matrix
  ``[[A, B], [B^T, C]]`` kept as the three 3x3 blocks ``(A, B, C)``; a rigid body of mass
  ``m`` with centre of mass ``c`` and rotational inertia ``I_c`` about it has ``C = m 1``,
  ``B = m [c]x`` and ``A = I_c - m [c]x [c]x`` (eq. 2.63).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from cosim.engine.symbolic import cos, sin

Vec3 = tuple[Any, Any, Any]
Mat3 = tuple[Vec3, Vec3, Vec3]
Motion = tuple[Vec3, Vec3]  # (angular, linear)
Force = tuple[Vec3, Vec3]  # (moment, force)
Inertia = tuple[Mat3, Mat3, Mat3]  # (A, B, C) of [[A, B], [B^T, C]]
Pose = tuple[Mat3, Vec3]  # (R, p): x_parent = R x_child + p


class StructuralZero(float):
    """The model's own zeros (an axis component, an inertia entry, the identity's off-diagonal
    terms): the only values the helpers below drop. A run-time value that happens to be 0.0
    (a joint at rest, q = -0.0) is a plain float and is computed like any other, so the
    interpreter performs exactly the operations of the traced code, where run-time values are
    symbols: the same bits (a signed zero, a NaN times 0) in every engine. Outside these
    helpers it is the float 0.0: plain arithmetic with it gives plain floats, and the tracer
    writes it as 0.0 (:meth:`cosim.compiled.program.Program.fmt` takes float subclasses)."""

    __slots__ = ()


ZERO = StructuralZero(0.0)
ZERO3: Vec3 = (ZERO, ZERO, ZERO)
IDENTITY: Mat3 = ((1.0, ZERO, ZERO), (ZERO, 1.0, ZERO), (ZERO, ZERO, 1.0))
ZERO33: Mat3 = (ZERO3, ZERO3, ZERO3)


def is_zero(x: Any) -> bool:
    """Whether ``x`` is a structural zero of the model (:class:`StructuralZero`)."""
    return x.__class__ is StructuralZero


def structural(x: Any) -> Any:
    """A model constant as the helpers keep it: exact zeros (of either sign) become
    :data:`ZERO`, tuples element by element; anything else unchanged. For values fixed when
    the model is built, never for run-time values."""
    if isinstance(x, tuple):
        return tuple(structural(e) for e in x)
    if x.__class__ in (float, int) and x == 0:
        return ZERO
    return x


def mul(a: Any, b: Any) -> Any:
    """``a * b``, or :data:`ZERO` where a factor is a structural zero."""
    if is_zero(a) or is_zero(b):
        return ZERO
    return a * b


def add(a: Any, b: Any) -> Any:
    """``a + b``, dropping a constant-0 term."""
    if is_zero(a):
        return b
    if is_zero(b):
        return a
    return a + b


def sub(a: Any, b: Any) -> Any:
    """``a - b``, dropping a constant-0 term."""
    if is_zero(b):
        return a
    if is_zero(a):
        return -b
    return a - b


def neg(a: Any) -> Any:
    return ZERO if is_zero(a) else -a


# -- 3-vectors and 3x3 matrices -----------------------------------------------------------------
def dot3(a: Sequence[Any], b: Sequence[Any]) -> Any:
    return add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))


def add3(a: Sequence[Any], b: Sequence[Any]) -> Vec3:
    return (add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2]))


def sub3(a: Sequence[Any], b: Sequence[Any]) -> Vec3:
    return (sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2]))


def scale3(s: Any, a: Sequence[Any]) -> Vec3:
    return (mul(s, a[0]), mul(s, a[1]), mul(s, a[2]))


def cross(a: Sequence[Any], b: Sequence[Any]) -> Vec3:
    """``a x b``."""
    return (
        sub(mul(a[1], b[2]), mul(a[2], b[1])),
        sub(mul(a[2], b[0]), mul(a[0], b[2])),
        sub(mul(a[0], b[1]), mul(a[1], b[0])),
    )


def matvec(M: Mat3, v: Sequence[Any]) -> Vec3:
    """``M v``."""
    return (dot3(M[0], v), dot3(M[1], v), dot3(M[2], v))


def tmatvec(M: Mat3, v: Sequence[Any]) -> Vec3:
    """``M^T v``."""
    return tuple(
        add(add(mul(M[0][j], v[0]), mul(M[1][j], v[1])), mul(M[2][j], v[2])) for j in range(3)
    )  # type: ignore[return-value]


def transpose(M: Mat3) -> Mat3:
    return tuple(tuple(M[i][j] for i in range(3)) for j in range(3))  # type: ignore[return-value]


def matmul(A: Mat3, B: Mat3) -> Mat3:
    """``A B``."""
    Bt = transpose(B)
    return tuple(tuple(dot3(A[i], Bt[j]) for j in range(3)) for i in range(3))  # type: ignore[return-value]


def matadd(A: Mat3, B: Mat3) -> Mat3:
    return tuple(tuple(add(A[i][j], B[i][j]) for j in range(3)) for i in range(3))  # type: ignore[return-value]


def congruence(R: Mat3, A: Mat3, symmetric: bool) -> Mat3:
    """``R A R^T``; with ``symmetric`` the upper triangle is computed and mirrored."""
    AR = tuple(tuple(dot3(A[i], R[j]) for j in range(3)) for i in range(3))  # (A R^T)_ij
    ARt = transpose(AR)  # type: ignore[arg-type]
    out = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i if symmetric else 0, 3):
            out[i][j] = dot3(R[i], ARt[j])  # sum_k R_ik (A R^T)_kj
            if symmetric:
                out[j][i] = out[i][j]
    return tuple(tuple(r) for r in out)  # type: ignore[return-value]


def cross_mat(p: Sequence[Any], M: Mat3) -> Mat3:
    """``[p]x M`` (column by column ``p x M[:, j]``)."""
    cols = [cross(p, (M[0][j], M[1][j], M[2][j])) for j in range(3)]
    return tuple(tuple(cols[j][i] for j in range(3)) for i in range(3))  # type: ignore[return-value]


def skew(p: Sequence[Any]) -> Mat3:
    """``[p]x``, the matrix of ``p x .``."""
    return ((0.0, neg(p[2]), p[1]), (p[2], 0.0, neg(p[0])), (neg(p[1]), p[0], 0.0))


# -- rotations ----------------------------------------------------------------------------------
def rpy_matrix(roll: float, pitch: float, yaw: float) -> Mat3:
    """URDF's ``rpy`` (rad): ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (fixed axes x, y, z)."""
    cr, sr = cos(roll), sin(roll)
    cp, sp = cos(pitch), sin(pitch)
    cy, sy = cos(yaw), sin(yaw)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def axis_rotation(axis: Sequence[float], c: Any, s: Any) -> Mat3:
    """Rotation by the angle with cosine ``c`` and sine ``s`` about the unit ``axis``
    (Rodrigues: ``R = c 1 + s [a]x + (1 - c) a a^T``). A coordinate axis (``+-x, y, z``) gives
    the exact sparse matrix (no ``c + (1 - c)`` on its diagonal)."""
    nz = [k for k in range(3) if axis[k] != 0.0]
    if len(nz) == 1:
        k = nz[0]
        sg = s if axis[k] > 0 else neg(s)
        i, j = (k + 1) % 3, (k + 2) % 3
        R = [[0.0] * 3 for _ in range(3)]
        R[k][k] = 1.0
        R[i][i] = c
        R[j][j] = c
        R[j][i] = sg
        R[i][j] = neg(sg)
        return tuple(tuple(r) for r in R)  # type: ignore[return-value]
    t = 1.0 - c
    a = axis
    S = skew(a)
    return tuple(
        tuple(
            add(add(c if i == j else 0.0, mul(s, S[i][j])), mul(t, a[i] * a[j])) for j in range(3)
        )
        for i in range(3)
    )  # type: ignore[return-value]


# -- spatial transforms by a pose (R, p) of the child in the parent -------------------------
def motion_to_child(pose: Pose, m: Motion) -> Motion:
    """Parent-coordinates motion in child coordinates: ``w' = R^T w``, ``v' = R^T (v - p x w)``."""
    R, p = pose
    w, v = m
    return (tmatvec(R, w), tmatvec(R, sub3(v, cross(p, w))))


def motion_to_parent(pose: Pose, m: Motion) -> Motion:
    """Child-coordinates motion in parent coordinates: ``w = R w'``, ``v = R v' + p x w``."""
    R, p = pose
    w = matvec(R, m[0])
    return (w, add3(matvec(R, m[1]), cross(p, w)))


def force_to_parent(pose: Pose, f: Force) -> Force:
    """Child-coordinates force in parent coordinates (``X^T f``): ``f = R f'``,
    ``n = R n' + p x f``."""
    R, p = pose
    ff = matvec(R, f[1])
    return (add3(matvec(R, f[0]), cross(p, ff)), ff)


def inertia_to_parent(pose: Pose, I: Inertia) -> Inertia:
    """``X^T I X``: a (articulated) inertia in child coordinates in parent coordinates.
    Rotated (``R A R^T`` per block), then shifted by ``p`` (Featherstone eq. 2.66, in blocks):
    ``C' = C``, ``B' = B + [p]x C``, ``A' = A + K + K^T - [p]x C [p]x`` with
    ``K = [p]x B^T``."""
    R, p = pose
    A = congruence(R, I[0], True)
    B = congruence(R, I[1], False)
    C = congruence(R, I[2], True)
    if all(is_zero(e) for e in p):
        return (A, B, C)
    K = cross_mat(p, transpose(B))
    PC = cross_mat(p, C)  # [p]x C
    PCP = transpose(cross_mat(p, transpose(PC)))  # ([p]x ([p]x C)^T)^T = [p]x C [p]x^T
    A2 = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            A2[i][j] = A2[j][i] = add(add(add(A[i][j], K[i][j]), K[j][i]), PCP[i][j])
    return (tuple(tuple(r) for r in A2), matadd(B, PC), C)  # type: ignore[return-value]


def inertia_times(I: Inertia, m: Motion) -> Force:
    """``I m``: ``n = A w + B v``, ``f = B^T w + C v``."""
    A, B, C = I
    w, v = m
    return (add3(matvec(A, w), matvec(B, v)), add3(tmatvec(B, w), matvec(C, v)))


def cross_motion(a: Motion, b: Motion) -> Motion:
    """``a x b`` of motions: ``(w x w_b, w x v_b + v x w_b)`` (eq. 2.31)."""
    w, v = a
    return (cross(w, b[0]), add3(cross(w, b[1]), cross(v, b[0])))


def cross_force(a: Motion, f: Force) -> Force:
    """``a x* f``: ``(w x n + v x f, w x f)`` (eq. 2.32)."""
    w, v = a
    return (add3(cross(w, f[0]), cross(v, f[1])), cross(w, f[1]))


def add_motion(a: Motion, b: Motion) -> Motion:
    return (add3(a[0], b[0]), add3(a[1], b[1]))


def add_force(a: Force, b: Force) -> Force:
    return (add3(a[0], b[0]), add3(a[1], b[1]))


def add_inertia(a: Inertia, b: Inertia) -> Inertia:
    return (matadd(a[0], b[0]), matadd(a[1], b[1]), matadd(a[2], b[2]))


def compose(a: Pose, b: Pose) -> Pose:
    """The pose ``a b`` (``b`` given in ``a``'s child frame)."""
    Ra, pa = a
    Rb, pb = b
    return (matmul(Ra, Rb), add3(matvec(Ra, pb), pa))


def rigid_inertia(mass: float, com: Sequence[float], I_c: Mat3) -> Inertia:
    """Spatial inertia about the frame's origin of a body of ``mass`` (kg), centre of mass
    ``com`` (m) and rotational inertia ``I_c`` (kg m^2) about the centre of mass, all in the
    frame's coordinates: ``A = I_c - m [c]x [c]x``, ``B = m [c]x``, ``C = m 1`` (eq. 2.63)."""
    cx = skew(com)
    cxcx = matmul(cx, cx)
    A = tuple(tuple(I_c[i][j] - mass * cxcx[i][j] for j in range(3)) for i in range(3))
    B = tuple(tuple(mass * cx[i][j] for j in range(3)) for i in range(3))
    C = tuple(tuple(mass if i == j else 0.0 for j in range(3)) for i in range(3))
    return (A, B, C)  # type: ignore[return-value]
