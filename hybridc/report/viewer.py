"""The data of report.html's 3-D viewer (static/viewer.js, on three.js): the robot's links as shapes in their own
frames, and per track (the optimised gait; the MuJoCo run when the result has one) the link frames at a fixed
frame rate from pinocchio's forward kinematics, with the contact points and forces.

Shapes: a link's URDF collision (else visual) boxes, cylinders and spheres where it has them; otherwise capsules
from its origin to its child links' origins and to the spec's points on it, a plate for the sole of a flat contact
(its support polygon's or ZMP box's extent), and, for a link whose children all sit at its origin (a torso
carrying the hips), a capsule through its centre of mass to twice that distance, as the stick figure
(animation.py) draws it.

The optimised gait is one cycle; it continues over several steps as the walking robot does: at every edge the
reset relabels the coordinates (eq. 15), the free coordinates (the base's position) carry on from where the
step ended, and the drawing follows the physical links through the swaps, with the world reflected back where
the relabelling mirrors the base's lateral position (hybrid/system.py's `relabel_permutation`, animation.py's `_mirror`). The pose of a
model link drawn at the place of its mirror image is (M p, M R M), which is the physical link's own pose when
the robot is mirror-symmetric (which such a relabelling requires). MuJoCo's state is physical already.

The page gets the data as gzip-compressed JSON in base64, and the three.js bundle the same way; numbers are
rounded (positions to 0.1 mm, quaternions to 1e-4, forces to 0.1 N).
"""
from __future__ import annotations

import base64
import functools
import gzip
import json
import os

import numpy as np
import pinocchio as pin

from ..model.mirror import mirror_name
from ..model.urdf import parse_xml
from ..simulate.closed_loop import contact_blocks
from ..hybrid.system import relabel_permutation
from .animation import StickFigure, _mirror, _side

FPS = 25.0  # frames per second of the embedded poses; the page interpolates between them
STEPS = 6  # steps of the optimised gait shown
STATIC = os.path.join(os.path.dirname(__file__), "static")


# -- the robot's shapes ------------------------------------------------------------------------------------------


def _urdf_shapes(urdf: str | None) -> dict:
    """{link: [shape]} from the URDF's primitive collision (else visual) geometry; meshes are left out."""
    if not urdf or not os.path.exists(urdf):
        return {}
    out = {}
    for link in parse_xml(urdf).children:
        if link.tag != "link":
            continue
        for tag in ("collision", "visual"):
            try:
                shapes = [s for g in link.children if g.tag == tag for s in [_urdf_shape(g)] if s]
            except ValueError:  # a number that is none: the kinematic tree's capsules instead
                shapes = []
            if shapes:
                out[link.attrib.get("name")] = shapes
                break
    return out


def _floats(text: str | None, default) -> list:
    return [float(v) for v in text.split()] if text else list(default)


def _urdf_shape(element) -> dict | None:
    origin, geometry = element.find("origin"), element.find("geometry")
    if geometry is None or not geometry.children:
        return None
    xyz = _floats(origin.attrib.get("xyz") if origin is not None else None, (0, 0, 0))
    rpy = _floats(origin.attrib.get("rpy") if origin is not None else None, (0, 0, 0))
    quat = pin.Quaternion(pin.rpy.rpyToMatrix(*rpy)).coeffs()
    g = geometry.children[0]
    at = {"p": _round(xyz, 4), "q": _round(quat, 4)}
    if g.tag == "box":
        return {"type": "box", "size": _round(_floats(g.attrib.get("size"), (0.1, 0.1, 0.1)), 4), **at}
    if g.tag == "sphere":
        return {"type": "sphere", "r": round(float(g.attrib.get("radius", 0.05)), 4), **at}
    if g.tag == "cylinder":
        return {"type": "cylinder", "r": round(float(g.attrib.get("radius", 0.05)), 4),
                "l": round(float(g.attrib.get("length", 0.1)), 4), **at}
    return None


def _capsule(a, b, r) -> dict:
    return {"type": "capsule", "a": _round(a, 4), "b": _round(b, 4), "r": round(float(r), 4)}


class Robot:
    """The links drawn (pinocchio BODY frames that have a shape), their shapes in their frames, and the link that
    each model link stands for after a relabelling. `soles_of`: the contacts whose soles are drawn (flat ones with
    a support polygon or a ZMP box)."""

    def __init__(self, mb, points: dict, q0, urdf: str | None = None, soles_of: list | None = None):
        self.mb = mb
        self.figure = fig = StickFigure(mb, points)
        model = fig.model
        pos = fig.positions(q0)
        oMf = {k: fig.data.oMf[k].copy() for k in fig.bodies}
        pts = {name: (model.getFrameId(ref.link), np.asarray(ref.offset, dtype=float)) for name, ref in points.items()}
        every = [p for p in pos.values()] + [oMf[f].act(o) for f, o in pts.values()]
        zs = [p[2] for p in every]
        r = 0.022 * max(max(zs) - min(min(zs), 0.0), 0.3)  # of the height of the joints and points
        given = _urdf_shapes(urdf)
        soles = _soles(soles_of or [], [model.frames[k].name for k in fig.bodies])
        self.links, self.frames = [], []
        for k in fig.bodies:
            name = model.frames[k].name
            inv = oMf[k].inverse()
            shapes = list(given.get(name, []))
            if not shapes:
                targets = [inv.act(pos[c]) for c, p in fig.parent.items() if p == k]
                targets += [o for f, o in pts.values() if f == k]
                targets = [t for t in targets if np.linalg.norm(t) > 1e-3]
                shapes = [_capsule(np.zeros(3), t, r) for t in _distinct(targets)]
                if name in soles:
                    shapes.append(_plate(*soles[name], 0.6 * r))
                inertia = model.inertias[model.frames[k].parentJoint]
                lever = model.frames[k].placement.actInv(pin.SE3(np.eye(3), np.asarray(inertia.lever))).translation
                head = model.frames[k].placement.isIdentity()  # the link heading its joint's body
                if not targets and head and inertia.mass > 0 and np.linalg.norm(lever) > 1e-3:
                    shapes.append(_capsule(np.zeros(3), 2.0 * lever, 2.0 * r))  # a torso through its COM
                if shapes:
                    shapes.append({"type": "sphere", "r": round(1.25 * r, 4), "p": [0, 0, 0], "q": [0, 0, 0, 1]})
            if shapes:
                self.links.append({"name": str(name), "side": _side(name), "shapes": shapes})
                self.frames.append(k)
        # the robot's height with its shapes (a torso drawn above the hips)
        ends = [oMf[k].act(np.asarray(v, dtype=float)) for k, link in zip(self.frames, self.links)
                for sh in link["shapes"] for v in (sh.get("a"), sh.get("b"), sh.get("p")) if v is not None]
        zs += [p[2] for p in ends]
        self.size = max(max(zs) - min(min(zs), 0.0), 0.3)
        # the model link each drawn link stands for after the coordinates are relabelled: links of one body pair
        # with the links of the body it is relabelled onto, in the order of the tree
        self.body = [mb.links[model.frames[k].name].joint if model.frames[k].name in mb.links else -1
                     for k in self.frames]
        self.by_body = {}
        for i, b in enumerate(self.body):
            self.by_body.setdefault(b, []).append(i)
        base = next((i for i, b in enumerate(self.body) if b >= 0), 0)
        self.base = base  # the first moving link, which the camera follows

    def counterpart(self, phys) -> np.ndarray:
        """index[i]: the drawn link whose place model link i takes under the coordinate map `phys` (model
        coordinate -> physical coordinate)."""
        out = np.arange(len(self.frames))
        for b, members in self.by_body.items():
            if b < 0:
                continue
            others = self.by_body.get(int(phys[b]), [])
            if len(others) == len(members):
                out[members] = others
        return out

    def poses(self, q, phys=None, mirror=None) -> np.ndarray:
        """(links, 7): position and quaternion (x, y, z, w) of every drawn link, physical order."""
        fig = self.figure
        fig.positions(q)
        M = np.diag(mirror if mirror is not None else np.ones(3))
        out = np.zeros((len(self.frames), 7))
        where = self.counterpart(phys) if phys is not None else np.arange(len(self.frames))
        for i, k in enumerate(self.frames):
            m = fig.data.oMf[k]
            out[where[i], :3] = M @ m.translation
            out[where[i], 3:] = pin.Quaternion(M @ m.rotation @ M).coeffs()
        return out

    def point(self, link: str, offset) -> np.ndarray:
        """A point on a link in the world, at the q of the last `poses` call."""
        m = self.figure.data.oMf[self.figure.model.getFrameId(link)]
        return m.translation + m.rotation @ np.asarray(offset, dtype=float)


def _soles(contacts, links) -> dict:
    """{link: (centre, extent)} of the flat contacts' soles (the support polygon's or the ZMP box's bounds about the
    contact point, in the link's frame), and of the other side's link where only one side has a sole in the spec
    (the model's stance foot is the only flat contact of a single support), mirrored."""
    out = {}
    for c in contacts:
        if c.type != "planar" or not (c.sole or c.zmp):
            continue
        corners = np.array(c.sole) if c.sole else np.array([[c.zmp["x"][a], c.zmp["y"][b]] for a in (0, 1)
                                                             for b in (0, 1)])
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        centre = np.asarray(c.point.offset, dtype=float) + [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0]
        out.setdefault(c.point.link, (centre, hi - lo))
    for link, (centre, extent) in list(out.items()):
        other = mirror_name(link, links)
        if other and other not in out:
            out[other] = (centre * [1.0, -1.0, 1.0], extent)
    return out


def _plate(centre, extent, thickness) -> dict:
    """A sole: a box on the contact plane, above it."""
    return {"type": "box", "size": _round([extent[0], extent[1], thickness], 4),
            "p": _round(np.asarray(centre) + [0.0, 0.0, thickness / 2], 4), "q": [0, 0, 0, 1]}


def _distinct(points, tol: float = 1e-3) -> list:
    out = []
    for p in points:
        if all(np.linalg.norm(p - o) > tol for o in out):
            out.append(p)
    return out


def _round(values, decimals: int) -> list:
    out = [round(float(v), decimals) for v in np.ravel(values)]
    return [0.0 if v == 0 else v for v in out]  # no -0.0


# -- the tracks --------------------------------------------------------------------------------------------------


def gait_segments(loop, steps: int) -> list:
    """[(start time, step, domain index, offset of the coordinates, phys, mirror)] of `steps` cycles of the
    optimised gait: each domain's nodes continued through the resets."""
    mb = loop.mb
    n = mb.n
    free = list(loop.free)
    out, t = [], 0.0
    offset, phys, mirror = np.zeros(n), np.arange(n), np.ones(3)
    for s in range(steps):
        for k, d in enumerate(loop.domains):
            out.append((t, s, k, offset.copy(), phys.copy(), mirror.copy()))
            R = np.asarray(loop.edges[k].R)
            after = R @ (d.nodes_q[-1] + offset)  # the reset's relabelling, eq. 15
            nxt = loop.domains[(k + 1) % len(loop.domains)].nodes_q[0]
            offset = np.zeros(n)
            offset[free] = after[free] - nxt[free]  # the free coordinates carry on
            phys, mirror = phys[relabel_permutation(R)], mirror * _mirror(mb, R)
            t += d.T
    return out


def gait_track(robot: Robot, loop, steps: int = STEPS, fps: float = FPS) -> dict:
    """The optimised gait over `steps` steps at `fps`: poses, contacts (point and force, world) per frame."""
    segs = gait_segments(loop, steps)
    splines = [loop.gait_trajectory(k)[0] for k in range(len(loop.domains))]
    lam = [np.array([loop.x[loop.problem.node_slices[(d.dom.index, i)]["lambda"]] for i in range(d.dom.nodes)])
           for d in loop.domains]
    duration = segs[-1][0] + loop.domains[segs[-1][2]].T
    poses, contacts, domain, step = [], [], [], []
    for t in _times(duration, fps):
        t0, s, k, offset, phys, mirror = next(seg for seg in reversed(segs) if seg[0] <= t + 1e-12)
        d = loop.domains[k]
        tl = min(max(t - t0, 0.0), d.T)
        q = splines[k](tl) + offset
        poses.append(robot.poses(q, phys, mirror))
        node_t = d.T * np.arange(d.dom.nodes) / d.dom.intervals
        lk = np.array([np.interp(tl, node_t, lam[k][:, j]) for j in range(lam[k].shape[1])])
        frame = []
        for c, off, _, _, _ in contact_blocks(d.dom):
            f = np.zeros(3)
            f[c.axes] = lk[off:off + len(c.axes)]
            frame.append(np.concatenate([mirror * robot.point(c.point.link, c.point.offset), mirror * f]))
        contacts.append(frame)
        domain.append(k)
        step.append(s)
    return _track("optimised gait", "gait", poses, contacts, domain, step, [d.dom.name for d in loop.domains],
                  f"{steps} steps of the optimised cycle")


def mujoco_track(robot: Robot, loop, arrays: dict, duration: float, status: str = "",
                 fps: float = FPS) -> dict | None:
    """The MuJoCo run (mujoco.npz) up to `duration`: its recorded states at `fps` (nearest earlier sample for
    the domain and the contacts, interpolated states)."""
    t = np.asarray(arrays.get("t", []), dtype=float)
    if len(t) < 2:
        return None
    q = np.asarray(arrays["q"], dtype=float)
    times = _times(min(duration, t[-1]), fps)
    poses, contacts, domain, step = [], [], [], []
    cpos, cforce = arrays.get("contact_position"), arrays.get("contact_force")
    for tt in times:
        qi = np.array([np.interp(tt, t, q[:, i]) for i in range(q.shape[1])])
        poses.append(robot.poses(qi))
        j = int(min(np.searchsorted(t, tt + 1e-12) - 1, len(t) - 1))
        j = max(j, 0)
        frame = []
        if cpos is not None and cforce is not None:
            for p, f in zip(cpos[j], cforce[j]):
                if np.linalg.norm(f) > 1e-6:
                    frame.append(np.concatenate([p, f]))
        contacts.append(frame)
        domain.append(int(arrays["domain"][j]))
        step.append(int(arrays["step"][j]))
    fell = "" if status in ("", "completed") else status
    note = f"stops at {times[-1]:.2f} s: {fell}" if fell else f"ends at {times[-1]:.2f} s"  # shown after its end
    return _track("MuJoCo", "mujoco", poses, contacts, domain, step, [d.dom.name for d in loop.domains], note)


def _times(duration: float, fps: float) -> np.ndarray:
    return np.arange(0.0, duration + 0.5 / fps, 1.0 / fps)


def _track(name, kind, poses, contacts, domain, step, domains, note) -> dict:
    out = []
    for p in poses:
        p = np.asarray(p)
        out.append([v for row in p for v in _round(row[:3], 4) + _round(row[3:], 4)])
    return {"name": name, "kind": kind, "frames": len(out), "poses": out,
            "contacts": [[_round(c[:3], 4) + _round(c[3:], 1) for c in frame] for frame in contacts],
            "domain": domain, "step": step, "domains": [str(d) for d in domains], "note": note}


def viewer_data(loop, mujoco: dict | None = None, mujoco_status: str = "", urdf: str | None = None,
                steps: int = STEPS, fps: float = FPS) -> dict:
    """Everything the page draws: links and shapes, the optimised gait and (with the arrays of mujoco.npz) the
    MuJoCo run over the same time."""
    mb = loop.mb
    points = dict(loop.system.points)
    robot = Robot(mb, points, loop.gait_start()[0], urdf, [c for d in loop.domains for c in d.dom.contacts])
    gait = gait_track(robot, loop, steps, fps)
    duration = (gait["frames"] - 1) / fps
    tracks = [gait]
    if mujoco:
        run = mujoco_track(robot, loop, mujoco, duration, mujoco_status, fps)
        if run is not None:
            tracks.append(run)
    weight = mb.total_mass * loop.system.gravity
    return {"version": 1, "fps": fps, "duration": round(duration, 4), "size": round(robot.size, 4),
            "force_scale": 0.5 * robot.size / weight if weight > 0 else 0.0, "base": robot.base,
            "links": robot.links, "tracks": tracks}


# -- into the page -----------------------------------------------------------------------------------------------


def pack(text: str) -> str:
    """gzip (without a time stamp, so the same data gives the same page) and base64."""
    return base64.b64encode(gzip.compress(text.encode(), compresslevel=9, mtime=0)).decode()


def unpack(text: str) -> str:
    return gzip.decompress(base64.b64decode(text)).decode()


@functools.lru_cache(maxsize=1)
def three_packed() -> str:
    with open(os.path.join(STATIC, "three.min.js"), encoding="utf-8") as fh:
        return pack(fh.read())


def viewer_js() -> str:
    with open(os.path.join(STATIC, "viewer.js"), encoding="utf-8") as fh:
        return fh.read()


def page_parts(data: dict) -> dict:
    """What templates/report_viewer.html.j2 inlines: the packed three.js and data, the viewer's script, and the
    counts the section names."""
    text = json.dumps(data, separators=(",", ":"))
    tracks = data["tracks"]
    return {"three": three_packed(), "data": pack(text), "script": viewer_js(), "links": len(data["links"]),
            "frames": tracks[0]["frames"], "fps": f"{data['fps']:g}", "duration": f"{data['duration']:.2f}",
            "mujoco": len(tracks) > 1, "json_kb": f"{len(text) / 1e3:.0f}"}
