"""Checks on a loaded Spec that go beyond the schema.

`check_cycle(spec)`: the edges form one directed cycle over all domains (Def. 1 of Hereid et al. 2018).
`check_names(spec, coordinates, joints, links)`: every name the spec uses refers to something that exists in the
robot model (generalized coordinates, actuable joints, links) or in the spec itself (points, domains).
`check_contact_links(spec, held)`: no contact is on a link that the base holds to the world.

The checks that need the model's kinematics are in hybridc/hybrid/checks.py, those of the URDF file in
hybridc/model/urdf.py and those of the IPOPT options in hybridc/solve/options.py.

All raise a one-line `SpecError` at the Loc of the offending entry. Names read by the loader are `Name`s that
carry their own Loc; for names built by hand the Loc of the enclosing node is used.
"""
from __future__ import annotations

from hybridc.errors import SpecError, did_you_mean
from hybridc.spec.types import AverageVelocity, Spec, StepLength, loc_of


def _where(thing) -> str:
    return thing.loc.path if thing.loc is not None else "?"


# ----------------------------------------------------------------------------------------------------------------
# The directed cycle


def check_cycle(spec: Spec) -> None:
    """sor and tar are one-to-one and onto (each domain is the source of exactly one edge and the target of
    exactly one edge), and following the edges from the first domain visits every domain once."""
    domains = spec.domains
    for edge in spec.edges:
        for end in (edge.source, edge.target):
            if end not in domains:
                raise SpecError(loc_of(end, edge.loc), f"unknown domain '{end}'", did_you_mean(end, domains))
    for role in ("source", "target"):
        for name in domains:
            edges = [e for e in spec.edges if getattr(e, role) == name]
            if len(edges) > 1:
                listed = ", ".join(_where(e) for e in edges)
                raise SpecError(edges[1].loc, f"domain '{name}' is the {role} of {len(edges)} edges ({listed}); "
                                              "a directed cycle needs exactly one")
    for name, domain in domains.items():
        for role in ("source", "target"):
            if not any(getattr(e, role) == name for e in spec.edges):
                raise SpecError(domain.loc, f"domain '{name}' is the {role} of no edge; "
                                            "a directed cycle needs exactly one")
    # Now sor and tar are bijections: the edges are a permutation of the domains, a union of disjoint cycles.
    out_edge = {e.source: e for e in spec.edges}
    cycles, seen = [], set()
    for start in domains:  # file order
        if start in seen:
            continue
        cycle, name = [], start
        while name not in seen:
            seen.add(name)
            cycle.append(out_edge[name])
            name = out_edge[name].target
        cycles.append(cycle)
    if len(cycles) > 1:
        text = ", ".join(" -> ".join([c[0].source] + [e.target for e in c]) for c in cycles)
        raise SpecError(cycles[1][0].loc, f"the edges form {len(cycles)} disjoint cycles ({text}); "
                                          "a hybrid system needs a single directed cycle through all domains")


# ----------------------------------------------------------------------------------------------------------------
# Names


class _Names:
    """Known names of one kind; `check` raises `unknown <kind> 'x'; did you mean 'y'?` at the name's Loc."""

    def __init__(self, kind: str, names, extra=(), near=(), near_message: str = ""):
        self.kind = kind
        self.names = set(names)
        self.allowed = self.names | set(extra)
        self.near = set(near)  # names a user may confuse with these, answered with near_message
        self.near_message = near_message

    def check(self, name, parent_loc) -> None:
        if name in self.allowed:
            return
        loc = loc_of(name, parent_loc)
        if name in self.near:
            raise SpecError(loc, self.near_message.format(name=name))
        raise SpecError(loc, f"unknown {self.kind} '{name}'", did_you_mean(name, self.names))


PLANAR_COMPONENTS = ("x", "z", "pitch")


def _check_guard_contact(spec, edge) -> None:
    """A contact-force guard watches a contact of the edge's source domain, not one of another domain."""
    name, contacts = edge.guard.contact, [c.name for c in spec.domains[edge.source].contacts]
    if name in contacts:
        return
    where = loc_of(name, edge.guard.loc)
    listed = ", ".join(f"'{c}'" for c in contacts)
    hint = f"its contact{'s are' if len(contacts) > 1 else ' is'} {listed}" if contacts else \
        "it has no contacts: use a position guard ('point', 'axis')"
    owner = next((d for d, dom in spec.domains.items() if name in [c.name for c in dom.contacts]), None)
    if owner is not None:
        raise SpecError(where, f"contact '{name}' belongs to domain '{owner}'; a contact-force guard watches a "
                               f"contact of the edge's source domain '{edge.source}'", hint)
    raise SpecError(where, f"unknown contact '{name}' of domain '{edge.source}'", did_you_mean(name, contacts) or hint)


def _check_sole_edge(spec, source, guard) -> None:
    """An edge guard needs a sole: a planar contact with a `zmp` extent, and an edge the base can roll onto."""
    c = next(c for c in source.contacts if c.name == guard.contact)
    where = loc_of(guard.edge, guard.loc)
    if c.type != "planar":
        raise SpecError(where, f"guard edge '{guard.edge}' is an edge of a sole, but contact '{c.name}' is a "
                               f"{c.type} contact", "leave out 'edge' to guard the contact's whole normal force, "
                                                    "or make it a planar contact with a zmp extent")
    if c.zmp is None and (c.zmp_polygon or c.zmp_points):
        raise SpecError(where, f"guard edge '{guard.edge}' is an edge of a sole, but planar contact '{c.name}' has a "
                               "support polygon, whose edges have no names",
                        f"give it a zmp extent {{x, y}} at {c.loc.path}: the zmp bounds are the sole's edges")
    if c.zmp is None:
        raise SpecError(where, f"guard edge '{guard.edge}' is an edge of a sole, but planar contact '{c.name}' has "
                               f"no zmp extent", f"give it one at {c.loc.path}: the zmp bounds are the sole's edges")
    if guard.edge in ("left", "right") and spec.robot.base == "planar":
        raise SpecError(where, f"guard edge '{guard.edge}' is a side of the sole, and a planar base cannot roll "
                               "onto it", "use heel or toe")


def _no_repeats(names, parent_loc, what: str) -> None:
    """`what` is e.g. 'actuated' in: joint 'x' is already actuated at <path>."""
    first = {}
    for name in names:
        if name in first:
            where = loc_of(first[name], parent_loc)
            raise SpecError(loc_of(name, parent_loc), f"'{name}' is already {what} at {where.path}")
        first[name] = name


def _check_point_position(spec: Spec, point: _Names, c) -> None:
    """A point_position constraint names defined points, a reference other than the point itself, and on a
    planar base no y limit: y is not a direction of motion there, so the row would be constant."""
    point.check(c.target, c.loc)
    if c.relative_to is not None:
        point.check(c.relative_to, c.loc)
        if c.relative_to == c.target:
            raise SpecError(loc_of(c.relative_to, c.loc), f"point '{c.target}' relative to itself is always 0",
                            "name another point of robot.points, or leave out relative_to for world coordinates")
    if spec.robot.base == "planar" and 1 in c.bounded:
        raise SpecError(c.limits_loc or c.loc, f"a planar base moves in x and z only: y of point '{c.target}' is "
                                               "constant, so a limit on it bounds nothing the gait can change",
                        "limit x and z only")


def check_names(spec: Spec, coordinates, joints, links) -> None:
    """coordinates: generalized coordinate names (BasePosX ... and the joints); joints: actuable joints; links."""
    coordinate = _Names("coordinate", coordinates)
    coordinate_or_all = _Names("coordinate", coordinates, extra=("all",))
    not_actuable = "'{name}' is a coordinate but not an actuable joint"
    joint = _Names("joint", joints, near=coordinates, near_message=not_actuable)
    joint_or_all = _Names("joint", joints, extra=("all",), near=coordinates, near_message=not_actuable)
    link = _Names("link", links)
    point = _Names("point", spec.robot.points)
    domain = _Names("domain", spec.domains, extra=("all",))

    robot = spec.robot
    for p in robot.points.values():
        link.check(p.link, p.loc)
    for s in robot.springs:
        coordinate.check(s.joint, s.loc)
    _no_repeats([s.joint for s in robot.springs], robot.loc, "given a spring")
    for a in robot.added_masses:
        point.check(a.point, a.loc)

    axes = ("x", "y", "z")

    def check_linear(linear, parent_loc):
        """Keys of a `linear` map: a coordinate, or `point.x|y|z` (a point's world position)."""
        for key in linear:
            if "." in key and key.split(".", 1)[0] in spec.robot.points:
                name, axis = key.split(".", 1)
                if axis not in axes:
                    raise SpecError(loc_of(key, parent_loc), f"unknown axis '{axis}' of point '{name}'; "
                                                             "expected x, y or z")
                continue
            if "." in key:
                point.check(key.split(".", 1)[0], loc_of(key, parent_loc))
            coordinate.check(key, parent_loc)

    for pv in spec.phase_variables.values():
        check_linear(pv.linear, pv.loc)
    output_names = set()
    for d in spec.domains.values():
        for name in d.actuated:
            joint.check(name, d.loc)
        _no_repeats(d.actuated, d.loc, "actuated")
        for c in d.contacts:
            point.check(c.point, c.loc)
        for h in d.holonomic:
            if h.coordinate is not None:
                coordinate.check(h.coordinate, h.loc)
                continue
            point.check(h.point, h.loc)
            if spec.robot.base == "planar":
                outside = [c for c in h.hold if c not in PLANAR_COMPONENTS]
                if outside:
                    raise SpecError(loc_of(outside[0], h.loc),
                                    f"a planar base moves only in x, z and pitch; '{outside[0]}' of point "
                                    f"'{h.point}' is held by the plane already", "hold only x, z or pitch")
        _no_repeats([h.coordinate for h in d.holonomic if h.coordinate is not None], d.loc,
                    "held by a holonomic constraint")
        held = {}
        for h in d.holonomic:
            for component in h.hold:
                where = loc_of(component, h.loc)
                if (h.point, component) in held:
                    raise SpecError(where, f"'{component}' of point '{h.point}' is already held by a holonomic "
                                           f"constraint at {held[h.point, component].path}")
                held[h.point, component] = where
        for u in d.unilateral:
            point.check(u.point, u.loc)
        if d.phase_variable.name is None:
            check_linear(d.phase_variable.linear, d.phase_variable.loc)
        for o in d.outputs.position + ([d.outputs.velocity] if d.outputs.velocity else []):
            check_linear(o.linear, o.loc)
        output_names.update(o.name for o in d.outputs.position)  # the ones with Bézier coefficients

    for e in spec.edges:
        if e.guard.contact is not None:
            _check_guard_contact(spec, e)
            if e.guard.edge is not None:
                _check_sole_edge(spec, spec.domains[e.source], e.guard)
        else:
            point.check(e.guard.point, e.guard.loc)
        relabel = e.reset.relabel
        for a, b in relabel.swap:
            coordinate.check(a, relabel.loc)
            coordinate.check(b, relabel.loc)
            if a == b:
                raise SpecError(loc_of(b, relabel.loc), f"'{b}' is swapped with itself; a swap pair names two "
                                                        "different coordinates")
        _no_repeats([name for pair in relabel.swap for name in pair], relabel.loc, "swapped")
        for name in relabel.negate:
            coordinate.check(name, relabel.loc)
        _no_repeats(relabel.negate, relabel.loc, "negated")
        for name in e.reset.free:
            coordinate.check(name, e.reset.loc)
        _no_repeats(e.reset.free, e.reset.loc, "free")

    seen_costs = {}
    for c in spec.cost:
        if c.type in seen_costs:
            raise SpecError(c.loc, f"cost type '{c.type}' is given twice (first at {seen_costs[c.type].path}); "
                                   "give each type once, with its weight")
        seen_costs[c.type] = c.loc
        if c.distance is not None:
            coordinate.check(c.distance, c.loc)
    for c in spec.constraints:
        if isinstance(c, (AverageVelocity, StepLength)):
            point.check(c.point, c.loc)
            continue
        for name in c.domains:
            _Names("domain", spec.domains).check(name, c.loc)
        if c.type == "orientation":
            link.check(c.target, c.loc)
        elif c.type == "point_velocity":
            point.check(c.target, c.loc)
        elif c.type == "point_position":
            _check_point_position(spec, point, c)
        else:
            doms = c.domains or list(spec.domains)
            names = {o.name for dn in doms for o in spec.domains[dn].outputs.position}
            _Names("output", names).check(c.target, c.loc)

    bounds = spec.bounds
    for name, bound in bounds.torque.items():
        joint_or_all.check(name, bound.loc)
    for name, bound in bounds.duration.items():
        domain.check(name, bound.loc)
    for name, bound in bounds.coordinates.items():
        coordinate_or_all.check(name, bound.loc)
    for name, bound in bounds.velocities.items():
        coordinate_or_all.check(name, bound.loc)
    for name in spec.initial_guess.posture:
        coordinate.check(name, spec.initial_guess.loc)
    for name, bound in bounds.alpha.items():
        _Names("output", output_names).check(name, bound.loc)


def check_contact_links(spec: Spec, held: dict) -> None:
    """`held`: {link: mass in kg of the body it belongs to} of the links a fixed base holds to the world, the
    only links whose body may have no mass (model/urdf.py rejects a moving one). A contact on such a link holds
    a point that cannot move: its rows are zero, and without this check the domain is rejected for an output
    count of eq. (16) that names neither the contact nor the link."""
    for d in spec.domains.values():
        for c in d.contacts:
            link = spec.robot.points[c.point].link
            if link not in held:
                continue
            what = "has no mass and does not move" if held[link] <= 0 else "does not move"
            raise SpecError(loc_of(c.point, c.loc), f"contact '{c.name}' is on link '{link}' (point "
                                                    f"'{c.point}'), which {what}: the fixed base holds it to the "
                                                    "world, so the contact would hold nothing",
                            "put contacts on points of links that move, such as the feet")
