"""The hybrid control system HC = (Γ, D, U, S, Δ, FG) of eq. (1), resolved against the robot model.

Names become indices, contacts become holonomic constraints η_v with their wrench λ_v, the actuated joints
become B_v, relabelling becomes the matrix R of eq. (15). Checks that need the model live here: the count of
position outputs (eq. 16) and independence of the outputs (full-rank Jacobian, Def. 3).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import SpecError
from ..model.multibody import Multibody

AXES = {"x": 0, "y": 1, "z": 2}


@dataclass
class PointRef:
    name: str
    link: str
    offset: tuple


@dataclass
class ContactModel:
    name: str
    point: PointRef
    axes: list  # held position axes, e.g. [0, 2] (x, z) for a planar base
    normal: int  # position in `axes` of the normal (z) component
    friction: float
    friction_model: str


@dataclass
class DomainModel:
    name: str
    index: int
    cardinal_nodes: int
    contacts: list  # [ContactModel]
    holonomic_coordinates: list  # [(name, coordinate index)]
    actuated: list  # coordinate indices
    unilateral: list  # [(name, PointRef, axis, min)]
    phase: np.ndarray  # θ(q) = phase · q
    phase_direction: int  # +1 increasing, -1 decreasing
    outputs: list  # [(name, coefficient vector)]
    epsilon: float
    bezier_order: int
    loc: object = None

    @property
    def intervals(self) -> int:
        return 2 * (self.cardinal_nodes - 1)

    @property
    def nodes(self) -> int:
        return self.intervals + 1

    @property
    def eta_names(self) -> list:
        names = [f"{c.name}.{'xyz'[a]}" for c in self.contacts for a in c.axes]
        return names + [f"{h}" for h, _ in self.holonomic_coordinates]

    @property
    def n_eta(self) -> int:
        return len(self.eta_names)

    @property
    def lambda_names(self) -> list:
        return [f"lambda.{e}" for e in self.eta_names]

    @property
    def n_alpha(self) -> int:
        return len(self.outputs) * (self.bezier_order + 1)


@dataclass
class EdgeModel:
    name: str
    source: int
    target: int
    guard_point: PointRef
    guard_axis: int
    guard_direction: int  # -1 falling, +1 rising
    guard_min_speed: float
    impact: bool
    relabel: np.ndarray  # R, n x n
    free: list  # coordinate indices left free by the position reset
    loc: object = None


@dataclass
class HybridSystem:
    name: str
    model: Multibody
    domains: list
    edges: list  # edges[k] has source domains[k]: the cycle in order
    gravity: float
    springs: list
    points: dict
    spec: object = field(repr=False, default=None)

    def edge_from(self, domain_index: int) -> EdgeModel:
        return next(e for e in self.edges if e.source == domain_index)


def _coeffs(mb: Multibody, linear: dict) -> np.ndarray:
    c = np.zeros(mb.n)
    for name, value in linear.items():
        c[mb.index(name)] += float(value)
    return c


def build_hybrid_system(spec, mb: Multibody) -> HybridSystem:
    points = {name: PointRef(name, p.link, tuple(p.offset)) for name, p in spec.robot.points.items()}
    planar = spec.robot.base == "planar"
    names = list(spec.domains)
    domains = []
    for k, (dname, d) in enumerate(spec.domains.items()):
        contacts = []
        for c in d.contacts:
            axes = [0, 2] if planar else [0, 1, 2]
            contacts.append(ContactModel(c.name, points[c.point], axes, len(axes) - 1, c.friction,
                                         c.friction_model))
        dom = DomainModel(
            name=dname, index=k, cardinal_nodes=d.cardinal_nodes, contacts=contacts,
            holonomic_coordinates=[(h.name, mb.index(h.coordinate)) for h in d.holonomic],
            actuated=[mb.index(a) for a in d.actuated],
            unilateral=[(u.name, points[u.point], AXES[u.axis], u.min) for u in d.unilateral],
            phase=_coeffs(mb, d.phase_variable.linear),
            phase_direction=1 if d.phase_variable.direction == "increasing" else -1,
            outputs=[(o.name, _coeffs(mb, o.linear)) for o in d.outputs.position],
            epsilon=d.outputs.epsilon, bezier_order=d.outputs.bezier_order, loc=d.loc)
        _check_outputs(dom, d, mb)
        domains.append(dom)

    # order edges along the cycle, starting from the first domain
    by_source = {names.index(e.source): e for e in spec.edges}
    edges = []
    for k in range(len(domains)):
        e = by_source[k]
        r = np.eye(mb.n)
        for a, b in e.reset.relabel.swap:
            ia, ib = mb.index(a), mb.index(b)
            r[[ia, ib]] = r[[ib, ia]]
        for name in e.reset.relabel.negate:
            r[mb.index(name)] *= -1.0
        edges.append(EdgeModel(
            name=e.name, source=k, target=names.index(e.target), guard_point=points[e.guard.point],
            guard_axis=AXES[e.guard.axis], guard_direction=-1 if e.guard.direction == "falling" else 1,
            guard_min_speed=e.guard.min_speed, impact=e.reset.impact == "plastic", relabel=r,
            free=[mb.index(f) for f in e.reset.free], loc=e.loc))
    return HybridSystem(spec.name, mb, domains, edges, spec.robot.gravity, list(spec.robot.springs), points, spec)


def _check_outputs(dom: DomainModel, d, mb: Multibody) -> None:
    """Eq. (16): the number of position outputs, and Def. 3: the outputs are independent."""
    n, m, nv, n1 = mb.n, len(dom.actuated), dom.n_eta, 0
    expected = m - n1 if m <= n - nv else n - nv - n1
    got = len(dom.outputs)
    if got != expected:
        how = f"m = {m} actuators <= n - n_v = {n} - {nv}" if m <= n - nv else \
            f"m = {m} actuators > n - n_v = {n} - {nv}"
        raise SpecError(d.outputs.loc, f"domain '{dom.name}' has {got} position outputs but eq. (16) requires "
                                       f"{expected} ({how}, {n1} velocity outputs)")
    if got:
        jac = np.array([c for _, c in dom.outputs])
        rank = np.linalg.matrix_rank(jac, tol=1e-9)
        if rank < got:
            # find the first output that depends on the ones before it
            for k in range(1, got + 1):
                if np.linalg.matrix_rank(jac[:k], tol=1e-9) < k:
                    break
            o = d.outputs.position[k - 1]
            raise SpecError(o.loc, f"output '{o.name}' depends on the outputs before it: the output Jacobian of "
                                   f"domain '{dom.name}' has rank {rank} < {got} (Def. 3)",
                            "choose independent outputs")
    if not np.any(dom.phase):
        raise SpecError(d.phase_variable.loc, "phase variable is identically zero")
