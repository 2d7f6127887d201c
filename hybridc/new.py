"""`hybridc new`: a commented starting spec for a robot, from its URDF.

The spec has the robot's joints, the chosen base (by default the one that the URDF's root joint from a world
link stands for), named points at the feet (the lowest chain ends, on their soles), one domain with the first
foot in contact and an impact edge back to the same domain with the model's mirror as relabelling (left and
right swapped, rolls and yaws negated), a cost, bounds (a torque bound per joint from the URDF's efforts), and
EMPTY outputs with the count that eq. (16) asks for and a suggestion to uncomment. Once the outputs are filled
in it passes `hybridc check`.
"""
from __future__ import annotations

import math
import os
import re

import jinja2
import numpy as np
import pinocchio as pin

from .codegen.emit import TEMPLATES
from .errors import SpecError
from .fileio import file_problem
from .model.mirror import is_right as _is_right, mirror_name as _mirror, propose_relabel
from .model.limits import effort_bound, effort_rule, robot_length
from .model.multibody import load_multibody, root_joint_mismatch
from .model.numeric import PinocchioModel
from .model.urdf import parse_xml, root_joint

BASES = ("planar", "floating", "fixed")
_IDENTIFIER = re.compile(r"[^A-Za-z0-9_]+")

def _identifier(text: str) -> str:
    out = _IDENTIFIER.sub("_", text).strip("_") or "robot"
    return f"robot_{out}" if out[0].isdigit() else out


def _tree(urdf: str, world=None) -> tuple:
    """(root link, leaf links in file order, {child link: (joint name, type, axis, parent link)}) of the URDF,
    without the root link and joint `world` (a `RootJoint`) that the base replaces."""
    robot = parse_xml(urdf)
    links = [e.attrib["name"] for e in robot.children if e.tag == "link"
             and not (world and e.attrib["name"] == world.link)]
    parents, up = set(), {}
    for e in robot.children:
        if e.tag == "joint" and not (world and e.attrib["name"] == world.joint):
            parent, child = e.find("parent").attrib["link"], e.find("child").attrib["link"]
            axis = e.find("axis").attrib.get("xyz", "1 0 0") if e.find("axis") is not None else "1 0 0"
            parents.add(parent)
            up[child] = (e.attrib["name"], e.attrib["type"], tuple(float(v) for v in axis.split()), parent)
    root = next(name for name in links if name not in up)
    return root, [name for name in links if name not in parents and name != root], up


def _origin(e) -> tuple:
    """(rotation, translation) of an element's <origin> (identity without one)."""
    o = e.find("origin") if e is not None else None
    xyz = [float(v) for v in o.attrib.get("xyz", "0 0 0").split()] if o is not None else [0.0] * 3
    rpy = [float(v) for v in o.attrib.get("rpy", "0 0 0").split()] if o is not None else [0.0] * 3
    return pin.rpy.rpyToMatrix(*rpy), np.array(xyz)


def _lowest_geometry(urdf: str, num, link: str):
    """The lowest point, at q = 0, of the link's collision (else visual) boxes, cylinders and spheres, in the
    world frame: below the centre of the lowest shape. None if the link has no such shape (meshes are not
    read)."""
    element = next((e for e in parse_xml(urdf).children if e.tag == "link" and e.attrib.get("name") == link), None)
    if element is None:
        return None
    shapes = [e for e in element.children if e.tag == "collision"] or \
        [e for e in element.children if e.tag == "visual"]
    rot_l = num.link_rotation(np.zeros(num.mb.n), link)
    pos_l = num.point(np.zeros(num.mb.n), link, (0, 0, 0))
    best = None
    for shape in shapes:
        geometry = shape.find("geometry")
        kinds = {c.tag: c for c in geometry.children} if geometry is not None else {}
        rot, pos = _origin(shape)
        rot, centre = rot_l @ rot, pos_l + rot_l @ pos
        try:
            if "box" in kinds:
                half = 0.5 * np.abs(np.array([float(v) for v in kinds["box"].attrib["size"].split()]))
                depth = float(np.abs(rot[2]) @ half)
            elif "cylinder" in kinds:
                r, length = float(kinds["cylinder"].attrib["radius"]), float(kinds["cylinder"].attrib["length"])
                a = abs(float(rot[2, 2]))
                depth = 0.5 * length * a + r * math.sqrt(max(0.0, 1.0 - a * a))
            elif "sphere" in kinds:
                depth = float(kinds["sphere"].attrib["radius"])
            else:
                continue
        except (KeyError, ValueError):
            continue
        low = centre - np.array([0.0, 0.0, depth])
        if best is None or low[2] < best[2]:
            best = low
    return best


def _feet(urdf: str, mb, num, leaves: list) -> list:
    """[(link, offset, sole height)] of the feet: one per rigid body that a chain ends in, at the lowest point of
    its collision or visual shapes if it has any, else at the lowest of its chain ends (the one nearest below
    the body's origin among equals); the feet are the bodies whose sole is within 2 cm of the lowest."""
    q0 = np.zeros(mb.n)
    bodies = {}
    for leaf in leaves:
        bodies.setdefault(mb.links[leaf].joint, []).append(leaf)
    found = []
    for body, ends in bodies.items():
        links = [name for name, link in mb.links.items() if link.joint == body]
        soles = [(link, low) for link in links for low in [_lowest_geometry(urdf, num, link)] if low is not None]
        if soles:
            link, low = min(soles, key=lambda s: s[1][2])
            offset = num.link_rotation(q0, link).T @ (low - num.point(q0, link, (0, 0, 0)))
            found.append((link, offset, float(low[2])))
            continue
        origin = num.point(q0, _body_head(mb, body), (0, 0, 0))
        at = {leaf: num.point(q0, leaf, (0, 0, 0)) for leaf in ends}
        lowest = min(p[2] for p in at.values())
        leaf = min((leaf for leaf in ends if at[leaf][2] <= lowest + 1e-9),
                   key=lambda leaf: float(np.linalg.norm((at[leaf] - origin)[:2])))
        found.append((leaf, np.zeros(3), float(at[leaf][2])))
    if not found:
        return []
    ground = min(f[2] for f in found)
    return [f for f in found if f[2] <= ground + 0.02]


def _body_head(mb, body: int) -> str:
    return next(name for name, link in mb.links.items() if link.joint == body)


def _torque_bounds(mb, actuated, bound: float) -> tuple:
    """(the `all` effort, {joint: effort} where it differs, joints without an effort, {joint: URDF effort} of the
    placeholders) from the URDF's limits. An effort above `bound` (model/limits.py) is a placeholder: the bound
    takes its place, rounded to two digits."""
    efforts, placeholders = {}, {}
    rounded = float(f"{bound:.2g}")
    for j in mb.joints:
        if j.name in actuated:
            e = float(mb.pin_model.effortLimit[mb.pin_model.joints[j.pin_joint].idx_v])
            efforts[j.name] = e if math.isfinite(e) and e > 0 else None
            if efforts[j.name] is not None and e > bound:
                placeholders[j.name], efforts[j.name] = e, rounded
    known = [e for e in efforts.values() if e is not None]
    if not known:
        return 100.0, {}, [name for name in efforts], {}
    common = max(sorted(set(known)), key=known.count)  # the most common effort; the smallest among equals
    return common, {name: e for name, e in efforts.items() if e is not None and e != common}, \
        [name for name, e in efforts.items() if e is None], placeholders


def _flow(items: list, indent: int, width: int = 114) -> str:
    """A YAML flow list, wrapped to `width` with its continuation lines at `indent` + 1."""
    lines, line = [], "["
    for k, item in enumerate(items):
        text = item + (", " if k < len(items) - 1 else "")
        if len(line) > 1 and indent + len(line) + len(text.rstrip()) > width:
            lines.append(line.rstrip())
            line = " "
        line += text
    lines.append(line + "]")
    return ("\n" + " " * indent).join(lines)


def choose_base(urdf: str, base: str | None) -> tuple:
    """(base, why): the base asked for, else the one the URDF's root joint stands for, else planar. A base that
    the root joint contradicts is the user's error."""
    found = root_joint(urdf) if file_problem(urdf) is None else None
    if found is not None and base is not None and found.base != base:
        message, hint = root_joint_mismatch(found, urdf, base)
        raise SpecError(None, message.replace("expected base:", "expected --base"),
                        hint.replace("base: ", "--base ", 1))
    if base is not None:
        return base, ""
    if found is not None and found.base is not None:
        return found.base, f"the URDF's root joint '{found.joint}' is {found.type}"
    return "planar", ""


def _leg_angle(up: dict, foot: str, coordinates) -> str | None:
    """The absolute angle of the virtual leg from the hip to `foot`, BaseRotY + hip + knee / 2 (exact when the
    thigh and the shin are as long), if the leg is a hip and a knee pitching about +y; else None."""
    chain, link = [], foot
    while link in up:
        name, kind, axis, link = up[link]
        if kind != "fixed":
            chain.insert(0, (name, kind, axis))
    if "BaseRotY" not in coordinates or len(chain) != 2:
        return None
    if any(kind not in ("revolute", "continuous") or axis != (0.0, 1.0, 0.0) for _, kind, axis in chain):
        return None
    return f"BaseRotY: 1.0, {chain[0][0]}: 1.0, {chain[1][0]}: 0.5"


def new_spec(urdf: str, base: str | None = None, spec_file: str | None = None) -> str:
    """The text of a starting spec for the robot of `urdf` with `base` (None: the base that the URDF's root joint
    stands for, else planar; `choose_base`), to be written to `spec_file` (the URDF path in it is relative to
    that file's directory; to the working directory without one)."""
    problem = file_problem(urdf)
    if problem is not None:
        raise SpecError(None, f"URDF file '{urdf}' {problem}")
    base, _ = choose_base(urdf, base)
    mb = load_multibody(urdf, base)  # checks the URDF's structure first
    root, leaves, up = _tree(urdf, root_joint(urdf) if base != "fixed" else None)
    leaves = [name for name in leaves if name in mb.links]
    num = PinocchioModel(mb)
    # the feet only: the points that the contacts and the guard use. The right side first: it is the stance
    # leg, as in specs/rabbit.yaml
    feet = _feet(urdf, mb, num, leaves)
    feet.sort(key=lambda f: (0 if _is_right(f[0]) else 1))
    points = [{"name": _identifier(link), "link": link,
               "offset": ", ".join(f"{0.0 if abs(v) < 5e-7 else v:.6g}" for v in offset)}
              for link, offset, _ in feet]
    hip_point = "hip" if "hip" not in [p["name"] for p in points] else "base_origin"
    contact = base != "fixed" and points
    stance = points[0] if contact else None
    swing = None
    if len(points) > 1:  # the other side's foot, or else the next one
        other = _mirror(points[0]["link"], [p["link"] for p in points]) or points[1]["link"]
        swing = next(p for p in points if p["link"] == other)
        points = [points[0], swing]

    actuated = list(mb.actuable)
    n, m = mb.n, len(actuated)
    n_v = (2 if base == "planar" else 3) if stance else 0
    n_outputs = m if m <= n - n_v else n - n_v
    rel = "<=" if m <= n - n_v else ">"
    eq16 = f"m = {m} actuated joints {rel} n - n_v = {n} - {n_v}"
    eq16 += f" (the stance contact holds {n_v} coordinates)" if n_v else ""
    # every admissible direction driven: position outputs alone would fix q, and a velocity output (eq. 17) moves
    # the phase variable along the one direction they leave
    velocity = m >= n - n_v
    if velocity:
        n_outputs -= 1
        eq16 += ", less the velocity output"
    swaps, negate = propose_relabel(mb)

    # the hip height: the base link's origin above the lowest sole, with the joints at 0
    leg = -min(f[2] for f in feet) if feet and min(f[2] for f in feet) < 0 else 1.0
    coordinate_bounds = []
    if base != "fixed":
        coordinate_bounds.append(("BasePosZ", f"{0.5 * leg:.2f}", f"{1.05 * leg:.2f}",
                                  f"TODO: the hip height; the legs are {leg:.2f} m long when straight"))
        coordinate_bounds.append(("BaseRotY", "-0.6", "0.6", "the base link's pitch"))
    if base == "floating":
        coordinate_bounds.append(("BaseRotX", "-0.3", "0.3", "the base link's roll"))
    length = robot_length(mb, [num.point(np.zeros(mb.n), link, offset) for link, offset, _ in feet])
    common, torques, no_effort, placeholders = _torque_bounds(mb, actuated, effort_bound(mb.total_mass, 9.81, length))
    placeholder_note = ""
    if placeholders:
        shown = sorted(set(placeholders.values()))
        placeholder_note = (f"TODO: the URDF's effort of {', '.join(placeholders)}, "
                            f"{' or '.join(f'{e:g}' for e in shown)} N m, looks like a placeholder; instead, "
                            f"{effort_rule(mb.total_mass, 9.81, length)} (rounded): give the motors' limits")

    leg_angle = _leg_angle(up, stance["link"], mb.coordinates) if stance else None
    if leg_angle is not None:
        phase = leg_angle
    elif base != "fixed":
        phase = f"{hip_point}.x: 1.0"
    else:
        phase = f"{(actuated or mb.coordinates)[0]}: 1.0"
    spec_dir = os.path.dirname(os.path.abspath(spec_file)) if spec_file else os.getcwd()
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), keep_trailing_newline=True,
                             undefined=jinja2.StrictUndefined)
    name = _identifier(mb.name or os.path.splitext(os.path.basename(urdf))[0])
    return env.get_template("new_spec.yaml.j2").render(
        name=name, robot=mb.name, spec_file=os.path.basename(spec_file) if spec_file else "SPEC.yaml",
        coordinates=mb.coordinates, urdf=os.path.relpath(os.path.abspath(urdf), spec_dir), base=base,
        base_comment={"planar": "                 # BasePosX, BasePosZ (m), BaseRotY (rad): the sagittal plane",
                      "floating": "               # BasePosX/Y/Z (m), BaseRotZ/Y/X (rad, Z-Y-X Euler angles)",
                      "fixed": "                  # no base coordinates"}[base],
        points=points, hip_point=hip_point, root_link=root,
        domain="right_stance" if stance and _is_right(stance["link"]) else "stance",
        actuated=actuated, stance=stance, swing=swing if contact else None,
        contact_holds={"planar": "x and z", "floating": "x, y and z", "fixed": ""}[base],
        phase=phase, leg_angle=leg_angle is not None,
        n_outputs=n_outputs, eq16=eq16, velocity=velocity,
        outputs=[a for a in actuated if not (velocity and phase.startswith(f"{a}:"))][:n_outputs],
        guard_point=(swing or (points[0] if points else None) or {"name": hip_point})["name"],
        edge="foot_strike" if swing else "step", impact="plastic" if contact else "none",
        impact_comment="            # a plastic impact of the swing foot (eqs. 37-38)" if contact else "",
        swap=_flow([f"[{a}, {b}]" for a, b in swaps], 14), negate=_flow(negate, 16), free=["BasePosX"] if base != "fixed" else [],
        torque=f"{common:g}", torques=[(name, f"{e:g}") for name, e in torques.items()], no_effort=no_effort,
        placeholder_note=placeholder_note,
        coordinate_bounds=coordinate_bounds)
