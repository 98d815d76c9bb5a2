"""URDF arms written by the tests (independent of the robots shipped under scenarios/robots/).

* :func:`tree_arm`: a 5-joint tree with every feature the dynamics handle (non-coordinate
  axes, ``rpy`` origins, a prismatic joint, a continuous joint, a branch, a fixed link with
  its own inertia, off-diagonal inertias, off-centre masses);
* :func:`pin_config`: joint positions as pinocchio's configuration (a continuous joint is
  ``(cos q, sin q)`` there).
"""

from __future__ import annotations

from pathlib import Path


def _inertial(m, c, I, rpy="0 0 0"):
    ixx, ixy, ixz, iyy, iyz, izz = I
    return (
        f'<inertial><origin xyz="{c[0]} {c[1]} {c[2]}" rpy="{rpy}"/><mass value="{m}"/>'
        f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>'
        "</inertial>"
    )


def _link(name, *inertial):
    return f'<link name="{name}">{_inertial(*inertial)}</link>'


def _joint(name, kind, parent, child, xyz, rpy, axis):
    lim = '<limit lower="-1" upper="1" effort="10" velocity="1"/>' if kind != "continuous" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{lim}</joint>'
    )


def tree_arm(folder: Path) -> Path:
    """A 5-joint tree (body order = pinocchio's, depth first): j1, j2, j3 (prismatic), j5
    and the branch j4 off link l1."""
    a = 1.0 / 3.0**0.5
    links = [
        '<link name="base"/>',
        _link(
            "l1", 1.3, (0.02, 0.01, 0.15), (0.02, 0.001, -0.002, 0.025, 0.003, 0.01), "0.1 0.2 0.3"
        ),
        _link("l2", 0.9, (0.2, -0.01, 0.02), (0.004, 0.0, 0.001, 0.03, 0.0, 0.031)),
        _link("l3", 0.5, (0.0, 0.03, 0.1), (0.006, 0.0002, 0.0, 0.006, 0.0001, 0.002)),
        _link("tool", 0.2, (0.01, 0.0, 0.04), (0.0004, 0.0, 0.0, 0.0005, 0.0, 0.0003)),
        _link("l5", 0.3, (0.05, 0.0, 0.0), (0.0003, 0.0, 0.0, 0.001, 0.0, 0.001)),
        _link("l4", 0.7, (0.0, 0.1, 0.0), (0.01, 0.0, 0.0, 0.002, 0.0, 0.01)),
    ]
    joints = [
        _joint("j1", "revolute", "base", "l1", "0 0 0.1", "0 0 0", "0 0 1"),
        _joint("j2", "revolute", "l1", "l2", "0.02 0 0.3", "0.3 -0.2 0.1", "0 1 0"),
        _joint("j3", "prismatic", "l2", "l3", "0.4 0 0", "0 0.5 0", "1 0 0"),
        _joint("fix", "fixed", "l3", "tool", "0 0 0.2", "0.2 0 0", "1 0 0"),
        _joint("j5", "continuous", "l3", "l5", "0 0.05 0.25", "0 0 0.4", f"{a} {a} {a}"),
        _joint("j4", "revolute", "l1", "l4", "0 0.1 0.2", "0 0 0", "1 0 0"),
    ]
    path = folder / "tree_arm.urdf"
    path.write_text('<robot name="tree_arm">' + "".join(links + joints) + "</robot>\n")
    return path


def pin_config(pm, q):
    """``q`` (one angle per joint) as a pinocchio configuration vector of model ``pm``."""
    import numpy as np

    out: list[float] = []
    for j, x in zip(pm.joints[1:], q):
        out += [np.cos(x), np.sin(x)] if j.nq == 2 else [x]
    return np.array(out)
