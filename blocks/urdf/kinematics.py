"""Forward kinematics and geometric Jacobians of a :class:`~blocks.urdf.model.RobotModel`.

Poses are ``(R, p)``: the frame's axes ``R`` (3x3, rows) and origin ``p`` (m) in the root
link's frame (the world), ``x_world = R x_frame + p``. Any link of the URDF is a frame,
also one merged into its body by a fixed joint. Traceable maths (floats or symbols).

The geometric Jacobian of a frame is the ``6 x n`` matrix (rows) with
``[v; w] = J(q) qd``: the linear velocity (m/s) of the frame's origin, then the angular
velocity (rad/s), both in world coordinates (pinocchio's ``LOCAL_WORLD_ALIGNED``; Siciliano
et al. 2009, eq. 3.30). Column ``j`` of a revolute joint with world axis ``z_j`` through
``o_j``: ``[z_j x (p - o_j); z_j]``; of a prismatic joint: ``[z_j; 0]``; zero for a joint
that does not move the frame. ``J^T F`` maps a world force ``F = [f; n]`` at the frame's
origin to joint torques.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from blocks.urdf.dynamics import joint_pose
from blocks.urdf.model import RobotModel
from blocks.urdf.parse import UrdfError
from blocks.urdf.spatial import IDENTITY, ZERO3, Pose, compose, cross, matvec, sub3


def body_poses(model: RobotModel, q: Sequence[Any]) -> list[Pose]:
    """World pose of every body's frame: ``T_i = T_parent(i) T_joint,i(q_i)``."""
    out: list[Pose] = []
    for i, b in enumerate(model.bodies):
        T = joint_pose(b, q[i])
        out.append(compose(out[b.parent], T) if b.parent >= 0 else T)
    return out


def _frame(model: RobotModel, link: str) -> tuple[int, Pose]:
    try:
        return model.frames[link]
    except KeyError:
        raise UrdfError(
            f"{model.path}: no link '{link}'; links: {', '.join(model.frames)}"
        ) from None


def frame_pose(model: RobotModel, q: Sequence[Any], link: str) -> Pose:
    """World pose ``(R, p)`` of ``link``'s frame at joint positions ``q``."""
    b, local = _frame(model, link)
    if b < 0:
        return local
    T = body_poses(model, q)[b]
    return T if local == (IDENTITY, ZERO3) else compose(T, local)


def ancestors(model: RobotModel, body: int) -> list[int]:
    """The bodies from the root to ``body`` (included), whose joints move it."""
    chain = []
    while body >= 0:
        chain.append(body)
        body = model.bodies[body].parent
    return chain[::-1]


def jacobian(model: RobotModel, q: Sequence[Any], link: str) -> list[list[Any]]:
    """Geometric Jacobian (6 rows: ``v`` then ``w``, world coordinates) of ``link``'s origin."""
    b, local = _frame(model, link)
    n = model.n
    J: list[list[Any]] = [[0.0] * n for _ in range(6)]
    if b < 0:
        return J
    T = body_poses(model, q)
    p = compose(T[b], local)[1]
    for j in ancestors(model, b):
        body = model.bodies[j]
        R, o = T[j]
        z = matvec(R, body.axis)  # the joint axis in world coordinates, through o
        col = (*cross(z, sub3(p, o)), *z) if body.kind == "revolute" else (*z, *ZERO3)
        for r in range(6):
            J[r][j] = col[r]
    return J
