"""Writes the shipped URDFs of scenarios/robots/ from their stated geometry and masses.

    .venv/bin/python scenarios/robots/make_robots.py          # rewrites the three .urdf files
    .venv/bin/python scenarios/robots/make_robots.py --table  # README.md's table

Every inertia is derived, not typed: a link is a solid cylinder of mass m (kg), length L and
radius r (m) about its centre of mass, its axis along the link, ``I_axis = m r^2 / 2`` and
``I_transverse = m (3 r^2 + L^2) / 12`` (any mechanics text, e.g. Meriam and Kraige, Appendix
B). The paper's arm is built from the Section 5 values alpha1, alpha2, alpha3 instead (see
README.md). Damping and friction are zero in all of them (the ``<dynamics>`` tags say so):
a released arm then follows pinocchio's forward dynamics exactly.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))  # the project, run from anywhere

from blocks.robot import ALPHA_PAPER  # noqa: E402  (Section 5, kg m^2)


def g6(x: float) -> str:
    return f"{x:.12g}"


def cylinder(m: float, L: float, r: float) -> tuple[float, float]:
    """(transverse, axial) moments of inertia (kg m^2) of a solid cylinder about its centre."""
    return m * (3.0 * r * r + L * L) / 12.0, m * r * r / 2.0


def inertial(m, com, rpy, ixx, iyy, izz, ixy=0.0, ixz=0.0, iyz=0.0) -> str:
    return (
        f'    <inertial>\n      <origin xyz="{" ".join(map(g6, com))}" '
        f'rpy="{" ".join(map(g6, rpy))}"/>\n      <mass value="{g6(m)}"/>\n'
        f'      <inertia ixx="{g6(ixx)}" ixy="{g6(ixy)}" ixz="{g6(ixz)}" iyy="{g6(iyy)}" '
        f'iyz="{g6(iyz)}" izz="{g6(izz)}"/>\n    </inertial>\n'
    )


def link(name: str, body: str = "", comment: str = "") -> str:
    c = f"  <!-- {comment} -->\n" if comment else ""
    return f'{c}  <link name="{name}">\n{body}  </link>\n'


def joint(name, kind, parent, child, xyz, rpy=(0, 0, 0), axis=None, limits=None) -> str:
    s = f'  <joint name="{name}" type="{kind}">\n'
    s += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    s += f'    <origin xyz="{" ".join(map(g6, xyz))}" rpy="{" ".join(map(g6, rpy))}"/>\n'
    if axis is not None:
        s += f'    <axis xyz="{" ".join(map(g6, axis))}"/>\n'
    if limits is not None:
        lo, hi, effort, vel = limits
        s += (
            f'    <limit lower="{g6(lo)}" upper="{g6(hi)}" effort="{g6(effort)}" '
            f'velocity="{g6(vel)}"/>\n'
        )
    if kind != "fixed":
        s += '    <dynamics damping="0" friction="0"/>\n'
    return s + "  </joint>\n"


def robot(name: str, comment: str, parts: list[str]) -> str:
    return (
        f'<?xml version="1.0"?>\n<!-- {comment} -->\n<robot name="{name}">\n'
        + "".join(parts)
        + "</robot>\n"
    )


def paper_2dof() -> str:
    """The paper's planar arm (Section 5) as a serial chain, joints about z (gravity along -z
    does no work). Joint 1 turns link 1; joint 2 turns link 2 relative to link 1, so
    ``q_urdf = (q1, q2 - q1)`` for the paper's absolute angles ``(q1, q2)``. With link 2's
    centre of mass at ``(0, -lc2, 0)`` in its frame, ``M`` in the absolute angles is
    ``[[I1 + m1 lc1^2 + m2 l1^2, -m2 l1 lc2 sin(q1 - q2)], [., I2 + m2 lc2^2]]``: the paper's
    with ``alpha1``, ``alpha2 = 2 m2 l1 lc2``, ``alpha3``."""
    a1, a2, a3 = ALPHA_PAPER
    l1, m1, lc1, m2 = 0.2, 0.5, 0.1, 0.1  # chosen lengths (m) and masses (kg)
    lc2 = 0.5 * a2 / (m2 * l1)  # alpha2 / 2 = m2 l1 lc2
    I1 = a1 - m1 * lc1**2 - m2 * l1**2  # alpha1 = I1 + m1 lc1^2 + m2 l1^2
    I2 = a3 - m2 * lc2**2  # alpha3 = I2 + m2 lc2^2
    # x and y moments: any with the triangle inequality; they do no work in the plane
    parts = [
        link("base"),
        joint("joint1", "continuous", "base", "link1", (0, 0, 0), axis=(0, 0, 1)),
        link("link1", inertial(m1, (lc1, 0, 0), (0, 0, 0), 0.6 * I1, 0.6 * I1, I1)),
        joint("joint2", "continuous", "link1", "link2", (l1, 0, 0), axis=(0, 0, 1)),
        link("link2", inertial(m2, (0, -lc2, 0), (0, 0, 0), 0.6 * I2, 0.6 * I2, I2)),
    ]
    return robot("paper_2dof", "the paper's 2-DOF arm; written by make_robots.py", parts)


def haptic_3dof() -> str:
    """A Phantom-like 3-DOF haptic master: a turret turning about z, a shoulder and an elbow
    pitching about y, a stylus fixed at the tip; small aluminium-and-plastic links."""
    L1, L2 = 0.135, 0.135  # upper arm, forearm (m): the Phantom Omni's 133 mm
    h0 = 0.07  # shoulder height above the base (m)
    parts = [link("base", comment="the desk stand, fixed to the world")]
    # turret: a vertical cylinder, m = 0.15 kg, r = 0.03 m, height 0.04 m
    t_tr, t_ax = cylinder(0.15, 0.04, 0.03)
    parts += [
        joint("yaw", "revolute", "base", "turret", (0, 0, 0.05), axis=(0, 0, 1),
              limits=(-1.7, 1.7, 1.0, 10.0)),
        link("turret", inertial(0.15, (0, 0, 0.0), (0, 0, 0), t_tr, t_tr, t_ax)),
    ]  # fmt: skip
    # upper arm along x: a cylinder of 0.06 kg, r = 0.008 m; given in a frame whose z is
    # the cylinder axis, turned onto x by pitch pi/2
    a_tr, a_ax = cylinder(0.06, L1, 0.008)
    parts += [
        joint("shoulder", "revolute", "turret", "upper_arm", (0, 0, h0 - 0.05),
              axis=(0, 1, 0), limits=(-1.0, 1.7, 1.0, 10.0)),
        link("upper_arm", inertial(0.06, (L1 / 2, 0, 0), (0, math.pi / 2, 0), a_tr, a_tr, a_ax)),
    ]  # fmt: skip
    f_tr, f_ax = cylinder(0.045, L2, 0.006)
    parts += [
        joint("elbow", "revolute", "upper_arm", "forearm", (L1, 0, 0), axis=(0, 1, 0),
              limits=(-1.2, 1.2, 1.0, 10.0)),
        link("forearm", inertial(0.045, (L2 / 2, 0, 0), (0, math.pi / 2, 0), f_tr, f_tr, f_ax)),
    ]  # fmt: skip
    # the stylus: 0.02 kg, 0.1 m long, r = 0.005 m, hanging down from the tip (fixed joint:
    # its inertia is merged into the forearm's)
    s_tr, s_ax = cylinder(0.02, 0.1, 0.005)
    parts += [
        joint("stylus_mount", "fixed", "forearm", "stylus", (L2, 0, 0), rpy=(0, 0.3, 0)),
        link("stylus", inertial(0.02, (0, 0, -0.05), (0, 0, 0), s_tr, s_tr, s_ax)),
    ]
    return robot("haptic_3dof", "a Phantom-like 3-DOF haptic master; by make_robots.py", parts)


# a 7-DOF arm in the shape of a KUKA LBR iiwa 14: joint offsets (m) along z of the previous
# frame, axes alternating z / y, masses (kg) and radii (m) of solid aluminium-shell cylinders
ARM7 = [  # (joint axis, offset of the joint from the previous one, link mass, length, radius)
    ((0, 0, 1), 0.1575, 4.0, 0.2025, 0.07),
    ((0, 1, 0), 0.2025, 4.0, 0.2045, 0.07),
    ((0, 0, 1), 0.2045, 3.0, 0.2155, 0.06),
    ((0, -1, 0), 0.2155, 2.7, 0.1845, 0.06),
    ((0, 0, 1), 0.1845, 1.7, 0.2155, 0.05),
    ((0, 1, 0), 0.2155, 1.8, 0.081, 0.05),
    ((0, 0, 1), 0.081, 0.3, 0.045, 0.04),
]
ARM7_LIMITS = (2.97, 2.09, 2.97, 2.09, 2.97, 2.09, 3.05)  # rad: 170, 120, ..., 175 degrees


def arm_7dof() -> str:
    """Seven revolute joints; link i a cylinder along z from its joint to the next one, its
    centre of mass at mid-length; a tool flange fixed at the end (turned, with 0.4 kg)."""
    parts = [link("base", comment="the arm's base, bolted to the floor")]
    prev = "base"
    for i, (axis, off, m, L, r) in enumerate(ARM7, start=1):
        tr, ax = cylinder(m, L, r)
        name = f"link{i}"
        parts.append(
            joint(f"joint{i}", "revolute", prev, name, (0, 0, off), axis=axis,
                  limits=(-ARM7_LIMITS[i - 1], ARM7_LIMITS[i - 1], 300.0, 1.5))
        )  # fmt: skip
        parts.append(link(name, inertial(m, (0, 0, L / 2), (0, 0, 0), tr, tr, ax)))
        prev = name
    t_tr, t_ax = cylinder(0.4, 0.03, 0.04)
    parts += [
        joint("flange", "fixed", prev, "tool", (0, 0, ARM7[-1][3]), rpy=(0, 0, 0.7854)),
        link("tool", inertial(0.4, (0, 0, 0.015), (0, 0, 0), t_tr, t_tr, t_ax)),
    ]
    return robot("arm_7dof", "a 7-DOF iiwa-like arm; written by make_robots.py", parts)


def table() -> str:
    """A markdown table of the shipped robots' moving links (what README.md shows)."""
    from blocks.urdf import load_model

    rows = ["| robot | joint | links it moves (fixed ones merged) | mass kg (merged) | the link's "
            "own I_xx, I_yy, I_zz about its COM, in its inertial frame, kg m^2 |",
            "|---|---|---|---|---|"]  # fmt: skip
    for name in ("paper_2dof", "haptic_3dof", "arm_7dof"):
        m = load_model(HERE / f"{name}.urdf")
        text = (HERE / f"{name}.urdf").read_text()
        for b in m.bodies:
            merged = [k for k, (i, _) in m.frames.items() if i == m.bodies.index(b)]
            inr = text.split(f'<link name="{b.link}">')[1].split("</link>")[0]
            I = [inr.split(f'{k}="')[1].split('"')[0] for k in ("ixx", "iyy", "izz")]
            kind = "continuous" if b.continuous else b.kind
            rows.append(f"| {name} | {b.joint} ({kind}) | {' + '.join(merged)} | "
                        f"{b.mass:.4g} | {', '.join(f'{float(v):.4g}' for v in I)} |")  # fmt: skip
    return "\n".join(rows)


def main() -> None:
    if "--table" in sys.argv:
        print(table())
        return
    for name, text in (
        ("paper_2dof.urdf", paper_2dof()),
        ("haptic_3dof.urdf", haptic_3dof()),
        ("arm_7dof.urdf", arm_7dof()),
    ):
        (HERE / name).write_text(text, encoding="utf-8")
        print(f"wrote {HERE / name}")


if __name__ == "__main__":
    main()
