"""Checks of a resolved hybrid system that need the model's kinematics, after `build_hybrid_system` (which checks
eq. (16), Def. 3 and the phase groups itself).

`check_system(system)`: angle bounds that look like degrees, a relabelling that is not a mirror symmetry of the
robot, and a phase variable that its domain's contacts and holonomic constraints hold constant. Each raises a
one-line `SpecError` at the Loc of the offending entry.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SpecError
from ..model.mirror import mirror_problem
from ..model.numeric import PinocchioModel
from .numeric import central_jacobian, holonomic_values, in_row_space, linear_value
from .system import nominal_configuration


def check_system(system) -> None:
    _check_angle_bounds(system.spec, system.model)
    _check_relabel_mirrors(system.spec, system.model)
    _check_phase_moves(system)


def _check_relabel_mirrors(spec, mb) -> None:
    """A relabelling that swaps or negates coordinates claims that the robot is its own mirror image (eq. 15 maps
    the post-impact state into the same domain): the model must agree, or the gait it finds is not one of the
    robot's."""
    for e in spec.edges:
        r = e.reset.relabel
        if r.swap or r.negate:
            problem = mirror_problem(mb, r.swap, r.negate)
            if problem is not None:
                raise SpecError(r.loc, f"the relabelling is not a mirror symmetry of the robot: {problem}")


def _check_angle_bounds(spec, mb) -> None:
    """A bound on an angle beyond ±2π is almost always written in degrees."""
    for name, bound in spec.bounds.coordinates.items():
        if name == "all":
            continue
        joint = mb.joints[mb.index(name)]
        if joint.kind != "revolute" or joint.continuous:
            continue
        for value in (bound.lower, bound.upper):
            if math.isfinite(value) and abs(value) > 2 * math.pi:
                raise SpecError(bound.loc, f"bound [{bound.lower:g}, {bound.upper:g}] on the angle '{name}' goes "
                                           f"beyond ±2π", f"angles are in radians: {value:g} deg is "
                                                          f"{math.radians(value):.4g}")


def _check_phase_moves(system) -> None:
    """θ(q) must be able to change while the domain's contacts and holonomic constraints hold: if ∂θ/∂q is a
    combination of the rows of J_η, then θ̇ = 0 on the whole domain, τ = (θ - θ+)/(θ- - θ+) is 0/0 and the
    outputs have no phase to follow. Checked at the nominal configuration and at a perturbed one (a
    coincidence of one configuration is not an error); for a shared phase variable, in every domain it spans."""
    mb = system.model
    num = PinocchioModel(mb, system.gravity)
    q_nom = nominal_configuration(mb, system.spec)
    configurations = [q_nom, q_nom + 0.05 * np.sin(1.0 + np.arange(mb.n))]

    def held_by(dom):
        """The constraints that hold θ constant in `dom` at every configuration tried ([] if θ does not depend
        on q at all), or None if θ can change."""
        owners = set()
        for q in configurations:
            grad = central_jacobian(lambda x: linear_value(num, dom.phase, x), q)[0]
            if np.linalg.norm(grad) < 1e-9:
                continue  # θ is constant here
            if dom.n_eta == 0:
                return None
            jac = central_jacobian(lambda x: holonomic_values(num, dom, x)[0], q)
            held, y = in_row_space(jac, grad)
            if not held:
                return None
            names = holonomic_values(num, dom, q)[1]
            owners.update(names[i] for i in np.flatnonzero(np.abs(y) > 1e-8 * np.abs(y).max()))
        return sorted(owners)

    groups = {}
    for dom in system.domains:
        groups.setdefault(dom.phase_group, []).append(dom)
    for doms in groups.values():
        held = [held_by(dom) for dom in doms]
        if any(h is None for h in held):
            continue
        dom = doms[0]
        d = system.spec.domains[dom.name]
        pv = d.phase_variable
        where = f"domain '{dom.name}'" if len(doms) == 1 else \
            f"domains {', '.join(repr(x.name) for x in doms)}"
        owners = sorted({o for h in held for o in h})
        if owners:
            why = f"{' and '.join(owners)} {'holds' if len(owners) == 1 else 'hold'} it constant"
        else:
            why = "it does not depend on q (the points it uses do not move)"
        raise SpecError(pv.loc, f"the phase variable cannot change in {where}: {why}, so θ̇ = 0 and τ(q) is "
                                "undefined", "build θ(q) from coordinates the domain moves, e.g. the stance leg's angle")
