"""The robot a URDF file describes, as the dynamics use it: a tree of moving bodies.

:func:`load_model` reads the file (:mod:`blocks.urdf.parse`), checks the tree and the
inertias, and returns a :class:`RobotModel`:

* one :class:`Body` per moving joint (``revolute``, ``continuous``, ``prismatic``), in
  depth-first order from the root link, a link's child joints in the order the file gives
  them: body ``i`` is moved by joint ``i``, which is ``q[i]`` (a serial chain: pinocchio's
  order too; pinocchio orders the branches of a tree by joint name);
* a link attached by a ``fixed`` joint is merged into the body it hangs from: its inertia is
  added to that body's (moved to the body's frame, :func:`~blocks.urdf.spatial.inertia_to_parent`)
  and its frame kept in :attr:`RobotModel.frames`;
* the root link is fixed to the world; links merged into it carry no dynamics.

Units: m, rad, kg, kg m^2. Refused, each with ``file:line`` and the element: a joint whose
parent or child link is not defined, a link with two parents, several roots, a loop, an
``<inertial>`` with negative or zero mass, an inertia that is not positive definite or whose
principal moments break the triangle inequality (``I1 + I2 >= I3``), a zero or non-unit axis
(off by more than 1e-6; a nearly unit axis is normalized), a moving body with no mass.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from blocks.urdf.parse import Inertial, Joint, Urdf, UrdfError, read_urdf
from blocks.urdf.spatial import (
    IDENTITY,
    ZERO3,
    ZERO33,
    Inertia,
    Pose,
    Vec3,
    add_inertia,
    compose,
    congruence,
    inertia_to_parent,
    rigid_inertia,
    rpy_matrix,
    structural,
)

AXIS_TOL = 1e-3  # how far from unit length an axis may be (CAD rounding), divided out


@dataclass(frozen=True)
class Body:
    """A body moved by one joint.

    ``origin``: the pose of the joint frame in the parent body's frame (constant; the parent's
    merged fixed links included); ``axis``: the unit joint axis in the joint frame (and in
    the body's, which turns or slides along it); ``inertia``: the body's spatial inertia
    (with its merged links) about its frame's origin, in its coordinates; ``lower``/``upper``
    (rad or m; ``None`` where not given); ``damping`` (N m s/rad, N s/m) and ``friction``
    (N m, N) from ``<dynamics>``.
    """

    joint: str
    link: str
    kind: str  # "revolute" (also continuous) or "prismatic"
    continuous: bool
    parent: int  # index of the parent body, -1 for the root (the world)
    origin: Pose
    axis: Vec3
    inertia: Inertia
    mass: float
    lower: float | None
    upper: float | None
    damping: float
    friction: float
    where: str


@dataclass(frozen=True)
class RobotModel:
    """A fixed-base robot: :attr:`bodies` in joint order, :attr:`frames` mapping every link
    name to ``(body index or -1, pose of the link frame in that body's frame)``."""

    name: str
    path: Path
    sha256: str
    root: str
    bodies: tuple[Body, ...]
    frames: dict[str, tuple[int, Pose]]

    @property
    def n(self) -> int:
        """Degrees of freedom (the number of moving joints)."""
        return len(self.bodies)

    @property
    def joint_names(self) -> list[str]:
        return [b.joint for b in self.bodies]

    @property
    def parents(self) -> list[int]:
        return [b.parent for b in self.bodies]


def load_model(path: str | Path) -> RobotModel:
    """Read and check the URDF at ``path``; :class:`~blocks.urdf.parse.UrdfError` otherwise."""
    urdf = read_urdf(path)
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return build_model(urdf, digest)


def _inertial_problem(link: str, inr: Inertial) -> str | None:
    if inr.mass < 0.0:
        return f"negative mass {inr.mass!r} kg"
    if inr.mass == 0.0:
        return "zero mass (leave out <inertial> for a massless frame attached by a fixed joint)"
    ixx, ixy, ixz, iyy, iyz, izz = inr.inertia
    ev = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    if ev[0] <= 0.0:
        kind = "zero" if not any(inr.inertia) else "not positive definite"
        return f"inertia {kind} (principal moments {', '.join(f'{e:.6g}' for e in ev)} kg m^2)"
    if ev[0] + ev[1] < ev[2] * (1.0 - 1e-9):
        return (
            "inertia breaks the triangle inequality I1 + I2 >= I3 of principal moments "
            f"({ev[0]:.6g} + {ev[1]:.6g} < {ev[2]:.6g} kg m^2): no rigid body has it"
        )
    return None


def _link_inertia(inr: Inertial) -> Inertia:
    """The link's spatial inertia about the link frame's origin, in link coordinates."""
    ixx, ixy, ixz, iyy, iyz, izz = inr.inertia
    I = ((ixx, ixy, ixz), (ixy, iyy, iyz), (ixz, iyz, izz))
    R = rpy_matrix(*inr.origin.rpy)
    return rigid_inertia(inr.mass, inr.origin.xyz, congruence(R, I, True))


def _axis(j: Joint) -> Vec3:
    norm = math.sqrt(sum(a * a for a in j.axis))
    if norm == 0.0:
        raise UrdfError(f"{j.axis_where}: <axis> of joint '{j.name}' is zero")
    if abs(norm - 1.0) > AXIS_TOL:  # rounding in a CAD export (0 0.70711 -0.70711) is not
        raise UrdfError(
            f"{j.axis_where}: <axis xyz> of joint '{j.name}' has length {norm:.9g}, expected "
            f"a unit vector (within {AXIS_TOL:g}, which is divided out): divide it by its length"
        )
    return tuple(a / norm for a in j.axis)  # type: ignore[return-value]


def build_model(urdf: Urdf, sha256: str = "") -> RobotModel:
    """The checked :class:`RobotModel` of a parsed URDF."""
    links = urdf.links
    parent_joint: dict[str, Joint] = {}
    children: dict[str, list[Joint]] = {name: [] for name in links}
    for j in urdf.joints:
        for end, link in (("parent", j.parent), ("child", j.child)):
            if link not in links:
                raise UrdfError(
                    f"{j.where}: joint '{j.name}': its {end} link '{link}' is not defined "
                    "(no <link name=...> with that name)"
                )
        if j.child in parent_joint:
            other = parent_joint[j.child]
            raise UrdfError(
                f"{j.where}: link '{j.child}' has two parents: joint '{j.name}' and joint "
                f"'{other.name}' ({other.where}); a URDF is a tree (a closed chain cannot be "
                "given)"
            )
        parent_joint[j.child] = j
        children[j.parent].append(j)
    roots = [name for name in links if name not in parent_joint]
    if len(roots) > 1:
        raise UrdfError(
            f"{urdf.path}: several root links (no joint has them as child): "
            + ", ".join(f"'{r}' ({links[r].where})" for r in roots)
            + "; connect them into one tree"
        )
    if not roots:
        j = urdf.joints[0]
        cycle, link = [j.name], j.parent
        while link in parent_joint and parent_joint[link].name not in cycle:
            cycle.append(parent_joint[link].name)
            link = parent_joint[link].parent
        raise UrdfError(
            f"{j.where}: every link has a parent: the joints form a loop (through "
            + ", ".join(repr(n) for n in cycle)
            + "); a URDF is a tree: make one link the root"
        )
    root = roots[0]
    for name, link in links.items():
        if link.inertial is not None:
            bad = _inertial_problem(name, link.inertial)
            if bad:
                raise UrdfError(f"{link.inertial.where}: <inertial> of link '{name}': {bad}")

    bodies: list[dict] = []
    frames: dict[str, tuple[int, Pose]] = {root: (-1, (IDENTITY, ZERO3))}
    inertias: dict[int, Inertia] = {}
    stack = [root]
    seen = {root}
    while stack:  # depth first, a link's joints in file order
        link = stack.pop()
        b_parent, pose_in_body = frames[link]
        for j in reversed(children[link]):  # reversed: popped in file order
            if j.child in seen:  # pragma: no cover - excluded by the one-parent check
                raise UrdfError(f"{j.where}: joint '{j.name}' closes a loop")
            seen.add(j.child)
            stack.append(j.child)
        order = children[link]
        for j in order:
            origin = compose(pose_in_body, (rpy_matrix(*j.origin.rpy), j.origin.xyz))
            if j.type == "fixed":
                frames[j.child] = (b_parent, origin)
            else:
                frames[j.child] = (len(bodies), (IDENTITY, ZERO3))
                bodies.append({"joint": j, "parent": b_parent, "origin": origin})
    # the stack visits children after their siblings were numbered; renumber depth first
    bodies, frames = _depth_first(bodies, frames, children, root)
    unreached = [n for n in links if n not in frames]
    if unreached:
        j = parent_joint[unreached[0]]
        raise UrdfError(
            f"{j.where}: links {', '.join(repr(n) for n in unreached)} are not reachable from "
            f"the root '{root}': their joints form a loop"
        )
    for name, link in links.items():
        b, pose = frames[name]
        if link.inertial is not None:
            I = inertia_to_parent(pose, _link_inertia(link.inertial))
            inertias[b] = add_inertia(inertias[b], I) if b in inertias else I
    out = []
    carried = [inertias[i][2][0][0] if i in inertias else 0.0 for i in range(len(bodies))]
    for i in reversed(range(len(bodies))):  # depth first: a body's children come after it
        if bodies[i]["parent"] >= 0:
            carried[bodies[i]["parent"]] += carried[i]
    for i, d in enumerate(bodies):
        j: Joint = d["joint"]
        I = inertias.get(i, (ZERO33, ZERO33, ZERO33))
        mass = I[2][0][0]
        if carried[i] <= 0.0:  # a massless link that carries a mass is fine (a wrist's)
            raise UrdfError(
                f"{links[j.child].where}: link '{j.child}', moved by joint '{j.name}', has no "
                "mass and carries none: give it an <inertial> (the forward dynamics divide by "
                "the inertia a joint moves)"
            )
        out.append(
            Body(
                j.name,
                j.child,
                "prismatic" if j.type == "prismatic" else "revolute",
                j.type == "continuous",
                d["parent"],
                structural(d["origin"]),
                structural(_axis(j)),
                structural(I),
                mass,
                j.lower,
                j.upper,
                j.damping,
                j.friction,
                j.where,
            )
        )
    frames = {k: (b, structural(pose)) for k, (b, pose) in frames.items()}
    return RobotModel(urdf.name, urdf.path, sha256, root, tuple(out), frames)


def _depth_first(bodies, frames, children, root):
    """Bodies renumbered in depth-first order (a link's joints in file order)."""
    joint_body = {d["joint"].name: k for k, d in enumerate(bodies)}
    order: list[int] = []

    def visit(link: str) -> None:
        for j in children[link]:
            if j.name in joint_body:
                order.append(joint_body[j.name])
            visit(j.child)

    visit(root)
    new_index = {old: new for new, old in enumerate(order)}
    new_bodies = []
    for old in order:
        d = dict(bodies[old])
        d["parent"] = new_index.get(d["parent"], -1) if d["parent"] >= 0 else -1
        new_bodies.append(d)
    new_frames = {
        name: (new_index[b] if b >= 0 else -1, pose) for name, (b, pose) in frames.items()
    }
    return new_bodies, new_frames
