"""Reading a URDF file: the XML into links and joints, each with its file and line.

Only what the dynamics need is read (``<link>``'s ``<inertial>``, ``<joint>``'s ``type``,
``<parent>``, ``<child>``, ``<origin>``, ``<axis>``, ``<limit>``, ``<dynamics>``); visual and
collision geometry, transmissions and Gazebo tags are ignored. The XML is parsed by the
standard library's expat (``xml.parsers.expat``, what ``xml.etree`` uses), which gives each
element's line. Every mistake is a :class:`UrdfError` naming ``file:line`` and the element;
checks of the tree itself (roots, loops, inertias) are in :mod:`blocks.urdf.model`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

from cosim.errors import CosimError

MAX_BYTES = 20_000_000  # a URDF of a robot is kilobytes; beyond this it is not one
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
REFUSED_TYPES = {
    "floating": "a floating base is not supported (the base is fixed to the world)",
    "planar": "planar joints are not supported (use two prismatic and one revolute joint)",
}


class UrdfError(CosimError):
    """A URDF file that cannot be read as a robot; the message names file:line and element."""


@dataclass
class Origin:
    """``<origin xyz rpy>``: the pose of a frame in its parent's (m, rad)."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class Inertial:
    """``<inertial>``: mass (kg), the centre-of-mass frame, the inertia about it (kg m^2):
    ``(ixx, ixy, ixz, iyy, iyz, izz)`` in that frame's axes."""

    mass: float
    origin: Origin
    inertia: tuple[float, float, float, float, float, float]
    where: str


@dataclass
class Link:
    name: str
    inertial: Inertial | None
    where: str


@dataclass
class Joint:
    """A ``<joint>``: limits (rad or m; ``None`` where not given), damping (N m s/rad or
    N s/m) and Coulomb friction (N m or N) from ``<dynamics>``."""

    name: str
    type: str
    parent: str
    child: str
    origin: Origin
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None
    damping: float
    friction: float
    where: str
    axis_where: str = ""


@dataclass
class Urdf:
    name: str
    path: Path
    links: dict[str, Link] = field(default_factory=dict)
    joints: list[Joint] = field(default_factory=list)


class _Node:
    __slots__ = ("attrs", "children", "line", "tag")

    def __init__(self, tag: str, attrs: dict[str, str], line: int):
        self.tag = tag
        self.attrs = attrs
        self.line = line
        self.children: list[_Node] = []

    def find(self, tag: str) -> _Node | None:
        return next((c for c in self.children if c.tag == tag), None)


def _parse_xml(data: bytes, where: str) -> _Node:
    parser = expat.ParserCreate()
    stack: list[_Node] = []
    roots: list[_Node] = []

    def start(tag, attrs):
        node = _Node(tag, attrs, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(node)
        stack.append(node)

    def end(tag):
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except expat.ExpatError as e:
        raise UrdfError(
            f"{where}:{e.lineno}: not a URDF file: XML error: {expat.ErrorString(e.code)}"
        ) from None
    return roots[0]


def read_urdf(path: str | Path) -> Urdf:
    """The links and joints of the URDF file at ``path``; :class:`UrdfError` otherwise."""
    path = Path(path)
    try:
        if not path.is_file():
            raise UrdfError(f"{path}: no such URDF file")
        with path.open("rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as e:
        raise UrdfError(f"{path}: cannot read the URDF file: {e.strerror}") from None
    if len(data) > MAX_BYTES:
        raise UrdfError(f"{path}: larger than {MAX_BYTES} bytes: not a URDF file")
    root = _parse_xml(data, str(path))
    if root.tag != "robot":
        raise UrdfError(f"{path}:{root.line}: the root element is <{root.tag}>, expected <robot>")
    out = Urdf(root.attrs.get("name", path.stem), path)
    for node in root.children:
        where = f"{path}:{node.line}"
        if node.tag == "link":
            link = _link(node, where)
            if link.name in out.links:
                raise UrdfError(f"{where}: <link name='{link.name}'> defined twice")
            out.links[link.name] = link
        elif node.tag == "joint":
            joint = _joint(node, where, str(path))
            if any(j.name == joint.name for j in out.joints):
                raise UrdfError(f"{where}: <joint name='{joint.name}'> defined twice")
            out.joints.append(joint)
    if not out.links:
        raise UrdfError(f"{path}:{root.line}: <robot> has no <link>")
    return out


def _name(node: _Node, where: str) -> str:
    name = node.attrs.get("name", "")
    if not name:
        raise UrdfError(f"{where}: <{node.tag}> without a name")
    return name


def _floats(text: str | None, n: int, what: str, where: str, default=None) -> tuple:
    if text is None:
        if default is None:
            raise UrdfError(f"{where}: {what} is missing")
        return default
    parts = text.split()
    try:
        vals = tuple(float(v) for v in parts)
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise UrdfError(f"{where}: {what}: expected {n} finite numbers, got {text!r}")
    return vals


def _origin(node: _Node | None, where: str, path: str) -> Origin:
    if node is None:
        return Origin()
    w = f"{path}:{node.line}"
    return Origin(
        _floats(node.attrs.get("xyz"), 3, "<origin xyz>", w, (0.0, 0.0, 0.0)),
        _floats(node.attrs.get("rpy"), 3, "<origin rpy>", w, (0.0, 0.0, 0.0)),
    )


def _link(node: _Node, where: str) -> Link:
    name = _name(node, where)
    path = where.rsplit(":", 1)[0]
    el = node.find("inertial")
    if el is None:
        return Link(name, None, where)
    w = f"{path}:{el.line}"
    m = el.find("mass")
    if m is None:
        raise UrdfError(f"{w}: <inertial> of link '{name}' has no <mass>")
    (mass,) = _floats(m.attrs.get("value"), 1, f"<mass value> of link '{name}'", w)
    i = el.find("inertia")
    if i is None:
        raise UrdfError(f"{w}: <inertial> of link '{name}' has no <inertia>")
    wi = f"{path}:{i.line}"
    vals = tuple(
        _floats(i.attrs.get(k), 1, f"<inertia {k}> of link '{name}'", wi, (0.0,))[0]
        for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    )
    return Link(name, Inertial(mass, _origin(el.find("origin"), w, path), vals, w), where)


def _joint(node: _Node, where: str, path: str) -> Joint:
    name = _name(node, where)
    jtype = node.attrs.get("type", "")
    if jtype in REFUSED_TYPES:
        raise UrdfError(f"{where}: <joint name='{name}' type='{jtype}'>: {REFUSED_TYPES[jtype]}")
    if jtype not in JOINT_TYPES:
        raise UrdfError(
            f"{where}: <joint name='{name}'>: unknown joint type {jtype!r}; expected one of "
            + ", ".join(JOINT_TYPES)
        )
    if node.find("mimic") is not None:
        raise UrdfError(f"{where}: <joint name='{name}'>: <mimic> joints are not supported")
    ends = {}
    for tag in ("parent", "child"):
        el = node.find(tag)
        if el is None or not el.attrs.get("link"):
            raise UrdfError(f"{where}: <joint name='{name}'> has no <{tag} link=...>")
        ends[tag] = el.attrs["link"]
    ax = node.find("axis")
    axis_where = f"{path}:{ax.line}" if ax is not None else where
    axis = (
        _floats(ax.attrs.get("xyz"), 3, f"<axis xyz> of joint '{name}'", axis_where, (1.0, 0, 0))
        if ax is not None
        else (1.0, 0.0, 0.0)  # the URDF default
    )
    lower = upper = None
    lim = node.find("limit")
    if lim is not None and jtype in ("revolute", "prismatic"):
        wl = f"{path}:{lim.line}"
        lower = _floats(lim.attrs.get("lower"), 1, f"<limit lower> of '{name}'", wl, (0.0,))[0]
        upper = _floats(lim.attrs.get("upper"), 1, f"<limit upper> of '{name}'", wl, (0.0,))[0]
    damping = friction = 0.0
    dyn = node.find("dynamics")
    if dyn is not None:
        wd = f"{path}:{dyn.line}"
        damping = _floats(dyn.attrs.get("damping"), 1, f"<dynamics damping> of '{name}'", wd,
                          (0.0,))[0]  # fmt: skip
        friction = _floats(dyn.attrs.get("friction"), 1, f"<dynamics friction> of '{name}'",
                           wd, (0.0,))[0]  # fmt: skip
        if damping < 0.0 or friction < 0.0:
            raise UrdfError(f"{wd}: <dynamics> of joint '{name}': damping and friction must be "
                            f"at least 0, got {damping!r}, {friction!r}")  # fmt: skip
    return Joint(
        name,
        jtype,
        ends["parent"],
        ends["child"],
        _origin(node.find("origin"), where, path),
        axis,  # type: ignore[arg-type]
        lower,
        upper,
        damping,
        friction,
        where,
        axis_where,
    )
