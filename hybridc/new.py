"""`hybridc new`: a commented starting spec for a robot, from its URDF.

The spec has the robot's joints, the chosen base, named points at the ends of the URDF's chains (the feet of a
legged robot), one domain with the first foot in contact and an impact edge back to the same domain with the
left and right joints swapped, a cost, bounds, and EMPTY outputs with the count that eq. (16) asks for and a
suggestion to uncomment. Once the outputs are filled in it passes `hybridc check`.
"""
from __future__ import annotations

import math
import os
import re

import jinja2
import numpy as np

from .codegen.emit import TEMPLATES
from .errors import SpecError
from .fileio import file_problem
from .model.multibody import load_multibody
from .model.numeric import PinocchioModel
from .model.urdf import parse_xml

BASES = ("planar", "floating", "fixed")
_IDENTIFIER = re.compile(r"[^A-Za-z0-9_]+")

# left <-> right in the common spellings of joint names
_MIRRORS = [(re.compile(p), r) for p, r in (
    (r"right", "left"), (r"left", "right"), (r"Right", "Left"), (r"Left", "Right"), (r"RIGHT", "LEFT"),
    (r"LEFT", "RIGHT"), (r"^r_", "l_"), (r"^l_", "r_"), (r"_r$", "_l"), (r"_l$", "_r"), (r"^R(?=[A-Z])", "L"),
    (r"^L(?=[A-Z])", "R"))]


def _mirror(name: str, names) -> str | None:
    """The name of the other side's joint or link, if there is one."""
    for pattern, repl in _MIRRORS:
        if pattern.search(name):
            other = pattern.sub(repl, name, count=1)
            if other != name and other in names:
                return other
    return None


def _is_right(name: str) -> bool:
    return bool(re.search(r"right|Right|RIGHT|^r_|_r$|^R(?=[A-Z])", name))


def _identifier(text: str) -> str:
    out = _IDENTIFIER.sub("_", text).strip("_") or "robot"
    return f"robot_{out}" if out[0].isdigit() else out


def _tree(urdf: str) -> tuple:
    """(root link, leaf links in file order, {child link: (joint name, type, axis, parent link)}) of the URDF."""
    robot = parse_xml(urdf)
    links = [e.attrib["name"] for e in robot.children if e.tag == "link"]
    parents, up = set(), {}
    for e in robot.children:
        if e.tag == "joint":
            parent, child = e.find("parent").attrib["link"], e.find("child").attrib["link"]
            axis = e.find("axis").attrib.get("xyz", "1 0 0") if e.find("axis") is not None else "1 0 0"
            parents.add(parent)
            up[child] = (e.attrib["name"], e.attrib["type"], tuple(float(v) for v in axis.split()), parent)
    root = next(name for name in links if name not in up)
    return root, [name for name in links if name not in parents and name != root], up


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


def new_spec(urdf: str, base: str = "planar", spec_file: str | None = None) -> str:
    """The text of a starting spec for the robot of `urdf` with `base`, to be written to `spec_file` (the URDF
    path in it is relative to that file's directory; to the working directory without one)."""
    problem = file_problem(urdf)
    if problem is not None:
        raise SpecError(None, f"URDF file '{urdf}' {problem}")
    mb = load_multibody(urdf, base)  # checks the URDF's structure first
    root, leaves, up = _tree(urdf)
    leaves = [name for name in leaves if name in mb.links]
    # the right side first: it is the stance leg, as in specs/rabbit.yaml
    leaves.sort(key=lambda name: (0 if _is_right(name) else 1))
    point_names = {link: _identifier(link) for link in leaves}  # a point is named after its link
    points = [{"name": point_names[link], "link": link} for link in leaves]
    hip_point = "hip" if "hip" not in point_names.values() else "base_origin"
    contact = base != "fixed" and points
    stance = points[0] if contact else None
    swing = None
    if len(points) > 1:  # the other side's foot, or else the next chain end
        other = _mirror(points[0]["link"], leaves) or points[1]["link"]
        swing = next(p for p in points if p["link"] == other)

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
    swaps, seen = [], set()
    for name in actuated:
        other = _mirror(name, actuated)
        if other and name not in seen and other not in seen:
            pair = (name, other) if _is_right(name) else (other, name)
            swaps.append(pair)
            seen.update(pair)

    # the hip height: the base link's origin above the lowest chain end, with the joints at 0
    num = PinocchioModel(mb)
    heights = [-float(num.point(np.zeros(n), link, (0, 0, 0))[2]) for link in leaves]
    leg = max(heights) if heights and max(heights) > 0 else 1.0
    coordinate_bounds = []
    if base != "fixed":
        coordinate_bounds.append(("BasePosZ", f"{0.5 * leg:.2f}", f"{1.05 * leg:.2f}",
                                  f"TODO: the hip height; the legs are {leg:.2f} m long when straight"))
        coordinate_bounds.append(("BaseRotY", "-0.6", "0.6", "the base link's pitch"))
    if base == "floating":
        coordinate_bounds.append(("BaseRotX", "-0.3", "0.3", "the base link's roll"))
    efforts = [float(mb.pin_model.effortLimit[mb.pin_model.joints[j.pin_joint].idx_v]) for j in mb.joints
               if j.name in actuated]
    efforts = [e for e in efforts if math.isfinite(e) and e > 0]
    torque = f"{max(efforts):g}" if efforts else "100"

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
        swaps=swaps, free=["BasePosX"] if base != "fixed" else [],
        torque=torque, coordinate_bounds=coordinate_bounds)
