"""Node-local constraint and cost functions of the NLP of eq. (34), as SymEngine expressions.

Each `Kernel` is one constraint *type*: a small function of named input blocks (q, dq, ddq, u, λ, the domain
parameters P = (T, α, [v_d], θ+, θ-, [d]), η̄, δF, ...) with default bounds per output. The NLP evaluates it at
every node where it applies, binding its blocks by name; code generation turns it into C functions (value,
sparse Jacobian, Hessian) that are looped over those nodes. A kernel carries its own description, the
equations it imposes (numbered as in symbolic/families.py) and the names of its blocks' elements, all of which
the generated C states.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from math import comb

import numpy as np
import symengine as se

from ..errors import SpecError
from ..hybrid import numeric as hn
from ..hybrid.checks import impulse_contacts, landed_rows
from ..hybrid.system import posed_configuration
from ..model.mechanics import Mechanics
from ..model.numeric import PinocchioModel
from ..spec.polygon import half_planes
from . import mechanics as M
from .families import FAMILIES
from .info import point_position_kernel_name
from .tape import Tape

INF = float("inf")
# The bound of a row whose value is a runtime value of the spec (a unilateral minimum, a guard's speed, a path
# constraint's limit): the NLP's layout supplies it from the spec at solve time, so it is no part of the kernel
# and changing it changes no generated code.
RUNTIME_BOUND = float("nan")
CONE_SMOOTHING = 1e-2  # N: μ f_z >= sqrt(f_t² + ε²) - ε is differentiable at f_t = 0 and feasible at f = 0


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
    tape: Tape | None = None  # intermediate quantities the outputs refer to (recursive dynamics, kinematics)
    description: str = ""  # what it imposes, for the header of its generated C (ASCII)
    equations: str = ""  # of Hereid et al. 2018, numbered as in symbolic/families.py; "" where there are none
    labels: dict = field(default_factory=dict)  # block name -> element names; blocks without are numbered

    def __post_init__(self):
        sizes = self.block_sizes()
        self.labels = {b: list(names) for b, names in self.labels.items() if b in sizes}  # a domain's table
        for b, names in self.labels.items():
            assert len(names) == sizes[b], f"{self.name}: {len(names)} labels for block {b}[{sizes[b]}]"

    @property
    def input_symbols(self) -> list:
        return [s for _, syms in self.inputs for s in syms]

    def block_sizes(self) -> dict:
        return {name: len(syms) for name, syms in self.inputs}

    def input_labels(self) -> list:
        """'q[LeftKneePitch]' per input: block and element; 'T' for a one-element block without labels."""
        out = []
        for b, syms in self.inputs:
            names = self.labels.get(b)
            if names is None:
                out += [b] if len(syms) == 1 else [f"{b}[{k}]" for k in range(len(syms))]
            else:
                out += [f"{b}[{x}]" for x in names]
        return out


def about(family: str, detail: str = "") -> dict:
    """description and equations of a kernel of `family`, the description followed by what is particular to it."""
    f = FAMILIES[family]
    return {"description": f.description + (f"; {detail}" if detail else ""), "equations": f.equations}


# Up to this many coordinates, kernels are plain nested expressions, differentiated directly and then CSE'd:
# for a small robot that gives less code (RABBIT's dynamics Hessian: 140 kB against 210 kB on a tape). Larger
# robots record the recursion on a tape, whose size stays linear in the number of bodies.
TAPE_MIN_COORDINATES = 12


def new_tape(system, prefix: str):
    return Tape(prefix) if system.model.n >= TAPE_MIN_COORDINATES else None


def symbols(prefix: str, n: int) -> list:
    return [se.Symbol(f"{prefix}_{i}") for i in range(n)]


def dot(coeffs, syms):
    return sum((M._num(c) * syms[i] for i, c in enumerate(coeffs) if c != 0), se.Integer(0))


# ---------------------------------------------------------------------------------------------------------------
# Quantities of a domain, shared by several kernels


@dataclass
class DomainSymbols:
    q: list
    dq: list
    ddq: list
    P: list  # the parameter block, laid out as dom.param_names
    eta: list
    eta_dot: list
    eta_ddot: list
    y1: tuple  # (actual, d/dt, d²/dt²) of the velocity output, or None
    y2: list
    y2_dot: list
    y2_ddot: list
    theta: object
    theta_dot: object
    tape: Tape = None
    motion: object = None

    @property
    def poses(self) -> list:
        return self.motion.poses

    def param(self, dom, name):
        return self.P[dom.param_index(name)]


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


def linear_value(system, expr, q, poses):
    """Value of a LinearExpr: coordinates and point coordinates."""
    v = dot(expr.coeffs, q)
    for point, axis, coeff in expr.points:
        p = M.point_position(system.model, poses, point.link, point.offset)
        v = v + M._num(coeff) * p[axis]
    return v


def linear_motion(expr, motion, q, dq, ddq) -> tuple:
    """Value, rate and acceleration of a LinearExpr, point terms from the forward recursion."""
    v, vd, vdd = dot(expr.coeffs, q), dot(expr.coeffs, dq), dot(expr.coeffs, ddq)
    for point, axis, coeff in expr.points:
        p, pd, pdd = motion.point(point.link, point.offset)
        c = M._num(coeff)
        v, vd, vdd = v + c * p[axis], vd + c * pd[axis], vdd + c * pdd[axis]
    return v, vd, vdd


def orientation_components(R, which) -> list:
    """Held orientation of a link, smooth near a flat foot: (R21, -R20, R10) ≈ (roll, pitch, yaw), whose rates
    are the link's angular velocity components in its yaw-rotated frame; their wrench components are moments."""
    table = {0: R[2][1], 1: -R[2][0], 2: R[1][0]}
    return [table[w] for w in which]


def euler_zyx(R) -> list:
    """(roll, pitch, yaw) of a rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return [se.atan2(R[2][1], R[2][2]), se.asin(-R[2][0]), se.atan2(R[1][0], R[0][0])]


def holonomic_motion(system, dom, motion, q, dq, ddq) -> tuple:
    """η_v, η̇_v = J dq and η̈_v = J ddq + J̇ dq, all from the forward recursion (no differentiation)."""
    eta, eta_dot, eta_ddot = [], [], []
    for c in dom.held_frames:  # a contact's rows in ground coordinates (hybrid/ground.py)
        p, pd, pdd = motion.point(c.point.link, c.point.offset)
        p, pd, pdd = c.frame_position(p, M._num), c.frame_direction(pd, M._num), c.frame_direction(pdd, M._num)
        eta += [p[a] for a in c.axes]
        eta_dot += [pd[a] for a in c.axes]
        eta_ddot += [pdd[a] for a in c.axes]
        if c.rotations:
            R, Rd, Rdd = (c.frame_rotation(x, M._num) for x in motion.rotation(c.point.link))
            eta += orientation_components(R, c.rotations)
            eta_dot += orientation_components(Rd, c.rotations)
            eta_ddot += orientation_components(Rdd, c.rotations)
    for _, i in dom.holonomic_coordinates:
        eta.append(q[i])
        eta_dot.append(dq[i])
        eta_ddot.append(ddq[i])
    return eta, M._keep(motion.tape, eta_dot), M._keep(motion.tape, eta_ddot)


def contact_wrenches(system, dom, motion, lam) -> list:
    """(link, offset, force in the world frame, moment in the link frame) of every contact for λ, such that
    applying them in the recursive Newton–Euler pass gives J_vᵀ λ (eq. 9); a contact's force is given along the
    ground's axes."""
    out, off = [], 0
    zero = se.Integer(0)
    for c in dom.held_frames:
        f = [zero] * 3
        for k, a in enumerate(c.axes):
            f[a] = lam[off + k]
        if c.ground:
            f = c.ground.world_force(f, M._num)
        m = [zero] * 3
        if c.rotations:
            R = c.frame_rotation(motion.rotation(c.point.link)[0], M._num)
            A = M.orientation_rate_map(R)
            for k, r in enumerate(c.rotations):
                lk = lam[off + len(c.axes) + k]
                m = [m[j] + A[r][j] * lk for j in range(3)]
        out.append((c.point.link, c.point.offset, f, m))
        off += c.size
    return out


def domain_symbols(system, dom) -> DomainSymbols:
    n = system.model.n
    q, dq, ddq = symbols("q", n), symbols("dq", n), symbols("ddq", n)
    P = [se.Symbol(f"P_{k}") for k in range(len(dom.param_names))]
    tape = new_tape(system, f"d{dom.index}_")
    motion = M.Motion(system.model, q, dq, ddq, tape)
    eta, eta_dot, eta_ddot = holonomic_motion(system, dom, motion, q, dq, ddq)
    theta, theta_dot, theta_ddot = linear_motion(dom.phase, motion, q, dq, ddq)
    tp, tm = P[dom.param_index("theta_plus")], P[dom.param_index("theta_minus")]
    span = tm - tp
    tau, tau_dot, tau_ddot = (theta - tp) / span, theta_dot / span, theta_ddot / span
    y2, y2_dot, y2_ddot = [], [], []
    for o in dom.outputs:
        actual, a_dot, a_ddot = linear_motion(o.expr, motion, q, dq, ddq)
        b, b1, b2 = bezier_derivatives([P[i] for i in dom.alpha_indices(o.name)], tau)
        # the chain rule through τ(q) written out, which keeps the expressions (and the C) small
        y2.append(actual - b)
        y2_dot.append(a_dot - b1 * tau_dot)
        y2_ddot.append(a_ddot - b2 * tau_dot ** 2 - b1 * tau_ddot)
    y1 = None
    if dom.velocity_output is not None:
        y1 = linear_motion(dom.velocity_output.expr, motion, q, dq, ddq)
    return DomainSymbols(q, dq, ddq, P, eta, eta_dot, eta_ddot, y1, y2, y2_dot, y2_ddot, theta, theta_dot,
                         tape, motion)


def domain_labels(system, dom) -> dict:
    """Element names of a domain's input blocks, for the generated C."""
    coords = system.model.coordinates
    return {"q": coords, "dq": coords, "ddq": coords, "u": [coords[j] for j in dom.actuated],
            "lambda": dom.eta_names, "P": dom.param_names, "eta_bar": dom.eta_bar_names}


# ---------------------------------------------------------------------------------------------------------------
# Kernels


def collocation_kernel(coordinates: list) -> Kernel:
    """Hermite–Simpson defects ζ and δ at an interior node (eqs. 34a–b (30–31)); Δt = h T with h = 2/N."""
    n = len(coordinates)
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
    labels = {b: coordinates for b, _ in blocks if b != "T"}
    return Kernel("collocation", blocks, outs, [0.0] * len(outs), [0.0] * len(outs), names, params=[h],
                  labels=labels, **about("collocation"))


def dynamics_kernel(system, dom, ds: DomainSymbols) -> Kernel:
    """F_v of eq. (26) at every node (eqs. 34c (26, 32)): inverse dynamics, holonomic acceleration, output
    dynamics."""
    mb = system.model
    n = mb.n
    u = symbols("u", len(dom.actuated))
    lam = symbols("lam", dom.n_eta)
    # D ddq + H - J^T λ in one recursive pass, the contact wrenches applied as external forces
    rows, _ = M.inverse_dynamics_ext(mb, ds.q, ds.dq, ds.ddq, system.gravity, system.springs, tape=ds.tape,
                                     wrenches=contact_wrenches(system, dom, ds.motion, lam), motion=ds.motion,
                                     added_masses=system.added_masses)
    rows = list(rows)
    off = sum(c.size for c in dom.held_frames)
    for k, (_, i) in enumerate(dom.holonomic_coordinates):
        rows[i] = rows[i] - lam[off + k]
    for k, j in enumerate(dom.actuated):
        rows[j] = rows[j] - u[k]
    eps = M._num(dom.epsilon)
    out_dyn, names_dyn = [], []
    if ds.y1 is not None:  # d/dt y1 + ε y1 = 0 with y1 = d/dt y1^a - v_d (eqs. 17, 20)
        vd = ds.param(dom, f"desired_velocity[{dom.velocity_output.name}]")
        out_dyn.append(ds.y1[2] + eps * (ds.y1[1] - vd))
        names_dyn.append(f"velocity_output_dynamics[{dom.velocity_output.name}]")
    out_dyn += [ds.y2_ddot[k] + 2 * eps * ds.y2_dot[k] + eps ** 2 * ds.y2[k] for k in range(len(ds.y2))]
    names_dyn += [f"output_dynamics[{o.name}]" for o in dom.outputs]
    outs = rows + list(ds.eta_ddot) + out_dyn
    names = ([f"inverse_dynamics[{c}]" for c in mb.coordinates] + [f"holonomic_acceleration[{e}]" for e in
             dom.eta_names] + names_dyn)
    blocks = [("q", ds.q), ("dq", ds.dq), ("ddq", ds.ddq), ("u", u), ("lambda", lam), ("P", ds.P)]
    return Kernel(f"dynamics_{dom.name}", blocks, outs, [0.0] * len(outs), [0.0] * len(outs), names, tape=ds.tape,
                  labels=domain_labels(system, dom), **about("dynamics"))


def wrench_admissibility(contact, lam_c) -> tuple:
    """ν λ >= 0 for one contact (eqs. 6–8): normal force, friction, torsional friction, ZMP."""
    npos = len(contact.axes)
    normal = lam_c[contact.normal]
    tangential = [lam_c[k] for k in range(npos) if k != contact.normal]
    moments = dict(zip(contact.rotations, lam_c[npos:]))  # 0 roll (m_x), 1 pitch (m_y), 2 yaw (m_z)
    mu = M._num(contact.design_friction)
    rows, names = [normal], [f"{contact.name}.normal_force"]
    if contact.friction_model == "cone" and len(tangential) == 2:
        eps2 = M._num(CONE_SMOOTHING ** 2)
        # the -ε keeps the apex f = 0 feasible (a leaving foot's force reaches 0 at its guard, eq. 46)
        rows.append(mu * normal - se.sqrt(tangential[0] ** 2 + tangential[1] ** 2 + eps2) + M._num(CONE_SMOOTHING))
        names.append(f"{contact.name}.friction_cone")
    else:
        for k, t in enumerate(tangential):
            rows += [mu * normal - t, mu * normal + t]
            names += [f"{contact.name}.friction[{k}]+", f"{contact.name}.friction[{k}]-"]
    if contact.torsional_friction is not None and 2 in moments:
        g = M._num(contact.torsional_friction)
        rows += [g * normal - moments[2], g * normal + moments[2]]
        names += [f"{contact.name}.torsional_friction+", f"{contact.name}.torsional_friction-"]
    if contact.sole and 0 in moments and 1 in moments:
        # the centre of pressure (x, y) = (-m_y, m_x) / f_z inside each edge a x + b y <= c of the polygon
        for k, (a, b, c) in enumerate(half_planes(contact.sole)):
            rows.append(M._num(c) * normal + M._num(a) * moments[1] - M._num(b) * moments[0])
            names.append(f"{contact.name}.zmp[{k}]")
    elif contact.zmp:
        # centre of pressure about the point: x = -m_y / f_z, y = m_x / f_z, inside the sole's extent
        if 1 in moments:
            lo, hi = contact.zmp["x"]
            rows += [M._num(hi) * normal + moments[1], -M._num(lo) * normal - moments[1]]
            names += [f"{contact.name}.zmp_x+", f"{contact.name}.zmp_x-"]
        if 0 in moments:
            lo, hi = contact.zmp["y"]
            rows += [M._num(hi) * normal - moments[0], moments[0] - M._num(lo) * normal]
            names += [f"{contact.name}.zmp_y+", f"{contact.name}.zmp_y-"]
    return rows, names


def admissibility_kernel(system, dom, ds: DomainSymbols) -> Kernel:
    """A_v >= 0 (eqs. 34d (5-8, 33)): contact wrenches, unilateral h_v(q) >= min, a monotonic phase variable."""
    lam = symbols("lam", dom.n_eta)
    rows, names, lower = [], [], []
    off = 0
    for c in dom.contacts:
        r, nm = wrench_admissibility(c, lam[off:off + c.size])
        rows += r
        names += nm
        off += c.size
    lower += [0.0] * len(rows)
    for name, point, axis, minimum in dom.unilateral:
        p = M.point_position(system.model, ds.poses, point.link, point.offset)
        rows.append(system.ground.height_of(p, M._num) if axis == 2 else p[axis])  # z: above the ground
        names.append(f"unilateral[{name}]")
        lower.append(RUNTIME_BOUND)
    rows.append(dom.phase_direction * ds.theta_dot)
    names.append("phase_rate")
    lower.append(0.0)
    blocks = [("q", ds.q), ("dq", ds.dq), ("lambda", lam)]
    return Kernel(f"admissibility_{dom.name}", blocks, rows, lower, [INF] * len(rows), names, tape=ds.tape,
                  labels=domain_labels(system, dom), **about("admissibility"))


def same_constraint(dom, nxt, eta_name: str) -> bool:
    """Two domains' η entries of one name are the same constraint only if they hold the same thing: the same
    point with the same contact type (a contact named 'stance_foot' on the right foot in one domain and on the
    left in the next is not), or the same coordinate."""
    contact = eta_name.split(".", 1)[0]
    a = next((c for c in dom.held_frames if c.name == contact), None)
    b = next((c for c in nxt.held_frames if c.name == contact), None)
    if a is not None and b is not None:
        return a.point.name == b.point.name and a.type == b.type and (a.axes, a.rotations) == (b.axes, b.rotations)
    ha, hb = dict(dom.holonomic_coordinates), dict(nxt.holonomic_coordinates)
    return eta_name in ha and eta_name in hb and ha[eta_name] == hb[eta_name]


@dataclass(frozen=True)
class Continued:
    """The initial conditions (34h-k) of a domain that hold already when it starts, up to collocation error:
    indices into η of η(q0) = η̄ and of J q̇0 = 0 rows, and indices of outputs of y2 = 0 and ẏ2 = 0 rows.
    Imposing them again would make the constraints redundant."""

    eta: frozenset = frozenset()
    eta_velocity: frozenset = frozenset()
    outputs: frozenset = frozenset()
    output_velocity: frozenset = frozenset()


def continued_from(system, dom) -> Continued:
    """What a domain continues from its predecessor.

    Across an identity edge (no impact, no relabelling): the holonomic constraints both domains have (same name,
    same thing held), the outputs both have under one phase variable, new constraint rows that the predecessor's
    constraints imply (a toe on a foot that was flat: its velocity, not its η̄, which is new), and outputs with
    fixed coefficients that they fix. Across an impact that leaves the positions alone (a heel strike): the
    positions of the shared constraints and outputs only; the velocities jump, and J q̇+ = 0, ẏ2+ = 0 are the
    conditions of the impact (hybrid invariance). Across any edge: the positions of outputs with fixed
    coefficients that the predecessor's fixed outputs give through the position reset. The shared values stay
    tied by eqs. (39)-(40). Across any edge: the ground rows that the cycle's height guards give already, through
    the resets and the domains whose constraints hold them (hybrid/checks.py, `landed_rows`)."""
    k = dom.index
    prev = system.domains[(k - 1) % len(system.domains)]
    edge = system.edge_from(prev.index)
    if edge.target != k:
        return Continued()
    landed = landed_rows(system, dom)
    if len(system.domains) == 1 or not edge.keeps_positions:
        positions, velocities = implied_outputs(system, prev, dom, edge)
        return Continued(eta=frozenset(landed), outputs=frozenset(positions), output_velocity=frozenset(velocities))
    prev_eta = set(prev.eta_names)
    shared = {i for i, e in enumerate(dom.eta_names) if e in prev_eta and same_constraint(prev, dom, e)}
    etas = landed | shared
    outs = set()
    if prev.phase_group == dom.phase_group and prev.bezier_order == dom.bezier_order:  # one polynomial (eq. 39)
        prev_outs = {o.name for o in prev.outputs}
        outs = {i for i, o in enumerate(dom.outputs) if o.name in prev_outs}
    positions, velocities = implied_outputs(system, prev, dom, edge, exclude=outs)
    if not edge.identity:
        return Continued(frozenset(etas), frozenset(), frozenset(outs | positions), frozenset(velocities))
    return Continued(frozenset(etas), frozenset(shared | implied_constraints(system, prev, dom, exclude=shared)),
                     frozenset(outs | positions), frozenset(outs | velocities))


def implied_constraints(system, prev, dom, exclude=()) -> set:
    """Rows of `dom`'s η whose gradient lies in the span of prev's constraint gradients at the nominal
    configuration, e.g. a toe line on a foot that was flat. Across an identity edge their velocity J q̇0 = 0
    holds already."""
    if not (prev.held_frames or prev.holonomic_coordinates) or not dom.n_eta:
        return set()
    num = PinocchioModel(system.model, system.gravity)
    q0 = posed_configuration(system.model, system.spec)
    J, G = hn.holonomic_jacobian(num, prev, q0), hn.holonomic_jacobian(num, dom, q0)
    return {i for i in range(dom.n_eta) if i not in exclude and hn.in_row_space(J, G[i])[0]}


def fixed_outputs(system) -> dict:
    """Output name -> the constant desired value of an output whose Bézier coefficients `bounds.alpha` fixes
    (lower = upper for all of them)."""
    return {name: b.lower for name, b in system.spec.bounds.alpha.items() if b.lower == b.upper}


def implied_outputs(system, prev, dom, edge, exclude=()) -> tuple:
    """(positions, velocities): outputs of `dom` with fixed Bézier coefficients whose initial conditions (34j–k)
    the predecessor fixes already at the switch. Imposed again they would be dependent rows, and without full row
    rank of the constraint Jacobian every IPOPT iteration regularises. prev ends on the constants of its fixed
    outputs (ẏ = 0) and on its holonomic constraints (J q̇ = 0); so, with q+ = R q- and q̇+ = Δ R q̇- (Δ the
    plastic impact's projection onto the target's constraints, or I), an output's
    - position is implied when ∂y/∂q R lies in the span of the gradients of prev's fixed outputs (the waist's
      roll and yaw that a planar gait fixes at 0 in every domain, mirrored by the relabelling) and, across an
      identity edge, of prev's holonomic constraints (a swing foot's orientation, held flat by the contact that
      just ended). Through fixed outputs alone the constants must agree, else no gait satisfies both: an error;
    - velocity is implied when ∂y/∂q Δ R lies in the span of both.
    Decided numerically at the nominal configuration (pinocchio; no solve-time numerics)."""
    fixed = fixed_outputs(system)
    targets = [i for i, o in enumerate(dom.outputs) if i not in exclude and o.name in fixed]
    sw = _switch(system, prev, dom, edge, fixed) if targets else None
    if sw is None:
        return set(), set()
    sources, G, J, R, q_plus = sw.sources, sw.G, sw.J, edge.relabel, sw.q_plus
    num = sw.num
    position_rows = G + (J if edge.identity else [])
    positions, velocities = set(), set()
    for i in targets:
        o = dom.outputs[i]
        g = hn.linear_gradient(num, o.expr, q_plus)
        if hn.in_row_space(np.array(G + J), g @ sw.velocity_map)[0]:
            velocities.add(i)
        if edge.free and np.abs(g[edge.free]).max() > 1e-9 * np.abs(g).max():
            continue  # the reset leaves a coordinate of the output free
        ok, a = hn.in_row_space(np.array(position_rows), g @ R) if position_rows else (False, None)
        if not ok:
            continue
        positions.add(i)
        if np.abs(a[len(G):]).max(initial=0.0) <= 1e-9 and not o.expr.points and all(not s.expr.points for s in sources):
            value = float(a[:len(G)] @ [fixed[s.name] for s in sources])
            if abs(value - fixed[o.name]) > 1e-9 * max(1.0, abs(value)):
                raise SpecError(system.spec.bounds.alpha[o.name].loc,
                                f"fixes output '{o.name}' at {fixed[o.name]:g} in domain '{dom.name}', but the "
                                f"fixed outputs of domain '{prev.name}' give it {value:g} after edge "
                                f"'{edge.name}'; no gait satisfies both",
                                hint="fix the coefficients of both domains' outputs consistently with the "
                                     "relabelling (a negated coordinate flips the sign)")
    return positions, velocities


@dataclass
class _Switch:
    """What the predecessor fixes at a switch (see `implied_outputs`), at the nominal configuration."""
    num: object
    sources: list  # prev's fixed outputs
    G: list  # their gradients
    J: list  # prev's holonomic gradients
    q_plus: np.ndarray
    velocity_map: np.ndarray  # q̇- -> q̇+ (Δ R)


def _switch(system, prev, dom, edge, fixed) -> "_Switch | None":
    sources = [o for o in prev.outputs if o.name in fixed]
    constrained = bool(prev.held_frames or prev.holonomic_coordinates)
    if not (sources or constrained):
        return None
    mech = Mechanics(system)
    num = mech.pin
    q0 = posed_configuration(system.model, system.spec)
    G = [hn.linear_gradient(num, o.expr, q0) for o in sources]
    J = list(hn.holonomic_jacobian(num, prev, q0)) if constrained else []
    R = edge.relabel
    q_plus = R @ q0
    velocity_map = R
    if edge.impact and dom.n_eta:
        D, Jt = mech.mass_matrix(q_plus), hn.holonomic_jacobian(num, dom, q_plus)
        DJt = np.linalg.solve(D, Jt.T)
        velocity_map = (np.eye(len(q0)) - DJt @ np.linalg.pinv(Jt @ DJt) @ Jt) @ R
    return _Switch(num, sources, G, J, q_plus, velocity_map)


# a fixed output's ẏ2+ = 0 this close to implied (relative residual of the span test) is nearly dependent
NEARLY_IMPLIED = 0.05


def nearly_implied_velocities(system) -> list:
    """(edge, domain, output, residual) for each output with fixed Bézier coefficients whose velocity after a
    plastic impact, ẏ2+ = 0 (eq. 28), is almost but not exactly what the predecessor already fixes: a model whose
    links are not quite symmetric about the plane of the motion (DURUS's legs) couples the lateral coordinates to
    the sagittal ones, so the impact moves an output that a planar gait pins, a little. The condition is then
    nearly dependent on the others (singular values of 1e-7 in the constraint Jacobian), which leaves IPOPT
    regularising every iteration; bounding the output's coefficients, rather than fixing them, lets it start on
    its own polynomial."""
    fixed = fixed_outputs(system)
    found = []
    for edge in system.edges:
        if not edge.impact:
            continue
        prev, dom = system.domains[edge.source], system.domains[edge.target]
        targets = [o for o in dom.outputs if o.name in fixed]
        sw = _switch(system, prev, dom, edge, fixed) if targets else None
        if sw is None or not (sw.G or sw.J):
            continue
        A = np.array(sw.G + sw.J)
        for o in targets:
            residual, _ = hn.row_space_residual(A, hn.linear_gradient(sw.num, o.expr, sw.q_plus) @ sw.velocity_map)
            if 1e-6 < residual <= NEARLY_IMPLIED:
                found.append((edge, dom, o, residual))
    return found


def initial_kernel(system, dom, ds: DomainSymbols) -> Kernel:
    """Initial conditions at the first node (eqs. 34h–k (27–28)) and τ(q0) = 0 where the phase variable starts."""
    eta_bar = symbols("eta_bar", len(dom.eta_bar_rows))
    held = dict(zip(dom.eta_bar_rows, eta_bar))  # a ground row is held at 0, its height above the ground
    cont = continued_from(system, dom)
    ke, kv = ([i for i in range(dom.n_eta) if i not in skip] for skip in (cont.eta, cont.eta_velocity))
    ko, kw = ([i for i in range(len(dom.outputs)) if i not in skip] for skip in (cont.outputs, cont.output_velocity))
    outs = ([ds.eta[i] - held[i] if i in held else ds.eta[i] for i in ke] + [ds.eta_dot[i] for i in kv]
            + [ds.y2[i] for i in ko]
            + [ds.y2_dot[i] for i in kw])
    names = ([f"holonomic[{dom.eta_names[i]}]" for i in ke] + [f"holonomic_velocity[{dom.eta_names[i]}]" for i in kv]
             + [f"output[{dom.outputs[i].name}]" for i in ko]
             + [f"output_velocity[{dom.outputs[i].name}]" for i in kw])
    detail = []
    entering = system.edge_from((dom.index - 1) % len(system.domains))
    if (cont.eta_velocity or cont.output_velocity) and entering.identity:
        detail.append("not again for what continues across the identity edge into the domain")
    elif cont.output_velocity:
        detail.append("not again for outputs whose values the predecessor's fixed outputs give through the reset")
    elif cont.eta or cont.outputs:
        detail.append("positions not again for what continues across the impact into the domain")
    if dom.phase_starts:
        outs.append(ds.theta - ds.param(dom, "theta_plus"))
        names.append("phase_start")
        detail.append("theta(q0) = theta+, where the phase variable starts")
    blocks = [("q", ds.q), ("dq", ds.dq), ("P", ds.P), ("eta_bar", eta_bar)]
    return Kernel(f"initial_{dom.name}", blocks, outs, [0.0] * len(outs), [0.0] * len(outs), names, tape=ds.tape,
                  labels=domain_labels(system, dom), **about("initial_conditions", "; ".join(detail)))


def terminal_kernel(system, dom, ds: DomainSymbols, edge) -> Kernel:
    """Guard at the last node (eqs. 34e–f (12, with 46 or 47)) and τ(qN) = 1 where the phase variable ends."""
    lam = symbols("lam", dom.n_eta)
    outs, names, lower, upper = [], [], [], []
    if edge.guard_edge is not None:  # the normal force on an edge of a sole: the CoP reaches the other edge
        c = dom.contacts[edge.guard_contact]
        row, width = c.edge_force(edge.guard_edge)
        rows, row_names = wrench_admissibility(c, lam[dom.wrench_slice(edge.guard_contact)])
        outs.append(rows[row_names.index(row)] / M._num(width))
        names.append(f"guard[{c.name}.{edge.guard_edge}_force]")
        lower.append(0.0)
        upper.append(0.0)
        family, detail = "edge_guard", [f"contact {c.name}, {edge.guard_edge} edge"]
    elif edge.guard_contact is not None:  # normal force of a leaving contact (eq. 46)
        # with f_z = 0 admissibility leaves its whole wrench 0; saying so (and dropping its admissibility rows
        # at this node, nlp/problem.py) keeps the active constraints independent, where f_z = 0 next to
        # f_z >= 0 and the ZMP pairs would not be
        c = dom.contacts[edge.guard_contact]
        block = dom.wrench_slice(edge.guard_contact)
        outs += lam[block]
        names += [f"guard[{c.name}.normal_force]" if k == c.normal else f"guard[{e}]"
                  for k, e in enumerate(dom.eta_names[block])]
        lower += [0.0] * c.size
        upper += [0.0] * c.size
        family, detail = "force_guard", [f"contact {c.name}"]
    else:  # a point's position (eq. 47), crossed in the given direction
        p, pd, _ = ds.motion.point(edge.guard_point.link, edge.guard_point.offset)
        if edge.guard_axis == 2:  # the height above the ground, and its rate along the ground's normal
            p, pd = system.ground.position(p, M._num), system.ground.direction(pd, M._num)
        outs += [p[edge.guard_axis], edge.guard_direction * pd[edge.guard_axis]]
        names += ["guard", "guard_rate"]
        lower += [0.0, RUNTIME_BOUND]  # the guard's min_speed
        upper += [0.0, INF]
        crossing = ("rising" if edge.guard_direction > 0 else "falling") + " at min_speed or faster"
        family, detail = "position_guard", [f"{edge.guard_point.name} {'xyz'[edge.guard_axis]} {crossing}"]
    if dom.phase_ends:
        outs.append(ds.theta - ds.param(dom, "theta_minus"))
        names.append("phase_end")
        lower.append(0.0)
        upper.append(0.0)
        detail.append("theta(qN) = theta-, where the phase variable ends")
    blocks = [("q", ds.q), ("dq", ds.dq), ("lambda", lam), ("P", ds.P)]
    return Kernel(f"terminal_{dom.name}", blocks, outs, lower, upper, names, tape=ds.tape,
                  labels=domain_labels(system, dom), **about(family, "; ".join(detail)))


def reset_kernel(system, edge, target) -> Kernel:
    """Reset map Δ_e with relabelling (eq. 34g): with a plastic impact as eqs. (37)–(38), the impulse δF a variable
    with admissible components; without, q+ = R q- and dq+ = R dq- (eqs. 14–15)."""
    mb = system.model
    n = mb.n
    qm, dqm, qp, dqp = symbols("qm", n), symbols("dqm", n), symbols("qp", n), symbols("dqp", n)
    R = edge.relabel
    rq = [dot(R[i], qm) for i in range(n)]
    rdq = [dot(R[i], dqm) for i in range(n)]
    outs, names, lower, upper = [], [], [], []
    tape = new_tape(system, f"e{edge.source}_")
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
        # D(q+) (dq+ - R dq-) - J+ᵀ δF: the inertial part of the recursion with the impulse as external wrench
        # (D includes the added masses' m Σ_a J_aᵀ J_a)
        motion = M.Motion(mb, qp, zero, jump, tape)
        momentum, _ = M.inverse_dynamics_ext(mb, qp, zero, jump, 0.0, tape=tape, motion=motion,
                                             wrenches=contact_wrenches(system, target, motion, impulse),
                                             added_masses=system.added_masses)
        off = sum(c.size for c in target.held_frames)
        for i in range(n):
            r = momentum[i]
            for k, (_, j) in enumerate(target.holonomic_coordinates):
                if j == i:
                    r = r - impulse[off + k]
            outs.append(r)
            names.append(f"impact[{mb.coordinates[i]}]")
        lower += [0.0] * len(outs)
        upper += [0.0] * len(outs)
        off, kept = 0, impulse_contacts(system, edge)
        for k_c, c in enumerate(target.contacts):
            if k_c not in kept:  # `impulse: free`, or a contact that stays down under `landing`: eq. (38) alone
                off += c.size
                continue
            normal = impulse[off + c.normal]
            outs.append(normal)  # a compressive impulse; its friction as for forces (pyramid in every case)
            names.append(f"impulse.{c.name}.normal_force")
            mu = M._num(c.design_friction)
            for k in range(len(c.axes)):
                if k != c.normal:
                    outs += [mu * normal - impulse[off + k], mu * normal + impulse[off + k]]
                    names += [f"impulse.{c.name}.friction[{k}]+", f"impulse.{c.name}.friction[{k}]-"]
            off += c.size
        lower += [0.0] * (len(outs) - len(lower))
        upper += [INF] * (len(outs) - len(upper))
    else:
        for i in range(n):
            outs.append(dqp[i] - rdq[i])
            names.append(f"velocity_reset[{mb.coordinates[i]}]")
        lower += [0.0] * (len(outs) - len(lower))
        upper += [0.0] * (len(outs) - len(upper))
    coords = mb.coordinates
    relabelled = any(R[i][j] != (i == j) for i in range(n) for j in range(n))
    detail = ["with relabelling R" if relabelled else "no relabelling, R = I"]
    if edge.impact and edge.impulse != "admissible":
        detail.append(f"impulse: {edge.impulse} (admissible only for "
                      f"{', '.join(target.contacts[k].name for k in kept) or 'no contact'})")
    if edge.free:
        detail.append("q+ free in " + ", ".join(coords[i] for i in edge.free))
    labels = {"q_minus": coords, "dq_minus": coords, "q_plus": coords, "dq_plus": coords,
              "impulse": target.eta_names}
    return Kernel(f"reset_{edge.name}", blocks, outs, lower, upper, names, tape=tape, labels=labels,
                  **about("reset_plastic_impact" if edge.impact else "reset_no_impact", "; ".join(detail)))


def tie_kernel(size: int, families: list) -> Kernel:
    """a - b = 0 of one size, for each of `families` that has ties of that size: per-node copies tied together
    ("parameter_ties", eqs. 44–45) and values shared across domains ("cross_domain_ties", eqs. 39–40)."""
    a, b = symbols("a", size), symbols("b", size)
    outs = [a[k] - b[k] for k in range(size)]
    if len(families) == 1:
        description = f"a - b = 0: {FAMILIES[families[0]].description}"
    else:  # say which equations each purpose is
        description = "a - b = 0 for " + " and for ".join(
            f"{FAMILIES[f].description} (eqs. {FAMILIES[f].equations})" for f in families)
    return Kernel(f"tie{size}", [("a", a), ("b", b)], outs, [0.0] * size, [0.0] * size,
                  [f"tie[{k}]" for k in range(size)], description=description,
                  equations=", ".join(FAMILIES[f].equations for f in families))


def _cycle_displacement(system, constraint, prefix: str):
    """(q_start, q_end symbols, p(q_end) - p(q_start) along the constraint's axis for its point, the tape)."""
    mb = system.model
    qs, qe = symbols("qs", mb.n), symbols("qe", mb.n)
    point = system.points[constraint.point]
    axis = "xyz".index(constraint.axis)
    tape = new_tape(system, prefix)
    ps = M.point_position(mb, M.world_poses(mb, qs, tape), point.link, point.offset)[axis]
    pe = M.point_position(mb, M.world_poses(mb, qe, tape), point.link, point.offset)[axis]
    return qs, qe, pe - ps, tape


def average_velocity_kernel(system, constraint, n_domains: int) -> Kernel:
    """(p(q_end) - p(q_start)) - v Σ T_v = 0 over the whole cycle, before the last relabelling (not in the paper)."""
    qs, qe, displacement, tape = _cycle_displacement(system, constraint, "v_")
    Ts = symbols("T", n_domains)
    v = se.Symbol("v")  # the constraint's value: a per-instance parameter, so a new target changes no code
    out = displacement - v * sum(Ts, se.Integer(0))
    labels = {"q_start": system.model.coordinates, "q_end": system.model.coordinates,
              "T": [d.name for d in system.domains]}
    return Kernel(f"average_velocity_{constraint.point}_{constraint.axis}", [("q_start", qs), ("q_end", qe),
                  ("T", Ts)], [out], [0.0], [0.0], ["average_velocity"], params=[v], tape=tape, labels=labels,
                  **about("average_velocity", f"point {constraint.point} along {constraint.axis}, v = p[0]"))


def step_length_kernel(system, constraint) -> Kernel:
    """p(q_end) - p(q_start) over the whole cycle, before the last relabelling (not in the paper); the length L is
    both bounds of the row, supplied by the layout, so a new length changes no code."""
    qs, qe, displacement, tape = _cycle_displacement(system, constraint, "s_")
    return Kernel(f"step_length_{constraint.point}_{constraint.axis}", [("q_start", qs), ("q_end", qe)],
                  [displacement], [RUNTIME_BOUND], [RUNTIME_BOUND], ["step_length"], tape=tape,
                  labels={"q_start": system.model.coordinates, "q_end": system.model.coordinates},
                  **about("step_length", f"point {constraint.point} along {constraint.axis}"))


def distance_kernel(system) -> Kernel:
    """d = x_end - x_start: the distance travelled over the cycle, for the cost of transport (eq. 49)."""
    xs, xe, d = se.Symbol("x_start"), se.Symbol("x_end"), se.Symbol("d")
    x = system.model.coordinates[system.cot.distance]
    return Kernel("distance", [("x_start", [xs]), ("x_end", [xe]), ("d", [d])], [d - (xe - xs)], [0.0], [0.0],
                  ["distance"], labels={"x_start": [x], "x_end": [x]}, **about("distance", f"x = {x}"))


def torque_cost_kernel(system, dom) -> Kernel:
    """w_i T Σ u² : one node's share of ∫ ||u||² dt by Simpson's rule (eqs. 35–36); w_i, per node, is the
    Simpson weight times the cost's weight (a runtime value)."""
    u = symbols("u", len(dom.actuated))
    T, w = se.Symbol("T"), se.Symbol("w")
    out = w * T * sum((x * x for x in u), se.Integer(0))
    return Kernel(f"cost_torque_{dom.name}", [("u", u), ("T", [T])], [out], [-INF], [INF], ["cost"], params=[w],
                  objective=True, labels=domain_labels(system, dom), **about("torque_squared"))


def cot_cost_kernel(system, dom, cost) -> Kernel:
    """w_i T Σ_j |u_j dq_j| / (m g d): one node's share of the mechanical cost of transport (eq. 49), with the
    power of every actuator and no regeneration; |x| is smoothed as sqrt(x² + s²) - s. w_i, per node, is the
    Simpson weight times the cost's weight; w_i and s are runtime values."""
    u = symbols("u", len(dom.actuated))
    dq = symbols("dq", len(dom.actuated))
    T, d, w, s = se.Symbol("T"), se.Symbol("d"), se.Symbol("w"), se.Symbol("s")
    power = sum((se.sqrt((u[k] * dq[k]) ** 2 + s ** 2) - s for k in range(len(u))), se.Integer(0))
    mg = M._num(system.model.total_mass * system.gravity)
    out = w * T * power / (mg * d)
    actuated = [system.model.coordinates[j] for j in dom.actuated]
    return Kernel(f"cost_transport_{dom.name}", [("u", u), ("dq", dq), ("T", [T]), ("d", [d])], [out], [-INF], [INF],
                  ["cost"], params=[w, s], objective=True, labels={"u": actuated, "dq": actuated},
                  **about("cost_of_transport"))


def path_constraint_kernel(system, dom, ds: DomainSymbols, constraint) -> Kernel:
    """Physical constraints (eqs. 50–52): a link's orientation, a point's velocity, an output's value; and a
    point's position (no equation in the paper), in the world or relative to another point."""
    mb = system.model
    if constraint.type == "orientation":
        R = ds.motion.rotation(constraint.target)[0]
        outs, names = euler_zyx(R), ["roll", "pitch", "yaw"]
        blocks = [("q", ds.q)]
        name = f"orientation_{constraint.target}"
        family, detail = "orientation", f"link {constraint.target}"
    elif constraint.type == "point_velocity":
        pt = system.points[constraint.target]
        outs, names = list(ds.motion.point(pt.link, pt.offset)[1]), ["vx", "vy", "vz"]
        blocks = [("q", ds.q), ("dq", ds.dq)]
        name = f"point_velocity_{constraint.target}"
        family, detail = "point_velocity", f"point {constraint.target}"
    elif constraint.type == "point_position":
        pt = system.points[constraint.target]
        outs = ds.motion.point(pt.link, pt.offset)[0]
        if constraint.relative_to is not None:
            ref = system.points[constraint.relative_to]
            outs = [a - b for a, b in zip(outs, ds.motion.point(ref.link, ref.offset)[0])]
        names = ["x", "y", "z"]
        blocks = [("q", ds.q)]
        name = point_position_kernel_name(constraint)
        family = "point_position"
        detail = f"point {constraint.target}" + (f" relative to {constraint.relative_to}" if constraint.relative_to
                                                 else " in the world")
    else:
        o = next(o for o in dom.outputs if o.name == constraint.target)
        outs, names = [linear_value(system, o.expr, ds.q, ds.poses)], [o.name]
        blocks = [("q", ds.q)]
        name = f"output_{dom.name}_{constraint.target}"
        family, detail = "output_value", f"output {constraint.target}"
    keep = constraint.bounded  # which limits are finite is structure; their values are runtime bounds
    return Kernel(name, blocks, [outs[k] for k in keep], [RUNTIME_BOUND] * len(keep),
                  [RUNTIME_BOUND] * len(keep), [names[k] for k in keep], tape=ds.tape,
                  labels=domain_labels(system, dom), **about(family, detail))
