"""Symbolic stage: every kernel the NLP of a hybrid system needs, with its exact derivatives."""
from __future__ import annotations

from . import kernels as K
from .derivatives import derive


def build_kernels(system) -> dict:
    """name -> Kernel, in a deterministic order."""
    spec = system.spec
    out = {"collocation": K.collocation_kernel(system.model.n)}
    weights = {c.type: c.weight for c in spec.cost}
    for dom in system.domains:
        ds = K.domain_symbols(system, dom)
        edge = system.edge_from(dom.index)
        size = len(K.parameter_block(dom, ds, None))
        for k in (K.dynamics_kernel(system, dom, ds), K.admissibility_kernel(system, dom, ds),
                  K.initial_kernel(system, dom, ds), K.terminal_kernel(system, dom, ds, edge),
                  K.tie_kernel(dom, size), K.reset_kernel(system, edge, system.domains[edge.target])):
            out[k.name] = k
        if "torque_squared" in weights and dom.actuated:
            k = K.torque_cost_kernel(dom, weights["torque_squared"])
            out[k.name] = k
    for c in spec.constraints:
        k = K.average_velocity_kernel(system, c, len(system.domains))
        out[k.name] = k
    return out


def derive_kernels(kernels: dict, hessian: bool = True) -> dict:
    return {name: derive(k, hessian) for name, k in kernels.items()}
