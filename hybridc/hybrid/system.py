"""The hybrid control system HC = (Γ, D, U, S, Δ, FG) of eq. (1), resolved against the robot model.

Names become indices, contacts become holonomic constraints η_v with their wrench λ_v, the actuated joints
become B_v, relabelling becomes the matrix R of eq. (15). Domains are ordered along the directed cycle,
starting from the first domain of the spec. Checks that need the model live here: the count of position
outputs (eq. 16) and independence of the outputs (full-rank Jacobian at a nominal configuration, Def. 3).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import SpecError, did_you_mean
from ..model.multibody import Multibody
from ..model.numeric import PinocchioModel
from ..spec.polygon import convex_hull, polygon_problem
from ..spec.types import PathConstraint
from .ground import GroundModel
from .numeric import holonomic_jacobian, holonomic_values, linear_gradient

AXES = {"x": 0, "y": 1, "z": 2}
ROTATION_NAMES = ("roll", "pitch", "yaw")


@dataclass
class PointRef:
    name: str
    link: str
    offset: tuple


@dataclass
class LinearExpr:
    """Σ c_i q_i + Σ c_k p_k,axis(q): coordinates and point coordinates (linear in q if `points` is empty)."""

    coeffs: np.ndarray
    points: list = field(default_factory=list)  # [(PointRef, axis index, coefficient)]

    @property
    def is_linear(self) -> bool:
        return not self.points


@dataclass
class ContactModel:
    """What a contact (or a bilateral `holonomic` entry on a point, type 'hold') holds: position axes of the
    point, then orientation components of its link; λ has one component per held quantity, in that order."""

    name: str
    type: str  # 'point' | 'line' | 'planar' | 'hold'
    point: PointRef
    axes: list  # held position axes, e.g. [0, 2] (x, z) for a planar base
    rotations: list  # held orientation components of the point's link: 0 roll, 1 pitch, 2 yaw
    normal: int  # index in λ_c of the normal force
    friction: float
    friction_model: str
    torsional_friction: float | None = None
    zmp: dict | None = None  # {'x': (lo, hi), 'y': (lo, hi)}; of a support polygon, its bounding box
    friction_margin: float = 0.0  # the NLP uses μ - margin; slipping is judged against μ
    sole: list | None = None  # corners of a convex support polygon [(x, y)], counter-clockwise, instead of the box
    ground: GroundModel | None = None  # a contact's: its rows are ground coordinates (None: a held point, world)

    def frame_position(self, p, num=float) -> list:
        """The point's position in the frame its rows hold it in: the ground's for a contact, else the world."""
        return self.ground.position(p, num) if self.ground else list(p)

    def frame_direction(self, v, num=float) -> list:
        return self.ground.direction(v, num) if self.ground else list(v)

    def frame_rotation(self, R, num=float):
        return self.ground.rotation(R, num) if self.ground else R

    @property
    def design_friction(self) -> float:
        return self.friction - self.friction_margin

    @property
    def size(self) -> int:
        return len(self.axes) + len(self.rotations)

    @property
    def component_names(self) -> list:
        return ["xyz"[a] for a in self.axes] + [ROTATION_NAMES[r] for r in self.rotations]

    def edge_force(self, edge: str) -> tuple:
        """(the ZMP row that vanishes with it, the sole's width across it) for the normal force on one edge of
        the sole, the foot resting on its edges: f_heel = f_z (x_toe - x_cop) / (x_toe - x_heel) is the row
        x_toe f_z + m_y >= 0 (x_cop <= x_toe) over the sole's length, and likewise for the other edges."""
        row, axis = SOLE_EDGE_ROWS[edge]
        lo, hi = self.zmp[axis]
        return f"{self.name}.{row}", hi - lo


# the ZMP row of `wrench_admissibility` that is the normal force on an edge of the sole, times the sole's width
SOLE_EDGE_ROWS = {"heel": ("zmp_x+", "x"), "toe": ("zmp_x-", "x"), "right": ("zmp_y+", "y"), "left": ("zmp_y-", "y")}


@dataclass
class Output:
    name: str
    expr: LinearExpr


@dataclass
class DomainModel:
    name: str
    index: int
    cardinal_nodes: int
    contacts: list  # [ContactModel] with the ground: wrench admissibility, guards, impulses
    holonomic_coordinates: list  # [(name, coordinate index)]
    actuated: list  # coordinate indices
    unilateral: list  # [(name, PointRef, axis, min)]
    phase: LinearExpr  # θ(q)
    phase_direction: int  # +1 increasing, -1 decreasing
    phase_group: str  # domains with the same group share θ+, θ- (one τ from 0 to 1 across them)
    outputs: list  # [Output], position outputs y2
    velocity_output: Output | None  # y1, with a constant desired velocity
    epsilon: float
    bezier_order: int
    constraints: list = field(default_factory=list)  # [(PathConstraint, node indices)]
    phase_starts: bool = True  # τ = 0 at the first node (first domain of its phase group)
    phase_ends: bool = True  # τ = 1 at the last node
    cot: bool = False  # the parameter block carries the cycle's distance d (cost of transport)
    loc: object = None
    holds: list = field(default_factory=list)  # [ContactModel] of `holonomic` point entries: no admissibility

    @property
    def held_frames(self) -> list:
        """Every constraint on a point and its link, in η order: the contacts, then the held points."""
        return self.contacts + self.holds

    @property
    def intervals(self) -> int:
        return 2 * (self.cardinal_nodes - 1)

    @property
    def nodes(self) -> int:
        return self.intervals + 1

    @property
    def eta_names(self) -> list:
        names = [f"{c.name}.{x}" for c in self.held_frames for x in c.component_names]
        return names + [f"{h}" for h, _ in self.holonomic_coordinates]

    def wrench_slice(self, k: int) -> slice:
        """Where contact k's rows sit in η (and its wrench in λ)."""
        start = sum(c.size for c in self.contacts[:k])
        return slice(start, start + self.contacts[k].size)

    @property
    def n_eta(self) -> int:
        return len(self.eta_names)

    @property
    def ground_rows(self) -> list:
        """Indices into η of the contacts' normal rows: held on the ground (0 in ground coordinates), not by a
        free constant."""
        return [self.wrench_slice(k).start + c.normal for k, c in enumerate(self.contacts)]

    @property
    def eta_bar_rows(self) -> list:
        """Indices into η of the rows held at a free constant η̄ (Remark 8): all but the ground rows."""
        ground = set(self.ground_rows)
        return [i for i in range(self.n_eta) if i not in ground]

    @property
    def eta_bar_names(self) -> list:
        return [self.eta_names[i] for i in self.eta_bar_rows]

    def full_eta_bar(self, eta_bar) -> np.ndarray:
        """Every row's constant: the free η̄ with the ground rows' 0 in between."""
        full = np.zeros(self.n_eta)
        full[self.eta_bar_rows] = eta_bar
        return full

    @property
    def lambda_names(self) -> list:
        return [f"lambda.{e}" for e in self.eta_names]

    @property
    def n_alpha(self) -> int:
        return len(self.outputs) * (self.bezier_order + 1)

    # The per-node parameter block P (defect variables of Sec. IV-C, tied across nodes by eqs. 44-45):
    # (T, α output-major, [v_d], θ+, θ-, [d])
    @property
    def param_names(self) -> list:
        names = ["T"] + [f"alpha[{o.name}][{k}]" for o in self.outputs for k in range(self.bezier_order + 1)]
        if self.velocity_output is not None:
            names.append(f"desired_velocity[{self.velocity_output.name}]")
        names += ["theta_plus", "theta_minus"]
        if self.cot:
            names.append("distance")
        return names

    def param_index(self, name: str) -> int:
        return self.param_names.index(name)

    def alpha_indices(self, output: str) -> list:
        return [self.param_index(f"alpha[{output}][{k}]") for k in range(self.bezier_order + 1)]


@dataclass
class EdgeModel:
    name: str
    source: int
    target: int
    guard_point: PointRef | None
    guard_axis: int | None
    guard_contact: int | None  # index of a source contact whose normal force is the guard
    guard_direction: int  # -1 falling, +1 rising
    guard_min_speed: float
    impact: bool
    relabel: np.ndarray  # R, n x n
    free: list  # coordinate indices left free by the position reset
    loc: object = None
    guard_edge: str | None = None  # with guard_contact: the sole's edge whose normal force is the guard
    impulse: str = "admissible"  # whose impulses are kept admissible: hybrid/checks.py `impulse_contacts`

    @property
    def identity(self) -> bool:
        """No impact and no relabelling: the state flows on unchanged (e.g. double -> single support)."""
        return not self.impact and self.keeps_positions

    @property
    def keeps_positions(self) -> bool:
        """q+ = q-: no relabelling and no free coordinates (an impact may still change the velocities)."""
        return not self.free and np.array_equal(self.relabel, np.eye(len(self.relabel)))


@dataclass
class CostModel:
    type: str
    weight: float
    distance: int | None = None  # coordinate index (cost of transport)
    smoothing: float = 0.01


@dataclass
class AddedMassModel:
    """A point mass moving with `point` along the world axes `axes` (indices) only (spec: robot.added_masses)."""

    name: str
    point: PointRef
    mass: float
    axes: list
    weight: bool  # its weight m g acts along -z (z is then among the axes)


@dataclass
class HybridSystem:
    name: str
    model: Multibody
    domains: list  # in cycle order
    edges: list  # edges[k] has source domains[k]
    gravity: float
    springs: list
    points: dict
    costs: list = field(default_factory=list)  # [CostModel]
    spec: object = field(repr=False, default=None)
    added_masses: list = field(default_factory=list)  # [AddedMassModel]
    ground: GroundModel = field(default_factory=GroundModel)

    def edge_from(self, domain_index: int) -> EdgeModel:
        return self.edges[domain_index]

    def next_domain(self, domain_index: int):
        return self.domains[self.edges[domain_index].target]

    @property
    def cot(self) -> CostModel | None:
        return next((c for c in self.costs if c.type == "cost_of_transport"), None)


def linear_expr(mb: Multibody, points: dict, linear: dict) -> LinearExpr:
    c = np.zeros(mb.n)
    pts = []
    for key, value in linear.items():
        if "." in key and key.split(".", 1)[0] in points:
            name, axis = key.split(".", 1)
            pts.append((points[name], AXES[axis], float(value)))
        else:
            c[mb.index(key)] += float(value)
    return LinearExpr(c, pts)


def relabel_permutation(R) -> np.ndarray:
    """π with (R q)_i = ± q_π(i) for a relabelling R (eq. 15): coordinate i after the reset is coordinate π(i)
    before it (the physical coordinate, and body, behind each label)."""
    return np.argmax(np.abs(np.asarray(R)), axis=1)


def _cycle_order(spec) -> list:
    names = list(spec.domains)
    by_source = {e.source: e for e in spec.edges}
    order, name = [], names[0]
    while name not in order:
        order.append(name)
        name = by_source[name].target
    return order


def _contact_model(c, points, planar_base: bool, ground: GroundModel) -> ContactModel:
    if planar_base:
        axes = [0, 2]
        rotations = [1] if c.type == "planar" else []
    else:
        axes = [0, 1, 2]
        rotations = {"point": [], "line": [0, 2], "planar": [0, 1, 2]}[c.type]
    zmp = {k: (b.lower, b.upper) for k, b in c.zmp.items()} if c.zmp else None
    sole = c.zmp_polygon or (_sole_corners(c, points) if c.zmp_points else None)
    if sole:  # a planar base holds no roll: its CoP row is the polygon's extent along x
        zmp = {a: (min(p[k] for p in sole), max(p[k] for p in sole)) for k, a in enumerate("xy")}
    return ContactModel(c.name, c.type, points[c.point], axes, rotations, len(axes) - 1, c.friction,
                        c.friction_model, c.torsional_friction, zmp, c.friction_margin, sole, ground)


def _sole_corners(c, points) -> list:
    """The support polygon of `zmp: {points: [...]}`: the convex hull of the points, about the contact point, in
    the plane (x, y) of their common link's frame (their z is left out)."""
    origin = points[c.point]
    for name in c.zmp_points:
        if name not in points:
            raise SpecError(name.loc, f"unknown point '{name}'", did_you_mean(name, points))
        if points[name].link != origin.link:
            raise SpecError(name.loc, f"point '{name}' is on link '{points[name].link}', but the sole of contact "
                                      f"'{c.name}' is on link '{origin.link}' (of its point '{c.point}')")
    given = [tuple(np.subtract(points[p].offset, origin.offset)[:2]) for p in c.zmp_points]
    corners = convex_hull(given)
    problem = polygon_problem(corners, len(corners))  # points inside the hull are allowed here
    if problem:
        raise SpecError(c.zmp_points[0].loc, f"the sole points of contact '{c.name}': {problem}")
    return corners


def _hold_model(h, points) -> ContactModel:
    """A `holonomic` entry on a point: its components in the canonical order (x, y, z, roll, pitch, yaw)."""
    axes = [AXES[a] for a in "xyz" if a in h.hold]
    rotations = [k for k, r in enumerate(ROTATION_NAMES) if r in h.hold]
    return ContactModel(h.name, "hold", points[h.point], axes, rotations, -1, 0.0, "none")


def build_hybrid_system(spec, mb: Multibody) -> HybridSystem:
    points = {name: PointRef(name, p.link, tuple(p.offset)) for name, p in spec.robot.points.items()}
    planar = spec.robot.base == "planar"
    ground = GroundModel(spec.ground.height, spec.ground.slope)
    order = _cycle_order(spec)
    costs = [CostModel(c.type, c.weight, mb.index(c.distance) if c.distance else None, c.smoothing)
             for c in spec.cost]
    has_cot = any(c.type == "cost_of_transport" for c in costs)
    domains = []
    for k, dname in enumerate(order):
        d = spec.domains[dname]
        pv = d.phase_variable
        vel = d.outputs.velocity
        dom = DomainModel(
            name=dname, index=k, cardinal_nodes=d.cardinal_nodes,
            contacts=[_contact_model(c, points, planar, ground) for c in d.contacts],
            holonomic_coordinates=[(h.name, mb.index(h.coordinate)) for h in d.holonomic if h.coordinate],
            holds=[_hold_model(h, points) for h in d.holonomic if h.coordinate is None],
            actuated=[mb.index(a) for a in d.actuated],
            unilateral=[(u.name, points[u.point], AXES[u.axis], u.min) for u in d.unilateral],
            phase=linear_expr(mb, points, pv.linear),
            phase_direction=1 if pv.direction == "increasing" else -1,
            phase_group=pv.name if pv.name is not None else f"{dname}.phase",
            outputs=[Output(o.name, linear_expr(mb, points, o.linear)) for o in d.outputs.position],
            velocity_output=Output(vel.name, linear_expr(mb, points, vel.linear)) if vel else None,
            epsilon=d.outputs.epsilon, bezier_order=d.outputs.bezier_order, cot=has_cot, loc=d.loc)
        _check_outputs(dom, d, mb, spec)
        domains.append(dom)

    by_source = {e.source: e for e in spec.edges}
    edges = []
    for dom in domains:
        e = by_source[dom.name]
        r = np.eye(mb.n)
        for a, b in e.reset.relabel.swap:
            ia, ib = mb.index(a), mb.index(b)
            r[[ia, ib]] = r[[ib, ia]]
        for name in e.reset.relabel.negate:
            r[mb.index(name)] *= -1.0  # applied after the swap: (R q)[name] = -(swapped q)[name]
        guard_contact = None
        if e.guard.contact is not None:
            guard_contact = [c.name for c in dom.contacts].index(e.guard.contact)
        edges.append(EdgeModel(
            name=e.name, source=dom.index, target=order.index(e.target),
            guard_point=points[e.guard.point] if e.guard.point else None,
            guard_axis=AXES[e.guard.axis] if e.guard.axis else None, guard_contact=guard_contact,
            guard_direction=-1 if e.guard.direction == "falling" else 1,
            guard_min_speed=e.guard.min_speed, impact=e.reset.impact == "plastic", relabel=r,
            free=[mb.index(f) for f in e.reset.free], loc=e.loc, guard_edge=e.guard.edge,
            impulse=e.reset.impulse))

    _phase_groups(domains, spec)
    added = [AddedMassModel(a.name, points[a.point], a.mass, [AXES[x] for x in a.axes], a.weight)
             for a in spec.robot.added_masses]
    system = HybridSystem(spec.name, mb, domains, edges, spec.robot.gravity, list(spec.robot.springs), points,
                          costs, spec, added, ground)
    _path_constraints(system, spec)
    return system


def _phase_groups(domains: list, spec) -> None:
    """Domains sharing a phase variable must be consecutive along the cycle; τ runs 0 -> 1 across them."""
    n = len(domains)
    for k, dom in enumerate(domains):
        prev, nxt = domains[(k - 1) % n], domains[(k + 1) % n]
        dom.phase_starts = n == 1 or prev.phase_group != dom.phase_group or k == 0
        dom.phase_ends = n == 1 or nxt.phase_group != dom.phase_group or k == n - 1
    seen = {}
    for k, dom in enumerate(domains):
        if dom.phase_group in seen and seen[dom.phase_group] != k - 1:
            d = spec.domains[dom.name]
            raise SpecError(d.phase_variable.loc if d.phase_variable.name is None else d.loc,
                            f"domain '{dom.name}' shares phase variable '{dom.phase_group}' with domain "
                            f"'{domains[seen[dom.phase_group]].name}', but they are not consecutive in the cycle "
                            f"({' -> '.join(x.name for x in domains)})")
        seen[dom.phase_group] = k


def _path_constraints(system: HybridSystem, spec) -> None:
    for c in spec.constraints:
        if not isinstance(c, PathConstraint):
            continue
        if c.type == "point_position" and c.relative_to is not None:
            _check_relative_points(system, c)
        for dom in system.domains:
            if c.domains and dom.name not in c.domains:
                continue
            if c.type == "output" and c.target not in [o.name for o in dom.outputs]:
                continue
            nodes = {"all": list(range(dom.nodes)), "first": [0], "middle": [dom.intervals // 2],
                     "last": [dom.intervals]}[c.nodes]
            dom.constraints.append((c, nodes))


def _check_relative_points(system: HybridSystem, c) -> None:
    """Two points of one rigid body keep their offset: p - p_ref would be a constant row of the NLP."""
    mb = system.model
    a, b = system.points[c.target], system.points[c.relative_to]
    if mb.links[a.link].joint == mb.links[b.link].joint:
        same = f"link '{a.link}'" if a.link == b.link else f"links '{a.link}' and '{b.link}', one rigid body,"
        raise SpecError(getattr(c.relative_to, "loc", None) or c.loc,
                        f"points '{a.name}' and '{b.name}' are both on {same} so their offset never changes: "
                        "the constraint would bound a constant", "relate the point to a point of another body")


def nominal_configuration(mb: Multibody, spec) -> np.ndarray:
    """Middle of the coordinate bounds (0 where unbounded): where the output Jacobian's rank is checked."""
    q = np.zeros(mb.n)
    table = spec.bounds.coordinates
    for i, name in enumerate(mb.coordinates):
        b = table.get(name, table.get("all"))
        if b is not None and np.isfinite(b.lower) and np.isfinite(b.upper):
            q[i] = 0.5 * (b.lower + b.upper)
    return q


def posed_configuration(mb: Multibody, spec) -> np.ndarray:
    """The nominal configuration with the `initial_guess.posture` values: where the checks that depend on the
    contacts' geometry (both feet flat) are made."""
    q = nominal_configuration(mb, spec)
    for name, value in spec.initial_guess.posture.items():
        q[mb.index(name)] = value
    return q


def output_jacobian(mb: Multibody, outputs: list, q: np.ndarray) -> np.ndarray:
    """∂y^a/∂q of the outputs at q, point terms by pinocchio (built only when an output has point terms)."""
    num = PinocchioModel(mb) if any(o.expr.points for o in outputs) else None
    return np.array([linear_gradient(num, o.expr, q) for o in outputs])


def forced_directions(mb: Multibody, dom: DomainModel, spec) -> int:
    """rank [B_v  J_vᵀ] at the nominal configuration with the posture: how many directions of the equations of
    motion the actuators and the contact wrenches reach. It is min(n, m + n_v) unless some admissible motion v
    (J_v v = 0) moves no actuated coordinate (B_vᵀ v = 0): with both feet flat, the pelvis rising while both foot
    springs extend. Such a passive mode is left to the zero dynamics, and no output may claim it."""
    return mb.n - passive_modes(mb, dom, spec).shape[1]


def passive_modes(mb: Multibody, dom: DomainModel, spec) -> np.ndarray:
    """The passive modes of `forced_directions`, as the columns of an orthonormal n x (n - rank) matrix: the
    motions v with B_vᵀ v = 0 and J_v v = 0 at the nominal configuration with the posture."""
    B = np.zeros((mb.n, len(dom.actuated)))
    B[dom.actuated, np.arange(len(dom.actuated))] = 1.0
    if dom.n_eta == 0:
        u, s, _ = np.linalg.svd(B)
        rank = np.linalg.matrix_rank(B)
    else:
        J = holonomic_jacobian(PinocchioModel(mb), dom, posed_configuration(mb, spec))
        u, s, _ = np.linalg.svd(np.hstack([B, J.T]))
        rank = int(np.sum(s > 1e-6 * s[0]))
    return u[:, rank:]


def _quoted(names: list) -> str:
    """'a', 'b' and 'c'."""
    quoted = [f"'{n}'" for n in names]
    return quoted[0] if len(quoted) == 1 else f"{', '.join(quoted[:-1])} and {quoted[-1]}"


def dependent_rows(rows: np.ndarray, given: np.ndarray | None = None, tol: float = 1e-9) -> list | None:
    """The smallest set of `rows` (indices) found that is linearly dependent once the rows `given` are included
    (a circuit: no proper subset of it is), or None if they are independent. Each order of removal gives a
    circuit; the smallest over the k rotations of the order is kept, the one with the earliest rows among
    equals."""
    a = np.asarray(rows, dtype=float)
    if given is not None and len(given):
        a = a - (a @ np.linalg.pinv(given)) @ given  # what the given rows do not already span
    k = len(a)
    scale = max(1.0, float(np.abs(np.asarray(rows)).max())) if k else 1.0

    def dependent(idx) -> bool:
        return np.linalg.matrix_rank(a[idx], tol=tol * scale) < len(idx)

    if k == 0 or not dependent(list(range(k))):
        return None
    best = None
    for start in range(k):
        kept = list(range(k))
        for i in list(range(start, k)) + list(range(start)):
            trial = [j for j in kept if j != i]
            if trial and dependent(trial):
                kept = trial
        if best is None or (len(kept), kept) < (len(best), best):
            best = kept
    return best


def _passive_culprits(dom: DomainModel, d, mb: Multibody, spec) -> str:
    """'; ... the outputs that move the passive modes', to say which output to drop when eq. (16)'s count is
    less than the outputs because a passive mode is left to the zero dynamics."""
    modes = passive_modes(mb, dom, spec)
    outs = ([dom.velocity_output] if dom.velocity_output else []) + dom.outputs
    spec_outs = ([d.outputs.velocity] if d.outputs.velocity else []) + d.outputs.position
    moved = np.abs(output_jacobian(mb, outs, posed_configuration(mb, spec)) @ modes).max(axis=1)
    names = [o.name for o, m in zip(spec_outs, moved) if m > 1e-6 * max(1.0, moved.max())]
    if not names:
        return ""
    return f"; {_quoted(names)} {'moves' if len(names) == 1 else 'move'} the passive direction, so " + \
        ("it is the output to drop" if len(names) == 1 else "one of them is the output to drop")


def _check_independent(dom: DomainModel, d, mb: Multibody, spec, outs: list) -> None:
    """Def. 3: the outputs are independent functions of q, and stay so on the contact manifold (with the rows
    of J_η). A dependent set is named, the smallest found, at its last output. Dependence through the
    contacts is checked at the nominal configuration and at a perturbed one (a coincidence of one
    configuration is not an error)."""
    spec_outs = ([d.outputs.velocity] if d.outputs.velocity else []) + d.outputs.position
    q = nominal_configuration(mb, spec)
    jac = output_jacobian(mb, outs, q)
    found, given = dependent_rows(jac), ""
    if found is None and dom.n_eta:
        num = PinocchioModel(mb)
        # J_η is by central differences (errors ~1e-10): a looser tolerance than for the outputs alone
        found = dependent_rows(jac, holonomic_jacobian(num, dom, q), tol=1e-6)
        q2 = q + 0.05 * np.sin(1.0 + np.arange(mb.n))
        if found is not None and dependent_rows(output_jacobian(mb, outs, q2), holonomic_jacobian(num, dom, q2),
                                                tol=1e-6):
            owners = sorted(set(holonomic_values(num, dom, q)[1]))
            given = f" by the {' and the '.join(owners)}" if len(found) == 1 else \
                f" given the {' and the '.join(owners)}"
        else:
            found = None
    if found is None:
        return
    names = [spec_outs[k].name for k in found]
    o = spec_outs[found[-1]]
    rank = np.linalg.matrix_rank(jac, tol=1e-9)
    if given:
        why = f"(Def. 3: the outputs of domain '{dom.name}' must stay independent on the contact manifold)"
        what = f"output '{o.name}' is held constant{given} {why}" if len(found) == 1 else \
            f"outputs {_quoted(names)} are dependent{given} {why}, and no smaller set of them is"
    else:
        why = f"the output Jacobian of domain '{dom.name}' has rank {rank} < {len(outs)} (Def. 3)"
        what = f"output '{o.name}' does not change with q: {why}" if len(found) == 1 else \
            f"outputs {_quoted(names)} are dependent: {why}, and no smaller set of its outputs is"
    raise SpecError(o.loc, what, "drop one of them or choose independent outputs" if len(found) > 1 else
                    "drop it or choose another output")


def _check_outputs(dom: DomainModel, d, mb: Multibody, spec) -> None:
    """Eq. (16): the number of position outputs, and Def. 3: the outputs are independent. Eq. (16) counts the
    directions the actuators can drive, min(m, n - n_v); in general that is rank [B Jᵀ] - n_v, which is less
    where a passive coordinate is left to its own dynamics (`forced_directions`)."""
    n, m, nv = mb.n, len(dom.actuated), dom.n_eta
    n1 = 1 if dom.velocity_output is not None else 0
    classic = m - n1 if m <= n - nv else n - nv - n1
    rank = forced_directions(mb, dom, spec)
    expected = rank - nv - n1
    got = len(dom.outputs)
    if n1 == 0 and expected >= n - nv and got >= n - nv:
        # the zero dynamics would be a point: y2 = 0 fixes q on the contact manifold, so τ(q) cannot advance
        raise SpecError(d.outputs.loc, f"domain '{dom.name}' has no velocity output and its actuators drive all "
                                       f"n - n_v = {n} - {nv} = {n - nv} admissible directions of motion, so "
                                       f"{got} position outputs would leave nothing for the phase variable to "
                                       "move along (the zero dynamics would be a point)",
                        f"give it a velocity output and {n - nv - 1} position outputs (eqs. 16-17)")
    if got != expected:
        how = f"m = {m} actuators <= n - n_v = {n} - {nv}" if m <= n - nv else \
            f"m = {m} actuators > n - n_v = {n} - {nv}"
        if expected != classic:
            passive = min(n, m + nv) - rank
            how = (f"of the n - n_v = {n} - {nv} admissible directions of motion {passive} "
                   f"{'is' if passive == 1 else 'are'} driven by no actuator (rank [B Jᵀ] = {rank}: a passive "
                   f"coordinate such as a spring, left to the zero dynamics), so {rank - nv} outputs in all")
        culprits = ""
        if got > expected and expected != classic:
            culprits = _passive_culprits(dom, d, mb, spec)
        raise SpecError(d.outputs.loc, f"domain '{dom.name}' has {got} position outputs but eq. (16) requires "
                                       f"{expected} ({how}, {n1} velocity outputs){culprits}")
    outs = ([dom.velocity_output] if dom.velocity_output else []) + dom.outputs
    if outs:
        _check_independent(dom, d, mb, spec, outs)
    if not np.any(dom.phase.coeffs) and not dom.phase.points:
        raise SpecError(d.phase_variable.loc, "phase variable is identically zero")
