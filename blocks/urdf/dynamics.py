"""Rigid-body dynamics of a :class:`~blocks.urdf.model.RobotModel`, in traceable maths.

For ``n`` joints, joint positions ``q`` (rad or m), velocities ``qd`` and accelerations
``qdd``, the equations of motion are::

    M(q) qdd + C(q, qd) qd + g(q) = tau                                   (N m or N)

* :func:`rnea` gives the left side (inverse dynamics, recursive Newton-Euler, Featherstone
  2008, Table 5.1);
* :func:`rnea_reference` gives ``M(q) qdd_r + C(q, qd) qd_r + g(q)`` with a reference
  velocity ``qd_r`` (the Slotine-Li form, eq. 10 of the paper for n joints) for the one ``C``
  with ``Mdot - 2 C`` skew-symmetric whose entries are the Christoffel symbols of ``M``
  (Echeandia and Wensing 2021, "Numerical methods to compute the Coriolis matrix and
  Christoffel symbols for rigid-body systems": the body force
  ``I a_r + 1/2 (v x* I v_r + v_r x* I v - I (v x v_r))``); with ``qd_r = qd`` it is
  :func:`rnea`. It is linear in every body's 10 inertial parameters, so the joint-torque
  regressor ``Y(q, qd, qd_r, qdd_r)`` is its derivative with respect to them;
* :func:`mass_matrix`: ``M(q)`` (composite rigid bodies, Table 6.2);
* :func:`aba`: the forward dynamics ``qdd = M^-1 (tau - C qd - g)`` in O(n)
  (articulated bodies, Table 7.1);
* :func:`gravity_torque`: ``g(q)``; :func:`coriolis_matrix`: ``C(q, qd)`` column by column.

``gravity`` is the acceleration of gravity in the root link's frame (m/s^2, default
``(0, 0, -9.81)``); the base is accelerated by ``-gravity`` instead (Featherstone 5.3).
Everything is floats in lists (or traced symbols, for the compiled engine): no numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from blocks.urdf.model import Body, RobotModel
from blocks.urdf.spatial import (
    IDENTITY,
    ZERO3,
    Force,
    Motion,
    Pose,
    add,
    add3,
    add_force,
    add_inertia,
    add_motion,
    axis_rotation,
    cross_force,
    cross_motion,
    dot3,
    force_to_parent,
    inertia_times,
    inertia_to_parent,
    matmul,
    matvec,
    motion_to_child,
    mul,
    scale3,
    sub,
    sub3,
)
from cosim.engine.symbolic import cos, sin

GRAVITY = (0.0, 0.0, -9.81)
ZERO_MOTION: Motion = (ZERO3, ZERO3)


def joint_pose(body: Body, qi: Any) -> Pose:
    """Pose of the body's frame in its parent body's frame at joint position ``qi``:
    the joint origin, then the rotation ``Rot(axis, qi)`` (revolute) or the translation
    ``axis qi`` (prismatic)."""
    R_o, p_o = body.origin
    if body.kind == "revolute":
        Rj = axis_rotation(body.axis, cos(qi), sin(qi))
        return (Rj if R_o == IDENTITY else matmul(R_o, Rj), p_o)
    return (R_o, add3(p_o, matvec(R_o, scale3(qi, body.axis))))


def joint_motion(body: Body, s: Any) -> Motion:
    """``S_i s``: the body's motion for joint rate ``s`` (``S = (axis, 0)`` revolute,
    ``(0, axis)`` prismatic, in the body's coordinates)."""
    a = scale3(s, body.axis)
    return (a, ZERO3) if body.kind == "revolute" else (ZERO3, a)


def joint_force(body: Body, f: Force) -> Any:
    """``S_i^T f``: the joint torque (N m) or force (N) that transmits the body force ``f``."""
    return dot3(body.axis, f[0] if body.kind == "revolute" else f[1])


def poses(model: RobotModel, q: Sequence[Any]) -> list[Pose]:
    """:func:`joint_pose` of every body."""
    return [joint_pose(b, q[i]) for i, b in enumerate(model.bodies)]


def _base_acceleration(gravity: Sequence[Any]) -> Motion:
    return (ZERO3, (-gravity[0], -gravity[1], -gravity[2]))  # a_0 = -a_g (Table 5.1)


def rnea(
    model: RobotModel,
    q: Sequence[Any],
    qd: Sequence[Any],
    qdd: Sequence[Any],
    gravity: Sequence[Any] = GRAVITY,
) -> list[Any]:
    """Inverse dynamics ``tau = M(q) qdd + C(q, qd) qd + g(q)`` (N m or N per joint)."""
    return rnea_reference(model, q, qd, qd, qdd, gravity)


def rnea_reference(
    model: RobotModel,
    q: Sequence[Any],
    qd: Sequence[Any],
    qd_r: Sequence[Any],
    qdd_r: Sequence[Any],
    gravity: Sequence[Any] = GRAVITY,
) -> list[Any]:
    """``M(q) qdd_r + C(q, qd) qd_r + g(q)`` with the Christoffel ``C`` (``Mdot - 2C`` skew).

    Forward: ``v_i = X_i v_p + S_i qd_i``, ``v_r,i = X_i v_r,p + S_i qd_r,i``,
    ``a_r,i = X_i a_r,p + S_i qdd_r,i + v_i x S_i qd_r,i``; body force
    ``f_i = I_i a_r,i + 1/2 (v_i x* I_i v_r,i + v_r,i x* I_i v_i - I_i (v_i x v_r,i))``;
    backward: ``tau_i = S_i^T f_i``, ``f_p += X_i^T f_i``. With ``qd_r is qd`` the force is
    the Newton-Euler ``I a + v x* I v`` (one product fewer)."""
    same = qd_r is qd
    bodies = model.bodies
    X = poses(model, q)
    a0 = _base_acceleration(gravity)
    v: list[Motion] = []
    vr: list[Motion] = []
    a_r: list[Motion] = []
    f: list[Force] = []
    for i, b in enumerate(bodies):
        k = b.parent
        vp, vrp, ap = (v[k], vr[k], a_r[k]) if k >= 0 else (ZERO_MOTION, ZERO_MOTION, a0)
        vi = add_motion(motion_to_child(X[i], vp), joint_motion(b, qd[i]))
        vri = vi if same else add_motion(motion_to_child(X[i], vrp), joint_motion(b, qd_r[i]))
        ari = add_motion(
            add_motion(motion_to_child(X[i], ap), joint_motion(b, qdd_r[i])),
            cross_motion(vi, joint_motion(b, qd_r[i])),
        )
        v.append(vi)
        vr.append(vri)
        a_r.append(ari)
        Iv = inertia_times(b.inertia, vi)
        if same:
            fi = add_force(inertia_times(b.inertia, ari), cross_force(vi, Iv))
        else:
            Ivr = inertia_times(b.inertia, vri)
            Ivv = inertia_times(b.inertia, cross_motion(vi, vri))
            half = add_force(cross_force(vi, Ivr), cross_force(vri, Iv))
            half = ((sub3(half[0], Ivv[0])), sub3(half[1], Ivv[1]))
            fi = add_force(
                inertia_times(b.inertia, ari), (scale3(0.5, half[0]), scale3(0.5, half[1]))
            )
        f.append(fi)
    tau: list[Any] = [0.0] * len(bodies)
    for i in range(len(bodies) - 1, -1, -1):
        b = bodies[i]
        tau[i] = joint_force(b, f[i])
        if b.parent >= 0:
            f[b.parent] = add_force(f[b.parent], force_to_parent(X[i], f[i]))
    return tau


def gravity_torque(
    model: RobotModel, q: Sequence[Any], gravity: Sequence[Any] = GRAVITY
) -> list[Any]:
    """``g(q)``: the joint torques that hold the robot still against gravity."""
    zero = [0.0] * model.n
    return rnea(model, q, zero, zero, gravity)


def coriolis_matrix(model: RobotModel, q: Sequence[Any], qd: Sequence[Any]) -> list[list[Any]]:
    """``C(q, qd)`` (rows), the Christoffel one of :func:`rnea_reference`, column ``j`` from
    ``qd_r = e_j`` without gravity and inertial terms."""
    n = model.n
    zero = [0.0] * n
    cols = []
    for j in range(n):
        e = [1.0 if k == j else 0.0 for k in range(n)]
        cols.append(rnea_reference(model, q, qd, e, zero, (0.0, 0.0, 0.0)))
    return [[cols[j][i] for j in range(n)] for i in range(n)]


def mass_matrix(model: RobotModel, q: Sequence[Any]) -> list[list[Any]]:
    """``M(q)`` (kg m^2, kg, ...) by composite rigid bodies: ``I^c_p += X_i^T I^c_i X_i``
    from the leaves, ``F = I^c_i S_i``, ``M_ii = S_i^T F``, then ``F`` carried to each ancestor
    ``j``: ``M_ij = M_ji = S_j^T F`` (Featherstone Table 6.2)."""
    bodies = model.bodies
    n = len(bodies)
    X = poses(model, q)
    Ic = [b.inertia for b in bodies]
    for i in range(n - 1, -1, -1):
        k = bodies[i].parent
        if k >= 0:
            Ic[k] = add_inertia(Ic[k], inertia_to_parent(X[i], Ic[i]))
    M: list[list[Any]] = [[0.0] * n for _ in range(n)]
    for i, b in enumerate(bodies):
        F = inertia_times(Ic[i], joint_motion(b, 1.0))
        M[i][i] = joint_force(b, F)
        j = i
        while bodies[j].parent >= 0:
            F = force_to_parent(X[j], F)
            j = bodies[j].parent
            M[i][j] = M[j][i] = joint_force(bodies[j], F)
    return M


def aba(
    model: RobotModel,
    q: Sequence[Any],
    qd: Sequence[Any],
    tau: Sequence[Any],
    gravity: Sequence[Any] = GRAVITY,
) -> list[Any]:
    """Forward dynamics ``qdd = M(q)^-1 (tau - C(q, qd) qd - g(q))`` (rad/s^2 or m/s^2) by
    articulated bodies (Featherstone Table 7.1):

    1. ``v_i = X_i v_p + S_i qd_i``, ``c_i = v_i x S_i qd_i``, ``I^A_i = I_i``,
       ``p^A_i = v_i x* I_i v_i``;
    2. from the leaves: ``U_i = I^A_i S_i``, ``D_i = S_i^T U_i``, ``u_i = tau_i - S_i^T p^A_i``,
       ``I^a = I^A_i - U_i U_i^T / D_i``, ``p^a = p^A_i + I^a c_i + U_i u_i / D_i``,
       ``I^A_p += X_i^T I^a X_i``, ``p^A_p += X_i^T p^a``;
    3. from the root (``a_0 = -gravity``): ``a'_i = X_i a_p + c_i``,
       ``qdd_i = (u_i - U_i^T a'_i) / D_i``, ``a_i = a'_i + S_i qdd_i``.
    """
    bodies = model.bodies
    n = len(bodies)
    X = poses(model, q)
    v: list[Motion] = []
    c: list[Motion] = []
    IA = []
    pA: list[Force] = []
    for i, b in enumerate(bodies):
        k = b.parent
        vJ = joint_motion(b, qd[i])
        vi = add_motion(motion_to_child(X[i], v[k]), vJ) if k >= 0 else vJ
        v.append(vi)
        c.append(cross_motion(vi, vJ) if k >= 0 else ZERO_MOTION)  # v_0 = 0: c_i = 0
        IA.append(b.inertia)
        pA.append(cross_force(vi, inertia_times(b.inertia, vi)))
    U: list[Force] = [ZERO_MOTION] * n
    Dinv: list[Any] = [0.0] * n
    u: list[Any] = [0.0] * n
    for i in range(n - 1, -1, -1):
        b = bodies[i]
        Ui = inertia_times(IA[i], joint_motion(b, 1.0))
        Di = joint_force(b, Ui)
        Dinv[i] = 1.0 / Di
        U[i] = Ui
        u[i] = sub(tau[i], joint_force(b, pA[i]))
        k = b.parent
        if k < 0:
            continue
        Uw, Uv = Ui
        Ud = (scale3(Dinv[i], Uw), scale3(Dinv[i], Uv))  # U / D
        A, B, C = IA[i]
        Ia = (
            _minus_outer(A, Ud[0], Uw, True),
            _minus_outer(B, Ud[0], Uv, False),
            _minus_outer(C, Ud[1], Uv, True),
        )
        ui_D = mul(u[i], Dinv[i])
        pa = add_force(
            add_force(pA[i], inertia_times(Ia, c[i])), (scale3(ui_D, Uw), scale3(ui_D, Uv))
        )
        IA[k] = add_inertia(IA[k], inertia_to_parent(X[i], Ia))
        pA[k] = add_force(pA[k], force_to_parent(X[i], pa))
    a0 = _base_acceleration(gravity)
    a: list[Motion] = []
    qdd: list[Any] = [0.0] * n
    for i, b in enumerate(bodies):
        k = b.parent
        ap = motion_to_child(X[i], a[k] if k >= 0 else a0)
        ap = add_motion(ap, c[i])
        Uw, Uv = U[i]
        qdd[i] = mul(sub(u[i], add(dot3(Uw, ap[0]), dot3(Uv, ap[1]))), Dinv[i])
        a.append(add_motion(ap, joint_motion(b, qdd[i])))
    return qdd


def _minus_outer(M, x, y, symmetric: bool):
    """``M - x y^T`` (upper triangle mirrored if ``symmetric``)."""
    out = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i if symmetric else 0, 3):
            out[i][j] = sub(M[i][j], mul(x[i], y[j]))
            if symmetric:
                out[j][i] = out[i][j]
    return tuple(tuple(r) for r in out)
