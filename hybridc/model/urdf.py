"""The structure of a URDF file, checked before pinocchio reads it, so that a broken URDF is a one-line error
(`line N: ...`) rather than urdfdom's report of several lines on stderr."""
from __future__ import annotations

from xml.parsers import expat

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


def urdf_problem(path: str) -> str | None:
    """Why the URDF at `path` cannot be read, in one line (`line N: ...`), or None if it is a well-formed URDF
    tree: XML, a <robot> with named links and joints whose parent and child are links, limits on revolute and
    prismatic joints, numeric attributes, and one root link that every link hangs from."""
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
    return None
