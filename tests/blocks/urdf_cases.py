"""Test URDFs beyond the shipped robots: prismatic joints, fixed joints, origins with rpy,
off-axis inertias, unaligned axes, a branching tree, continuous joints; and broken ones."""

from __future__ import annotations

from pathlib import Path

ROBOTS = Path(__file__).resolve().parents[2] / "scenarios" / "robots"
SHIPPED = sorted(ROBOTS.glob("*.urdf"))


def inertial(m=1.0, xyz="0 0 0", rpy="0 0 0", I="0.1 0.01 -0.02 0.2 0.03 0.15") -> str:
    ixx, ixy, ixz, iyy, iyz, izz = I.split()
    return (
        f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{m}"/>'
        f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>'
        "</inertial>"
    )


def link(name: str, body: str = "") -> str:
    return f'<link name="{name}">{body}</link>\n'


def joint(name, kind, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1", extra="") -> str:
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{extra}</joint>\n'
    )


def robot(*parts: str) -> str:
    return '<?xml version="1.0"?>\n<robot name="case">\n' + "".join(parts) + "</robot>\n"


# a branching tree: revolute, prismatic, continuous and fixed joints, origins with rpy,
# off-axis inertias with rotated inertial frames, an unaligned axis
BRANCHY = robot(
    link("base", inertial(5.0)),
    joint("j1", "revolute", "base", "a1", "0.1 0 0.3", "0.2 -0.1 0.3", "0 0 1",
          '<limit lower="-2" upper="2" effort="10" velocity="1"/>'),
    link("a1", inertial(2.0, "0.05 0.02 0.1", "0.3 0.2 0.1")),
    joint("j2", "prismatic", "a1", "a2", "0 0.1 0.2", "0 0.4 0", "1 0 0",
          '<limit lower="-0.5" upper="0.5" effort="10" velocity="1"/>'),
    link("a2", inertial(1.5, "0.1 0 -0.05", "0.1 0 0.5", "0.05 0.002 0.001 0.04 -0.003 0.03")),
    joint("j3", "continuous", "a2", "a3", "0.2 0 0", "-0.3 0.1 0.2", "0.6 0 0.8"),
    link("a3", inertial(1.0, "0 0.1 0", "0 0 0", "0.02 0 0 0.01 0 0.02")),
    joint("tool_fix", "fixed", "a3", "tool", "0 0.2 0.05", "0.5 0.5 -0.2"),
    link("tool", inertial(0.3, "0.02 0 0.03", "0.1 0.2 0.3", "0.002 0.0001 0 0.003 0 0.0025")),
    joint("tip_fix", "fixed", "tool", "tip", "0 0 0.1", "0 0 0.7"),
    link("tip"),
    joint("b1", "revolute", "base", "c1", "-0.2 0 0.1", "0 0 1.0", "0 1 0",
          '<limit lower="-1" upper="1" effort="10" velocity="1"/>'),
    link("c1", inertial(1.2, "0 0 0.2")),
    joint("b2", "prismatic", "c1", "c2", "0 0 0.4", "0 0 0", "0 0 -1",
          '<limit lower="0" upper="0.3" effort="10" velocity="1"/>'),
    link("c2", inertial(0.8, "0 0 0.1", "0 0 0", "0.01 0 0 0.01 0 0.005")),
)  # fmt: skip

LIMIT = '<limit lower="-1" upper="1" effort="10" velocity="1"/>'

# prismatic - revolute - prismatic, a fixed base link with a mass of its own
PRP = robot(
    link("base", inertial(3.0)),
    joint("p1", "prismatic", "base", "l1", "0 0 0.1", "0 0 0", "0 0 1", LIMIT),
    link("l1", inertial(1.0, "0 0 0.05")),
    joint("r2", "revolute", "l1", "l2", "0 0 0.2", "1.5707963267948966 0 0", "0 0 1", LIMIT),
    link("l2", inertial(0.7, "0.15 0 0", "0 0 0", "0.004 0 0 0.02 0 0.02")),
    joint("p3", "prismatic", "l2", "l3", "0.3 0 0", "0 0 0", "1 0 0", LIMIT),
    link("l3", inertial(0.4, "0.05 0 0", "0 0 0", "0.001 0 0 0.002 0 0.002")),
)

# one body on a prismatic joint along x: m = 2 kg, gravity along -z does no work
SLIDER = """<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="cart"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.1" effort="100" velocity="1"/>
    <dynamics damping="DAMPING" friction="FRICTION"/>
  </joint>
  <link name="cart">
    <inertial><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
"""


def slider(damping: float = 0.0, friction: float = 0.0) -> str:
    return SLIDER.replace("DAMPING", repr(damping)).replace("FRICTION", repr(friction))


# a wrist of successive revolute joints through a massless link (common in real URDFs), and
# an axis as a CAD export rounds it (length 1.0000045, divided out)
WRIST = robot(
    link("base"),
    joint(
        "j1",
        "revolute",
        "base",
        "a",
        xyz="0 0 0.3",
        axis="0 0.70711 -0.70711",
        extra='<limit lower="-2" upper="2" effort="10" velocity="1"/>',
    ),
    link("a"),
    joint(
        "j2",
        "revolute",
        "a",
        "b",
        xyz="0.1 0 0",
        axis="1 0 0",
        extra='<limit lower="-2" upper="2" effort="10" velocity="1"/>',
    ),
    link("b", inertial(m=1.5, xyz="0.05 0.02 0.1")),
)

CASES = {"branchy": BRANCHY, "prp": PRP, "wrist": WRIST}

GOOD = robot(
    link("base"),
    joint("j", "revolute", "base", "a", axis="0 1 0"),
    link("a", inertial()),
)

#: (name, URDF text, pattern of the error, line it names)
BROKEN = [
    ("not_xml", "<robot><link name='a'></robot>", r"not a URDF file: XML error", 1),
    ("not_robot", "<?xml version='1.0'?>\n<model/>", r"root element is <model>", 2),
    ("unknown_type", GOOD.replace('type="revolute"', 'type="ball"'),
     r"unknown joint type 'ball'", 4),
    ("floating", GOOD.replace('type="revolute"', 'type="floating"'), r"floating base is not", 4),
    ("planar", GOOD.replace('type="revolute"', 'type="planar"'), r"planar joints are not", 4),
    ("no_parent_link", GOOD.replace('<parent link="base"/>', '<parent link="nope"/>'),
     r"parent link 'nope' is not defined", 4),
    ("no_child_tag", GOOD.replace('<child link="a"/>', ""), r"has no <child link", 4),
    ("two_parents", robot(link("base"), link("b", inertial()), joint("j1", "revolute", "base", "a"),
                          joint("j2", "revolute", "b", "a"), link("a", inertial())),
     r"link 'a' has two parents", 6),
    ("two_roots", robot(link("base"), link("other"), joint("j", "revolute", "base", "a"),
                        link("a", inertial())), r"several root links.*'base'.*'other'", None),
    ("loop", robot(link("a", inertial()), link("b", inertial()),
                   joint("j1", "revolute", "a", "b"), joint("j2", "revolute", "b", "a")),
     r"form a loop", None),
    ("zero_inertia", robot(link("base"), joint("j", "revolute", "base", "a"),
                           link("a", inertial(I="0 0 0 0 0 0"))), r"inertia zero", 5),
    ("not_pd", robot(link("base"), joint("j", "revolute", "base", "a"),
                     link("a", inertial(I="0.1 0.2 0 0.1 0 0.1"))), r"not positive definite", 5),
    ("triangle", robot(link("base"), joint("j", "revolute", "base", "a"),
                       link("a", inertial(I="0.1 0 0 0.1 0 0.3"))), r"triangle inequality", 5),
    ("negative_mass", robot(link("base"), joint("j", "revolute", "base", "a"),
                            link("a", inertial(m=-1.0))), r"negative mass", 5),
    ("zero_axis", GOOD.replace('axis xyz="0 1 0"', 'axis xyz="0 0 0"'),
     r"<axis> of joint 'j' is zero", 4),
    ("long_axis", GOOD.replace('axis xyz="0 1 0"', 'axis xyz="0 1 1"'), r"has length 1.414", 4),
    ("massless", robot(link("base"), joint("j", "revolute", "base", "a"), link("a")),
     r"link 'a', moved by joint 'j', has no mass", 5),
    ("bad_number", GOOD.replace('xyz="0 0 0" rpy', 'xyz="0 zero 0" rpy', 1),
     r"<origin xyz>: expected 3 finite numbers", 4),
]  # fmt: skip
