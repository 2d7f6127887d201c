"""Layout of the NLP of eq. (34): variables and constraints grouped by node, bounds, and global sparsity.

Per domain v and node i the variables are (q, dq, ddq, u, λ, P) with P = (T, α, θ+, θ-) copied at every node
(defect variables, Sec. IV-C) or, with `domain_parameters: per_domain`, one P per domain that every node refers
to; then η̄_v (Remark 8: the held values but the contacts' heights, which are the ground's) and, for an impact
edge out of v, the impulse δF. Each
constraint is a kernel instance: the global indices of its inputs, its per-instance parameters and its rows.
Kernels are instanced in node order, so the constraint Jacobian is banded.

The layout needs only the kernels' interfaces (`KernelInfo`), not their expressions, and it reads every runtime
value of the spec itself: variable bounds, the bounds of rows that kernels leave to it (RUNTIME_BOUND) and the
per-instance parameters (Simpson and cost weights, an average velocity's target; a step length is both bounds
of its row). The parameters reach the generated code as the NLP's parameter vector `params`, so a compiled
problem is solved with other runtime values without generating or compiling anything.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import SpecError
from ..hybrid.checks import path_limits
from ..spec.types import AverageVelocity, StepLength
from ..symbolic.build import cross_domain_ties
from ..symbolic.info import KernelInfo, point_position_kernel_name

INF = float("inf")


@dataclass
class Instance:
    inputs: np.ndarray  # global variable index per kernel input
    params: np.ndarray
    row: int  # first constraint row (constraints) or -1 (cost terms)
    label: str  # "domain[node]" for reports


@dataclass
class KernelUse:
    info: KernelInfo
    instances: list = field(default_factory=list)
    p_offset: int = 0  # where its instances' parameters start in Problem.params


@dataclass
class Problem:
    n_x: int
    x_names: list
    x_lb: np.ndarray
    x_ub: np.ndarray
    g_lb: np.ndarray
    g_ub: np.ndarray
    g_names: list  # "kernel:label:output"
    kernels: list  # [KernelUse], constraints and costs, by name
    node_slices: dict  # (domain index, node) -> {block: slice}
    domain_slices: dict  # domain index -> {'eta_bar': slice, 'impulse': slice or None}
    params: np.ndarray = None  # the NLP's parameter vector: every instance's parameters, kernel by kernel
    jac_rows: np.ndarray = None  # global Jacobian triplets in CSC order
    jac_cols: np.ndarray = None
    hess_rows: np.ndarray = None  # upper triangle, CSC order
    hess_cols: np.ndarray = None

    @property
    def n_g(self) -> int:
        return len(self.g_lb)

    @property
    def jacobian_nnz(self) -> int:
        return len(self.jac_rows)


class _Builder:
    def __init__(self):
        self.names, self.lb, self.ub = [], [], []

    def add(self, names, lb, ub) -> slice:
        start = len(self.names)
        self.names += list(names)
        self.lb += list(lb)
        self.ub += list(ub)
        return slice(start, len(self.names))


def _admissibility_lower(kernel, dom, edge, i: int) -> list:
    """Lower bounds of the admissibility rows at node i: the unilateral minima of the spec. Unilateral
    conditions hold at the interior nodes: at the first and last node the point is where the previous domain's
    contact and the guard put it, and the inequality next to those equalities would make the active
    constraints dependent. At the last node of a contact-force guard the leaving contact's wrench is 0 by the
    guard (all of it), so its rows are dropped there for the same reason."""
    leaving = dom.contacts[edge.guard_contact].name + "." if edge.guard_contact is not None else None
    if edge.guard_edge is not None:  # only the edge's own ZMP row, which the guard holds at 0
        leaving = dom.contacts[edge.guard_contact].edge_force(edge.guard_edge)[0]
    minimum = {f"unilateral[{name}]": m for name, _, _, m in dom.unilateral}
    lower = list(kernel.lower)
    for k, name in enumerate(kernel.output_names):
        if name in minimum:
            lower[k] = -INF if i in (0, dom.intervals) else float(minimum[name])
        elif leaving and i == dom.intervals and (name == leaving if edge.guard_edge else name.startswith(leaving)):
            lower[k] = -INF
    return lower


def _terminal_lower(kernel, edge) -> list:
    """The guard's rows: 'guard_rate' at least the spec's min_speed in the crossing direction (eq. 34f)."""
    return [float(edge.guard_min_speed) if name == "guard_rate" else v
            for name, v in zip(kernel.output_names, kernel.lower)]


def _bound_vector(names, table, default=None):
    """Bounds by name from a spec table (with 'all'); else the per-name `default` (URDF joint limits), else free."""
    lo, hi = [], []
    for k, name in enumerate(names):
        b = table.get(name, table.get("all"))
        d = default[k] if default is not None else (-INF, INF)
        lo.append(b.lower if b is not None else d[0])
        hi.append(b.upper if b is not None else d[1])
    return lo, hi


def _parameter_bounds(dom, spec) -> tuple:
    """Bounds of the parameter block P: T by `bounds.duration`, α by `bounds.alpha`, v_d by
    `bounds.desired_velocity`, d > 0; θ± free."""
    dur = spec.bounds.duration.get(dom.name, spec.bounds.duration.get("all"))
    lo = [-INF] * len(dom.param_names)
    hi = [INF] * len(dom.param_names)
    lo[0], hi[0] = (dur.lower, dur.upper) if dur is not None else (1e-3, INF)
    for o in dom.outputs:
        b = spec.bounds.alpha.get(o.name)
        if b is not None:
            for k in dom.alpha_indices(o.name):
                lo[k], hi[k] = b.lower, b.upper
    if dom.velocity_output is not None and spec.bounds.desired_velocity is not None:
        k = dom.param_index(f"desired_velocity[{dom.velocity_output.name}]")
        lo[k], hi[k] = spec.bounds.desired_velocity.lower, spec.bounds.desired_velocity.upper
    if dom.cot:
        lo[dom.param_index("distance")] = 1e-3  # the cost of transport divides by it
    return lo, hi


def _inherited_parameters(system) -> dict:
    """domain index -> indices of P whose bounds fix them to the value that a cross-domain tie (eqs. 39-40)
    already carries in from the previous domain. Those are left unbounded: a tie between two fixed variables is
    a row of zeros once IPOPT takes fixed variables out, and a Jacobian without full row rank makes every
    iteration regularise (the roll and yaw outputs that a planar gait pins to 0 in three domains)."""
    out = {}
    for dom, nxt, pairs, _ in cross_domain_ties(system):
        (lo_a, hi_a), (lo_b, hi_b) = _parameter_bounds(dom, system.spec), _parameter_bounds(nxt, system.spec)
        for i, j in pairs:
            if lo_a[i] == hi_a[i] == lo_b[j] == hi_b[j]:
                out.setdefault(nxt.index, set()).add(j)
    return out


# Peak memory of `hybridc check` per NLP variable (with its constraints, Jacobian and names), measured on RABBIT:
# 134 MB at 274 variables, 356 MB at 216,058 (2,001 cardinal nodes)
BYTES_PER_VARIABLE = 1100
# Peak memory of a whole build per NLP variable (IPOPT's KKT system and MUMPS's factors come on top of the layout),
# measured on RABBIT with three iterations and the verification: 266 MB at 21,658 variables, 689 MB at 108,058
BUILD_BYTES_PER_VARIABLE = 6000
MEMORY_FRACTION = 0.5


def max_variables(max_memory: int | None = None) -> int:
    """The largest NLP built before refusing: `max_memory` bytes (`--max-memory`), else a fraction of the
    machine's memory, at the measured cost of a build per variable."""
    if max_memory is None:
        max_memory = MEMORY_FRACTION * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    return int(max_memory / BUILD_BYTES_PER_VARIABLE)


def layout_memory(n_x: int) -> float:
    """The estimated peak memory in bytes of laying out an NLP of n_x variables."""
    return float(n_x * BYTES_PER_VARIABLE)


def build_memory(n_x: int) -> float:
    """The estimated peak memory in bytes of building (laying out, solving, verifying) an NLP of n_x variables."""
    return float(n_x * BUILD_BYTES_PER_VARIABLE)


def _bytes(n: float) -> str:
    unit, scale = next((u, f) for u, f in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3), ("B", 1.0)) if n >= f or f == 1.0)
    return f"{n / scale:.3g} {unit}"


def check_size(spec, n: int, max_memory: int | None = None) -> None:
    """Refuse, before anything is allocated per node, a spec whose NLP would not be built in memory: its node
    variables (q, dq, ddq and the torques of each node, a lower bound of the layout's) are counted from the
    domains' node counts, so `cardinal_nodes: 2000000` fails at once instead of exhausting the machine."""
    limit = max_variables(max_memory)
    sizes = sorted(((2 * d.cardinal_nodes - 1, 3 * n + len(d.actuated), name, d)
                    for name, d in spec.domains.items()), key=lambda s: -s[0] * s[1])
    total = sum(nodes * per_node for nodes, per_node, _, _ in sizes)
    if total <= limit:
        return
    parts = ", ".join(f"'{name}': {nodes:,} nodes of {per_node} variables" for nodes, per_node, name, _ in sizes)
    budget = (f"{MEMORY_FRACTION:.0%} of this machine's memory" if max_memory is None
              else f"--max-memory {_bytes(max_memory)}")
    raise SpecError(sizes[0][3].loc, f"the NLP would have at least {total:,} variables ({parts}), more than the "
                                     f"{limit:,} that fit in {budget}",
                    "use fewer cardinal_nodes" + (", or a larger --max-memory" if max_memory is not None else ""))


def build_problem(system, kernels: dict) -> Problem:
    """`kernels` maps kernel name -> KernelInfo (or DerivedKernel) of the kernels symbolic.build made for
    `system`'s structure; the values come from `system`."""
    spec = system.spec
    mb = system.model
    n = mb.n
    coords = mb.coordinates
    bld = _Builder()
    node_slices, domain_slices = {}, {}
    # translation invariance: the cycle starts at 0 along the free coordinates, but for the height, which the
    # contacts on the ground give (on a slope the base climbs, and BasePosZ is free with BasePosX)
    free_x = {i for e in system.edges for i in e.free if coords[i] != "BasePosZ"}
    copies = spec.parameter_copies

    q_lo, q_hi = _bound_vector(coords, spec.bounds.coordinates,
                               default=[(j.lower, j.upper) for j in mb.joints])
    dq_lo, dq_hi = _bound_vector(coords, spec.bounds.velocities)
    inherited = _inherited_parameters(system)
    for dom in system.domains:
        act = [coords[i] for i in dom.actuated]
        u_lo, u_hi = _bound_vector(act, spec.bounds.torque)
        p_lo, p_hi = _parameter_bounds(dom, spec)
        for k in inherited.get(dom.index, ()):
            p_lo[k], p_hi[k] = -INF, INF
        # a parameter fixed by its bounds is fixed at the first node only: the ties (eqs. 44-45) carry the
        # value to the other copies, and fixing those too would make every tie row redundant
        p_lo_rest = [lo if lo != hi else -INF for lo, hi in zip(p_lo, p_hi)]
        p_hi_rest = [hi if lo != hi else INF for lo, hi in zip(p_lo, p_hi)]
        for i in range(dom.nodes):
            tag = f"{dom.name}[{i}]"
            ql, qh = list(q_lo), list(q_hi)
            if dom.index == 0 and i == 0:
                for k in free_x:
                    ql[k] = qh[k] = 0.0
            node_slices[(dom.index, i)] = s = {
                "q": bld.add([f"{tag}.q[{c}]" for c in coords], ql, qh),
                "dq": bld.add([f"{tag}.dq[{c}]" for c in coords], dq_lo, dq_hi),
                "ddq": bld.add([f"{tag}.ddq[{c}]" for c in coords], [-INF] * n, [INF] * n),
                "u": bld.add([f"{tag}.u[{a}]" for a in act], u_lo, u_hi),
                "lambda": bld.add([f"{tag}.{x}" for x in dom.lambda_names], [-INF] * dom.n_eta, [INF] * dom.n_eta),
            }
            if copies or i == 0:
                s["P"] = bld.add([f"{tag}.{x}" for x in dom.param_names], p_lo if i == 0 else p_lo_rest,
                                 p_hi if i == 0 else p_hi_rest)
            else:  # one block per domain: every node refers to the first node's
                s["P"] = node_slices[(dom.index, 0)]["P"]
        n_bar = len(dom.eta_bar_names)  # the contacts' normal rows are held on the ground, not by an η̄
        eta = bld.add([f"{dom.name}.eta_bar[{e}]" for e in dom.eta_bar_names], [-INF] * n_bar, [INF] * n_bar)
        edge = system.edge_from(dom.index)
        target = system.domains[edge.target]
        imp = None
        if edge.impact:
            imp = bld.add([f"{edge.name}.impulse[{e}]" for e in target.eta_names], [-INF] * target.n_eta,
                          [INF] * target.n_eta)
        domain_slices[dom.index] = {"eta_bar": eta, "impulse": imp}

    uses = {name: KernelUse(k if isinstance(k, KernelInfo) else KernelInfo.of(k)) for name, k in kernels.items()}
    g_lb, g_ub, g_names = [], [], []

    def place(kname, blocks: dict, label, params=(), lower=None, upper=None):
        """An instance of kernel `kname` with its input blocks bound by name: {block: slice, index or indices};
        `lower`/`upper` replace the kernel's bounds (and must, where it leaves them to the layout)."""
        use = uses[kname]
        k = use.info
        idx = _bind(k, blocks)
        row = -1
        if not k.objective:
            row = len(g_lb)
            lo, hi = k.lower if lower is None else lower, k.upper if upper is None else upper
            assert len(lo) == len(hi) == k.n_out, kname
            assert not np.isnan(lo).any() and not np.isnan(hi).any(), f"{kname}: a runtime bound not supplied"
            g_lb.extend(lo)
            g_ub.extend(hi)
            g_names.extend(f"{kname}:{label}:{o}" for o in k.output_names)
        assert len(set(idx.tolist())) == len(idx), f"{kname} uses a variable twice"
        assert len(params) == k.n_params, kname
        use.instances.append(Instance(idx, np.array(params, dtype=float), row, label))

    last_dom = system.domains[-1]
    for dom in system.domains:
        N = dom.intervals
        d = dom.index
        edge = system.edge_from(d)
        path = {}
        for constraint, nodes in dom.constraints:
            for i in nodes:
                path.setdefault(i, []).append(constraint)
        for i in range(dom.nodes):
            s = node_slices[(d, i)]
            label = f"{dom.name}[{i}]"
            T = s["P"].start + dom.param_index("T")
            if i == 0:
                place(f"initial_{dom.name}", {**_pick(s, "q", "dq", "P"), "eta_bar": domain_slices[d]["eta_bar"]},
                      label)
            place(f"dynamics_{dom.name}", _pick(s, "q", "dq", "ddq", "u", "lambda", "P"), label)
            place(f"admissibility_{dom.name}", _pick(s, "q", "dq", "lambda"), label,
                  lower=_admissibility_lower(uses[f"admissibility_{dom.name}"].info, dom, edge, i))
            for constraint in path.get(i, []):
                keep = constraint.bounded
                lower, upper = path_limits(system, constraint, edge, i == N)
                place(_path_kernel_name(dom, constraint),
                      _pick(s, "q", "dq") if constraint.type == "point_velocity" else _pick(s, "q"), label,
                      lower=[lower[k] for k in keep], upper=[upper[k] for k in keep])
            if i % 2 == 1:
                a, b = node_slices[(d, i - 1)], node_slices[(d, i + 1)]
                ins = {f"{blk}_{tag}": node[blk] for tag, node in (("a", a), ("m", s), ("b", b))
                       for blk in ("q", "dq", "ddq")}
                place("collocation", {**ins, "T": T}, label, params=[2.0 / N])
            if i > 0 and copies:
                place(f"tie{len(dom.param_names)}", {"a": node_slices[(d, i - 1)]["P"], "b": s["P"]}, label)
            for cost in system.costs:
                if not dom.actuated:
                    continue
                w = [cost.weight * simpson_weight(i, N)]
                if cost.type == "torque_squared":
                    place(f"cost_torque_{dom.name}", {"u": s["u"], "T": T}, label, params=w)
                elif cost.type == "cost_of_transport":
                    d_index = s["P"].start + dom.param_index("distance")
                    place(f"cost_transport_{dom.name}", {"u": s["u"], "dq": [s["dq"].start + j for j in dom.actuated],
                                                         "T": T, "d": d_index}, label, params=w + [cost.smoothing])
            if i == N:
                place(f"terminal_{dom.name}", _pick(s, "q", "dq", "lambda", "P"), label,
                      lower=_terminal_lower(uses[f"terminal_{dom.name}"].info, edge))
        # reset into the next domain
        last = node_slices[(d, N)]
        first = node_slices[(edge.target, 0)]
        ins = {"q_minus": last["q"], "dq_minus": last["dq"], "q_plus": first["q"], "dq_plus": first["dq"]}
        if edge.impact:
            ins["impulse"] = domain_slices[d]["impulse"]
        place(f"reset_{edge.name}", ins, edge.name)

    # values shared across domains (eqs. 39-40), between the last node of v and the first of v+
    for dom, nxt, pairs, etas in cross_domain_ties(system):
        pa, pb = node_slices[(dom.index, dom.intervals)]["P"].start, node_slices[(nxt.index, 0)]["P"].start
        ea, eb = domain_slices[dom.index]["eta_bar"].start, domain_slices[nxt.index]["eta_bar"].start
        a = [pa + i for i, _ in pairs] + [ea + i for i, _ in etas]
        b = [pb + j for _, j in pairs] + [eb + j for _, j in etas]
        place(f"tie{len(a)}", {"a": a, "b": b}, f"{dom.name}->{nxt.name}")

    cot = system.cot
    if cot is not None:
        x0 = node_slices[(0, 0)]["q"].start + cot.distance
        x1 = node_slices[(last_dom.index, last_dom.intervals)]["q"].start + cot.distance
        place("distance", {"x_start": x0, "x_end": x1,
                           "d": node_slices[(0, 0)]["P"].start + system.domains[0].param_index("distance")}, "cycle")

    cycle = {"q_start": node_slices[(0, 0)]["q"], "q_end": node_slices[(last_dom.index, last_dom.intervals)]["q"]}
    for c in spec.constraints:
        if isinstance(c, AverageVelocity):
            place(f"average_velocity_{c.point}_{c.axis}", {
                **cycle, "T": [node_slices[(dm.index, 0)]["P"].start for dm in system.domains]}, "cycle",
                params=[c.value])
        elif isinstance(c, StepLength):
            place(f"step_length_{c.point}_{c.axis}", cycle, "cycle", lower=[c.value], upper=[c.value])

    ordered = [uses[k] for k in sorted(uses)]
    params, offset = [], 0
    for use in ordered:
        use.p_offset = offset
        for inst in use.instances:
            params += list(inst.params)
        offset = len(params)
    prob = Problem(
        n_x=len(bld.names), x_names=bld.names, x_lb=np.array(bld.lb), x_ub=np.array(bld.ub),
        g_lb=np.array(g_lb, dtype=float), g_ub=np.array(g_ub, dtype=float), g_names=g_names,
        kernels=ordered, node_slices=node_slices, domain_slices=domain_slices,
        params=np.array(params, dtype=float))
    _global_sparsity(prob)
    return prob


def _pick(node: dict, *blocks) -> dict:
    return {b: node[b] for b in blocks}


def _bind(kernel, blocks: dict) -> np.ndarray:
    """Global indices of a kernel's inputs from its blocks given by name ({block: slice, index or indices}),
    concatenated in the kernel's own block order: every block it takes, with its size, and no other."""
    names = [b for b, _ in kernel.inputs]
    missing, extra = [b for b in names if b not in blocks], [b for b in blocks if b not in names]
    if missing:
        raise ValueError(f"kernel {kernel.name} takes blocks {names}: {missing} not given")
    if extra:
        raise ValueError(f"kernel {kernel.name} takes blocks {names}, not {extra}")
    out = []
    for b, size in kernel.inputs:
        v = blocks[b]
        idx = list(range(v.start, v.stop)) if isinstance(v, slice) else [v] if np.ndim(v) == 0 else list(v)
        if len(idx) != size:
            raise ValueError(f"kernel {kernel.name}: block {b} has {size} inputs, given {len(idx)} variables")
        out += idx
    return np.array(out, dtype=np.int64)


def _path_kernel_name(dom, constraint) -> str:
    if constraint.type == "orientation":
        return f"orientation_{constraint.target}"
    if constraint.type == "point_velocity":
        return f"point_velocity_{constraint.target}"
    if constraint.type == "point_position":
        return point_position_kernel_name(constraint)
    return f"output_{dom.name}_{constraint.target}"


def simpson_weight(i: int, N: int) -> float:
    """Simpson quadrature weight of node i as a fraction of T (h = 2T/N per Simpson interval)."""
    h = 2.0 / N
    if i == 0 or i == N:
        return h / 6.0
    return 4.0 * h / 6.0 if i % 2 == 1 else 2.0 * h / 6.0


def _global_sparsity(prob: Problem) -> None:
    """Global CSC structures of the constraint Jacobian and the upper-triangular Lagrangian Hessian, and the
    position of every kernel instance's non-zeros in them (`jac_map`, `hess_map` on each instance)."""
    jr, jc, hr, hc = [], [], [], []
    for use in prob.kernels:
        k = use.info
        krow = np.array([r for r, _ in k.jac], dtype=np.int64)
        kcol = np.array([j for _, j in k.jac], dtype=np.int64)
        hi = np.array([i for i, _ in k.hess], dtype=np.int64)
        hj = np.array([j for _, j in k.hess], dtype=np.int64)
        for inst in use.instances:
            if inst.row >= 0:
                jr.append(inst.row + krow)
                jc.append(inst.inputs[kcol])
            a, b = inst.inputs[hi], inst.inputs[hj]
            hr.append(np.minimum(a, b))
            hc.append(np.maximum(a, b))
    jr = np.concatenate(jr) if jr else np.zeros(0, np.int64)
    jc = np.concatenate(jc) if jc else np.zeros(0, np.int64)
    # CSC order: by column, then row
    order = np.lexsort((jr, jc))
    key = jc * (prob.n_g + 1) + jr
    assert len(np.unique(key)) == len(key), "duplicate Jacobian entries"
    prob.jac_rows, prob.jac_cols = jr[order], jc[order]
    pos = np.empty(len(order), dtype=np.int64)
    pos[order] = np.arange(len(order))
    hr = np.concatenate(hr) if hr else np.zeros(0, np.int64)
    hc = np.concatenate(hc) if hc else np.zeros(0, np.int64)
    hkey = hc * prob.n_x + hr
    ukeys, hpos = np.unique(hkey, return_inverse=True)  # sorted by column then row = CSC order
    prob.hess_cols, prob.hess_rows = ukeys // prob.n_x, ukeys % prob.n_x
    jo = ho = 0
    for use in prob.kernels:
        nj, nh = len(use.info.jac), len(use.info.hess)
        for inst in use.instances:
            if inst.row >= 0:
                inst.jac_map = pos[jo:jo + nj]
                jo += nj
            else:
                inst.jac_map = None
            inst.hess_map = hpos[ho:ho + nh]
            ho += nh
