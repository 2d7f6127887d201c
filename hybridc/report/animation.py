"""A stick figure of the robot walking, drawn from the URDF's link frames (pinocchio frames of the model), as a
GIF (matplotlib's PillowWriter): a side view for planar gaits, side and front views for 3-D ones.

Segments join each link's frame to its parent link's frame; a link whose children all sit at its own origin
(a torso carrying the hips) is drawn from its origin through its centre of mass to twice that distance. Legs
are coloured by the physical side they belong to: relabelling (eq. 15) swaps the model's stance and swing
coordinates at every impact, and the drawing follows the physical legs through those swaps. A relabelling that
mirrors the base's lateral position (a left/right symmetric 3-D gait) is undone in the drawing the same way.
"""
from __future__ import annotations

import os
import tempfile

import numpy as np
import pinocchio as pin
from matplotlib.figure import Figure
from matplotlib.backends.backend_agg import FigureCanvasAgg

from ..hybrid.system import relabel_permutation

SIDE_COLORS = {"left": "tab:blue", "right": "tab:red", None: "0.15"}


def _parent_frame(frame):
    return frame.parentFrame if hasattr(frame, "parentFrame") else frame.previousFrame


def _side(name: str):
    low = name.lower()
    if "left" in low or low.startswith("l_"):
        return "left"
    if "right" in low or low.startswith("r_"):
        return "right"
    return None


class StickFigure:
    """Link frames of the robot and the segments between them."""

    def __init__(self, mb, points: dict | None = None):
        self.mb = mb
        self.model = mb.pin_model
        self.data = self.model.createData()
        frames = self.model.frames
        self.bodies = [k for k, f in enumerate(frames) if f.type == pin.FrameType.BODY]
        body_set = set(self.bodies)
        self.parent = {}
        for k in self.bodies:
            p = _parent_frame(frames[k])
            seen = 0
            while p not in body_set and p > 0 and seen < len(frames):
                p = _parent_frame(frames[p])
                seen += 1
            self.parent[k] = p if p in body_set and p != k else None
        # the coordinate whose body carries each link (for the side of a leg through relabelling)
        self.coordinate = {k: mb.links[frames[k].name].joint if frames[k].name in mb.links else -1
                           for k in self.bodies}
        self.points = points or {}
        q0 = np.zeros(mb.n)
        pos = self.positions(q0)
        self.spokes = {}
        for k in self.bodies:
            children = [c for c, p in self.parent.items() if p == k]
            reach = max([np.linalg.norm(pos[c] - pos[k]) for c in children], default=0.0)
            j = frames[k].parentJoint
            inertia = self.model.inertias[j]
            if reach < 1e-2 and inertia.mass > 0 and np.linalg.norm(inertia.lever) > 1e-3 \
                    and frames[k].placement.isIdentity():
                self.spokes[k] = 2.0 * np.asarray(inertia.lever)

    def positions(self, q) -> dict:
        pin.framesForwardKinematics(self.model, self.data, self.mb.to_pinocchio_q(np.asarray(q, dtype=float)))
        return {k: self.data.oMf[k].translation.copy() for k in self.bodies}

    def drawing(self, q) -> tuple:
        """[(start, end, coordinate)] segments, and {point name: position} of the named points."""
        pos = self.positions(q)
        segs = [(pos[p], pos[k], self.coordinate[k]) for k, p in self.parent.items() if p is not None]
        for k, lever in self.spokes.items():
            j = self.model.frames[k].parentJoint
            segs.append((pos[k], self.data.oMi[j].act(lever), self.coordinate[k]))
        pts = {}
        for name, ref in self.points.items():
            fid = self.model.getFrameId(ref.link)
            m = self.data.oMf[fid]
            pts[name] = m.translation + m.rotation @ np.asarray(ref.offset, dtype=float)
        return segs, pts


def _mirror(mb, R) -> np.ndarray:
    """Reflection of the world axes implied by a relabelling that negates base positions."""
    s = np.ones(3)
    for axis, name in enumerate(("BasePosX", "BasePosY", "BasePosZ")):
        if name in mb.coordinates:
            i = mb.index(name)
            if R[i, i] < 0:
                s[axis] = -1.0
    return s


def frames_of(loop, sim, fps: float = 25.0, max_time: float | None = None) -> list:
    """[(t, q, physical coordinate map, world reflection)] at a uniform frame rate through the simulation."""
    mb = loop.mb
    segs = sim.segments
    if not segs:
        return []
    t_end = segs[-1].t[-1] if max_time is None else min(segs[-1].t[-1], max_time)
    times = np.arange(0.0, t_end + 1e-12, 1.0 / fps)
    # relabelling state after each transition, in time order
    phys = np.arange(mb.n)
    mirror = np.ones(3)
    states = []  # (time of the transition, phys, mirror)
    for tr in sim.transitions:
        R = loop.edges[tr.edge].R
        phys = phys[relabel_permutation(R)]
        mirror = mirror * _mirror(mb, R)
        states.append((tr.t, phys.copy(), mirror.copy()))
    out = []
    for t in times:
        seg = next((s for s in segs if s.t[0] <= t <= s.t[-1]), segs[-1])
        q = np.array([np.interp(t, seg.t, seg.q[:, i]) for i in range(mb.n)])
        ph, mi = np.arange(mb.n), np.ones(3)
        for tt, p, m in states:
            if tt <= t + 1e-12:
                ph, mi = p, m
        out.append((t, q, ph, mi))
    return out


def write_gif(loop, sim, path: str, fps: float = 20.0, max_time: float | None = None, dpi: int = 70,
              planar: bool | None = None) -> str:
    """Write the walking stick figure to `path` (GIF); returns the path."""
    from matplotlib.animation import PillowWriter

    mb = loop.mb
    fig_data = StickFigure(mb, {name: ref for name, ref in loop.system.points.items()})
    planar = (mb.base == "planar") if planar is None else planar
    frames = frames_of(loop, sim, fps, max_time)
    if not frames:
        raise ValueError("nothing to animate: the simulation has no recorded segment")
    views = [("side (x-z)", 0)] if planar else [("side (x-z)", 0), ("front (y-z)", 1)]
    fig = Figure(figsize=(5.0 * len(views), 3.2))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.9, wspace=0.25)
    axes = [fig.add_subplot(1, len(views), k + 1) for k in range(len(views))]
    segs0, pts0 = fig_data.drawing(frames[0][1])
    zs = [p[2] for s in segs0 for p in s[:2]]
    height = max(max(zs) - min(min(zs), 0.0), 0.5)
    half = 1.25 * height
    coord_side = {i: _side(c) for i, c in enumerate(mb.coordinates)}
    ground = loop.system.ground
    rise = np.tan(ground.slope)  # the ground's height at x is ground.height + x rise
    artists = []
    for ax, (title, axis) in zip(axes, views):
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
        floor, = ax.plot([], [], color="0.3", lw=1)
        ticks, = ax.plot([], [], "|", color="0.5", ms=6)
        lines = [ax.plot([], [], lw=3, solid_capstyle="round")[0] for _ in segs0]
        dots, = ax.plot([], [], "o", color="0.2", ms=3)
        label = ax.set_title(title, fontsize=9)
        artists.append((ax, axis, title, floor, ticks, lines, dots, label))
    writer = PillowWriter(fps=fps)
    os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)
    with writer.saving(fig, path, dpi):
        for t, q, phys, mirror in frames:
            segs, pts = fig_data.drawing(q)
            base = np.mean([p for s in segs for p in s[:2]], axis=0) * mirror
            under = ground.height + base[0] * rise  # the ground below the robot
            for ax, axis, title, floor, ticks, lines, dots, label in artists:
                centre = base[axis]
                ax.set_xlim(centre - half, centre + half)
                ax.set_ylim(under - 0.05 * height, under + 1.15 * height)
                label.set_text(f"{title}   t = {t:5.2f} s")
                xs = np.array([centre - half, centre + half])
                floor.set_data(xs, ground.height + xs * rise if axis == 0 else [under, under])
                tk = np.arange(np.floor((centre - half) * 10) / 10, centre + half, 0.1)
                ticks.set_data(tk, ground.height + tk * rise if axis == 0 else np.full_like(tk, under))
                for line, (a, b, c) in zip(lines, segs):
                    a, b = a * mirror, b * mirror
                    side = coord_side.get(int(phys[c]) if c is not None and c >= 0 else -1)
                    line.set_data([a[axis], b[axis]], [a[2], b[2]])
                    line.set_color(SIDE_COLORS[side])
                pp = np.array([p * mirror for p in pts.values()]).reshape(-1, 3)
                dots.set_data(pp[:, axis], pp[:, 2])
            writer.grab_frame()
    return path


def gif_bytes(loop, sim, **kw) -> bytes:
    """The animation as GIF bytes (written through a temporary file)."""
    fd, path = tempfile.mkstemp(suffix=".gif")
    os.close(fd)
    try:
        write_gif(loop, sim, path, **kw)
        with open(path, "rb") as fh:
            return fh.read()
    finally:
        os.unlink(path)
