"""Checks of a resolved hybrid system that need the model's kinematics, after `build_hybrid_system` (which checks
eq. (16), Def. 3 and the phase groups itself).

`check_system(system)`: angle bounds that look like degrees, a relabelling that is not a mirror symmetry of the
robot, a point that strikes the ground but is no contact of the domain it lands in, and a phase variable that its
domain's contacts and holonomic constraints hold constant. Each raises a one-line `SpecError` at the Loc of the
offending entry.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError
from ..model.mirror import mirror_problem, robot_size
from ..model.numeric import PinocchioModel
from .numeric import central_jacobian, holonomic_jacobian, holonomic_values, in_row_space, linear_value
from .system import nominal_configuration, posed_configuration


def check_system(system) -> None:
    _check_angle_bounds(system.spec, system.model)
    _check_relabel_mirrors(system.spec, system.model)
    _check_landings(system)
    _check_phase_moves(system)
    for edge in system.edges:
        impulse_contacts(system, edge)  # `impulse: landing` needs a contact that lands


# How closely the point that strikes must land on a contact's link: the mirror check's 1 % of the robot's size
# (model/mirror.py) for the spec check. A free coordinate of the reset moves a ground row beyond rounding.
LANDING_TOL = 0.01
EXACT_TOL = 1e-9


@dataclass(frozen=True)
class Landing:
    """Where the point of an edge's height guard lands in the target domain: the target contact whose link it
    is on after the reset (index into target.contacts, or None), and whether it is that contact's own point."""

    contact: int | None
    own_point: bool = False


def landing(system, edge) -> Landing | None:
    """The Landing of an edge whose guard is a point's height (None for other guards, and with a fixed base). The
    point that strikes, P at q-, is on the target contact C's link after the reset when its position, mirrored
    (y -> -y) if the edge relabels, has constant coordinates l in that link's frame at q+ = R q-; compared at the
    nominal configuration with the posture and at a perturbed one. It is C's own point when l is C's offset."""
    if edge.guard_point is None or edge.guard_axis != 2 or system.model.base == "fixed":
        return None  # a fixed base holds the robot to the world: nothing stands on the ground
    mb = system.model
    num = PinocchioModel(mb, system.gravity)
    target = system.domains[edge.target]
    R = edge.relabel
    mirror = np.diag([1.0, -1.0, 1.0]) if not np.array_equal(R, np.eye(mb.n)) else np.eye(3)
    configurations = _configurations(system)
    size = max(1e-3, robot_size(mb))
    point = edge.guard_point
    best = None
    for k, c in enumerate(target.contacts):
        local = []
        for q in configurations:
            p = mirror @ num.point(q, point.link, point.offset)
            qp = R @ q
            rot, origin = num.link_rotation(qp, c.point.link), num.point(qp, c.point.link, (0.0, 0.0, 0.0))
            local.append(rot.T @ (p - origin))
        spread = float(np.linalg.norm(local[0] - local[1]))
        if spread > LANDING_TOL * size:
            continue
        own = float(np.linalg.norm(local[0] - np.asarray(c.point.offset))) <= LANDING_TOL * size
        if own or c.type in ("line", "planar"):  # a point of a toe line, or of a flat foot's sole, is held too
            found = Landing(k, own)
            if best is None or (found.own_point and not best.own_point):
                best = found
    return best or Landing(None)


def path_limits(system, constraint, edge, last: bool) -> tuple:
    """(lower, upper) of a path constraint at a node. At the last node, a velocity limit on the guard's own point
    along the ground's normal that the guard's crossing rate already implies (e.g. eq. 51's v_z <= 0 next to a
    falling guard's rate >= min_speed >= 0) is dropped: the two rows are the same function, and at a soft
    touchdown both would be active and the active constraints dependent."""
    lower, upper = list(constraint.lower), list(constraint.upper)
    if (last and constraint.type == "point_velocity" and edge.guard_point is not None and edge.guard_axis == 2
            and not system.ground.slope and constraint.target == edge.guard_point.name):
        rate = float(edge.guard_min_speed)  # direction * v_z >= rate
        if edge.guard_direction < 0 and upper[2] >= -rate:
            upper[2] = math.inf
        elif edge.guard_direction > 0 and lower[2] <= rate:
            lower[2] = -math.inf
    return lower, upper


def impulse_contacts(system, edge) -> list:
    """Indices of the target's contacts whose impulse at a plastic impact is kept compressive and in its friction
    pyramid: every contact (`impulse: admissible`), the one that the guard's point lands on (`landing`: the
    contacts that stay on the ground keep whatever impulse the impact gives them), or none (`free`)."""
    target = system.domains[edge.target]
    if not edge.impact or edge.impulse == "free":
        return []
    if edge.impulse == "admissible":
        return list(range(len(target.contacts)))
    land = landing(system, edge)
    if land is None or land.contact is None:
        why = ("its guard is not a point's height" if land is None
               else f"its guard's point lands on no contact of domain '{target.name}'")
        reset = next(e.reset for e in system.spec.edges if e.name == edge.name)
        raise SpecError(reset.loc, f"edge '{edge.name}': 'impulse: landing' keeps the impulse of the contact "
                                   f"that lands admissible, but {why}",
                        hint="use 'impulse: admissible' or 'impulse: free'")
    return [land.contact]


def _configurations(system) -> list:
    """The configurations the kinematic checks compare at: the nominal one with the posture, and a perturbed one
    (a coincidence of one configuration is not a property of the model)."""
    q1 = posed_configuration(system.model, system.spec)
    return [q1, q1 + 0.05 * np.sin(1.0 + np.arange(system.model.n))]


def _check_landings(system) -> None:
    """A guard on a point's height ends the source domain when that point meets the ground: after the reset the
    point must stand on the ground in the target, as one of its contacts (its own point, or on the link of a line
    or flat contact), directly or through the relabelling. An empty relabelling on the impact edge of a
    one-domain cycle lands the swing foot as itself while the stance contact stays on the other foot: the gait
    would walk with its stance foot below the ground."""
    for edge in system.edges:
        found = landing(system, edge)
        if found is None or found.contact is not None:
            continue
        target = system.domains[edge.target]
        spec_edge = next(e for e in system.spec.edges if e.name == edge.name)
        point = edge.guard_point.name
        contacts = ", ".join(f"'{c.name}' at point '{c.point.name}'" for c in target.contacts)
        what = f"its contacts are {contacts}" if len(target.contacts) > 1 else \
            f"its contact is {contacts}" if contacts else "it has no contacts"
        relabelled = not np.array_equal(edge.relabel, np.eye(system.model.n))
        hint = (f"swap the legs in reset.relabel.swap (the left and right joints) so that '{point}' lands as the "
                "stance contact's point" if not relabelled and edge.source == edge.target else
                f"make '{point}' a contact of domain '{target.name}', or relabel so that it becomes one")
        raise SpecError(spec_edge.loc, f"the point that strikes the ground, '{point}' (the "
                                       f"guard's), is no contact of domain '{target.name}' after the reset"
                                       f"{' and its relabelling' if relabelled else ''}: {what}", hint)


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


def landed_rows(system, dom, exact: bool = False) -> set:
    """Indices into η of `dom`'s ground rows whose initial condition η(q0) = 0 the cycle's guards give already:
    imposed again, each would be a (nearly) dependent row of the constraint Jacobian. `exact=True`: only those
    that the entering edge's height guard gives alone, through q+ = R q- (the point that struck lands as the
    contact's own point); the verification checks them apart, and the rest with the holonomic drift. See
    `_grounded`."""
    cache = system.__dict__.setdefault("_grounded", {})
    if "rows" not in cache:
        cache["rows"] = _grounded(system)
    return set(cache["rows"][dom.index][1 if exact else 0])


def _grounded(system) -> list:
    """Per domain (landed, exact): the ground rows at its first node known to be 0 from the height guards.

    A height guard H(q-) = 0 is an imposed row at the source's last node: the point that struck is on the ground.
    Such knowledge, a function f(q) known to be 0, crosses an edge through q+ = R q- (not when a coordinate the
    reset leaves free moves it: BasePosX on a slope) and lasts through a domain while the domain's holonomic
    constraints hold f constant (∂f/∂q in the span of their gradients: a toe on a foot that stays flat), up to
    the collocation drift. A ground row whose gradient lies in the span of what is known at the domain's start
    is left out: a heel that is down and the toe that strikes give the flat foot's height; that toe, carried
    through the flat-footed domains, gives the stance toe's height when the heel lifts. Only guards seed the
    knowledge, never a ground row imposed somewhere else, so a dropped row never rests on itself. Decided at two
    configurations (`_configurations`), twice around the cycle so that what the last domains know reaches the
    first."""
    n_dom = len(system.domains)
    result = [(set(), set()) for _ in range(n_dom)]
    if system.model.base == "fixed":
        return result
    num = PinocchioModel(system.model, system.gravity)
    configurations = _configurations(system)
    at = range(len(configurations))

    def across(edge, f):
        """(f as a function of q+, its gradients at the configurations) for f known at q-; None if a coordinate
        the reset leaves free moves it."""
        R_inv = np.linalg.inv(edge.relabel)
        g = lambda q: f(R_inv @ q)  # noqa: E731
        grads = [central_jacobian(lambda x: [g(x)], q)[0] for q in configurations]
        if edge.free and any(np.abs(d[edge.free]).max() > EXACT_TOL * max(1.0, np.abs(d).max()) for d in grads):
            return None
        return g, grads

    def guard(edge):
        """What the edge's height guard puts on the ground, known at its target's start (None: nothing)."""
        point = edge.guard_point if edge.guard_axis == 2 else None
        if point is None:
            return None
        return across(edge, lambda q: system.ground.height_of(num.point(q, point.link, point.offset)))

    def spans(known, grad, c) -> bool:
        return bool(known) and in_row_space(np.array([k[1][c] for k in known]), grad)[0]

    held = [[holonomic_jacobian(num, dom, q) for q in configurations] if dom.n_eta else None
            for dom in system.domains]
    known_at_start = [[] for _ in range(n_dom)]
    order = [0]
    while len(order) < n_dom:
        order.append(system.edge_from(order[-1]).target)
    for _ in range(2):
        for k in order:
            edge = system.edge_from(k)
            ends = [across(edge, f) for f, grads in known_at_start[k]  # held constant to the domain's end
                    if held[k] is not None and all(in_row_space(held[k][c], grads[c])[0] for c in at)]
            ends.append(guard(edge))
            nxt = known_at_start[edge.target] = []
            for e in ends:  # unless the span of what is known has it already
                if e is not None and not all(spans(nxt, e[1][c], c) for c in at):
                    nxt.append(e)
    for k, dom in enumerate(system.domains):
        entering = guard(next(e for e in system.edges if e.target == k))
        exact = [entering] if entering is not None else []
        for r in dom.ground_rows:
            if all(spans(known_at_start[k], held[k][c][r], c) for c in at):
                result[k][0].add(r)
            if all(spans(exact, held[k][c][r], c) for c in at):
                result[k][1].add(r)
    return result
