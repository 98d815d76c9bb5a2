"""The Slotine-Li joint-torque regressor of a serial (or tree) URDF arm, in traceable maths.

For a fixed-base robot with ``n`` moving joints (:class:`~blocks.urdf.model.RobotModel`)::

    Y(q, qd, qd_r, qdd_r) theta = M(q) qdd_r + C(q, qd) qd_r + g(q)          (Slotine-Li 1987)

exactly, with ``Y`` of size ``n x 10 n`` and ``theta`` the 10 inertial parameters per body, in
body order, each about the *body frame's origin* and in *body-frame axes* (the frame the joint
moves; links merged by fixed joints included, :mod:`blocks.urdf.model`)::

    theta_i = (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz)

(kg, kg m, kg m^2; ``c`` the centre of mass, ``I = I_c - m [c]x [c]x`` the rotational inertia
about the origin; pinocchio's ``toDynamicParameters`` orders the last six ``xx, xy, yy, xz, yz,
zz``). ``C`` is the Christoffel-symbol Coriolis matrix, so ``Mdot - 2 C`` is skew-symmetric
(the property the adaptive laws' Lyapunov proofs use) and ``C(q, x) y = C(q, y) x``.

How (a Newton-Euler pass with two velocities; Featherstone's spatial notation, body frames)::

    v_i   = X_i v_p   + S_i qd_i                                 velocity
    vr_i  = X_i vr_p  + S_i qd_r,i                               reference velocity
    ar_i  = X_i ar_p  + S_i qdd_r,i + v_i x (S_i qd_r,i)         reference acceleration
    f_i   = I_i (ar_i - 1/2 v_i x vr_i)
            + 1/2 [v_i x* (I_i vr_i) + vr_i x* (I_i v_i)]        form "christoffel"
    f_i   = I_i ar_i + v_i x* (I_i vr_i)                         form "niemeyer_slotine"
    tau_j = S_j^T sum_{i in subtree(j)} X_{j<-i}^* f_i

with ``v_0 = vr_0 = 0`` and ``ar_0 = (0, -g)`` (gravity as a base acceleration). The
"christoffel" form is the passivity-based body Coriolis factorization of Garofalo, Ott and
Albu-Schaeffer (ICRA 2013; also Wang, Xie, "Passivity based adaptive Jacobian tracking", 2009):
per body ``C_b(v) w = 1/2 [v x* I w + w x* I v - I (v x w)]``, and with the ``v x S qd_r`` of the
acceleration pass the joint-space ``C`` it implies is Christoffel's (symmetric in ``qd``,
``qd_r``, ``Mdot - 2C`` skew). "niemeyer_slotine" (Niemeyer, Slotine, 1991) has the same
``C qd`` and ``Mdot - 2C`` skew as well, but its ``C`` is not Christoffel's: the alternative,
as a parameter (docs/paper-notes.md). With ``qd_r = qd``, ``qdd_r = qdd`` both give the
inverse dynamics ``M qdd + C qd + g``.

``f_i`` is linear in ``theta_i``: ``f_i = A_i theta_i`` (``A_i`` 6 x 10), so ``Y``'s block
``(j, i) = S_j^T X_{j<-i}^* A_i`` for ``j`` an ancestor of ``i`` (or ``i`` itself), 0 otherwise,
and ``Y^T s`` is a forward pass: block ``i = A_i^T w_i`` with ``w_i = X_i w_p + S_i s_i``.

The joint maps (``X_i``, ``S_i``) are :mod:`blocks.urdf.dynamics`'s. Joint damping and
friction are not in ``theta``: the regressor is the rigid-body part.
Everything runs on floats or on :mod:`cosim.engine.symbolic` symbols (the compiled engine
makes C of it); the model's constants are Python floats, so exact zeros drop out.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from blocks.urdf.dynamics import joint_force, joint_motion, joint_pose
from blocks.urdf.model import Body, RobotModel
from blocks.urdf.spatial import (
    ZERO3,
    Force,
    Motion,
    Pose,
    add,
    add3,
    add_force,
    add_motion,
    cross,
    cross_force,
    cross_motion,
    dot3,
    force_to_parent,
    motion_to_child,
    mul,
    scale3,
    sub3,
)

PER_BODY = 10
PARAMETER_NAMES = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_xz", "I_yy", "I_yz", "I_zz")
FORMS = ("christoffel", "niemeyer_slotine")
GRAVITY = (0.0, 0.0, -9.81)  # m/s^2, in the root link's frame


def body_parameters(body: Body) -> list[float]:
    """``theta_i`` (10 numbers, the module's order) of one body from its spatial inertia
    ``[[A, B], [B^T, C]]``: ``m = C_11``, ``m c`` from ``B = m [c]x``, ``I = A``."""
    A, B, C = body.inertia
    return [
        C[0][0],
        B[2][1],  # m c_x
        B[0][2],  # m c_y
        B[1][0],  # m c_z
        A[0][0],
        A[0][1],
        A[0][2],
        A[1][1],
        A[1][2],
        A[2][2],
    ]


def model_parameters(model: RobotModel) -> list[float]:
    """``theta`` (10 n numbers) of the whole robot, body by body."""
    return [x for b in model.bodies for x in body_parameters(b)]


def parameter_labels(model: RobotModel) -> list[str]:
    """``link.m``, ``link.mc_x``, ... one per entry of ``theta``."""
    return [f"{b.link}.{name}" for b in model.bodies for name in PARAMETER_NAMES]


# -- one body -----------------------------------------------------------------------------------
def inertia_apply(theta: Sequence[Any], m: Motion) -> Force:
    """``I(theta) m`` for the 10 parameters ``theta`` of one body (linear in ``theta``)::

    n = I w + h x v,   f = m v - h x w,   h = m c
    """
    mass, h = theta[0], (theta[1], theta[2], theta[3])
    xx, xy, xz, yy, yz, zz = theta[4:10]
    w, v = m
    Iw = (
        add(add(mul(xx, w[0]), mul(xy, w[1])), mul(xz, w[2])),
        add(add(mul(xy, w[0]), mul(yy, w[1])), mul(yz, w[2])),
        add(add(mul(xz, w[0]), mul(yz, w[1])), mul(zz, w[2])),
    )
    return (add3(Iw, cross(h, v)), sub3(scale3(mass, v), cross(h, w)))


UNIT = tuple(tuple(1.0 if j == k else 0.0 for j in range(PER_BODY)) for k in range(PER_BODY))


def body_force(theta: Sequence[Any], v: Motion, vr: Motion, ar: Motion, form: str) -> Force:
    """``f_i`` of the module docstring for parameters ``theta`` (one body)."""
    if form == "christoffel":
        u = add_motion(ar, _scale_motion(-0.5, cross_motion(v, vr)))  # ar - 1/2 v x vr
        f = inertia_apply(theta, u)
        g = add_force(
            cross_force(v, inertia_apply(theta, vr)), cross_force(vr, inertia_apply(theta, v))
        )
        return add_force(f, _scale_force(0.5, g))
    if form == "niemeyer_slotine":
        return add_force(inertia_apply(theta, ar), cross_force(v, inertia_apply(theta, vr)))
    raise ValueError(f"regressor form must be one of {FORMS}, got {form!r}")


def _scale_motion(s: float, m: Motion) -> Motion:
    return (scale3(s, m[0]), scale3(s, m[1]))


def _scale_force(s: float, f: Force) -> Force:
    return (scale3(s, f[0]), scale3(s, f[1]))


def spatial_dot(f: Force, m: Motion) -> Any:
    """``f . m`` (power, W): ``n . w + f . v``."""
    return add(dot3(f[0], m[0]), dot3(f[1], m[1]))


# -- passes -------------------------------------------------------------------------------------
def reference_pass(
    model: RobotModel,
    q: Sequence[Any],
    qd: Sequence[Any],
    qd_r: Sequence[Any],
    qdd_r: Sequence[Any],
    gravity: Sequence[float] = GRAVITY,
) -> tuple[list[Pose], list[Motion], list[Motion], list[Motion]]:
    """Poses ``X_i`` (body in parent), ``v_i``, ``vr_i``, ``ar_i`` of the forward pass."""
    a0: Motion = (ZERO3, tuple(-g for g in gravity))  # ar_0 = -g: gravity as base acceleration
    zero: Motion = (ZERO3, ZERO3)
    poses, v, vr, ar = [], [], [], []
    for i, b in enumerate(model.bodies):
        X = joint_pose(b, q[i])
        vp, vrp, arp = (
            (zero, zero, a0) if b.parent < 0 else (v[b.parent], vr[b.parent], ar[b.parent])
        )
        Sqd_r = joint_motion(b, qd_r[i])
        vi = add_motion(motion_to_child(X, vp), joint_motion(b, qd[i]))  # v_i
        vri = add_motion(motion_to_child(X, vrp), Sqd_r)  # vr_i
        ari = add_motion(  # ar_i = X ar_p + S qdd_r + v_i x S qd_r
            add_motion(motion_to_child(X, arp), joint_motion(b, qdd_r[i])), cross_motion(vi, Sqd_r)
        )
        poses.append(X)
        v.append(vi)
        vr.append(vri)
        ar.append(ari)
    return poses, v, vr, ar


def regressor_times(
    model: RobotModel,
    q: Sequence[Any],
    qd: Sequence[Any],
    qd_r: Sequence[Any],
    qdd_r: Sequence[Any],
    theta: Sequence[Any],
    gravity: Sequence[float] = GRAVITY,
    form: str = "christoffel",
) -> list[Any]:
    """``Y(q, qd, qd_r, qdd_r) theta`` (N m or N per joint), by the Newton-Euler pass (no
    ``Y`` built): ``M qdd_r + C qd_r + g`` for the parameters ``theta`` (10 n)."""
    poses, v, vr, ar = reference_pass(model, q, qd, qd_r, qdd_r, gravity)
    n = model.n
    f = [
        body_force(theta[PER_BODY * i : PER_BODY * (i + 1)], v[i], vr[i], ar[i], form)
        for i in range(n)
    ]
    tau: list[Any] = [0.0] * n
    for i in reversed(range(n)):  # leaves first: a body's subtree is summed before it moves up
        b = model.bodies[i]
        tau[i] = joint_force(b, f[i])  # tau_i = S_i^T f_i
        if b.parent >= 0:
            f[b.parent] = add_force(f[b.parent], force_to_parent(poses[i], f[i]))
    return tau


def _columns(model, poses, v, vr, ar, form) -> list[list[Force]]:
    """``A_i`` per body: its 10 columns, the body force of each unit parameter."""
    return [
        [body_force(UNIT[k], v[i], vr[i], ar[i], form) for k in range(PER_BODY)]
        for i in range(model.n)
    ]


def regressor_transpose_times(
    model: RobotModel,
    q: Sequence[Any],
    qd: Sequence[Any],
    qd_r: Sequence[Any],
    qdd_r: Sequence[Any],
    s: Sequence[Any],
    gravity: Sequence[float] = GRAVITY,
    form: str = "christoffel",
) -> list[Any]:
    """``Y(q, qd, qd_r, qdd_r)^T s`` (10 n numbers) for a joint vector ``s``: block ``i`` is
    ``A_i^T w_i`` with ``w_i = X_i w_p + S_i s_i`` (``Y``'s block (j, i) is
    ``S_j^T X_{j<-i}^* A_i``, and ``(X^*)^T = X^{-1}`` moves ``S_j s_j`` down to body ``i``)."""
    poses, v, vr, ar = reference_pass(model, q, qd, qd_r, qdd_r, gravity)
    A = _columns(model, poses, v, vr, ar, form)
    out: list[Any] = []
    w: list[Motion] = []
    for i, b in enumerate(model.bodies):
        wp: Motion = (ZERO3, ZERO3) if b.parent < 0 else w[b.parent]
        wi = add_motion(motion_to_child(poses[i], wp), joint_motion(b, s[i]))
        w.append(wi)
        out.extend(spatial_dot(col, wi) for col in A[i])
    return out


def regressor(
    model: RobotModel,
    q: Sequence[Any],
    qd: Sequence[Any],
    qd_r: Sequence[Any],
    qdd_r: Sequence[Any],
    gravity: Sequence[float] = GRAVITY,
    form: str = "christoffel",
) -> list[list[Any]]:
    """The ``n x 10 n`` matrix ``Y(q, qd, qd_r, qdd_r)`` (rows: joints; columns: ``theta``)."""
    poses, v, vr, ar = reference_pass(model, q, qd, qd_r, qdd_r, gravity)
    A = _columns(model, poses, v, vr, ar, form)
    n = model.n
    Y: list[list[Any]] = [[0.0] * (PER_BODY * n) for _ in range(n)]
    for i in range(n):
        cols = list(A[i])
        j = i
        while j >= 0:  # up the chain from body i to the root
            bj = model.bodies[j]
            for k, col in enumerate(cols):
                Y[j][PER_BODY * i + k] = joint_force(bj, col)  # S_j^T X_{j<-i}^* A_i
            if bj.parent >= 0:
                cols = [force_to_parent(poses[j], col) for col in cols]
            j = bj.parent
    return Y
