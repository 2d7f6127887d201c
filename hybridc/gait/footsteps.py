"""Where the feet land: the footprints of a periodic gait over several cycles, and the step length and width
between consecutive landings.

The feet are the contact points of the domains, and a foot is the body that a contact point's link is fixed
to. A foot *lands* where a domain holds a contact on a body that the domain before it (along the cycle) does not
hold: at the impact of a point foot or a flat foot, at the heel strike of a heel-toe gait. The relabelling R of
each edge says which body of the source is which body of the target, so the feet are followed through the
swaps of left and right without reading any names.

Consecutive cycles are laid end to end in the world of the first domain of the first cycle. Across an edge, the
robot after the reset is the robot before it, mirrored in y -> -y when the relabelling swaps or negates anything
(it is then a mirror symmetry of the model, which `check_system` verifies), and moved by what the free
coordinates change (x restarts at the new stance foot). With T(q) the placement of the base body in the world,
the target's world is therefore reached from the source's by W = T(q+) T(R q-)^-1 M (M the mirror, or the
identity), and a point p of the target's world is W^-1 p in the source's.

A step goes from one landing to the next landing of another foot: its length is the signed distance along x (the
direction of walking), its width the signed distance along y, positive when the feet are on their own sides: a
step from a right stance foot puts the landing foot to its left (+y), one from a left stance foot to its right.
A negative width means that the feet cross. The side of a foot is that of its contact point in the model at
q = 0 (y < 0 is right), followed through the mirrors; a contact point on the mid-plane has no side, and the width
is then taken from the other foot's side, or not given at all (a planar robot whose legs are both at y = 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model.multibody import BASE_COORDINATES
from ..model.numeric import PinocchioModel
from ..hybrid.system import relabel_permutation

MIRROR = np.diag([1.0, -1.0, 1.0, 1.0])
SIDE_TOLERANCE = 1e-6  # m: a contact point closer than this to the mid-plane at q = 0 has no side


@dataclass
class Footprint:
    """A contact held in one domain of one cycle, in the world of the first domain of the first cycle."""

    cycle: int
    domain: str
    contact: str
    type: str  # the contact's type: 'point', 'line', 'planar'
    position: np.ndarray  # at the domain's first node
    body: int  # the foot: the coordinate whose body carries the point, in the first domain's labels
    side: int  # +1 left, -1 right, 0 on the mid-plane (physical)
    lands: str | None  # the edge at which this foot lands here, if it does


@dataclass
class Footstep:
    """From one landing to the next landing of another foot."""

    edge: str  # the edge at which the foot lands
    domain: str  # the domain it lands in
    start: np.ndarray  # where the stance foot landed
    end: np.ndarray  # where this foot lands
    length: float  # along x, m
    width: float | None  # along y, positive on the feet's own sides, m

    @property
    def crossed(self) -> bool:
        return self.width is not None and self.width < 0.0

    def to_dict(self) -> dict:
        return {"edge": self.edge, "domain": self.domain, "length_m": self.length, "width_m": self.width,
                "crossed": self.crossed}


class _Frames:
    """Base placements and contact sides of one model."""

    def __init__(self, system):
        self.system = system
        self.mb = system.model
        self.num = PinocchioModel(self.mb, system.gravity)
        base = BASE_COORDINATES[self.mb.base]
        self.base_joint = self.mb.joints[len(base) - 1].pin_joint if base else None

    def base(self, q) -> np.ndarray:
        """T(q): the 4x4 placement of the base body in the world (the identity for a fixed base)."""
        if self.base_joint is None:
            return np.eye(4)
        pin.forwardKinematics(self.num.model, self.num.data, self.num.q(q))
        return np.array(self.num.data.oMi[self.base_joint].homogeneous)

    def edge_map(self, edge, q_minus, q_plus) -> np.ndarray:
        """W: the source's world to the target's, W = T(q+) T(R q-)^-1 M."""
        R = np.asarray(edge.relabel, dtype=float)
        mirror = MIRROR if not np.array_equal(R, np.eye(len(R))) else np.eye(4)
        return self.base(q_plus) @ np.linalg.inv(self.base(R @ q_minus)) @ mirror

    def point(self, q, ref) -> np.ndarray:
        return self.num.point(q, ref.link, ref.offset)

    def side(self, ref) -> int:
        y = float(self.point(np.zeros(self.mb.n), ref)[1])
        return 0 if abs(y) < SIDE_TOLERANCE else (1 if y > 0 else -1)

    def body(self, ref) -> int:
        return self.mb.links[ref.link].joint


def _q(problem, x, dom, node) -> np.ndarray:
    return np.asarray(x[problem.node_slices[(dom.index, node)]["q"]], dtype=float)


def _domains(f: _Frames, problem, x, cycles: int):
    """(cycle, domain, its world -> the first domain's of the first cycle, the coordinate of the first domain's
    labels that each label stands for, -1 after an odd number of mirrors else 1) along `cycles` cycles."""
    system = f.system
    to_global, phys, parity = np.eye(4), np.arange(f.mb.n), 1
    for cycle in range(cycles):
        for dom in system.domains:
            yield cycle, dom, to_global, phys, parity
            edge = system.edge_from(dom.index)
            W = f.edge_map(edge, _q(problem, x, dom, dom.intervals), _q(problem, x, system.domains[edge.target], 0))
            to_global = to_global @ np.linalg.inv(W)
            phys = phys[relabel_permutation(edge.relabel)]
            if not np.array_equal(np.asarray(edge.relabel), np.eye(f.mb.n)):
                parity = -parity


def footprints(system, problem, x, cycles: int = 2) -> list:
    """[Footprint] of every contact of every domain over `cycles` cycles of the periodic gait x, in time order."""
    f = _Frames(system)
    doms = system.domains
    # the feet on the ground before the cycle starts: the last domain's, through the last edge's relabelling
    before = np.argsort(relabel_permutation(system.edge_from(doms[-1].index).relabel))  # π⁻¹: the last domain's labels, as the first's
    held = {int(before[f.body(c.point)]) for c in doms[-1].contacts if f.body(c.point) >= 0}
    out = []
    for cycle, dom, to_global, phys, parity in _domains(f, problem, x, cycles):
        q0 = _q(problem, x, dom, 0)
        into = system.edge_from((dom.index - 1) % len(doms))  # in the cycle order, the edge before this domain
        now = set()
        for c in dom.contacts:
            b = f.body(c.point)
            body = int(phys[b]) if b >= 0 else -1
            now.add(body)
            position = (to_global @ np.append(f.point(q0, c.point), 1.0))[:3]
            out.append(Footprint(cycle, dom.name, c.name, getattr(c, "type", "point"), position, body,
                                 parity * f.side(c.point), into.name if body not in held else None))
        held = now
    return out


def base_path(system, problem, x, cycles: int) -> np.ndarray:
    """The base body's origin at every node over `cycles` cycles, in the world of footprints()."""
    f = _Frames(system)
    return np.array([(to_global @ f.base(_q(problem, x, dom, i))[:, 3])[:3]
                     for _, dom, to_global, _, _ in _domains(f, problem, x, cycles) for i in range(dom.nodes)])


def landings(prints: list) -> list:
    """[(Footprint of the landing, mean position)]: one per foot landing in a domain, in time order (a foot that
    lands with several contact points at once lands at their mean)."""
    out, seen = [], {}
    for p in prints:
        if p.lands is None:
            continue
        key = (p.cycle, p.domain, p.body)
        if key in seen:
            seen[key].append(p.position)
            continue
        seen[key] = [p.position]
        out.append((p, seen[key]))
    return [(p, np.mean(positions, axis=0)) for p, positions in out]


def footsteps(system, problem, x, prints: list | None = None) -> list:
    """[Footstep] of one cycle of the periodic gait x: every landing of the second cycle, from the landing of
    another foot before it."""
    prints = footprints(system, problem, x, cycles=2) if prints is None else prints
    events = landings(prints)
    out = []
    for k, (p, end) in enumerate(events):
        if p.cycle != 1:
            continue
        previous = next(((q, pos) for q, pos in reversed(events[:k]) if q.body != p.body), None)
        if previous is None:
            continue
        stance, start = previous
        d = end - start
        side = -stance.side if stance.side else p.side  # the side the landing foot belongs on
        out.append(Footstep(p.lands, p.domain, start, end, float(d[0]), float(side * d[1]) if side else None))
    return out


def figures(steps: list) -> dict:
    """The gait's step figures from its footsteps: mean length and width, whether the feet cross, each step."""
    widths = [s.width for s in steps if s.width is not None]
    return {"step_length_m": float(np.mean([s.length for s in steps])) if steps else None,
            "step_width_m": float(np.mean(widths)) if widths else None,
            "feet_crossed": any(s.crossed for s in steps),
            "footsteps": [s.to_dict() for s in steps]}
