"""Symbolic stage: every kernel the NLP of a hybrid system needs, with its exact derivatives."""
from __future__ import annotations

from ..spec.types import AverageVelocity, StepLength
from . import kernels as K
from .derivatives import derive


def cross_domain_ties(system) -> list:
    """(v, v+, [(P index in v, P index in v+)], [(η̄ index in v, η̄ index in v+)]) for every edge but the last
    (eqs. 39–40): shared outputs' α, the shared desired velocity, a shared phase variable's θ±, the distance d
    of the cost of transport, and holonomic constants of contacts present in both domains."""
    out = []
    doms = system.domains
    for dom in doms[:-1]:
        nxt = system.next_domain(dom.index)
        pairs = []
        shared = {o.name for o in dom.outputs} & {o.name for o in nxt.outputs}
        for o in dom.outputs:
            if o.name in shared and dom.bezier_order == nxt.bezier_order:
                pairs += list(zip(dom.alpha_indices(o.name), nxt.alpha_indices(o.name)))
        if dom.velocity_output and nxt.velocity_output and dom.velocity_output.name == nxt.velocity_output.name:
            name = f"desired_velocity[{dom.velocity_output.name}]"
            pairs.append((dom.param_index(name), nxt.param_index(name)))
        if dom.phase_group == nxt.phase_group:
            pairs += [(dom.param_index(x), nxt.param_index(x)) for x in ("theta_plus", "theta_minus")]
        if dom.cot:
            pairs.append((dom.param_index("distance"), nxt.param_index("distance")))
        etas = [(i, nxt.eta_bar_names.index(e)) for i, e in enumerate(dom.eta_bar_names)
                if e in nxt.eta_bar_names and K.same_constraint(dom, nxt, e)]
        if pairs or etas:
            out.append((dom, nxt, pairs, etas))
    return out


def build_kernels(system) -> dict:
    """name -> Kernel, in a deterministic order."""
    spec = system.spec
    out = {"collocation": K.collocation_kernel(system.model.coordinates)}

    def add(k):
        out.setdefault(k.name, k)

    ties = cross_domain_ties(system)
    per_node = {len(dom.param_names) for dom in system.domains} if spec.parameter_copies else set()
    shared = {len(pairs) + len(etas) for _, _, pairs, etas in ties}

    def tie(size):  # one kernel per size, which may serve both kinds of tie
        return K.tie_kernel(size, [f for f, sizes in (("parameter_ties", per_node), ("cross_domain_ties", shared))
                                   if size in sizes])

    for dom in system.domains:
        ds = K.domain_symbols(system, dom)
        edge = system.edge_from(dom.index)
        for k in (K.dynamics_kernel(system, dom, ds), K.admissibility_kernel(system, dom, ds),
                  K.initial_kernel(system, dom, ds), K.terminal_kernel(system, dom, ds, edge),
                  K.reset_kernel(system, edge, system.domains[edge.target])):
            add(k)
        if spec.parameter_copies:  # the ties of eqs. 44-45
            add(tie(len(dom.param_names)))
        for cost in system.costs:
            if cost.type == "torque_squared" and dom.actuated:
                add(K.torque_cost_kernel(system, dom))
            elif cost.type == "cost_of_transport" and dom.actuated:
                add(K.cot_cost_kernel(system, dom, cost))
        for constraint, _ in dom.constraints:
            add(K.path_constraint_kernel(system, dom, ds, constraint))
    for _, _, pairs, etas in ties:
        add(tie(len(pairs) + len(etas)))
    if system.cot is not None:
        add(K.distance_kernel(system))
    for c in spec.constraints:
        if isinstance(c, AverageVelocity):
            add(K.average_velocity_kernel(system, c, len(system.domains)))
        elif isinstance(c, StepLength):
            add(K.step_length_kernel(system, c))
    return out


def derive_kernels(kernels: dict, hessian: bool = True) -> dict:
    return {name: derive(k, hessian) for name, k in kernels.items()}
