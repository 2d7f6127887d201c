"""The structure of a URDF file, checked before pinocchio reads it, so that a broken URDF is a one-line error
(`line N: ...`) rather than urdfdom's report of several lines on stderr."""
from __future__ import annotations

import math
from dataclasses import dataclass
from xml.etree import ElementTree
from xml.parsers import expat

import numpy as np

from ..errors import did_you_mean

_URDF_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


class _Element:
    __slots__ = ("tag", "attrib", "line", "children")

    def __init__(self, tag, attrib, line):
        self.tag, self.attrib, self.line, self.children = tag, attrib, line, []

    def find(self, tag):
        return next((c for c in self.children if c.tag == tag), None)


def parse_xml(path: str) -> _Element:
    """The XML tree of a file with the line of every element (ElementTree does not keep lines)."""
    parser = expat.ParserCreate()
    root, stack = [], []

    def start(tag, attrib):
        element = _Element(tag, attrib, parser.CurrentLineNumber)
        (stack[-1].children if stack else root).append(element)
        stack.append(element)

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda tag: stack.pop()
    with open(path, "rb") as fh:
        parser.ParseFile(fh)
    return root[0]


@dataclass
class RootJoint:
    """A massless root link (the `world` of a URDF as published) with one joint, floating or planar, to the
    robot: the URDF's way of saying what hybridc's `base` says."""

    link: str
    joint: str
    type: str  # 'floating' | 'planar'
    child: str
    line: int  # of the <joint>
    axis: tuple  # a planar joint's normal

    @property
    def base(self) -> str | None:
        """The hybridc base this joint stands for, or None (a planar joint whose plane is not x-z)."""
        if self.type == "floating":
            return "floating"
        return "planar" if np.allclose(np.abs(self.axis) / np.linalg.norm(self.axis), (0, 1, 0)) else None


def root_joint(path: str) -> RootJoint | None:
    """The floating or planar joint from a massless root link, or None (also for a file that is not a URDF:
    `urdf_problem` says why)."""
    try:
        robot = parse_xml(path)
    except (expat.ExpatError, OSError):
        return None
    return _root_joint(robot)


def _root_joint(robot: _Element) -> RootJoint | None:
    if robot.tag != "robot":
        return None
    links = [e for e in robot.children if e.tag == "link" and e.attrib.get("name")]
    joints = [e for e in robot.children if e.tag == "joint"]
    end = lambda e, role: (e.find(role).attrib.get("link") if e.find(role) is not None else None)
    children = {end(e, "child") for e in joints}
    roots = [e for e in links if e.attrib["name"] not in children]
    if len(roots) != 1:
        return None
    name = roots[0].attrib["name"]
    below = [e for e in joints if end(e, "parent") == name]
    if len(below) != 1 or below[0].attrib.get("type") not in ("floating", "planar") or not end(below[0], "child"):
        return None
    try:
        if _mass(roots[0])[0] != 0:  # a root with mass is a body of the robot, not the world
            return None
        axis = tuple(float(v) for v in below[0].find("axis").attrib.get("xyz", "1 0 0").split()) \
            if below[0].find("axis") is not None else (1.0, 0.0, 0.0)
    except ValueError:
        return None  # urdf_problem reports the number
    if len(axis) != 3 or not np.all(np.isfinite(axis)) or not np.any(axis):
        return None
    j = below[0]
    return RootJoint(name, j.attrib.get("name", ""), j.attrib["type"], end(j, "child"), j.line, axis)


def _without_root_joint(robot: _Element, base: str) -> _Element:
    """`robot` without the root link and joint that `base` stands for: hybridc's own base replaces them."""
    found = _root_joint(robot)
    if found is None or found.base != base:
        return robot
    out = _Element(robot.tag, robot.attrib, robot.line)
    out.children = [e for e in robot.children if not (e.tag == "link" and e.attrib.get("name") == found.link)
                    and not (e.tag == "joint" and e.attrib.get("name") == found.joint)]
    return out


def without_root_joint_xml(path: str, found: RootJoint) -> str:
    """The URDF text of `path` without the root link and joint `found`, for pinocchio to read."""
    tree = ElementTree.parse(path)
    robot = tree.getroot()
    for e in list(robot):
        if (e.tag == "link" and e.get("name") == found.link) or (e.tag == "joint" and e.get("name") == found.joint):
            robot.remove(e)
    return ElementTree.tostring(robot, encoding="unicode")


def urdf_problem(path: str, base: str = "floating") -> str | None:
    """Why the URDF at `path` cannot be read, in one line (`line N: ...`), or None if it is a well-formed URDF
    tree: XML, a <robot> with named links and joints whose parent and child are links, limits on revolute and
    prismatic joints, finite numeric attributes, one root link that every link hangs from, and a physical
    inertia on every body that moves (`base` 'fixed' holds the root link to the world)."""
    try:
        robot = parse_xml(path)
    except expat.ExpatError as exc:
        return f"not well-formed XML: {expat.ErrorString(exc.code)} at line {exc.lineno}, column {exc.offset + 1}"
    except OSError as exc:
        return exc.strerror or str(exc)
    if robot.tag != "robot":
        return f"line {robot.line}: the root element is <{robot.tag}>, expected <robot>"
    if not robot.attrib.get("name"):
        return f"line {robot.line}: <robot> has no name attribute"
    robot = _without_root_joint(robot, base)
    links = {}
    for e in robot.children:
        if e.tag == "link":
            name = e.attrib.get("name")
            if not name:
                return f"line {e.line}: <link> has no name attribute"
            if name in links:
                return f"line {e.line}: duplicate link '{name}' (first at line {links[name].line})"
            links[name] = e
    number_attributes = {"origin": ("xyz", "rpy"), "axis": ("xyz",), "mass": ("value",),
                         "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
                         "limit": ("lower", "upper", "effort", "velocity")}

    def bad_number(e):
        for child in [e] + e.children:
            for key in number_attributes.get(child.tag, ()):
                if key in child.attrib:
                    text = child.attrib[key]
                    try:
                        values = [float(v) for v in text.split()]
                    except ValueError:
                        values = []
                    if len(values) != (3 if key in ("xyz", "rpy") else 1):
                        return f"line {child.line}: <{child.tag} {key}=\"{text}\">: expected " + \
                               ("3 numbers" if key in ("xyz", "rpy") else "a number")
                    if not all(math.isfinite(v) for v in values):
                        return f"line {child.line}: <{child.tag} {key}=\"{text}\">: expected " + \
                               ("3 finite numbers" if key in ("xyz", "rpy") else "a finite number")
            if child is not e:
                found = bad_number(child)
                if found:
                    return found
        return None

    for e in links.values():
        found = bad_number(e)
        if found:
            return found
    joints, parent_of = {}, {}
    for e in robot.children:
        if e.tag != "joint":
            continue
        name = e.attrib.get("name")
        if not name:
            return f"line {e.line}: <joint> has no name attribute"
        if name in joints:
            return f"line {e.line}: duplicate joint '{name}' (first at line {joints[name].line})"
        joints[name] = e
        kind = e.attrib.get("type")
        if kind not in _URDF_JOINT_TYPES:
            got = f"type '{kind}'" if kind else "no type"
            hint = did_you_mean(kind, _URDF_JOINT_TYPES) if kind else None
            return f"line {e.line}: joint '{name}' has {got}; expected one of {', '.join(_URDF_JOINT_TYPES)}" + \
                (f"; {hint}" if hint else "")
        ends = {}
        for role in ("parent", "child"):
            ref = e.find(role)
            link = ref.attrib.get("link") if ref is not None else None
            if not link:
                return f"line {e.line}: joint '{name}' has no <{role} link=\"...\"/>"
            if link not in links:
                hint = did_you_mean(link, links)
                return f"line {ref.line}: joint '{name}' names {role} link '{link}', which is not a link of the " \
                       f"URDF" + (f"; {hint}" if hint else "")
            ends[role] = link
        if ends["child"] in parent_of:
            return f"line {e.line}: link '{ends['child']}' is the child of two joints, '{parent_of[ends['child']]}' " \
                   f"and '{name}'"
        parent_of[ends["child"]] = name
        if kind in ("revolute", "prismatic"):
            limit = e.find("limit")
            if limit is None:
                return f"line {e.line}: {kind} joint '{name}' has no <limit lower=... upper=... effort=... " \
                       "velocity=.../>"
            for key in ("effort", "velocity"):
                if key not in limit.attrib:
                    return f"line {limit.line}: the <limit> of joint '{name}' has no {key} attribute"
        found = bad_number(e)
        if found:
            return found
    if not links:
        return f"line {robot.line}: <robot> has no <link>"
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        if not roots:
            return "the joints form a loop: every link is the child of a joint"
        return f"{len(roots)} links are the child of no joint ({', '.join(roots)}); a URDF is a tree with one root link"
    children = {}
    for e in joints.values():
        children.setdefault(e.find("parent").attrib["link"], []).append(e.find("child").attrib["link"])
    seen, todo = set(), [roots[0]]
    while todo:
        name = todo.pop()
        seen.add(name)
        todo += [c for c in children.get(name, []) if c not in seen]
    lost = [name for name in links if name not in seen]
    if lost:
        return f"link '{lost[0]}' is not connected to the root link '{roots[0]}': the joints form a loop"
    return _inertia_problem(links, joints, parent_of, held=base == "fixed")


def _mass(link) -> tuple:
    """(mass in kg, the element to point at) of a <link>: one without <inertial> has none."""
    inertial = link.find("inertial")
    mass = inertial.find("mass") if inertial is not None else None
    if mass is None or "value" not in mass.attrib:
        return 0.0, link
    return float(mass.attrib["value"]), mass


def _bodies(links, joints, parent_of) -> dict:
    """{link: the link that heads its rigid body}: a fixed joint merges its child into the parent's body, as
    pinocchio does, so a massless frame link on a fixed joint is part of the body that carries it."""
    head = {}
    for name in links:
        top = name
        while top in parent_of and joints[parent_of[top]].attrib["type"] == "fixed":
            top = joints[parent_of[top]].find("parent").attrib["link"]
        head[name] = top
    return head


def _inertia_problem(links, joints, parent_of, held: bool) -> str | None:
    """A moving body needs a mass > 0, and each of its links with mass a positive definite inertia whose
    principal moments satisfy the triangle inequality. A body held to the world (the root of a fixed base) is
    left alone: its inertia never enters the dynamics."""
    head = _bodies(links, joints, parent_of)
    root = next(name for name in links if name not in parent_of)
    moving = [name for name in links if not (held and head[name] == root)]
    for name in moving:
        mass, where = _mass(links[name])
        if mass < 0:
            return f"line {where.line}: link '{name}': mass {mass:g} kg; a moving link needs a mass > 0"
    for name in moving:
        if head[name] != name:
            continue
        fixed = [other for other in links if head[other] == name and other != name]
        if _mass(links[name])[0] + sum(_mass(links[other])[0] for other in fixed) <= 0:
            where = _mass(links[name])[1]
            found = "mass 0 kg" if where.tag == "mass" else "no <inertial>, so mass 0 kg"
            if fixed:
                found += f", and the links fixed to it ({', '.join(fixed)}) have none either"
            return f"line {where.line}: link '{name}': {found}; a moving link needs a mass > 0"
    for name in moving:
        if _mass(links[name])[0] > 0:
            found = _tensor_problem(name, links[name].find("inertial"))
            if found:
                return found
    return None


def _tensor_problem(name: str, inertial) -> str | None:
    """Why the <inertia> of a link with mass is not that of a rigid body, or None."""
    e = inertial.find("inertia")
    if e is None:
        e = inertial  # no <inertia>: every moment is 0
    get = lambda key: float(e.attrib.get(key, 0.0))
    tensor = np.array([[get("ixx"), get("ixy"), get("ixz")],
                       [get("ixy"), get("iyy"), get("iyz")],
                       [get("ixz"), get("iyz"), get("izz")]])
    moments = np.linalg.eigvalsh(tensor)
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] <= 0:
        return f"line {e.line}: link '{name}': inertia with principal moments {shown} kg m^2; a link with mass " \
               "needs a positive definite inertia (all principal moments > 0)"
    slack = 1e-9 * moments.sum()  # a thin plate meets the inequality with equality, up to rounding
    if moments[0] + moments[1] < moments[2] - slack:
        return f"line {e.line}: link '{name}': inertia with principal moments {shown} kg m^2 breaks the triangle " \
               "inequality; each principal moment must be at most the sum of the other two"
    return None
