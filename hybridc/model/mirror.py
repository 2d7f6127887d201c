"""The sagittal mirror y -> -y of a robot: the relabelling of its coordinates that maps the model onto itself.

A symmetric gait's impact map swaps left and right and changes the sign of the coordinates that the mirror
flips (eq. 15). Under M = diag(1, -1, 1) a rotation about an axis a becomes the rotation about -M a (an angular
velocity is a pseudovector), a translation along a the translation along M a. So coordinate i, mirrored onto
coordinate j, keeps its sign when j's axis is -M a_i (revolute) or M a_i (prismatic), and changes it when the
axis is the opposite. On the mid-plane (j = i): rotations about x or z and translations along y change sign,
rotations about y do not, which gives the base's BasePosY, BaseRotZ and BaseRotX. Everything is compared at
q = 0, which the relabelling maps to itself: if the mirrored bodies and joints agree there, they agree at every
q.
"""
from __future__ import annotations

import re

import numpy as np

MIRROR = np.diag([1.0, -1.0, 1.0])

# left <-> right in the common spellings of joint and link names
_MIRRORS = [(re.compile(p), r) for p, r in (
    (r"right", "left"), (r"left", "right"), (r"Right", "Left"), (r"Left", "Right"), (r"RIGHT", "LEFT"),
    (r"LEFT", "RIGHT"), (r"^r_", "l_"), (r"^l_", "r_"), (r"_r$", "_l"), (r"_l$", "_r"), (r"^R(?=[A-Z])", "L"),
    (r"^L(?=[A-Z])", "R"))]


def mirror_name(name: str, names) -> str | None:
    """The name of the other side's joint or link, if there is one."""
    for pattern, repl in _MIRRORS:
        if pattern.search(name):
            other = pattern.sub(repl, name, count=1)
            if other != name and other in names:
                return other
    return None


def is_right(name: str) -> bool:
    return bool(re.search(r"right|Right|RIGHT|^r_|_r$|^R(?=[A-Z])", name))


def _frames(mb) -> list:
    """[(rotation, origin)] of every joint's frame in the world at q = 0 (its body's frame there)."""
    out = []
    for j in mb.joints:
        rot, pos = (np.eye(3), np.zeros(3)) if j.parent < 0 else out[j.parent]
        out.append((rot @ j.rotation, pos + rot @ j.translation))
    return out


def robot_size(mb) -> float:
    """The farthest joint origin from the base's at q = 0: the length the mirror's tolerances scale with."""
    frames = _frames(mb)
    return max(float(np.linalg.norm(pos - frames[0][1])) for _, pos in frames)


def _mirrored_axis(kind: str, axis: np.ndarray) -> np.ndarray:
    return MIRROR @ axis if kind == "prismatic" else -MIRROR @ axis


def _sign(mb, frames, i: int, j: int) -> float:
    """+1 if the mirror of coordinate i's motion is coordinate j's, -1 if it is its opposite, 0 if neither."""
    a_i = frames[i][0] @ mb.joints[i].axis
    a_j = frames[j][0] @ mb.joints[j].axis
    c = float(np.dot(a_j, _mirrored_axis(mb.joints[i].kind, a_i)))
    return float(np.sign(c)) if abs(abs(c) - 1.0) < 1e-6 else 0.0


def propose_relabel(mb, tol: float = 1e-6) -> tuple:
    """(swap pairs (right, left), negated coordinates) of the mirror: joints paired by their names, then by
    their positions (mirrored, with mirrored parents) for names that do not say their side; and the signs from
    the joint axes."""
    frames = _frames(mb)
    names = mb.coordinates
    partner = {}
    for name in mb.actuable:
        other = mirror_name(name, mb.actuable)
        if other and name not in partner and other not in partner:
            partner[name], partner[other] = other, name
    for i in range(mb.n):  # parents come first, so a joint's parent is paired before the joint
        a = mb.joints[i]
        if a.name in partner or a.name not in mb.actuable or abs(frames[i][1][1]) <= tol:
            continue
        for j in range(i + 1, mb.n):
            b = mb.joints[j]
            parent_a = names[a.parent] if a.parent >= 0 else None
            parent_b = names[b.parent] if b.parent >= 0 else None
            if b.name in partner or b.name not in mb.actuable or b.kind != a.kind or \
                    partner.get(parent_a, parent_a) != parent_b or \
                    np.linalg.norm(MIRROR @ frames[i][1] - frames[j][1]) > tol or _sign(mb, frames, i, j) == 0:
                continue
            partner[a.name], partner[b.name] = b.name, a.name
            break
    swap, negate = [], []
    for i, name in enumerate(names):
        other = partner.get(name, name)
        if name in partner and (name, other) not in swap and (other, name) not in swap:
            right_first = is_right(name) if is_right(name) != is_right(other) else frames[i][1][1] < 0
            swap.append((name, other) if right_first else (other, name))
        if _sign(mb, frames, i, names.index(other)) < 0:
            negate.append(name)
    return swap, negate


def _parent(mb, i: int) -> str:
    return f"'{mb.joints[i].name}'" if i >= 0 else "the world"


def _body_link(mb, i: int) -> str:
    """The URDF link that heads the body of coordinate i (the first link attached to it)."""
    return next((link.name for link in mb.links.values() if link.joint == i), mb.joints[i].name)


def mirror_problem(mb, swap, negate, mass_tol: float = 0.02, inertia_tol: float = 0.05,
                   length_tol: float = 0.01) -> str | None:
    """Why the relabelling (swap pairs, negated coordinates) is not a mirror symmetry of the model, naming the
    first joint or link (in the order of the tree) that breaks it; None if it is one. Masses are compared to
    `mass_tol` relative, the centres of mass and the joints' origins to `length_tol` of the robot's size (the
    farthest joint origin from the base's at q = 0), the inertias to `inertia_tol` of the larger principal
    moment: a robot built from CAD is symmetric to about that (DURUS's torso has products of inertia of 4 % of
    its largest moment). A planar base moves in the x-z plane, so there only x, z and the inertia about y
    matter."""
    frames = _frames(mb)
    names = mb.coordinates
    sigma = {i: i for i in range(mb.n)}
    for a, b in swap:
        sigma[names.index(a)], sigma[names.index(b)] = names.index(b), names.index(a)
    sign = {i: (-1.0 if names[sigma[i]] in negate else 1.0) for i in range(mb.n)}
    planar = mb.base == "planar"
    seen = [0, 2] if planar else [0, 1, 2]
    length_tol *= robot_size(mb)

    def length(u, v) -> float:
        return float(np.linalg.norm((u - v)[seen]))

    for i, joint in enumerate(mb.joints):
        j = sigma[i]
        other = mb.joints[j]
        mirrored = f"'{other.name}'" if j != i else "itself"
        parent_i = sigma[joint.parent] if joint.parent >= 0 else -1
        if other.kind != joint.kind or parent_i != other.parent:
            if other.kind != joint.kind:
                return f"joint '{joint.name}' is {joint.kind} but {mirrored}, onto which the relabelling maps it, " \
                       f"is {other.kind}"
            return f"joint '{joint.name}' hangs from {_parent(mb, joint.parent)} but {mirrored}, onto which the " \
                   f"relabelling maps it, from {_parent(mb, other.parent)}"
        d = length(MIRROR @ frames[i][1], frames[j][1])
        if d > length_tol:
            if j == i:
                return f"joint '{joint.name}' is {d * 500:.3g} mm off the mid-plane y = 0, but the relabelling " \
                       "maps it onto itself; swap it with the other side's joint"
            return f"joint '{joint.name}': its mirror image is {d * 1000:.3g} mm from {mirrored}, onto which the " \
                   "relabelling maps it"
        expected = sign[i] * _mirrored_axis(joint.kind, frames[i][0] @ joint.axis)
        axis = frames[j][0] @ other.axis
        if np.linalg.norm(expected - axis) > 1e-6:
            flipped = np.linalg.norm(expected + axis) <= 1e-6
            if flipped:
                verb = "keeps" if names[j] in negate else "changes"
                onto = "" if j == i else f" onto {mirrored}"
                return f"the mirror {verb} the sign of joint '{joint.name}'{onto}, so '{names[j]}' " \
                       f"{'must not' if names[j] in negate else 'must'} be in the negate list"
            return f"joint '{joint.name}': the mirror of its axis is not the axis of {mirrored}"
    for i, joint in enumerate(mb.joints):
        j = sigma[i]
        other = mb.joints[j]
        if joint.mass <= 0 and other.mass <= 0:
            continue
        link, link_j = _body_link(mb, i), _body_link(mb, j)
        mirrored = f"its mirror '{link_j}'" if j != i else "its mirror image"
        if abs(joint.mass - other.mass) > mass_tol * max(joint.mass, other.mass):
            more = joint.mass > other.mass
            return f"link '{link}' has mass {joint.mass:.6g} kg, {100 * abs(joint.mass / other.mass - 1):.3g} % " \
                   f"{'more' if more else 'less'} than {mirrored} ({other.mass:.6g} kg)"
        rot_i, rot_j = frames[i][0], frames[j][0]
        com_i = MIRROR @ (frames[i][1] + rot_i @ joint.com)
        com_j = frames[j][1] + rot_j @ other.com
        d = length(com_i, com_j)
        if d > length_tol:
            return f"link '{link}': the mirror image of its centre of mass is {d * 1000:.3g} mm from that of " \
                   f"{mirrored}"
        inertia_i = MIRROR @ rot_i @ joint.inertia @ rot_i.T @ MIRROR
        inertia_j = rot_j @ other.inertia @ rot_j.T
        if planar:
            inertia_i, inertia_j = inertia_i[1:2, 1:2], inertia_j[1:2, 1:2]
        scale = max(np.abs(np.linalg.eigvalsh(inertia_i)).max(), np.abs(np.linalg.eigvalsh(inertia_j)).max())
        d = float(np.abs(inertia_i - inertia_j).max())
        if d > inertia_tol * scale:
            return f"link '{link}': the mirror image of its inertia differs from that of {mirrored} by " \
                   f"{d:.3g} kg m^2 ({100 * d / scale:.3g} % of the larger principal moment)"
    return None
