"""Independent verification of a solved gait: every constraint of the NLP re-evaluated with pinocchio + numpy.

The NLP's constraints are SymEngine expressions (hybridc.symbolic.kernels) compiled to C; IPOPT only ever saw
that C. Here each family is written again from the paper's equations, numerically: kinematics, Jacobians,
J̇q̇ and D(q)q̈ + H(q, q̇) from pinocchio, the virtual constraints (Bézier outputs through τ(q)) by hand. The
nodes each family applies to are chosen from the hybrid system, not read from the NLP's kernel instances, so
a layout error shows up too. The two paths share only the variable layout (`problem.node_slices`).

Violation of an equality row is |value|; of lower <= value <= upper it is max(lower - value, value - upper, 0).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from math import comb

import numpy as np

from ..model.numeric import PinocchioModel

INF = float("inf")
N_WORST = 10


# ---------------------------------------------------------------------------------------------------------------
# Rows and the report


@dataclass
class Block:
    """Rows of one family at one place (a node, an edge, the cycle), with their bounds."""

    family: str
    kernel: str  # the NLP kernel these rows mirror (to align with problem.g_names); None for variable bounds
    label: str  # "domain[node]", the edge name, "cycle"
    names: list  # the kernel's output names
    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    display: list = None  # friendlier row names for reports (default: names)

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
# Numerical pieces of a domain


@dataclass
class Node:
    """The variables of one node: q, dq, ddq, u, λ and the node's copy of P = (T, α, θ+, θ-)."""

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


def _node(problem, x, dom, i) -> Node:
    s = problem.node_slices[(dom.index, i)]
    P = x[s["P"]]
    m = dom.bezier_order + 1
    alpha = P[[k for o in dom.outputs for k in dom.alpha_indices(o.name)]].reshape(len(dom.outputs), m)
    return Node(x[s["q"]], x[s["dq"]], x[s["ddq"]], x[s["u"]], x[s["lambda"]], P, float(P[0]), alpha,
                float(P[dom.param_index("theta_plus")]), float(P[dom.param_index("theta_minus")]))


def _bernstein(coef: np.ndarray, tau: float) -> np.ndarray:
    """Σ_k coef[:, k] C(m, k) τ^k (1-τ)^(m-k), one Bézier polynomial per row of coef."""
    m = coef.shape[1] - 1
    if m < 0:
        return np.zeros(coef.shape[0])
    basis = np.array([comb(m, k) * tau ** k * (1.0 - tau) ** (m - k) for k in range(m + 1)])
    return coef @ basis


def bezier(alpha: np.ndarray, tau: float) -> tuple:
    """B(τ), B'(τ), B''(τ) for every output (rows of α), from the forward differences of the coefficients."""
    m = alpha.shape[1] - 1
    d1 = m * np.diff(alpha, axis=1)
    d2 = (m - 1) * np.diff(d1, axis=1)
    return _bernstein(alpha, tau), _bernstein(d1, tau), _bernstein(d2, tau)


class Mechanics:
    """pinocchio kinematics and dynamics of the system, with the springs added to the inverse dynamics."""

    def __init__(self, system):
        self.system = system
        self.mb = system.model
        self.pin = PinocchioModel(system.model, system.gravity)

    def point(self, q, ref) -> np.ndarray:
        return self.pin.point(q, ref.link, ref.offset)

    def point_jacobian(self, q, ref) -> np.ndarray:
        return self.pin.point_jacobian(q, ref.link, ref.offset)

    def holonomic(self, dom, q, dq=None) -> tuple:
        """η_v(q), its Jacobian J_v(q) and (given dq) J̇_v dq: contact points along held axes, then coordinates."""
        n = self.mb.n
        eta, jac, bias = [], [], []
        for c in dom.contacts:
            p = self.point(q, c.point)
            J = self.point_jacobian(q, c.point)
            b = (self.pin.point_acceleration_bias(q, dq, c.point.link, c.point.offset) if dq is not None
                 else np.zeros(3))
            eta += [p[a] for a in c.axes]
            jac += [J[a] for a in c.axes]
            bias += [b[a] for a in c.axes]
        for _, i in dom.holonomic_coordinates:
            eta.append(q[i])
            jac.append(np.eye(n)[i])
            bias.append(0.0)
        return np.array(eta, dtype=float), np.array(jac, dtype=float).reshape(len(eta), n), np.array(bias)

    def inverse_dynamics(self, q, dq, ddq) -> np.ndarray:
        """D(q) ddq + H(q, dq) (eq. 9), H including spring-dampers k (q - rest) + d dq."""
        tau = self.pin.inverse_dynamics(q, dq, ddq)
        for s in self.system.springs:
            k = self.mb.index(s.joint)
            tau[k] += s.stiffness * (q[k] - s.rest) + s.damping * dq[k]
        return tau

    def mass_matrix(self, q) -> np.ndarray:
        return self.pin.mass_matrix(q)


def phase(dom, nd: Node) -> tuple:
    """θ = c·q and τ, τ̇, τ̈ with τ = (θ - θ+)/(θ- - θ+)."""
    c = dom.phase.coeffs
    span = nd.theta_minus - nd.theta_plus
    theta = float(c @ nd.q)
    return theta, (theta - nd.theta_plus) / span, float(c @ nd.dq) / span, float(c @ nd.ddq) / span


def outputs(dom, nd: Node) -> tuple:
    """y2 = C q - B(τ), ẏ2 = C dq - B' τ̇, ÿ2 = C ddq - B'' τ̇² - B' τ̈ (eq. 18 and its derivatives)."""
    if not dom.outputs:
        z = np.zeros(0)
        return z, z, z
    C = np.array([o.expr.coeffs for o in dom.outputs], dtype=float)
    _, tau, tau_dot, tau_ddot = phase(dom, nd)
    b, b1, b2 = bezier(nd.alpha, tau)
    return C @ nd.q - b, C @ nd.dq - b1 * tau_dot, C @ nd.ddq - b2 * tau_dot ** 2 - b1 * tau_ddot


def wrench_cone(contact, lam_c) -> tuple:
    """ν λ >= 0 for one contact (eqs. 6–7): normal force, then friction (pyramid, or cone in 3-D)."""
    normal = lam_c[contact.normal]
    tangential = [lam_c[k] for k in range(len(lam_c)) if k != contact.normal]
    mu = contact.friction
    rows, names = [normal], [f"{contact.name}.normal_force"]
    if contact.friction_model == "cone" and len(tangential) == 2:
        rows += [mu ** 2 * normal ** 2 - tangential[0] ** 2 - tangential[1] ** 2, mu * normal]
        names += [f"{contact.name}.friction_cone", f"{contact.name}.friction_cone_side"]
    else:
        for k, t in enumerate(tangential):
            rows += [mu * normal - t, mu * normal + t]
            names += [f"{contact.name}.friction[{k}]+", f"{contact.name}.friction[{k}]-"]
    return rows, names


def _contact_wrenches(dom, lam) -> tuple:
    rows, names, off = [], [], 0
    for c in dom.contacts:
        r, nm = wrench_cone(c, lam[off:off + len(c.axes)])
        rows += r
        names += nm
        off += len(c.axes)
    return rows, names


# ---------------------------------------------------------------------------------------------------------------
# Families, one function per equation of the paper


def collocation_defects_30_31(system, problem, x, dom, i) -> list:
    """Hermite–Simpson defects ζ (eq. 30) and δ (eq. 31) at interior node i, Δt = t_{i+1} - t_{i-1} = 2T/N."""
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


def constrained_dynamics_26(mech, dom, nd: Node, label) -> list:
    """F_v of eq. (26): D ddq + H - B u - J^T λ, J ddq + J̇ dq, ÿ2 + 2ε ẏ2 + ε² y2 (eq. 32 at every node)."""
    mb = mech.mb
    _, J, Jdot_dq = mech.holonomic(dom, nd.q, nd.dq)
    Bu = np.zeros(mb.n)
    Bu[dom.actuated] = nd.u
    inverse = mech.inverse_dynamics(nd.q, nd.dq, nd.ddq) - Bu - J.T @ nd.lam
    holonomic_acc = J @ nd.ddq + Jdot_dq
    y, yd, ydd = outputs(dom, nd)
    eps = dom.epsilon
    out_dyn = ydd + 2.0 * eps * yd + eps ** 2 * y
    kernel = f"dynamics_{dom.name}"
    return [_equal("dynamics", kernel, label, [f"inverse_dynamics[{c}]" for c in mb.coordinates], inverse),
            _equal("holonomic_acceleration", kernel, label, [f"holonomic_acceleration[{e}]" for e in dom.eta_names],
                   holonomic_acc),
            _equal("output_dynamics", kernel, label, [f"output_dynamics[{o.name}]" for o in dom.outputs], out_dyn)]


def admissibility_33(mech, dom, nd: Node, label) -> list:
    """A_v >= 0 (eqs. 4–7, 33): contact wrenches, unilateral h_v(q) >= min, monotonic phase variable."""
    rows, names = _contact_wrenches(dom, nd.lam)
    lower = [0.0] * len(rows)
    for name, point, axis, minimum in dom.unilateral:
        rows.append(mech.point(nd.q, point)[axis])
        names.append(f"unilateral[{name}]")
        lower.append(float(minimum))
    rows.append(dom.phase_direction * float(dom.phase.coeffs @ nd.dq))
    names.append("phase_rate")
    lower.append(0.0)
    return [_between("admissibility", f"admissibility_{dom.name}", label, names, rows, lower, INF)]


def initial_conditions_34h_k(mech, problem, x, dom, nd: Node, label) -> list:
    """η(q0) = η̄ (34h), J q̇0 = 0 (34i), y2 = 0 (34j), ẏ2 = 0 (34k) and τ(q0) = 0."""
    eta_bar = x[problem.domain_slices[dom.index]["eta_bar"]]
    eta, J, _ = mech.holonomic(dom, nd.q)
    y, yd, _ = outputs(dom, nd)
    theta = float(dom.phase.coeffs @ nd.q)
    values = np.concatenate([eta - eta_bar, J @ nd.dq, y, yd, [theta - nd.theta_plus]])
    names = ([f"holonomic[{e}]" for e in dom.eta_names] + [f"holonomic_velocity[{e}]" for e in dom.eta_names]
             + [f"output[{o.name}]" for o in dom.outputs] + [f"output_velocity[{o.name}]" for o in dom.outputs]
             + ["phase_start"])
    return [_equal("initial", f"initial_{dom.name}", label, names, values)]


def guard_34e_f(mech, dom, edge, nd: Node, label) -> list:
    """H_e(q_N) = 0 (34e), direction · Ḣ_e >= min speed (34f, non-strict) and τ(q_N) = 1."""
    guard = mech.point(nd.q, edge.guard_point)[edge.guard_axis]
    guard_rate = edge.guard_direction * float(mech.point_jacobian(nd.q, edge.guard_point)[edge.guard_axis] @ nd.dq)
    theta = float(dom.phase.coeffs @ nd.q)
    return [_between("terminal", f"terminal_{dom.name}", label, ["guard", "guard_rate", "phase_end"],
                     [guard, guard_rate, theta - nd.theta_minus], [0.0, float(edge.guard_min_speed), 0.0],
                     [0.0, INF, 0.0])]


def reset_map_37(system, edge, minus: Node, plus: Node) -> list:
    """q+ - R q- = 0 (eq. 37) on the coordinates the reset does not leave free; without an impact also
    dq+ - R dq- = 0."""
    mb = system.model
    R = edge.relabel
    keep = [i for i in range(mb.n) if i not in edge.free]
    blocks = [_equal("reset", f"reset_{edge.name}", edge.name,
                     [f"position_reset[{mb.coordinates[i]}]" for i in keep], (plus.q - R @ minus.q)[keep])]
    if not edge.impact:
        blocks.append(_equal("reset", f"reset_{edge.name}", edge.name,
                             [f"velocity_reset[{c}]" for c in mb.coordinates], plus.dq - R @ minus.dq))
    return blocks


def impact_map_38(mech, problem, x, edge, minus: Node, plus: Node) -> list:
    """D(q+)(dq+ - R dq-) - J_{v+}^T(q+) δF = 0 (eq. 38), and the impulse δF admissible (ν δF >= 0)."""
    if not edge.impact:
        return []
    system = mech.system
    target = system.domains[edge.target]
    impulse = x[problem.domain_slices[edge.source]["impulse"]]
    _, J, _ = mech.holonomic(target, plus.q)
    residual = mech.mass_matrix(plus.q) @ (plus.dq - edge.relabel @ minus.dq) - J.T @ impulse
    rows, names = _contact_wrenches(target, impulse)
    kernel = f"reset_{edge.name}"
    return [_equal("impact", kernel, edge.name, [f"impact[{c}]" for c in system.model.coordinates], residual),
            _between("impact", kernel, edge.name, [f"impulse.{n}" for n in names], rows, 0.0, INF)]


def parameter_ties_44_45(dom, before: Node, node: Node, label) -> list:
    """P^(i-1) - P^(i) = 0: T (eq. 44), α (eq. 45) and θ± copied per node."""
    pn = dom.param_names
    return [_equal("tie", f"tie{len(pn)}", label, [f"tie[{k}]" for k in range(len(pn))], before.P - node.P,
                   [f"tie.{p}" for p in pn])]


def average_velocity(mech, problem, x, constraint) -> list:
    """p(q at the end of the cycle, before the last relabelling) - p(q at its start) - v Σ_v T_v = 0."""
    system = mech.system
    last = system.domains[-1]
    q_start = x[problem.node_slices[(0, 0)]["q"]]
    q_end = x[problem.node_slices[(last.index, last.intervals)]["q"]]
    period = sum(float(x[problem.node_slices[(d.index, 0)]["P"].start]) for d in system.domains)
    point = system.points[constraint.point]
    axis = "xyz".index(constraint.axis)
    value = mech.point(q_end, point)[axis] - mech.point(q_start, point)[axis] - constraint.value * period
    return [_equal("average_velocity", f"average_velocity_{constraint.point}_{constraint.axis}", "cycle",
                   ["average_velocity"], [value])]


def variable_bounds(problem, x) -> list:
    """x_lb <= x <= x_ub (torque, joint, velocity and duration limits; pinned coordinates)."""
    finite = np.isfinite(problem.x_lb) | np.isfinite(problem.x_ub)
    idx = np.flatnonzero(finite)
    return [Block("variable_bounds", None, "", [problem.x_names[k] for k in idx], x[idx], problem.x_lb[idx],
                  problem.x_ub[idx])]


def invariant_drift(system, problem, x) -> dict:
    """max over nodes of |η(q) - η̄| and |y2(q, α)|: the NLP holds them only at the first node (34h, 34j) and
    their second derivatives elsewhere, so away from it they drift by the collocation error. A diagnostic."""
    mech = Mechanics(system)
    eta_drift = output_error = 0.0
    for dom in system.domains:
        eta_bar = x[problem.domain_slices[dom.index]["eta_bar"]]
        for i in range(dom.nodes):
            nd = _node(problem, x, dom, i)
            if dom.n_eta:
                eta_drift = max(eta_drift, float(np.abs(mech.holonomic(dom, nd.q)[0] - eta_bar).max()))
            if dom.outputs:
                output_error = max(output_error, float(np.abs(outputs(dom, nd)[0]).max()))
    return {"holonomic": eta_drift, "outputs": output_error}


# ---------------------------------------------------------------------------------------------------------------


def evaluate(system, problem, x) -> list:
    """Every constraint row of the gait optimisation (eq. 34 with eqs. 37–38, 44–45), as Blocks."""
    x = np.asarray(x, dtype=float)
    mech = Mechanics(system)
    blocks = []
    for dom in system.domains:
        N = dom.intervals
        edge = system.edge_from(dom.index)
        nodes = [_node(problem, x, dom, i) for i in range(dom.nodes)]
        for i, nd in enumerate(nodes):
            label = f"{dom.name}[{i}]"
            if i == 0:
                blocks += initial_conditions_34h_k(mech, problem, x, dom, nd, label)
            blocks += constrained_dynamics_26(mech, dom, nd, label)
            blocks += admissibility_33(mech, dom, nd, label)
            if i % 2 == 1:
                blocks += collocation_defects_30_31(system, problem, x, dom, i)
            if i > 0:
                blocks += parameter_ties_44_45(dom, nodes[i - 1], nd, label)
            if i == N:
                blocks += guard_34e_f(mech, dom, edge, nd, label)
        plus = _node(problem, x, system.domains[edge.target], 0)
        blocks += reset_map_37(system, edge, nodes[N], plus)
        blocks += impact_map_38(mech, problem, x, edge, nodes[N], plus)
    for c in system.spec.constraints:
        blocks += average_velocity(mech, problem, x, c)
    blocks += variable_bounds(problem, x)
    return blocks


def verify(system, problem, x) -> VerificationReport:
    """Re-evaluate every constraint at x without the generated code; report the violations."""
    blocks = evaluate(system, problem, x)
    families, viols, descs = {}, [], []
    g_index = {name: k for k, name in enumerate(problem.g_names)}
    row_violation = np.full(problem.n_g, np.nan)
    unmatched = []
    for b in blocks:
        v = b.violations()
        if len(v):
            families[b.family] = max(families.get(b.family, 0.0), float(v.max()))
        viols.append(v)
        descs += b.descriptions()
        if b.kernel is not None:
            for name, vk in zip(b.g_names(), v):
                k = g_index.get(name)
                if k is None:
                    unmatched.append(name)
                else:
                    row_violation[k] = vk
    viols = np.concatenate(viols) if viols else np.zeros(0)
    order = np.argsort(-viols, kind="stable")[:N_WORST]
    worst = [(float(viols[k]), descs[k]) for k in order]
    return VerificationReport(max_violation=float(viols.max()) if len(viols) else 0.0, families=families,
                              worst=worst, n_rows=len(viols), row_violation=row_violation, unmatched=unmatched,
                              drift=invariant_drift(system, problem, np.asarray(x, dtype=float)))
