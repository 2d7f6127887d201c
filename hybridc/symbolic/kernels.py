"""Node-local constraint and cost functions of the NLP (eqs. 26, 30–38, 44–45), as SymEngine expressions.

Each `Kernel` is one constraint *type*: a small function of named input blocks (q, dq, ddq, u, λ, the domain
parameters P = (T, α, θ+, θ-), η̄, δF, ...) with default bounds per output. The NLP evaluates it at every node
where it applies; code generation turns it into one C function (with its sparse Jacobian and Hessian) that is
looped over those nodes.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from math import comb

import numpy as np
import symengine as se

from . import mechanics as M

INF = float("inf")


@dataclass
class Kernel:
    name: str
    inputs: list  # [(block name, [symbols])]
    outputs: list  # [expression]
    lower: list  # per output
    upper: list
    output_names: list
    params: list = field(default_factory=list)  # per-instance constants (symbols)
    objective: bool = False  # a cost term: one output, summed into f

    @property
    def input_symbols(self) -> list:
        return [s for _, syms in self.inputs for s in syms]

    def block_sizes(self) -> dict:
        return {name: len(syms) for name, syms in self.inputs}


def symbols(prefix: str, n: int) -> list:
    return [se.Symbol(f"{prefix}_{i}") for i in range(n)]


# ---------------------------------------------------------------------------------------------------------------
# Quantities of a domain, shared by several kernels


@dataclass
class DomainSymbols:
    """Symbolic pieces of one domain: η(q), its Jacobian, outputs y2 and the phase variable."""

    q: list
    dq: list
    ddq: list
    alpha: list
    theta_plus: object
    theta_minus: object
    eta: list
    eta_dot: list
    eta_ddot: list
    y2: list
    y2_dot: list
    y2_ddot: list
    theta: object


def bezier(alpha_row, tau):
    """Bézier polynomial of order M = len(alpha_row) - 1 at τ (desired output, Sec. III-A)."""
    m = len(alpha_row) - 1
    return sum((alpha_row[k] * comb(m, k) * tau ** k * (1 - tau) ** (m - k) for k in range(m + 1)), se.Integer(0))


def bezier_derivatives(alpha_row, tau) -> tuple:
    """B(τ), dB/dτ, d²B/dτ² from the forward differences of the coefficients."""
    m = len(alpha_row) - 1
    d1 = [m * (alpha_row[k + 1] - alpha_row[k]) for k in range(m)]
    d2 = [(m - 1) * (d1[k + 1] - d1[k]) for k in range(m - 1)]
    zero = se.Integer(0)
    return bezier(alpha_row, tau), (bezier(d1, tau) if d1 else zero), (bezier(d2, tau) if d2 else zero)


def holonomic_expressions(system, dom, q, poses) -> list:
    """η_v(q): contact point positions along held axes, then held coordinates."""
    eta = []
    for c in dom.contacts:
        p = M.point_position(system.model, poses, c.point.link, c.point.offset)
        eta += [p[a] for a in c.axes]
    eta += [q[i] for _, i in dom.holonomic_coordinates]
    return eta


def domain_symbols(system, dom) -> DomainSymbols:
    n = system.model.n
    q, dq, ddq = symbols("q", n), symbols("dq", n), symbols("ddq", n)
    alpha = symbols("alpha", dom.n_alpha)
    tp, tm = se.Symbol("theta_plus"), se.Symbol("theta_minus")
    poses = M.world_poses(system.model, q)
    eta = holonomic_expressions(system, dom, q, poses)
    eta_dot = M.time_derivative(eta, q, dq)
    eta_ddot = M.time_derivative(eta_dot, q, dq, ddq)
    theta = sum((M._num(c) * q[i] for i, c in enumerate(dom.phase) if c != 0), se.Integer(0))
    theta_dot = sum((M._num(c) * dq[i] for i, c in enumerate(dom.phase) if c != 0), se.Integer(0))
    theta_ddot = sum((M._num(c) * ddq[i] for i, c in enumerate(dom.phase) if c != 0), se.Integer(0))
    span = tm - tp
    tau, tau_dot, tau_ddot = (theta - tp) / span, theta_dot / span, theta_ddot / span
    order = dom.bezier_order
    y2, y2_dot, y2_ddot = [], [], []
    for k, (_, coeff) in enumerate(dom.outputs):
        actual = sum((M._num(c) * q[i] for i, c in enumerate(coeff) if c != 0), se.Integer(0))
        a_dot = M.time_derivative([actual], q, dq)[0]
        a_ddot = M.time_derivative([a_dot], q, dq, ddq)[0]
        b, b1, b2 = bezier_derivatives(alpha[k * (order + 1):(k + 1) * (order + 1)], tau)
        # chain rule through τ(q) written out, which keeps the expressions (and the C) small
        y2.append(actual - b)
        y2_dot.append(a_dot - b1 * tau_dot)
        y2_ddot.append(a_ddot - b2 * tau_dot ** 2 - b1 * tau_ddot)
    return DomainSymbols(q, dq, ddq, alpha, tp, tm, eta, eta_dot, eta_ddot, y2, y2_dot, y2_ddot, theta)


def parameter_block(dom, ds: DomainSymbols, T) -> list:
    """The per-node copy of the domain parameters P = (T, α, θ+, θ-), tied across nodes (eqs. 44–45)."""
    return [T] + list(ds.alpha) + [ds.theta_plus, ds.theta_minus]


# ---------------------------------------------------------------------------------------------------------------
# Kernels


def collocation_kernel(n: int) -> Kernel:
    """Hermite–Simpson defects ζ and δ at an interior node (eqs. 30–31); Δt = h T with h = 2/N."""
    blocks = []
    xs = {}
    for tag in ("a", "m", "b"):  # node i-1, interior node i, node i+1
        q, dq, ddq = symbols(f"q{tag}", n), symbols(f"dq{tag}", n), symbols(f"ddq{tag}", n)
        blocks += [(f"q_{tag}", q), (f"dq_{tag}", dq), (f"ddq_{tag}", ddq)]
        xs[tag] = (q + dq, dq + ddq)  # x = (q, dq), slope = (dq, ddq)
    T = se.Symbol("T")
    h = se.Symbol("h")
    blocks.append(("T", [T]))
    dt = h * T
    (xa, sa), (xm, sm), (xb, sb) = xs["a"], xs["m"], xs["b"]
    zeta = [sm[k] - 3 / (2 * dt) * (xb[k] - xa[k]) + (sa[k] + sb[k]) / 4 for k in range(2 * n)]
    delta = [xm[k] - (xb[k] + xa[k]) / 2 - dt / 8 * (sa[k] - sb[k]) for k in range(2 * n)]
    outs = zeta + delta
    names = [f"zeta[{k}]" for k in range(2 * n)] + [f"delta[{k}]" for k in range(2 * n)]
    return Kernel("collocation", blocks, outs, [0.0] * len(outs), [0.0] * len(outs), names, params=[h])


def dynamics_kernel(system, dom, ds: DomainSymbols) -> Kernel:
    """F_v of eq. (26): inverse dynamics, holonomic acceleration, output dynamics (eq. 32)."""
    mb = system.model
    n = mb.n
    u = symbols("u", len(dom.actuated))
    lam = symbols("lam", dom.n_eta)
    T = se.Symbol("T")
    tau = M.inverse_dynamics(mb, ds.q, ds.dq, ds.ddq, system.gravity, system.springs)
    jac_eta = M.jacobian(ds.eta, ds.q)
    rows = []
    for i in range(n):
        r = tau[i]
        for k, j in enumerate(dom.actuated):
            if j == i:
                r = r - u[k]
        for k in range(dom.n_eta):
            if jac_eta[k][i] != 0:
                r = r - jac_eta[k][i] * lam[k]
        rows.append(r)
    eps = M._num(dom.epsilon)
    out_dyn = [ds.y2_ddot[k] + 2 * eps * ds.y2_dot[k] + eps ** 2 * ds.y2[k] for k in range(len(ds.y2))]
    outs = rows + list(ds.eta_ddot) + out_dyn
    names = ([f"inverse_dynamics[{c}]" for c in mb.coordinates] + [f"holonomic_acceleration[{e}]" for e in
             dom.eta_names] + [f"output_dynamics[{o}]" for o, _ in dom.outputs])
    blocks = [("q", ds.q), ("dq", ds.dq), ("ddq", ds.ddq), ("u", u), ("lambda", lam),
              ("P", parameter_block(dom, ds, T))]
    return Kernel(f"dynamics_{dom.name}", blocks, outs, [0.0] * len(outs), [0.0] * len(outs), names)


def wrench_admissibility(contact, lam_c) -> tuple:
    """ν λ >= 0 for one contact (eqs. 6–7): normal force, then friction (pyramid or cone)."""
    normal = lam_c[contact.normal]
    tangential = [lam_c[k] for k in range(len(lam_c)) if k != contact.normal]
    mu = M._num(contact.friction)
    rows, names = [normal], [f"{contact.name}.normal_force"]
    if contact.friction_model == "cone" and len(tangential) == 2:
        rows.append(mu ** 2 * normal ** 2 - tangential[0] ** 2 - tangential[1] ** 2)
        names.append(f"{contact.name}.friction_cone")
        rows.append(mu * normal)  # keeps the squared form on the upper nappe of the cone
        names.append(f"{contact.name}.friction_cone_side")
    else:
        for k, t in enumerate(tangential):
            rows += [mu * normal - t, mu * normal + t]
            names += [f"{contact.name}.friction[{k}]+", f"{contact.name}.friction[{k}]-"]
    return rows, names


def admissibility_kernel(system, dom, ds: DomainSymbols) -> Kernel:
    """A_v >= 0 (eqs. 5, 33): contact wrenches, unilateral h_v(q) >= min, and a monotonic phase variable."""
    lam = symbols("lam", dom.n_eta)
    poses = M.world_poses(system.model, ds.q)
    rows, names, lower = [], [], []
    off = 0
    for c in dom.contacts:
        r, nm = wrench_admissibility(c, lam[off:off + len(c.axes)])
        rows += r
        names += nm
        off += len(c.axes)
    lower += [0.0] * len(rows)
    for name, point, axis, minimum in dom.unilateral:
        p = M.point_position(system.model, poses, point.link, point.offset)
        rows.append(p[axis])
        names.append(f"unilateral[{name}]")
        lower.append(float(minimum))
    rows.append(dom.phase_direction * sum((M._num(c) * ds.dq[i] for i, c in enumerate(dom.phase) if c != 0),
                                          se.Integer(0)))
    names.append("phase_rate")
    lower.append(0.0)
    blocks = [("q", ds.q), ("dq", ds.dq), ("lambda", lam)]
    return Kernel(f"admissibility_{dom.name}", blocks, rows, lower, [INF] * len(rows), names)


def initial_kernel(system, dom, ds: DomainSymbols) -> Kernel:
    """Initial conditions at the first node (eqs. 34h–k) and τ(q0) = 0."""
    eta_bar = symbols("eta_bar", dom.n_eta)
    T = se.Symbol("T")
    outs = ([ds.eta[k] - eta_bar[k] for k in range(dom.n_eta)] + list(ds.eta_dot) + list(ds.y2)
            + list(ds.y2_dot) + [ds.theta - ds.theta_plus])
    names = ([f"holonomic[{e}]" for e in dom.eta_names] + [f"holonomic_velocity[{e}]" for e in dom.eta_names]
             + [f"output[{o}]" for o, _ in dom.outputs] + [f"output_velocity[{o}]" for o, _ in dom.outputs]
             + ["phase_start"])
    blocks = [("q", ds.q), ("dq", ds.dq), ("P", parameter_block(dom, ds, T)), ("eta_bar", eta_bar)]
    return Kernel(f"initial_{dom.name}", blocks, outs, [0.0] * len(outs), [0.0] * len(outs), names)


def terminal_kernel(system, dom, ds: DomainSymbols, edge) -> Kernel:
    """Guard at the last node (eqs. 34e–f) and τ(qN) = 1."""
    poses = M.world_poses(system.model, ds.q)
    p = M.point_position(system.model, poses, edge.guard_point.link, edge.guard_point.offset)
    guard = p[edge.guard_axis]
    guard_dot = M.time_derivative([guard], ds.q, ds.dq)[0]
    T = se.Symbol("T")
    outs = [guard, edge.guard_direction * guard_dot, ds.theta - ds.theta_minus]
    names = ["guard", "guard_rate", "phase_end"]
    blocks = [("q", ds.q), ("dq", ds.dq), ("P", parameter_block(dom, ds, T))]
    return Kernel(f"terminal_{dom.name}", blocks, outs, [0.0, float(edge.guard_min_speed), 0.0],
                  [0.0, INF, 0.0], names)


def reset_kernel(system, edge, target) -> Kernel:
    """Reset map Δ_e with relabelling (eqs. 37–38); δF is a variable, with an admissible impulse."""
    mb = system.model
    n = mb.n
    qm, dqm, qp, dqp = symbols("qm", n), symbols("dqm", n), symbols("qp", n), symbols("dqp", n)
    R = edge.relabel
    rq = [sum((M._num(R[i][j]) * qm[j] for j in range(n) if R[i][j] != 0), se.Integer(0)) for i in range(n)]
    rdq = [sum((M._num(R[i][j]) * dqm[j] for j in range(n) if R[i][j] != 0), se.Integer(0)) for i in range(n)]
    outs, names, lower, upper = [], [], [], []
    for i in range(n):
        if i not in edge.free:
            outs.append(qp[i] - rq[i])
            names.append(f"position_reset[{mb.coordinates[i]}]")
    blocks = [("q_minus", qm), ("dq_minus", dqm), ("q_plus", qp), ("dq_plus", dqp)]
    if edge.impact:
        impulse = symbols("impulse", target.n_eta)
        blocks.append(("impulse", impulse))
        jump = [dqp[i] - rdq[i] for i in range(n)]
        zero = [se.Integer(0)] * n
        momentum = M.inverse_dynamics(mb, qp, zero, jump, 0.0)  # D(q+) (dq+ - R dq-)
        poses = M.world_poses(mb, qp)
        jac = M.jacobian(holonomic_expressions(system, target, qp, poses), qp)
        for i in range(n):
            r = momentum[i]
            for k in range(target.n_eta):
                if jac[k][i] != 0:
                    r = r - jac[k][i] * impulse[k]
            outs.append(r)
            names.append(f"impact[{mb.coordinates[i]}]")
        lower += [0.0] * len(outs)
        upper += [0.0] * len(outs)
        off = 0
        for c in target.contacts:
            rows, nm = wrench_admissibility(c, impulse[off:off + len(c.axes)])
            off += len(c.axes)
            outs += rows
            names += [f"impulse.{x}" for x in nm]
            lower += [0.0] * len(rows)
            upper += [INF] * len(rows)
    else:
        for i in range(n):
            outs.append(dqp[i] - rdq[i])
            names.append(f"velocity_reset[{mb.coordinates[i]}]")
        lower += [0.0] * len(outs)
        upper += [0.0] * len(outs)
    return Kernel(f"reset_{edge.name}", blocks, outs, lower, upper, names)


def tie_kernel(dom, size: int) -> Kernel:
    """P^(i) - P^(i+1) = 0: T, α and θ± copied per node and tied (eqs. 44–45)."""
    a, b = symbols("a", size), symbols("b", size)
    outs = [a[k] - b[k] for k in range(size)]
    return Kernel(f"tie_{dom.name}", [("P_a", a), ("P_b", b)], outs, [0.0] * size, [0.0] * size,
                  [f"tie[{k}]" for k in range(size)])


def average_velocity_kernel(system, constraint, n_domains: int) -> Kernel:
    """(p(q_end) - p(q_start)) - v Σ T_v = 0 over the whole cycle, before the last relabelling."""
    mb = system.model
    qs, qe = symbols("qs", mb.n), symbols("qe", mb.n)
    Ts = symbols("T", n_domains)
    point = system.points[constraint.point]
    axis = "xyz".index(constraint.axis)
    ps = M.point_position(mb, M.world_poses(mb, qs), point.link, point.offset)[axis]
    pe = M.point_position(mb, M.world_poses(mb, qe), point.link, point.offset)[axis]
    out = pe - ps - M._num(constraint.value) * sum(Ts, se.Integer(0))
    return Kernel(f"average_velocity_{constraint.point}_{constraint.axis}", [("q_start", qs), ("q_end", qe),
                  ("T", Ts)], [out], [0.0], [0.0], ["average_velocity"])


def torque_cost_kernel(dom, weight: float) -> Kernel:
    """w_i T Σ u² : one node's share of ∫ ||u||² dt by Simpson's rule (eqs. 35–36); w_i is per node."""
    u = symbols("u", len(dom.actuated))
    T, w = se.Symbol("T"), se.Symbol("w")
    out = M._num(weight) * w * T * sum((x * x for x in u), se.Integer(0))
    return Kernel(f"cost_torque_{dom.name}", [("u", u), ("T", [T])], [out], [-INF], [INF], ["cost"], params=[w],
                  objective=True)
