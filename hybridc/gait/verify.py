"""Independent verification of a solved gait: every constraint of the NLP re-evaluated with pinocchio + numpy.

The NLP's constraints are SymEngine expressions (hybridc.symbolic.kernels) compiled to C; IPOPT only ever saw
that C. Here each family is written again from the paper's equations, numerically (hybridc/model/mechanics.py):
positions, velocities and accelerations of points and links, their Jacobians and D(q)q̈ + H(q, q̇) from
pinocchio, the virtual constraints (Bézier outputs through τ(q)) by hand. The nodes each family applies to are
chosen from the hybrid system, not read from the NLP's kernel instances, so a layout error shows up too. The two
paths share only the variable layout (`problem.node_slices`, `problem.domain_slices`) and the row names of
`problem.g_names`.

Violation of an equality row is |value|; of lower <= value <= upper it is max(lower - value, value - upper, 0).

Rows are grouped by the family keys of hybridc.symbolic.families (the kernels' table, eq. 34). Where rows of one
family are checked in parts, a part is labelled `family.part`: dynamics.inverse_dynamics,
dynamics.holonomic_acceleration and dynamics.output_dynamics (34c), reset_plastic_impact.position_reset and
reset_plastic_impact.impact (34g). The bounds on x, no rows of g, are `variable_bounds`. Function names carry no
equation numbers (a function that checks a whole family is named by its key); each docstring opens with the
equations it checks, a family's as the table writes them ("Eqs. 34h-k (27-28): ...").
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..hybrid.checks import impulse_contacts, landed_rows, path_limits
from ..hybrid.numeric import in_row_space
from ..hybrid.system import posed_configuration
from ..model.mechanics import (
    Holonomic, Kinematics, Mechanics, euler_zyx, holonomic_9_10, linear_motion, phase_variable, position_outputs_18,
)
from ..spec.polygon import half_planes
from ..spec.types import AverageVelocity, StepLength
from ..symbolic.families import FAMILIES
from ..symbolic.info import point_position_kernel_name

INF = float("inf")
N_WORST = 10
# μ f_z >= sqrt(f_t² + ε²) - ε: the smoothed friction cone of the NLP (N); a definition, so it is restated here
CONE_SMOOTHING = 1e-2


# ---------------------------------------------------------------------------------------------------------------
# Rows and the report


@dataclass
class Block:
    """Rows of one family at one place (a node, an edge, the cycle), with their bounds."""

    family: str  # a key of FAMILIES, "key.part", or "variable_bounds"
    kernel: str  # the NLP kernel these rows mirror (to align with problem.g_names); None for variable bounds
    label: str  # "domain[node]", the edge name, "domain->next", "cycle"
    names: list  # the kernel's output names
    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    display: list = None  # friendlier row names for reports (default: names)

    def __post_init__(self):
        if self.family.split(".")[0] not in FAMILIES and self.family != "variable_bounds":
            raise ValueError(f"{self.family!r} is no family of hybridc.symbolic.families")

    def violations(self) -> np.ndarray:
        v = np.maximum(np.maximum(self.lower - self.values, self.values - self.upper), 0.0)
        return np.where(np.isnan(v), INF, v)  # a NaN row is not satisfied

    def descriptions(self) -> list:
        names = self.display or self.names
        if self.kernel is None:
            return [f"{self.family} {n}" for n in names]
        return [f"{self.family} {self.label} {n}" for n in names]

    def g_names(self) -> list:
        return [f"{self.kernel}:{self.label}:{n}" for n in self.names]


def _equal(family, kernel, label, names, values, display=None) -> Block:
    values = np.asarray(values, dtype=float).ravel()
    z = np.zeros(len(values))
    return Block(family, kernel, label, list(names), values, z, z.copy(), display)


def _between(family, kernel, label, names, values, lower, upper, display=None) -> Block:
    values = np.asarray(values, dtype=float).ravel()
    lower = np.broadcast_to(np.asarray(lower, dtype=float), values.shape).copy()
    upper = np.broadcast_to(np.asarray(upper, dtype=float), values.shape).copy()
    return Block(family, kernel, label, list(names), values, lower, upper, display)


@dataclass
class VerificationReport:
    max_violation: float
    families: dict  # family -> max violation
    worst: list  # [(violation, description)], worst first
    n_rows: int = 0
    # per NLP constraint row (aligned with problem.g_names): the violation found here, NaN if not re-evaluated
    row_violation: np.ndarray = field(default=None, repr=False)
    unmatched: list = field(default_factory=list)  # rows evaluated here that the NLP does not have
    # per NLP constraint row: the value and the bounds re-derived here (NaN where not re-evaluated)
    row_value: np.ndarray = field(default=None, repr=False)
    row_lower: np.ndarray = field(default=None, repr=False)
    row_upper: np.ndarray = field(default=None, repr=False)
    # not constraints: how far the discretised gait is from the continuous invariants of Lemma 1 at the nodes
    drift: dict = field(default_factory=dict)

    @property
    def constraint_violation(self) -> float:
        """Largest violation over the NLP's constraints g (all families but the variable bounds)."""
        vals = [v for f, v in self.families.items() if f != "variable_bounds"]
        return max(vals) if vals else 0.0

    @property
    def unverified_rows(self) -> int:
        """NLP constraint rows that no family here re-evaluated (0 when the two paths cover the same rows)."""
        return 0 if self.row_violation is None else int(np.isnan(self.row_violation).sum())

    def passed(self, tolerance: float) -> bool:
        return self.max_violation <= tolerance and not self.unmatched and self.unverified_rows == 0

    def to_dict(self) -> dict:
        return {
            "max_violation": float(self.max_violation),
            "families": {k: float(v) for k, v in self.families.items()},
            "worst": [[float(v), d] for v, d in self.worst],
            "n_rows": int(self.n_rows),
            "unverified_rows": self.unverified_rows,
            "unmatched": list(self.unmatched),
            "drift": {k: float(v) for k, v in self.drift.items()},
        }


# ---------------------------------------------------------------------------------------------------------------
# The variables of a node and what follows from them


@dataclass
class Node:
    """The variables of one node: q, dq, ddq, u, λ and the node's copy of P = (T, α, [v_d], θ+, θ-, [d])."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    u: np.ndarray
    lam: np.ndarray
    P: np.ndarray
    T: float
    alpha: np.ndarray  # outputs x (bezier order + 1)
    theta_plus: float
    theta_minus: float
    desired_velocity: float = None


def _node(problem, x, dom, i) -> Node:
    s = problem.node_slices[(dom.index, i)]
    P = x[s["P"]]
    m = dom.bezier_order + 1
    alpha = P[[k for o in dom.outputs for k in dom.alpha_indices(o.name)]].reshape(len(dom.outputs), m)
    vd = None
    if dom.velocity_output is not None:
        vd = float(P[dom.param_index(f"desired_velocity[{dom.velocity_output.name}]")])
    return Node(x[s["q"]], x[s["dq"]], x[s["ddq"]], x[s["u"]], x[s["lambda"]], P, float(P[0]), alpha,
                float(P[dom.param_index("theta_plus")]), float(P[dom.param_index("theta_minus")]), vd)


@dataclass
class State:
    """A node with its kinematics, holonomic constraints, phase variable and outputs evaluated."""

    nd: Node
    kin: Kinematics
    hol: Holonomic
    theta: tuple  # (θ, θ̇, θ̈)
    tau: tuple  # (τ, τ̇, τ̈)
    y2: tuple  # (y2, ẏ2, ÿ2) of the position outputs
    y1: tuple  # (value, rate, acceleration) of the velocity output's actual expression, or None


def _state(mech, problem, x, dom, i) -> State:
    """The State of node i of `dom` in the solution x."""
    nd = _node(problem, x, dom, i)
    kin = mech.kinematics(nd.q, nd.dq, nd.ddq)
    theta, tau = phase_variable(dom, nd, kin)
    y1 = linear_motion(dom.velocity_output.expr, kin) if dom.velocity_output is not None else None
    return State(nd, kin, holonomic_9_10(dom, kin), theta, tau, position_outputs_18(dom, nd, kin, tau), y1)


# ---------------------------------------------------------------------------------------------------------------
# Contact wrenches and impulses (parts of 34d and 34g)


def wrench_admissibility(contact, lam_c) -> tuple:
    """Eqs. 6–8, ν λ >= 0 for one contact: normal force (6); friction (7) with μ less the friction margin, the
    smoothed cone μ f_z - sqrt(f_t1² + f_t2² + ε²) + ε where the spec asks for a cone and two tangential forces
    exist, else the pyramid; torsional friction γ f_z ± m_z (7) where the yaw is held; the centre of pressure
    (x, y) = (-m_y / f_z, m_x / f_z) inside the sole's extent (8) where pitch / roll are held."""
    npos = len(contact.axes)
    normal = lam_c[contact.normal]
    tangential = [lam_c[k] for k in range(npos) if k != contact.normal]
    moments = dict(zip(contact.rotations, lam_c[npos:]))
    mu = contact.design_friction  # μ less the spec's friction margin
    name = contact.name
    rows, names = [normal], [f"{name}.normal_force"]
    if contact.friction_model == "cone" and len(tangential) == 2:
        rows.append(mu * normal - np.sqrt(tangential[0] ** 2 + tangential[1] ** 2 + CONE_SMOOTHING ** 2)
                    + CONE_SMOOTHING)
        names.append(f"{name}.friction_cone")
    else:
        for k, t in enumerate(tangential):
            rows += [mu * normal - t, mu * normal + t]
            names += [f"{name}.friction[{k}]+", f"{name}.friction[{k}]-"]
    if contact.torsional_friction is not None and 2 in moments:
        g = contact.torsional_friction
        rows += [g * normal - moments[2], g * normal + moments[2]]
        names += [f"{name}.torsional_friction+", f"{name}.torsional_friction-"]
    if contact.sole and 0 in moments and 1 in moments:  # (-m_y, m_x) / f_z inside the polygon
        for k, (a, b, c) in enumerate(half_planes(contact.sole)):
            rows.append(c * normal + a * moments[1] - b * moments[0])
            names.append(f"{name}.zmp[{k}]")
    elif contact.zmp:
        if 1 in moments:  # -m_y / f_z in [lo, hi]
            lo, hi = contact.zmp["x"]
            rows += [hi * normal + moments[1], -lo * normal - moments[1]]
            names += [f"{name}.zmp_x+", f"{name}.zmp_x-"]
        if 0 in moments:  # m_x / f_z in [lo, hi]
            lo, hi = contact.zmp["y"]
            rows += [hi * normal - moments[0], moments[0] - lo * normal]
            names += [f"{name}.zmp_y+", f"{name}.zmp_y-"]
    return rows, names


def _contact_wrenches(dom, lam) -> tuple:
    rows, names, off = [], [], 0
    for c in dom.contacts:  # the ground contacts, first in λ; held points have no admissibility
        r, nm = wrench_admissibility(c, lam[off:off + c.size])
        rows += r
        names += nm
        off += c.size
    return rows, names


def impulse_admissibility(target, impulse, kept) -> tuple:
    """ν δF >= 0 of an impact into `target`: per contact in `kept` (indices) a compressive normal impulse and the
    friction pyramid on every tangential axis (k = the axis' index in the contact)."""
    rows, names, off = [], [], 0
    for j, c in enumerate(target.contacts):
        if j not in kept:
            off += c.size
            continue
        normal, mu = impulse[off + c.normal], c.design_friction
        rows.append(normal)
        names.append(f"impulse.{c.name}.normal_force")
        for k in range(len(c.axes)):
            if k != c.normal:
                rows += [mu * normal - impulse[off + k], mu * normal + impulse[off + k]]
                names += [f"impulse.{c.name}.friction[{k}]+", f"impulse.{c.name}.friction[{k}]-"]
        off += c.size
    return rows, names


# ---------------------------------------------------------------------------------------------------------------
# The families of eq. (34) and their parts


def collocation(system, problem, x, dom, i) -> list:
    """Eqs. 34a-b (30-31): Hermite–Simpson defects ζ (30) and δ (31) at interior node i,
    Δt = t_{i+1} - t_{i-1} = 2T/N."""
    a, m, b = (_node(problem, x, dom, k) for k in (i - 1, i, i + 1))
    dt = 2.0 / dom.intervals * m.T  # the interior node's copy of T
    xa, xm, xb = (np.concatenate([nd.q, nd.dq]) for nd in (a, m, b))
    sa, sm, sb = (np.concatenate([nd.dq, nd.ddq]) for nd in (a, m, b))
    zeta = sm - 3.0 / (2.0 * dt) * (xb - xa) + (sa + sb) / 4.0
    delta = xm - (xb + xa) / 2.0 - dt / 8.0 * (sa - sb)
    n2 = len(xa)
    coords = system.model.coordinates
    state = [f"q[{c}]" for c in coords] + [f"dq[{c}]" for c in coords]
    return [_equal("collocation", "collocation", f"{dom.name}[{i}]", [f"zeta[{k}]" for k in range(n2)], zeta,
                   [f"zeta.{s}" for s in state]),
            _equal("collocation", "collocation", f"{dom.name}[{i}]", [f"delta[{k}]" for k in range(n2)], delta,
                   [f"delta.{s}" for s in state])]


def inverse_dynamics(mech, dom, st: State, label) -> list:
    """Eq. 9, the first row of F_v (26): D q̈ + H - B u - J_vᵀ λ, J_v with the orientation and coordinate
    rows."""
    mb = mech.mb
    nd = st.nd
    Bu = np.zeros(mb.n)
    Bu[dom.actuated] = nd.u
    residual = mech.inverse_dynamics(nd.q, nd.dq, nd.ddq) - Bu - st.hol.J.T @ nd.lam
    return [_equal("dynamics.inverse_dynamics", f"dynamics_{dom.name}", label,
                   [f"inverse_dynamics[{c}]" for c in mb.coordinates], residual)]


def holonomic_acceleration(dom, st: State, label) -> list:
    """Eq. 10, J_v q̈ + J̇_v q̇ = 0: the classical accelerations of the contact points and the components of
    R̈ = R (W² + Ẇ) of the contact links, from pinocchio's frame accelerations; q̈_i of held coordinates."""
    return [_equal("dynamics.holonomic_acceleration", f"dynamics_{dom.name}", label,
                   [f"holonomic_acceleration[{e}]" for e in dom.eta_names], st.hol.eta_ddot)]


def velocity_output_dynamics(dom, st: State, label) -> list:
    """Eq. 20, ẏ1 + ε y1 = 0 with y1 = ẏ1^a - v_d (17, constant desired velocity)."""
    if st.y1 is None:
        return []
    _, rate, acc = st.y1
    value = acc + dom.epsilon * (rate - st.nd.desired_velocity)
    return [_equal("dynamics.output_dynamics", f"dynamics_{dom.name}", label,
                   [f"velocity_output_dynamics[{dom.velocity_output.name}]"], [value])]


def position_output_dynamics(dom, st: State, label) -> list:
    """Eq. 21, ÿ2 + 2ε ẏ2 + ε² y2 = 0."""
    y, yd, ydd = st.y2
    eps = dom.epsilon
    return [_equal("dynamics.output_dynamics", f"dynamics_{dom.name}", label,
                   [f"output_dynamics[{o.name}]" for o in dom.outputs], ydd + 2.0 * eps * yd + eps ** 2 * y)]


def dynamics(mech, dom, st: State, label) -> list:
    """Eqs. 34c (26, 32): F_v = 0 (26) at every node (32), in its four parts (9, 10, 20, 21)."""
    return (inverse_dynamics(mech, dom, st, label) + holonomic_acceleration(dom, st, label)
            + velocity_output_dynamics(dom, st, label) + position_output_dynamics(dom, st, label))


def admissibility(mech, dom, st: State, label, interior: bool = True, leaving=None) -> list:
    """Eqs. 34d (5-8, 33): A_v >= 0 (5) at every node (33): contact wrenches (6–8), unilateral h_v(q) >= min at
    interior nodes, monotonic phase variable. The rows of a `leaving` contact are not imposed (its guard holds its
    wrench at 0), nor a single row named `leaving` (an edge guard holds that edge's force at 0)."""
    rows, names = _contact_wrenches(dom, st.nd.lam)
    lower = [-INF if leaving and (n == leaving or n.startswith(leaving + ".")) else 0.0 for n in names]
    for name, point, axis, minimum in dom.unilateral:
        p = st.kin.point(point.link, point.offset)[0]
        rows.append(mech.system.ground.height_of(p) if axis == 2 else p[axis])  # z: the height above the ground
        names.append(f"unilateral[{name}]")
        lower.append(float(minimum) if interior else -INF)
    rows.append(dom.phase_direction * st.theta[1])
    names.append("phase_rate")
    lower.append(0.0)
    return [_between("admissibility", f"admissibility_{dom.name}", label, names, rows, lower, INF)]


def _gradient(kin, expr) -> np.ndarray:
    g = expr.coeffs.astype(float).copy()
    for point, axis, coeff in expr.points:
        g += coeff * kin.point_jacobian(point.link, point.offset)[axis]
    return g


def implied_outputs(mech, prev, dom, edge, exclude=()) -> tuple:
    """(positions, velocities): outputs of `dom` with fixed coefficients that `prev` fixes at the switch. The
    output's gradient through the position reset R (through Δ R, Δ the plastic impact's projection, for the
    velocity) lies in the row space of the gradients of prev's fixed outputs and of J_prev (for a position, J_prev
    only across an identity edge); relative residual <= 1e-6 by least squares, from pinocchio's Jacobians at the
    nominal configuration (the middle of the coordinate bounds with the spec's posture) and at R times it."""
    system, mb = mech.system, mech.mb
    fixed = {name for name, b in system.spec.bounds.alpha.items() if b.lower == b.upper}
    targets = [i for i, o in enumerate(dom.outputs) if i not in exclude and o.name in fixed]
    sources = [o for o in prev.outputs if o.name in fixed]
    constrained = bool(prev.held_frames or prev.holonomic_coordinates)
    if not targets or not (sources or constrained):  # with free coefficients y2(0) = 0 is no repetition
        return set(), set()
    q0 = posed_configuration(mb, system.spec)
    R = edge.relabel
    kin, kin_plus = mech.kinematics(q0), mech.kinematics(R @ q0)
    G = [_gradient(kin, o.expr) for o in sources]
    J = list(holonomic_9_10(prev, kin).J) if constrained else []
    velocity_map = R
    if edge.impact and dom.n_eta:
        D, Jt = mech.mass_matrix(R @ q0), holonomic_9_10(dom, kin_plus).J
        DJt = np.linalg.solve(D, Jt.T)
        velocity_map = (np.eye(len(q0)) - DJt @ np.linalg.pinv(Jt @ DJt) @ Jt) @ R
    position_rows = G + (J if edge.identity else [])
    positions, velocities = set(), set()
    for i in targets:
        g = _gradient(kin_plus, dom.outputs[i].expr)
        if in_row_space(np.array(G + J), g @ velocity_map)[0]:
            velocities.add(i)
        if edge.free and np.abs(g[edge.free]).max() > 1e-9 * np.abs(g).max():
            continue
        if position_rows and in_row_space(np.array(position_rows), g @ R)[0]:
            positions.add(i)
    return positions, velocities


def _same_held(a, b, eta_name: str) -> bool:
    """The η entry of this name holds the same thing in both domains: the same point and contact type, or the
    same coordinate (eq. 40 ties only constraints present in both)."""
    name = eta_name.split(".", 1)[0]
    ca = next((c for c in a.held_frames if c.name == name), None)
    cb = next((c for c in b.held_frames if c.name == name), None)
    if ca is not None and cb is not None:
        return ca.point.name == cb.point.name and ca.type == cb.type and (ca.axes, ca.rotations) == (cb.axes,
                                                                                                     cb.rotations)
    ha, hb = dict(a.holonomic_coordinates), dict(b.holonomic_coordinates)
    return eta_name in ha and eta_name in hb and ha[eta_name] == hb[eta_name]


def implied_constraints(mech, prev, dom, exclude=()) -> set:
    """Rows of dom's η whose gradient lies in the row space of J_prev at the nominal configuration (a toe line on
    a foot that was flat), by least squares on pinocchio's Jacobians."""
    if not (prev.held_frames or prev.holonomic_coordinates) or not dom.n_eta:
        return set()
    kin = mech.kinematics(posed_configuration(mech.mb, mech.system.spec))
    J, G = holonomic_9_10(prev, kin).J, holonomic_9_10(dom, kin).J
    return {i for i in range(dom.n_eta) if i not in exclude and in_row_space(J, G[i])[0]}


def continued_from(mech, dom) -> tuple:
    """(η rows, η velocity rows, output rows, output velocity rows) of the initial conditions (27–28) that a
    domain carries on from its predecessor and that are not imposed again, as they hold already up to
    collocation error. Across an identity edge: holonomic constraints of both domains, outputs of both under one
    phase variable, the velocity of new constraints that the predecessor's constraints imply, and outputs that
    they fix. Across an impact that keeps the positions: the positions of the shared constraints and outputs.
    Across any edge: the positions of fixed outputs that prev's fixed outputs give through the reset, and the
    ground rows that the cycle's height guards give already (`landed_rows`; those of the entering guard alone
    are checked apart, the rest are in the drift)."""
    system = mech.system
    doms = system.domains
    prev = doms[(dom.index - 1) % len(doms)]
    edge = system.edge_from(prev.index)
    if edge.target != dom.index:
        return set(), set(), set(), set()
    landed = landed_rows(system, dom)
    if len(doms) == 1 or not edge.keeps_positions:
        return (landed, set(), *implied_outputs(mech, prev, dom, edge))
    shared = {i for i, e in enumerate(dom.eta_names) if e in set(prev.eta_names) and _same_held(prev, dom, e)}
    etas = shared | landed
    outs = set()
    if prev.phase_group == dom.phase_group and prev.bezier_order == dom.bezier_order:
        outs = {i for i, o in enumerate(dom.outputs) if o.name in {p.name for p in prev.outputs}}
    positions, velocities = implied_outputs(mech, prev, dom, edge, exclude=outs)
    if not edge.identity:
        return etas, set(), outs | positions, velocities
    return etas, shared | implied_constraints(mech, prev, dom, exclude=shared), outs | positions, outs | velocities


def initial_conditions(mech, problem, x, dom, st: State, label) -> list:
    """Eqs. 34h-k (27-28): η(q0) = η̄ and J q̇0 = 0 (27), y2 = 0 and ẏ2 = 0 (28), and τ(q0) = 0 where the phase
    variable starts; rows continued across an identity edge are left out. A contact's height is held at the
    ground's 0, not at a free η̄; where the NLP leaves that row to the guard it came from, it is checked here all
    the same (a block of its own, which no NLP row mirrors)."""
    eta_bar = dom.full_eta_bar(x[problem.domain_slices[dom.index]["eta_bar"]])
    skip_eta, skip_vel, skip_out, skip_out_vel = continued_from(mech, dom)
    ke, kv = ([i for i in range(dom.n_eta) if i not in skip] for skip in (skip_eta, skip_vel))
    ko, kw = ([i for i in range(len(dom.outputs)) if i not in skip] for skip in (skip_out, skip_out_vel))
    h = st.hol
    y, yd, _ = st.y2
    values = np.concatenate([(h.eta - eta_bar)[ke], (h.J @ st.nd.dq)[kv], y[ko], yd[kw]])
    names = ([f"holonomic[{dom.eta_names[i]}]" for i in ke] + [f"holonomic_velocity[{dom.eta_names[i]}]" for i in kv]
             + [f"output[{dom.outputs[i].name}]" for i in ko]
             + [f"output_velocity[{dom.outputs[i].name}]" for i in kw])
    if dom.phase_starts:
        values = np.append(values, st.theta[0] - st.nd.theta_plus)
        names.append("phase_start")
    blocks = [_equal("initial_conditions", f"initial_{dom.name}", label, names, values)]
    landed = sorted(landed_rows(mech.system, dom, exact=True))  # the rest: in the drift (`invariant_drift`)
    if landed:
        blocks.append(_equal("initial_conditions", None, label, [f"landed[{dom.eta_names[i]}]" for i in landed],
                             h.eta[landed]))
    return blocks


def force_guard(dom, edge, st: State) -> tuple:
    """Eqs. 34e-f (12, 46): H_e = λ^f of the leaving contact's normal force = 0 (46), and with it the
    contact's whole wrench."""
    c = dom.contacts[edge.guard_contact]
    block = dom.wrench_slice(edge.guard_contact)
    names = [f"guard[{c.name}.normal_force]" if k == c.normal else f"guard[{e}]"
             for k, e in enumerate(dom.eta_names[block])]
    return list(st.nd.lam[block]), names, [0.0] * c.size, [0.0] * c.size


def edge_guard(dom, edge, st: State) -> tuple:
    """Eqs. 34e-f (12, 46): on a sole resting on its edges, the normal force on the guard's edge is 0, the centre
    of pressure on the opposite edge (its ZMP row over the sole's width)."""
    c = dom.contacts[edge.guard_contact]
    row, width = c.edge_force(edge.guard_edge)
    rows, names = wrench_admissibility(c, st.nd.lam[dom.wrench_slice(edge.guard_contact)])
    return [rows[names.index(row)] / width], [f"guard[{c.name}.{edge.guard_edge}_force]"], [0.0], [0.0]


def position_guard(edge, st: State, ground) -> tuple:
    """Eqs. 34e-f (12, 47): H_e = p^axis(q_N) = 0 (47), crossed in the given direction: direction · Ḣ_e >= min
    speed (12, non-strict). Along z, p is the height above the ground and ṗ its rate along the ground's normal."""
    p, pd, _ = st.kin.point(edge.guard_point.link, edge.guard_point.offset)
    if edge.guard_axis == 2:
        p, pd = ground.position(p), ground.direction(pd)
    return ([p[edge.guard_axis], edge.guard_direction * pd[edge.guard_axis]], ["guard", "guard_rate"],
            [0.0, float(edge.guard_min_speed)], [0.0, INF])


def guard(dom, edge, st: State, label, ground) -> list:
    """Eqs. 34e-f: the guard at the last node, `force_guard` or `position_guard`, and τ(q_N) = 1 where the phase
    variable ends."""
    if edge.guard_edge is not None:
        family, (values, names, lower, upper) = "edge_guard", edge_guard(dom, edge, st)
    elif edge.guard_contact is not None:
        family, (values, names, lower, upper) = "force_guard", force_guard(dom, edge, st)
    else:
        family, (values, names, lower, upper) = "position_guard", position_guard(edge, st, ground)
    if dom.phase_ends:
        values.append(st.theta[0] - st.nd.theta_minus)
        names.append("phase_end")
        lower.append(0.0)
        upper.append(0.0)
    return [_between(family, f"terminal_{dom.name}", label, names, values, lower, upper)]


def reset(system, edge, minus: Node, plus: Node) -> list:
    """Eqs. 34g (14-15), `reset_no_impact` on an edge without impact: q+ - R q- = 0 on the coordinates the reset
    does not leave free, and dq+ - R dq- = 0 (an identity edge, or a relabelling without impact). On an edge with
    a plastic impact only the positions, eq. 37, a part of `reset_plastic_impact`."""
    mb = system.model
    R = edge.relabel
    keep = [i for i in range(mb.n) if i not in edge.free]
    family = "reset_plastic_impact.position_reset" if edge.impact else "reset_no_impact"
    blocks = [_equal(family, f"reset_{edge.name}", edge.name,
                     [f"position_reset[{mb.coordinates[i]}]" for i in keep], (plus.q - R @ minus.q)[keep])]
    if not edge.impact:
        blocks.append(_equal(family, f"reset_{edge.name}", edge.name,
                             [f"velocity_reset[{c}]" for c in mb.coordinates], plus.dq - R @ minus.dq))
    return blocks


def impact(mech, problem, x, edge, minus: Node, plus: State) -> list:
    """Eq. 38, the impact part of `reset_plastic_impact`: D(q+)(dq+ - R dq-) - J_{v+}ᵀ(q+) δF = 0 (plastic
    impact (13)), J_{v+} the target's holonomic Jacobian (orientation and coordinate rows too); the impulse
    admissible."""
    if not edge.impact:
        return []
    system = mech.system
    target = system.domains[edge.target]
    impulse = x[problem.domain_slices[edge.source]["impulse"]]
    J = plus.hol.J  # the first node of the target domain: its η at q+
    residual = mech.mass_matrix(plus.nd.q) @ (plus.nd.dq - edge.relabel @ minus.dq) - J.T @ impulse
    rows, names = impulse_admissibility(target, impulse, impulse_contacts(system, edge))
    kernel = f"reset_{edge.name}"
    family = "reset_plastic_impact.impact"
    return [_equal(family, kernel, edge.name, [f"impact[{c}]" for c in system.model.coordinates], residual),
            _between(family, kernel, edge.name, names, rows, 0.0, INF)]


def parameter_ties(dom, before: Node, node: Node, label) -> list:
    """Eqs. 44-45: P^(i-1) - P^(i) = 0, T (44), α (45), v_d, θ± and d copied per node."""
    pn = dom.param_names
    return [_equal("parameter_ties", f"tie{len(pn)}", label, [f"tie[{k}]" for k in range(len(pn))],
                   before.P - node.P, [f"tie.{p}" for p in pn])]


def shared_values(system) -> list:
    """(v, v+, [(P index in v, P index in v+)], [(η̄ index in v, η̄ index in v+)]) for every edge but the last:
    α of the outputs both domains have with one Bézier order (39), the shared desired velocity, θ± of a
    shared phase variable, the cycle's distance d, and η̄ of the holonomic constraints both have (40)."""
    out = []
    for dom in system.domains[:-1]:
        nxt = system.next_domain(dom.index)
        pairs = []
        theirs = {o.name for o in nxt.outputs}
        if dom.bezier_order == nxt.bezier_order:
            for o in dom.outputs:
                if o.name in theirs:
                    pairs += list(zip(dom.alpha_indices(o.name), nxt.alpha_indices(o.name)))
        vo, vn = dom.velocity_output, nxt.velocity_output
        if vo is not None and vn is not None and vo.name == vn.name:
            name = f"desired_velocity[{vo.name}]"
            pairs.append((dom.param_index(name), nxt.param_index(name)))
        if dom.phase_group == nxt.phase_group:
            pairs += [(dom.param_index(p), nxt.param_index(p)) for p in ("theta_plus", "theta_minus")]
        if dom.cot:
            pairs.append((dom.param_index("distance"), nxt.param_index("distance")))
        etas = [(i, nxt.eta_bar_names.index(e)) for i, e in enumerate(dom.eta_bar_names)
                if e in nxt.eta_bar_names and _same_held(dom, nxt, e)]
        if pairs or etas:
            out.append((dom, nxt, pairs, etas))
    return out


def cross_domain_ties(problem, x, dom, nxt, pairs, etas) -> list:
    """Eqs. 39-40: α_v[o] - α_v+[o] = 0 (39) and η̄_v[c] - η̄_v+[c] = 0 (40), with the other shared values,
    between the last node of v and the first node of v+."""
    pa, pb = x[problem.node_slices[(dom.index, dom.intervals)]["P"]], x[problem.node_slices[(nxt.index, 0)]["P"]]
    ea, eb = x[problem.domain_slices[dom.index]["eta_bar"]], x[problem.domain_slices[nxt.index]["eta_bar"]]
    values = [pa[i] - pb[j] for i, j in pairs] + [ea[i] - eb[j] for i, j in etas]
    display = [f"tie.{dom.param_names[i]}" for i, _ in pairs] + [f"tie.eta_bar[{dom.eta_bar_names[i]}]"
                                                                  for i, _ in etas]
    return [_equal("cross_domain_ties", f"tie{len(values)}", f"{dom.name}->{nxt.name}",
                   [f"tie[{k}]" for k in range(len(values))], values, display)]


def _path_block(family, kernel, label, names, values, constraint, limits=None) -> Block:
    """The rows of a path constraint: its components with a finite limit (as the NLP has them), between
    `limits` (lower, upper) where given, else the constraint's own."""
    keep = constraint.bounded
    lower, upper = limits or (constraint.lower, constraint.upper)
    return _between(family, kernel, label, [names[k] for k in keep], [values[k] for k in keep],
                    [lower[k] for k in keep], [upper[k] for k in keep])


def orientation(st: State, constraint, label) -> list:
    """Eq. 50: φ^min <= φ(q) <= φ^max, Z-Y-X Euler angles (roll, pitch, yaw) of a link."""
    R = st.kin.rotation(constraint.target)[0]
    return [_path_block("orientation", f"orientation_{constraint.target}", label, ["roll", "pitch", "yaw"],
                        euler_zyx(R), constraint)]


def point_velocity(system, st: State, constraint, label, limits) -> list:
    """Eq. 51: v^min <= ṗ(q, q̇) <= v^max, a point's world velocity; at a strike without the limit that the
    guard's rate row checks already (`path_limits`)."""
    pt = system.points[constraint.target]
    v = st.kin.point(pt.link, pt.offset)[1]
    return [_path_block("point_velocity", f"point_velocity_{constraint.target}", label, ["vx", "vy", "vz"], v,
                        constraint, limits)]


def point_position(system, st: State, constraint, label) -> list:
    """No equation in the paper: p^min <= p(q) <= p^max, a point's world position, or p(q) - p_ref(q) for a
    constraint relative to the point ref (world axes)."""
    pt = system.points[constraint.target]
    p = st.kin.point(pt.link, pt.offset)[0]
    if constraint.relative_to is not None:
        ref = system.points[constraint.relative_to]
        p = p - st.kin.point(ref.link, ref.offset)[0]
    return [_path_block("point_position", point_position_kernel_name(constraint), label, ["x", "y", "z"], p,
                        constraint)]


def output_value(dom, st: State, constraint, label) -> list:
    """Eq. 52: φ^min <= y2^a(q) <= φ^max, the actual value of a position output."""
    o = next(o for o in dom.outputs if o.name == constraint.target)
    return [_path_block("output_value", f"output_{dom.name}_{constraint.target}", label, [o.name],
                        [linear_motion(o.expr, st.kin)[0]], constraint)]


def path_constraints(system, dom, st: State, constraint, label, edge, last: bool) -> list:
    """Eqs. 50-52: one path constraint at one node, `orientation`, `point_velocity`, `output_value`, or
    `point_position` (no equation); `last`: the domain's last node, before `edge`."""
    if constraint.type == "orientation":
        return orientation(st, constraint, label)
    if constraint.type == "point_velocity":
        return point_velocity(system, st, constraint, label, path_limits(system, constraint, edge, last))
    if constraint.type == "point_position":
        return point_position(system, st, constraint, label)
    return output_value(dom, st, constraint, label)


def distance(system, problem, x) -> list:
    """Eq. 49: d - (x_end - x_start) = 0, the distance the cost of transport divides by, the coordinate's
    travel over the cycle before the last relabelling; d is the first node's copy."""
    cot = system.cot
    if cot is None:
        return []
    first, last = system.domains[0], system.domains[-1]
    x_start = x[problem.node_slices[(first.index, 0)]["q"]][cot.distance]
    x_end = x[problem.node_slices[(last.index, last.intervals)]["q"]][cot.distance]
    d = x[problem.node_slices[(first.index, 0)]["P"]][first.param_index("distance")]
    return [_equal("distance", "distance", "cycle", ["distance"], [d - (x_end - x_start)])]


def _cycle_displacement(mech, problem, x, constraint) -> float:
    """p(q at the end of the cycle, before the last relabelling) - p(q at its start), of the constraint's point
    along its axis."""
    last = mech.system.domains[-1]
    q_start = x[problem.node_slices[(0, 0)]["q"]]
    q_end = x[problem.node_slices[(last.index, last.intervals)]["q"]]
    point = mech.system.points[constraint.point]
    axis = "xyz".index(constraint.axis)
    return float(mech.point(q_end, point)[axis] - mech.point(q_start, point)[axis])


def average_velocity(mech, problem, x, constraint) -> list:
    """No equation in the paper: p(q at the end of the cycle, before the last relabelling) - p(q at its start)
    - v Σ_v T_v = 0."""
    period = sum(float(x[problem.node_slices[(d.index, 0)]["P"].start]) for d in mech.system.domains)
    value = _cycle_displacement(mech, problem, x, constraint) - constraint.value * period
    return [_equal("average_velocity", f"average_velocity_{constraint.point}_{constraint.axis}", "cycle",
                   ["average_velocity"], [value])]


def step_length(mech, problem, x, constraint) -> list:
    """No equation in the paper: p(q at the end of the cycle, before the last relabelling) - p(q at its start)
    = L, the point's displacement along one axis."""
    return [_between("step_length", f"step_length_{constraint.point}_{constraint.axis}", "cycle", ["step_length"],
                     [_cycle_displacement(mech, problem, x, constraint)], constraint.value, constraint.value)]


def variable_bounds(problem, x) -> list:
    """x_lb <= x <= x_ub (torque, joint, velocity and duration limits; pinned coordinates)."""
    finite = np.isfinite(problem.x_lb) | np.isfinite(problem.x_ub)
    idx = np.flatnonzero(finite)
    return [Block("variable_bounds", None, "", [problem.x_names[k] for k in idx], x[idx], problem.x_lb[idx],
                  problem.x_ub[idx])]


def invariant_drift(system, problem, x, states=None) -> dict:
    """max over nodes of |η(q) - η̄| and |y2(q, α)|: the NLP holds them only at the first node (27, 28) and
    their second derivatives elsewhere, so away from it they drift by the collocation error. A diagnostic."""
    mech = Mechanics(system)
    eta_drift = output_error = 0.0
    for dom in system.domains:
        eta_bar = dom.full_eta_bar(x[problem.domain_slices[dom.index]["eta_bar"]])
        for i in range(dom.nodes):
            st = states[(dom.index, i)] if states is not None else _state(mech, problem, x, dom, i)
            if dom.n_eta:
                eta_drift = max(eta_drift, float(np.abs(st.hol.eta - eta_bar).max()))
            if dom.outputs:
                output_error = max(output_error, float(np.abs(st.y2[0]).max()))
    return {"holonomic": eta_drift, "outputs": output_error}


# ---------------------------------------------------------------------------------------------------------------


def _states(mech, problem, x) -> dict:
    return {(dom.index, i): _state(mech, problem, x, dom, i) for dom in mech.system.domains for i in range(dom.nodes)}


def evaluate(system, problem, x, states=None) -> list:
    """Every constraint row of the gait optimisation (eq. 34 with eqs. 37–40, 44–45, 49–52), as Blocks."""
    x = np.asarray(x, dtype=float)
    mech = Mechanics(system)
    states = states if states is not None else _states(mech, problem, x)
    blocks = []
    for dom in system.domains:
        N = dom.intervals
        edge = system.edge_from(dom.index)
        path = {}
        for constraint, nodes in dom.constraints:
            for i in nodes:
                path.setdefault(i, []).append(constraint)
        for i in range(dom.nodes):
            st = states[(dom.index, i)]
            label = f"{dom.name}[{i}]"
            if i == 0:
                blocks += initial_conditions(mech, problem, x, dom, st, label)
            blocks += dynamics(mech, dom, st, label)
            leaving = None
            if edge.guard_contact is not None and i == N:
                c = dom.contacts[edge.guard_contact]
                leaving = c.edge_force(edge.guard_edge)[0] if edge.guard_edge else c.name
            blocks += admissibility(mech, dom, st, label, interior=0 < i < N, leaving=leaving)
            for constraint in path.get(i, []):
                blocks += path_constraints(system, dom, st, constraint, label, edge, i == N)
            if i % 2 == 1:
                blocks += collocation(system, problem, x, dom, i)
            if i > 0 and system.spec.parameter_copies:
                blocks += parameter_ties(dom, states[(dom.index, i - 1)].nd, st.nd, label)
            if i == N:
                blocks += guard(dom, edge, st, label, system.ground)
        minus, plus = states[(dom.index, N)].nd, states[(edge.target, 0)]
        blocks += reset(system, edge, minus, plus.nd)
        blocks += impact(mech, problem, x, edge, minus, plus)
    for dom, nxt, pairs, etas in shared_values(system):
        blocks += cross_domain_ties(problem, x, dom, nxt, pairs, etas)
    blocks += distance(system, problem, x)
    for c in system.spec.constraints:
        if isinstance(c, AverageVelocity):
            blocks += average_velocity(mech, problem, x, c)
        elif isinstance(c, StepLength):
            blocks += step_length(mech, problem, x, c)
    blocks += variable_bounds(problem, x)
    return blocks


def verify(system, problem, x) -> VerificationReport:
    """Re-evaluate every constraint at x without the generated code; report the violations."""
    x = np.asarray(x, dtype=float)
    states = _states(Mechanics(system), problem, x)
    blocks = evaluate(system, problem, x, states)
    families, viols, descs = {}, [], []
    g_index = {}
    for k, name in enumerate(problem.g_names):  # a name may repeat (two constraints of one kernel at a node)
        g_index.setdefault(name, []).append(k)
    taken = {}
    row_violation = np.full(problem.n_g, np.nan)
    row_value, row_lower, row_upper = (np.full(problem.n_g, np.nan) for _ in range(3))
    unmatched = []
    for b in blocks:
        v = b.violations()
        if len(v):
            families[b.family] = max(families.get(b.family, 0.0), float(v.max()))
        viols.append(v)
        descs += b.descriptions()
        if b.kernel is not None:
            for k, name in enumerate(b.g_names()):
                rows = g_index.get(name, [])
                used = taken.get(name, 0)
                if used >= len(rows):
                    unmatched.append(name)
                    continue
                r = rows[used]
                taken[name] = used + 1
                row_violation[r], row_value[r] = v[k], b.values[k]
                row_lower[r], row_upper[r] = b.lower[k], b.upper[k]
    viols = np.concatenate(viols) if viols else np.zeros(0)
    order = np.argsort(-viols, kind="stable")[:N_WORST]
    worst = [(float(viols[k]), descs[k]) for k in order]
    return VerificationReport(max_violation=float(viols.max()) if len(viols) else 0.0, families=families,
                              worst=worst, n_rows=len(viols), row_violation=row_violation, unmatched=unmatched,
                              row_value=row_value, row_lower=row_lower, row_upper=row_upper,
                              drift=invariant_drift(system, problem, x, states))
