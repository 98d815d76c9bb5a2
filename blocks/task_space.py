"""Task-space (Cartesian) teleoperation: master and slave with different kinematics coupled
through their end-effectors (Siciliano et al., *Robotics*, 2009, ch. 3, 8; Hokayem, Spong,
"Bilateral teleoperation: an historical survey", 2006, Sec. 5).

* ``task_kinematics``: a URDF link's world position ``x`` (m), its displacement
  ``dx = x(q) - x(q0)`` from a reference posture, velocity ``xd = J qd`` (m/s), orientation
  ``R`` (row-major 3x3) and the position Jacobian ``J`` (3 x n, row-major) (forward kinematics
  and Jacobian as :mod:`blocks.urdf.kinematics`'s, in dense arithmetic: :func:`kinematics`);
* ``jacobian_transpose``: ``tau = J^T f`` (N m), the joint torques of a Cartesian force ``f``
  (N) at the end-effector: the power balance ``tau . qd = f . (J qd)``;
* ``null_space_damping``: ``tau_null = (I - J^T J^{+T}) (tau_0 - D qd)`` with
  ``J^+ = J^T (J J^T)^{-1}`` (the 3x3 inverse by its adjugate), a redundant arm's damping (and
  posture torque ``tau_0``) that exerts no force at the end-effector: ``J^{+T} tau_null = 0``,
  equivalently ``J tau_null = 0`` (``consistency: static``, the torque-space projector); or,
  ``consistency: dynamic``, ``J^+`` weighted by ``M(q)^-1`` (Khatib 1987), no end-effector
  acceleration: ``J M^-1 tau_null = 0`` (docs/paper-notes.md);
* ``cartesian_coupling``: position and force scaling with a Cartesian PD between the two
  end-effectors: ``x_d = alpha dx_m``, ``f_s = K_p (x_d - dx_s) + K_d (alpha xd_m - xd_s)``
  on the slave and ``f_m = -beta f_s`` reflected to the master.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from blocks.urdf.dynamics import mass_matrix
from blocks.urdf.parse import UrdfError
from cosim.engine.block import Param, Params, Port, StaticBlock
from cosim.engine.registry import register
from cosim.engine.symbolic import cos, dot, sin


def load(p: Params, base_dir: str, need_link: bool = True):
    """The URDF model the ``urdf`` parameter names (as ``urdf_robot``'s), or a problem."""
    from blocks.urdf.model import load_model
    from blocks.urdf_robot import resolve_urdf

    try:
        model = load_model(resolve_urdf(p.urdf, base_dir))
    except UrdfError as e:
        return None, [f"parameter 'urdf': {e}"]
    if need_link and p.link not in model.frames:
        return None, [
            f"parameter 'link': no link '{p.link}' in {model.path}; links: "
            + ", ".join(model.frames)
        ]
    return model, []


def inverse3(A: Sequence[Sequence[Any]]) -> list[list[Any]]:
    """``A^-1`` of a 3x3 matrix by the adjugate over the determinant (Cramer)."""
    (a, b, c), (d, e, f), (g, h, i) = A
    co = [
        [e * i - f * h, c * h - b * i, b * f - c * e],
        [f * g - d * i, a * i - c * g, c * d - a * f],
        [d * h - e * g, b * g - a * h, a * e - b * d],
    ]  # adj(A)
    det = a * co[0][0] + b * co[1][0] + c * co[2][0]
    return [[x / det for x in row] for row in co]


def rows(J_flat: Sequence[Any], n: int) -> list[Sequence[Any]]:
    """A row-major 3 x n matrix from its ``3 n`` entries."""
    return [J_flat[r * n : (r + 1) * n] for r in range(3)]


def transpose_times(J: Sequence[Sequence[Any]], f: Sequence[Any]) -> list[Any]:
    """``J^T f`` for the 3 rows ``J`` and a 3-vector ``f``."""
    return [J[0][j] * f[0] + J[1][j] * f[1] + J[2][j] * f[2] for j in range(len(J[0]))]


def plus_diagonal(A: Sequence[Sequence[Any]], mu2: Any) -> list[list[Any]]:
    """``A + mu^2 I`` (3x3)."""
    return [[A[r][c] + mu2 if r == c else A[r][c] for c in range(3)] for r in range(3)]


def null_space_torque(J: Sequence[Sequence[Any]], tau0: Sequence[Any], mu2: Any = 0.0) -> list[Any]:
    """``(I - J^T J^{+T}) tau0 = tau0 - J^T (J J^T + mu^2 I)^{-1} J tau0`` (``mu = 0``: the
    pseudo-inverse; ``mu > 0``: damped least squares, finite at a singular ``J``)."""
    JJt = plus_diagonal([[dot(J[r], J[c]) for c in range(3)] for r in range(3)], mu2)
    Jt0 = [dot(J[r], tau0) for r in range(3)]  # J tau0
    lam = [dot(row, Jt0) for row in inverse3(JJt)]  # (J J^T)^-1 J tau0
    return [t - m for t, m in zip(tau0, transpose_times(J, lam))]


@register("task_kinematics")
class TaskKinematics(StaticBlock):
    """Forward kinematics and position Jacobian of the URDF link ``link`` (its frame's origin,
    world coordinates of the root link). ``x``, ``dx``, ``R``, ``J`` depend on ``q``; ``xd``
    on ``q`` and ``qd``."""

    params = (
        Param("urdf", "robots/paper_2dof.urdf", "URDF file, as urdf_robot's", "str"),
        Param("link", "link2", "the end-effector: a link of the URDF", "str"),
        Param("q0", [], "reference posture for dx (rad, m; empty: all zero)", "vector"),
    )

    def configure(self, name, p, base_dir):
        model, problems = load(p, base_dir)
        if problems:
            return problems
        n = model.n
        if p.q0 and len(p.q0) not in (1, n):
            return [f"parameter 'q0': expected 1 or {n} numbers, got {len(p.q0)}"]
        self.model = self.info = model
        self.inputs = (
            Port("q", n, "joint positions (rad, m)"),
            Port("qd", n, "joint velocities (rad/s, m/s)", default=0.0),
        )
        self.outputs = (
            Port("x", 3, "end-effector position (m)", feedthrough=("q",)),
            Port("dx", 3, "x(q) - x(q0) (m)", feedthrough=("q",)),
            Port("xd", 3, "end-effector velocity J qd (m/s)", feedthrough=("q", "qd")),
            Port("R", 9, "end-effector orientation, row-major", feedthrough=("q",)),
            Port("J", 3 * n, "position Jacobian (3 x n, row-major, m/rad)", feedthrough=("q",)),
        )
        q0 = tuple(p.q0) * n if len(p.q0) == 1 else (tuple(p.q0) or (0.0,) * n)
        self.x0 = kinematics(model, q0, p.link)[1]  # constants of the model and q0
        return []

    def key_params(self, p):
        return {**p.as_dict(), "urdf_sha256": self.model.sha256}

    def output(self, t, x, u, p):
        q, qd = u
        R, pos, J = kinematics(self.model, q, p.link)
        xd = [dot(row, qd) for row in J]  # xd = J qd
        dx = [a - b for a, b in zip(pos, self.x0)]
        return (list(pos), dx, xd, [e for r in R for e in r], [e for r in J for e in r])


# Forward kinematics in dense arithmetic: every product formed, none dropped by the value of
# a factor, so the interpreter (floats, where a joint angle may be exactly 0.0) and the traced
# code (symbols) perform the same operations and agree to the bit, also at q = -0.0 (the
# spatial helpers of blocks/urdf drop a term whose factor *is* 0.0, which a float input can be).
def _mat(A: Sequence[Sequence[Any]], B: Sequence[Sequence[Any]]) -> list[list[Any]]:
    return [[dot(A[i], [B[0][j], B[1][j], B[2][j]]) for j in range(3)] for i in range(3)]


def _vec(A: Sequence[Sequence[Any]], v: Sequence[Any]) -> list[Any]:
    return [dot(A[i], v) for i in range(3)]


def _cross(a: Sequence[Any], b: Sequence[Any]) -> list[Any]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _rotation(axis: Sequence[float], c: Any, s: Any) -> list[list[Any]]:
    """Rodrigues, ``R = c 1 + s [a]x + (1 - c) a a^T``, every entry formed."""
    x, y, z = axis
    t = 1.0 - c
    return [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]


def world_poses(model: Any, q: Sequence[Any]) -> list[tuple[list[list[Any]], list[Any]]]:
    """World pose ``(R, p)`` of every body frame: ``T_i = T_parent T_origin T_joint(q_i)``."""
    out: list[tuple[list[list[Any]], list[Any]]] = []
    for i, b in enumerate(model.bodies):
        R_o, p_o = b.origin
        if b.kind == "revolute":
            R_l, p_l = _mat(R_o, _rotation(b.axis, cos(q[i]), sin(q[i]))), list(p_o)
        else:
            R_l = [list(r) for r in R_o]
            p_l = [po + d for po, d in zip(p_o, _vec(R_o, [a * q[i] for a in b.axis]))]
        if b.parent < 0:
            out.append((R_l, p_l))
        else:
            R_p, p_p = out[b.parent]
            out.append((_mat(R_p, R_l), [a + d for a, d in zip(p_p, _vec(R_p, p_l))]))
    return out


def kinematics(model: Any, q: Sequence[Any], link: str):
    """``(R, p, J)`` of ``link``: its world orientation, origin (m) and the 3 linear-velocity
    rows of the geometric Jacobian, column ``j`` ``z_j x (p - o_j)`` (revolute) or ``z_j``
    (prismatic), ``z_j`` the joint's world axis through ``o_j`` (Siciliano et al. eq. 3.30)."""
    b, (R_loc, p_loc) = model.frames[link]
    n = model.n
    J: list[list[Any]] = [[0.0] * n for _ in range(3)]
    if b < 0:
        return [list(r) for r in R_loc], list(p_loc), J
    T = world_poses(model, q)
    R_b, o_b = T[b]
    p = [a + d for a, d in zip(o_b, _vec(R_b, p_loc))]
    for j in reversed(range(b + 1)):
        if j != b and not _is_ancestor(model, j, b):
            continue
        body = model.bodies[j]
        R, o = T[j]
        z = _vec(R, body.axis)
        col = _cross(z, [a - c for a, c in zip(p, o)]) if body.kind == "revolute" else z
        for r in range(3):
            J[r][j] = col[r]
    return _mat(R_b, R_loc), p, J


def _is_ancestor(model: Any, j: int, b: int) -> bool:
    while b >= 0:
        if b == j:
            return True
        b = model.bodies[b].parent
    return False


class _Sized(StaticBlock):
    """A block with an input ``J`` of ``3 n`` entries (sized at configure)."""

    params = (Param("n", 3, "number of joints", "int", minimum=1),)

    def configure(self, name, p, base_dir):
        J = Port("J", 3 * p.n, "position Jacobian (3 x n, row-major), task_kinematics.J")
        self.inputs = (J, *type(self).inputs[1:])
        return []


@register("jacobian_transpose")
class JacobianTranspose(_Sized):
    """``tau = J^T f`` (N m): the joint torques of the end-effector force ``f`` (N)."""

    inputs = (
        Port("J", 3, "position Jacobian (3 x n, row-major), task_kinematics.J"),
        Port("f", 3, "force at the end-effector (N)"),
    )
    outputs = (Port("tau", "n", "joint torques J^T f (N m)", feedthrough=("J", "f")),)

    def output(self, t, x, u, p):
        return (transpose_times(rows(u[0], p.n), u[1]),)


def ldl_solve(M: Sequence[Sequence[Any]], b: Sequence[Any]) -> list[Any]:
    """``M^-1 b`` for a symmetric positive-definite ``M`` by ``M = L D L^T`` (unit lower ``L``,
    diagonal ``D``; no square root, no pivoting: a mass matrix needs none), then
    ``L y = b``, ``L^T x = D^-1 y``."""
    n = len(M)
    L: list[list[Any]] = [[0.0] * n for _ in range(n)]
    D: list[Any] = [0.0] * n
    for j in range(n):
        acc = M[j][j]
        for k in range(j):
            acc = acc - L[j][k] * L[j][k] * D[k]
        D[j] = acc  # D_j = M_jj - sum_k L_jk^2 D_k
        for i in range(j + 1, n):
            acc = M[i][j]
            for k in range(j):
                acc = acc - L[i][k] * L[j][k] * D[k]
            L[i][j] = acc / D[j]  # L_ij = (M_ij - sum_k L_ik L_jk D_k) / D_j
    y: list[Any] = [0.0] * n
    for i in range(n):  # L y = b
        acc = b[i]
        for k in range(i):
            acc = acc - L[i][k] * y[k]
        y[i] = acc
    x: list[Any] = [0.0] * n
    for i in reversed(range(n)):  # L^T x = D^-1 y
        acc = y[i] / D[i]
        for k in range(i + 1, n):
            acc = acc - L[k][i] * x[k]
        x[i] = acc
    return x


def dynamic_null_space_torque(
    J: Sequence[Sequence[Any]], M: Sequence[Sequence[Any]], tau0: Sequence[Any], mu2: Any = 0.0
) -> list[Any]:
    """``(I - J^T Jbar^T) tau0`` with the dynamically consistent inverse
    ``Jbar = M^-1 J^T (J M^-1 J^T)^-1`` (Khatib 1987): ``tau0 - J^T Lambda J M^-1 tau0``,
    ``Lambda = (J M^-1 J^T)^-1``, so that ``J M^-1 tau_null = 0``."""
    Minv_Jt = [ldl_solve(M, row) for row in J]  # rows: (M^-1 J^T)^T = J M^-1
    A = plus_diagonal([[dot(J[r], Minv_Jt[c]) for c in range(3)] for r in range(3)], mu2)
    z = [dot(row, tau0) for row in Minv_Jt]  # J M^-1 tau0
    lam = [dot(row, z) for row in inverse3(A)]  # Lambda J M^-1 tau0
    return [t - m for t, m in zip(tau0, transpose_times(J, lam))]


@register("null_space_damping")
class NullSpaceDamping(_Sized):
    """``tau_null = (I - J^T J^{+T}) (tau_0 - D qd)`` (N m): joint damping ``D`` (N m s/rad)
    and a posture torque ``tau_0`` that do not act on the end-effector. ``consistency``:
    ``static``: ``J^+ = J^T (J J^T)^{-1}``, no end-effector force, ``J tau_null = 0``;
    ``dynamic``: ``J^+ = M^-1 J^T (J M^-1 J^T)^-1`` with ``M(q)`` of ``urdf`` (input ``q``),
    no end-effector acceleration, ``J M^-1 tau_null = 0``. Exact for ``mu = 0`` and ``J`` of
    full row rank; ``mu > 0`` (damped least squares, Nakamura 1991) keeps a singular ``J``
    finite, the identities then holding to ``mu^2 / sigma_min(J)^2``."""

    params = (
        *_Sized.params,
        Param("D", 1.0, "joint damping diag(D) (N m s/rad)", "vector", size="n"),
        Param(
            "consistency",
            "static",
            "'static' (J tau_null = 0) or 'dynamic' (J M^-1 tau_null = 0, needs urdf)",
            "choice",
            choices=("static", "dynamic"),
        ),
        Param("urdf", "", "URDF file for M(q) (consistency: dynamic), as urdf_robot's", "str"),
        Param(
            "mu",
            1e-6,
            "damped least squares: (J J^T + mu^2 I)^-1 (mu in J's units, m/rad); 0: exact",
            minimum=0.0,
        ),
    )
    inputs = (
        Port("J", 3, "position Jacobian (3 x n, row-major)"),
        Port("qd", "n", "joint velocities (rad/s)"),
        Port("tau0", "n", "posture torque to project (N m)", default=0.0),
    )
    outputs = (Port("tau", "n", "null-space torque (N m)"),)

    def configure(self, name, p, base_dir):
        super().configure(name, p, base_dir)
        if p.consistency == "static":
            if p.urdf:
                return ["parameter 'urdf' is used by consistency: dynamic only; remove it"]
            return []
        if not p.urdf:
            return ["consistency: dynamic needs parameter 'urdf' (the robot whose M(q) weighs J^+)"]
        model, problems = load(p.replace(link=""), base_dir, need_link=False)
        if problems:
            return problems
        if model.n != p.n:
            return [f"parameter 'n' is {p.n}, but {model.path} has {model.n} joints"]
        self.model = self.info = model
        self.inputs = (*self.inputs, Port("q", p.n, "joint positions (rad), for M(q)"))
        return []

    def key_params(self, p):
        sha = self.model.sha256 if p.consistency == "dynamic" else ""
        return {**p.as_dict(), "urdf_sha256": sha}

    def output(self, t, x, u, p):
        J = rows(u[0], p.n)
        t0 = [a - D * b for a, D, b in zip(u[2], p.D, u[1])]  # tau_0 - D qd
        if p.consistency == "static":
            return (null_space_torque(J, t0, p.mu * p.mu),)
        M = mass_matrix(self.model, u[3])
        return (dynamic_null_space_torque(J, M, t0, p.mu * p.mu),)


@register("cartesian_coupling")
class CartesianCoupling(StaticBlock):
    """Position-scaled Cartesian PD with force reflection (N): ``x_d = alpha dx_m``,
    ``f_s = K_p (x_d - dx_s) + K_d (alpha xd_m - xd_s)``, ``f_m = -beta f_s``."""

    params = (
        Param("alpha", 1.0, "position scaling alpha (slave m per master m)"),
        Param("beta", 1.0, "force scaling beta (master N per slave N)"),
        Param("K_p", 200.0, "Cartesian stiffness diag(K_p) (N/m)", "vector", size=3),
        Param("K_d", 20.0, "Cartesian damping diag(K_d) (N s/m)", "vector", size=3),
    )
    inputs = (
        Port("dx_m", 3, "master end-effector displacement (m)"),
        Port("xd_m", 3, "master end-effector velocity (m/s)"),
        Port("dx_s", 3, "slave end-effector displacement (m)"),
        Port("xd_s", 3, "slave end-effector velocity (m/s)"),
    )
    outputs = (
        Port("f_s", 3, "force on the slave's end-effector (N)"),
        Port("f_m", 3, "force reflected to the master's end-effector (N)"),
        Port("x_d", 3, "the slave's target alpha dx_m (m)", feedthrough=("dx_m",)),
        Port("e", 3, "tracking error x_d - dx_s (m)", feedthrough=("dx_m", "dx_s")),
    )

    def output(self, t, x, u, p):
        dx_m, xd_m, dx_s, xd_s = u
        a = p.alpha
        x_d = [a * v for v in dx_m]  # x_d = alpha dx_m
        e = [xd - xs for xd, xs in zip(x_d, dx_s)]
        f_s = [
            Kp * ei + Kd * (a * vm - vs)  # K_p e + K_d (alpha xd_m - xd_s)
            for Kp, Kd, ei, vm, vs in zip(p.K_p, p.K_d, e, xd_m, xd_s)
        ]
        f_m = [-p.beta * f for f in f_s]  # force reflection, scaled
        return (f_s, f_m, x_d, e)
