"""`load_spec(path) -> Spec`: read a hybridc spec (language version 1) into the dataclasses of types.py.

The YAML is composed (not constructed) so that every node keeps its line; a small walker then turns nodes into
values with typed getters (`get_float`, `get_int`, `get_str`, `get_enum`, `get_list`, `get_map`, `get_bound`)
and one function per dataclass. Every mistake in the spec becomes a one-line `SpecError` at
`file:line: key.path`. docs/spec.md documents the language key by key.
"""
from __future__ import annotations

import dataclasses

import math
import os
import re

import yaml
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

from hybridc.errors import SpecError, did_you_mean
from hybridc.fileio import file_problem
from hybridc.spec.checks import check_cycle
from hybridc.spec.paths import key_parts
from hybridc.spec.polygon import convex_hull, polygon_problem
from hybridc.spec.types import (
    HESSIAN_SHIFT, AddedMass, AverageVelocity, Bound, Bounds, Contact, CostTerm, Domain, Edge, Ground, Guard,
    Holonomic, InitialGuess, Loc, Name, Output, Outputs, PathConstraint, PhaseVariable, Point, Relabel, Reset,
    Robot, Solver, Spec, SpecPath, Spring, Stabilize, StepLength, Unilateral,
)

LANGUAGE_VERSION = 1
TOP = "(top level)"  # Loc.path of the document itself

_STR = "tag:yaml.org,2002:str"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_NULL = "tag:yaml.org,2002:null"
_MERGE = "tag:yaml.org,2002:merge"
_MAP = "tag:yaml.org,2002:map"

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

# Enumerations of language version 1.
BASES = ("fixed", "planar", "floating")
CONTACT_TYPES = ("point", "line", "planar")
FRICTION_MODELS = ("pyramid", "cone")
AXES = ("x", "y", "z")
GUARD_DIRECTIONS = ("falling", "rising")
HELD_COMPONENTS = ("x", "y", "z", "roll", "pitch", "yaw")
SOLE_EDGES = ("heel", "toe", "left", "right")
PHASE_DIRECTIONS = ("increasing", "decreasing")
IMPACTS = ("plastic", "none")
IMPULSES = ("admissible", "landing", "free")
COST_TYPES = ("torque_squared", "cost_of_transport")
CONSTRAINT_TYPES = ("average_velocity", "step_length", "orientation", "point_velocity", "point_position", "output")
# the components of a path constraint's min and max, by type ('output' has one, unnamed)
PATH_COMPONENTS = {"orientation": ("roll", "pitch", "yaw"), "point_velocity": AXES, "point_position": AXES}
NODE_SELECTIONS = ("all", "first", "middle", "last")
INITIAL_GUESS_TYPES = ("nominal", "random", "file")
HESSIANS = ("exact", "limited-memory")
LINEAR_SOLVERS = ("mumps", "spral")
DOMAIN_PARAMETERS = ("per_node", "per_domain")
# IPOPT options that have their own solver key; solver.options may not set them a second time.
_SOLVER_KEY_OF_OPTION = {
    "max_iter": "max_iter", "tol": "tol", "constr_viol_tol": "constr_viol_tol", "linear_solver": "linear_solver",
    "hessian_approximation": "hessian", "print_level": "print_level",
}


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads `1e-8`, `1E5`, `-.5` as floats (YAML 1.2); YAML 1.1 would read them as strings."""


_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != _FLOAT]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    _FLOAT,
    re.compile(
        r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
            |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
            |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
            |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
            |[-+]?\.(?:inf|Inf|INF)
            |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


# ----------------------------------------------------------------------------------------------------------------
# The node walker


class _Node:
    """A YAML node together with where it came from: the file as the user named it, a 1-based line, a key path."""

    __slots__ = ("node", "ctx", "line", "path")

    def __init__(self, ctx: "_Context", node, path: str, line: int | None = None):
        self.node = node
        self.ctx = ctx
        self.path = path
        self.line = line if line is not None else node.start_mark.line + 1

    @property
    def loc(self) -> Loc:
        return Loc(self.ctx.file, self.line, self.path or TOP)

    def error(self, message: str, hint: str | None = None) -> SpecError:
        return SpecError(self.loc, message, hint)

    def name(self, value: str) -> Name:
        return Name(value, self.loc)

    def key(self, key: str, value_node, key_line: int) -> "_Node":
        return _Node(self.ctx, value_node, f"{self.path}.{key}" if self.path else key, key_line)

    def item(self, index: int, value_node) -> "_Node":
        return _Node(self.ctx, value_node, f"{self.path}[{index}]")

    def empty_child(self, key: str) -> "_Node":
        """An empty mapping standing for an omitted optional section, so that its defaults apply."""
        return self.key(key, MappingNode(_MAP, []), self.line)

    def construct(self):
        return self.ctx.loader.construct_object(self.node)


class _Context:
    def __init__(self, file: str, loader: _Loader):
        self.file = file  # as the user gave it
        self.dir = os.path.dirname(os.path.abspath(file))
        self.loader = loader

    def resolve(self, relative: str) -> str:
        return os.path.abspath(os.path.join(self.dir, os.path.expanduser(relative)))


def _quote(text: str) -> str:
    text = text.replace("\n", "\\n")
    return f"'{text[:40]}...'" if len(text) > 40 else f"'{text}'"


def _describe(n: _Node) -> str:
    """What the user wrote, for `expected ..., got <this>`."""
    node = n.node
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return f"a list of {len(node.value)}" if node.value else "an empty list"
    if node.tag == _STR:
        return _quote(node.value)
    if node.tag == _NULL:
        return "nothing" if node.value in ("", "~") else node.value
    if node.tag == _BOOL:
        return f"the boolean {node.value}"
    return node.value


def _one_of(choices) -> str:
    quoted = [f"'{c}'" for c in choices]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]


def _is_scalar(n: _Node, *tags) -> bool:
    return isinstance(n.node, ScalarNode) and n.node.tag in tags


_WITH_UNIT = re.compile(r"\s*([-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)\s*([A-Za-z\u00b0\u00b5%][^\n]*)\Z")
_degree_units = ("deg", "degs", "degree", "degrees", "\u00b0")


def _unit_hint(n: _Node) -> str | None:
    """For a number written with a unit ('0.5 s', '30 deg'): numbers are bare, in SI units."""
    m = _WITH_UNIT.match(n.node.value) if _is_scalar(n, _STR) else None
    if not m:
        return None
    value, unit = float(m.group(1)), m.group(2).strip()
    if unit.lower() in _degree_units:
        return f"angles are in radians without a unit: {m.group(1)} deg is {math.radians(value):.6g}"
    return f"write the number alone: hybridc takes SI units (m, kg, s, rad, N, N m) and no unit text"


def get_float(n: _Node, *, minimum: float | None = None, positive: bool = False, finite: bool = True) -> float:
    """A number (ints are accepted, booleans are not)."""
    if not _is_scalar(n, _INT, _FLOAT):
        raise n.error(f"expected a number, got {_describe(n)}", _unit_hint(n))
    try:
        value = float(n.construct())
    except OverflowError:
        raise n.error(f"number too large: {n.node.value[:20]}...") from None
    if math.isnan(value):
        raise n.error(f"expected a number, got {n.node.value}")
    if finite and math.isinf(value):
        raise n.error(f"expected a finite number, got {n.node.value}")
    if positive and not value > 0:
        raise n.error(f"expected a number > 0, got {n.node.value}")
    if minimum is not None and value < minimum:
        raise n.error(f"expected a number >= {minimum:g}, got {n.node.value}")
    return value


def get_int(n: _Node, *, minimum: int | None = None, maximum: int | None = None) -> int:
    if not _is_scalar(n, _INT):
        raise n.error(f"expected an integer, got {_describe(n)}")
    value = int(n.construct())
    if minimum is not None and value < minimum:
        raise n.error(f"expected an integer >= {minimum}, got {n.node.value}")
    if maximum is not None and value > maximum:
        raise n.error(f"expected an integer <= {maximum}, got {n.node.value}")
    return value


def get_str(n: _Node) -> Name:
    """A non-empty string, returned as a `Name` that remembers its Loc."""
    if not _is_scalar(n, _STR):
        hint = "quote it" if _is_scalar(n, _BOOL, _NULL, _INT, _FLOAT) and n.node.value else None
        raise n.error(f"expected a string, got {_describe(n)}", hint)
    if not n.node.value.strip():
        raise n.error("expected a non-empty string")
    return n.name(n.node.value)


def _check_identifier(n: _Node, text: str) -> Name:
    if not _IDENTIFIER.match(text):
        raise n.error(f"invalid name {_quote(text)}: use letters, digits and '_', not starting with a digit")
    return n.name(text)


def get_name(n: _Node) -> Name:
    """A name the spec defines (domain, point, contact, output, edge ...): an identifier."""
    return _check_identifier(n, get_str(n))


def get_enum(n: _Node, choices) -> Name:
    value = get_str(n)
    if value not in choices:
        raise n.error(f"expected {_one_of(choices)}, got '{value}'", did_you_mean(value, choices))
    return value


def get_list(n: _Node, *, nonempty: bool = False) -> list:
    """The entries of a YAML list, as child nodes `path[i]`."""
    if not isinstance(n.node, SequenceNode):
        raise n.error(f"expected a list, got {_describe(n)}")
    if nonempty and not n.node.value:
        raise n.error("expected at least one entry, got an empty list")
    return [n.item(i, v) for i, v in enumerate(n.node.value)]


def _key_text(n: _Node, key_node) -> str:
    if not isinstance(key_node, ScalarNode) or key_node.tag != _STR or not key_node.value.strip():
        where = _Node(n.ctx, key_node, n.path)
        got = _describe(where)
        hint = "quote it" if isinstance(key_node, ScalarNode) and key_node.tag != _STR and key_node.value else None
        raise where.error(f"expected a name as key, got {got}", hint)
    return key_node.value


def _pairs(n: _Node, node, merging: tuple) -> dict:
    """{key: (key_node, value_node)} of one mapping node: explicit keys (no duplicates) override merged ones
    (`<<: *anchor` or `<<: [*a, *b]`, earlier merges win), keys in the order they first appear."""
    explicit = {}
    merged = {}
    for key_node, value_node in node.value:
        if key_node.tag == _MERGE:
            sources = value_node.value if isinstance(value_node, SequenceNode) else [value_node]
            for source in sources:
                if not isinstance(source, MappingNode):
                    raise _Node(n.ctx, key_node, n.path).error(
                        f"'<<' merges a mapping or a list of mappings, got {_describe(_Node(n.ctx, source, n.path))}")
                if source in merging:
                    raise _Node(n.ctx, key_node, n.path).error("'<<' merges a mapping into itself")
                for key, pair in _pairs(n, source, merging + (source,)).items():
                    merged.setdefault(key, pair)
            continue
        key = _key_text(n, key_node)
        if key in explicit:
            first = explicit[key][0].start_mark.line + 1
            raise n.key(key, value_node, key_node.start_mark.line + 1).error(
                f"duplicate key '{key}' (first at line {first})")
        explicit[key] = (key_node, value_node)
    out = {key: explicit.get(key, pair) for key, pair in merged.items()}
    out.update((key, pair) for key, pair in explicit.items() if key not in merged)
    return out


def get_map(n: _Node) -> dict:
    """{key: child node} of a YAML mapping, in file order; merge keys applied, duplicate keys rejected."""
    if not isinstance(n.node, MappingNode):
        raise n.error(f"expected a mapping, got {_describe(n)}")
    return {key: n.key(key, v, k.start_mark.line + 1) for key, (k, v) in _pairs(n, n.node, (n.node,)).items()}


def get_bound(n: _Node) -> Bound:
    """`[lower, upper]`, lower <= upper; ±.inf allowed."""
    if not isinstance(n.node, SequenceNode) or len(n.node.value) != 2:
        raise n.error(f"expected [lower, upper], got {_describe(n)}")
    lower_n, upper_n = get_list(n)
    lower, upper = get_float(lower_n, finite=False), get_float(upper_n, finite=False)
    if lower > upper:
        raise n.error(f"lower bound {lower_n.node.value} is greater than upper bound {upper_n.node.value}")
    return Bound(lower=lower, upper=upper, loc=n.loc)


def get_bool(n: _Node) -> bool:
    if not _is_scalar(n, _BOOL):
        raise n.error(f"expected true or false, got {_describe(n)}")
    return bool(n.construct())


def get_vector3(n: _Node) -> tuple:
    if not isinstance(n.node, SequenceNode) or len(n.node.value) != 3:
        raise n.error(f"expected a list of 3 numbers [x, y, z], got {_describe(n)}")
    return tuple(get_float(item) for item in get_list(n))


def get_linear(n: _Node) -> dict:
    """{coordinate: coefficient}, at least one entry; keys are `Name`s."""
    entries = get_map(n)
    if not entries:
        raise n.error("expected at least one {coordinate: coefficient} entry")
    return {child.name(key): get_float(child) for key, child in entries.items()}


def get_names(n: _Node) -> list:
    """A list of strings (references to joints, coordinates ...)."""
    return [get_str(item) for item in get_list(n)]


class _Fields:
    """The keys of one mapping checked against a schema. Unknown keys are errors at once; a missing required key
    is an error when it is asked for, so that errors come roughly in file order."""

    def __init__(self, n: _Node, required: str = "", optional: str = "", entries: dict | None = None):
        self.n = n
        self.entries = get_map(n) if entries is None else entries
        self.required = required.split()
        allowed = self.required + optional.split()
        for key, child in self.entries.items():
            if key not in allowed:
                where = f"in {n.path}" if n.path else "at the top level"
                raise child.error(f"unknown key '{key}' {where}", did_you_mean(key, allowed))

    def __contains__(self, key: str) -> bool:
        return key in self.entries

    def __getitem__(self, key: str) -> _Node:
        """The child node of a required key."""
        assert key in self.required, key
        if key not in self.entries:
            raise self.n.error(f"missing required key '{key}'")
        return self.entries[key]

    def get(self, key: str, getter, default=None, **kwargs):
        """getter(child) if the key is present, else the default."""
        return getter(self.entries[key], **kwargs) if key in self.entries else default

    def section(self, key: str) -> _Node:
        """The child mapping, or an empty one at this node's line when the key is omitted (defaults apply)."""
        return self.entries[key] if key in self.entries else self.n.empty_child(key)

    def items(self, key: str) -> list:
        """The child list's entries, [] when the key is omitted."""
        return get_list(self.entries[key]) if key in self.entries else []


def _unique_names(things, what: str = "name") -> None:
    """Names defined in one scope (e.g. a domain's constraints) must differ."""
    seen = {}
    for thing in things:
        if thing.name in seen:
            raise SpecError(thing.name.loc or thing.loc,
                            f"duplicate {what} '{thing.name}'; {seen[thing.name].loc.path} already uses it")
        seen[thing.name] = thing


# ----------------------------------------------------------------------------------------------------------------
# One function per dataclass


def _point(name: Name, n: _Node) -> Point:
    f = _Fields(n, "link offset")
    return Point(name=name, link=get_str(f["link"]), offset=get_vector3(f["offset"]), loc=n.loc)


def _spring(n: _Node) -> Spring:
    f = _Fields(n, "joint stiffness damping", "rest")
    return Spring(
        joint=get_str(f["joint"]),
        stiffness=get_float(f["stiffness"], minimum=0),
        damping=get_float(f["damping"], minimum=0),
        rest=f.get("rest", get_float, 0.0),
        loc=n.loc,
    )


def _added_mass(n: _Node) -> AddedMass:
    f = _Fields(n, "name point mass axes", "weight")
    name, point, mass = get_name(f["name"]), get_str(f["point"]), get_float(f["mass"], positive=True)
    axes = []
    for item in get_list(f["axes"], nonempty=True):
        axis = get_enum(item, AXES)
        if axis in axes:
            raise item.error(f"axis '{axis}' is given twice")
        axes.append(axis)
    weight = f.get("weight", get_bool, False)
    if weight and "z" not in axes:
        raise f.entries["weight"].error("a mass that does not move along z has no weight to carry; "
                                        "add z to its axes or leave weight false")
    return AddedMass(name=name, point=point, mass=mass, axes=axes, weight=weight, loc=n.loc)


def _check_input_file(n: _Node, what: str, written: str, path: str) -> None:
    """An error at `n` if the file it names cannot be read; a path not found shows where it was resolved to."""
    problem = file_problem(path)
    if problem == "not found":
        raise n.error(f"{what} '{written}' not found (resolved to {path})")
    if problem is not None:
        raise n.error(f"{what} '{written}' {problem}")


def _robot(n: _Node) -> Robot:
    f = _Fields(n, "urdf base", "gravity points springs added_masses")
    urdf_n = f["urdf"]
    urdf = get_str(urdf_n)
    resolved = n.ctx.resolve(urdf)
    _check_input_file(urdf_n, "URDF file", urdf, resolved)
    base = get_enum(f["base"], BASES)
    gravity = f.get("gravity", get_float, 9.81, minimum=0)
    points = {}
    if "points" in f:
        for key, child in get_map(f.entries["points"]).items():
            name = _check_identifier(child, key)
            points[name] = _point(name, child)
    added_masses = [_added_mass(item) for item in f.items("added_masses")]
    _unique_names(added_masses, "added mass name")
    return Robot(
        urdf=SpecPath(resolved, urdf_n.loc, str(urdf)),  # its structure is checked when the model is built
        base=base,
        gravity=gravity,
        points=points,
        springs=[_spring(item) for item in f.items("springs")],
        loc=n.loc,
        added_masses=added_masses,
    )


def _contact(n: _Node) -> Contact:
    f = _Fields(n, "name point type friction", "friction_model friction_margin torsional_friction zmp")
    kind = get_enum(f["type"], CONTACT_TYPES)
    zmp = polygon = sole_points = None
    if "zmp" in f:
        if kind != "planar":
            raise f.entries["zmp"].error(f"'zmp' applies to planar contacts (a sole), not to a {kind} contact")
        zmp, polygon, sole_points = _zmp(f.entries["zmp"])
    if "torsional_friction" in f and kind != "planar":
        raise f.entries["torsional_friction"].error(
            f"'torsional_friction' applies to planar contacts, not to a {kind} contact")
    return Contact(
        name=get_name(f["name"]),
        point=get_str(f["point"]),
        type=kind,
        friction=get_float(f["friction"], minimum=0),
        friction_model=f.get("friction_model", get_enum, "pyramid", choices=FRICTION_MODELS),
        loc=n.loc,
        torsional_friction=f.get("torsional_friction", get_float, None, minimum=0),
        zmp=zmp,
        friction_margin=_margin(f),
        zmp_polygon=polygon,
        zmp_points=sole_points,
    )


def _corner(n: _Node) -> tuple:
    if not isinstance(n.node, SequenceNode) or len(n.node.value) != 2:
        raise n.error(f"expected a corner [x, y] of the support polygon, got {_describe(n)}")
    return tuple(get_float(item) for item in get_list(n))


def _zmp(n: _Node) -> tuple:
    """(box, polygon, sole points) of a flat contact's `zmp`, one of them given: the sole's extent `{x, y}`, the
    corners of a convex support polygon, or points of the contact's link whose convex hull it is."""
    entries = get_map(n)
    if "polygon" not in entries and "points" not in entries:
        zf = _Fields(n, "x y", entries=entries)
        box = {"x": get_bound(zf["x"]), "y": get_bound(zf["y"])}
        for axis, b in box.items():
            if not b.lower <= 0.0 <= b.upper:
                raise zf[axis].error(f"the sole's extent along {axis} must contain the contact point (0), "
                                     f"got [{b.lower:g}, {b.upper:g}]")
        return box, None, None
    zf = _Fields(n, "", "polygon points", entries=entries)
    if len(entries) > 1:
        raise entries["points"].error("the support polygon is given once: its corners ('polygon') or the sole's "
                                      "points ('points'), not both")
    if "points" in zf:
        return None, None, get_names(zf.entries["points"])
    given = [_corner(item) for item in get_list(zf.entries["polygon"], nonempty=True)]
    corners = convex_hull(given)
    problem = polygon_problem(corners, len(given))
    if problem:
        raise zf.entries["polygon"].error(problem)
    return None, corners, None


def _margin(f) -> float:
    margin = f.get("friction_margin", get_float, 0.0, minimum=0)
    if "friction_margin" in f and margin >= get_float(f["friction"]):
        raise f.entries["friction_margin"].error(f"friction_margin {margin:g} leaves no friction to design with; "
                                                 "it must be smaller than friction")
    return margin


def _holonomic(n: _Node) -> Holonomic:
    f = _Fields(n, "name", "coordinate point hold")
    name = get_name(f["name"])
    if "coordinate" in f:
        for key in ("point", "hold"):
            if key in f:
                raise f.entries[key].error("a holonomic constraint holds either a coordinate ('coordinate') or "
                                           "components of a point ('point', 'hold'), not both")
        return Holonomic(name=name, coordinate=get_str(f.entries["coordinate"]), loc=n.loc)
    if "point" not in f and "hold" not in f:
        raise n.error("missing required key 'coordinate', or 'point' and 'hold'", "a holonomic constraint holds a "
                      "coordinate ('coordinate') or components of a point ('point', 'hold')")
    for key in ("point", "hold"):
        if key not in f:
            raise n.error(f"missing required key '{key}'", "a holonomic constraint holds a coordinate "
                                                           "('coordinate') or components of a point ('point', 'hold')")
    hold = []
    for item in get_list(f.entries["hold"], nonempty=True):
        component = get_enum(item, HELD_COMPONENTS)
        if component in hold:
            raise item.error(f"component '{component}' is held twice")
        hold.append(component)
    return Holonomic(name=name, coordinate=None, loc=n.loc, point=get_str(f.entries["point"]), hold=hold)


def _unilateral(n: _Node) -> Unilateral:
    f = _Fields(n, "name point axis", "min")
    return Unilateral(
        name=get_name(f["name"]),
        point=get_str(f["point"]),
        axis=get_enum(f["axis"], AXES),
        min=f.get("min", get_float, 0.0),
        loc=n.loc,
    )


def _phase_variable(n: _Node, name=None) -> PhaseVariable:
    f = _Fields(n, "linear direction")
    return PhaseVariable(linear=get_linear(f["linear"]), direction=get_enum(f["direction"], PHASE_DIRECTIONS),
                         loc=n.loc, name=name)


def _phase_reference(n: _Node, shared: dict) -> PhaseVariable:
    """A domain's phase variable: inline, or the name of one under `phase_variables`."""
    if _is_scalar(n, _STR):
        name = get_str(n)
        if name not in shared:
            raise n.error(f"unknown phase variable '{name}'", did_you_mean(name, shared) or
                          ("define it under 'phase_variables'" if not shared else None))
        return shared[name]
    return _phase_variable(n)


class _OutputScope:
    """The outputs declared once under the top-level `outputs` (name -> [Output]; a posture is several), and the
    constant desired values of posture outputs (output name -> (value, Loc)), which become fixed `bounds.alpha`."""

    def __init__(self):
        self.declared, self.held, self.used = {}, {}, set()

    def define(self, n: _Node, name: Name | None = None) -> list:
        """An output written out: `{name, linear}` or `{name, posture}`; at the top level the key is the name."""
        f = _Fields(n, "" if name else "name", "linear posture")
        name = name or get_name(f["name"])
        if "linear" not in f and "posture" not in f:
            raise n.error("missing required key 'linear'", "or 'posture', for joints held at constant values")
        if "linear" in f and "posture" in f:
            raise f.entries["posture"].error("an output is either a linear map of coordinates ('linear') or a "
                                             "posture ('posture'), not both")
        if "linear" in f:
            return [Output(name=name, linear=get_linear(f.entries["linear"]), loc=n.loc)]
        return self._posture(name, f.entries["posture"])

    def _posture(self, name: Name, n: _Node) -> list:
        """Joints held at constant desired values: one output per joint, y = q_j, each with all its Bézier
        coefficients fixed to the value (the fixed-α path, which keeps the NLP free of dependent rows).
        `[joint, ...]` holds them at 0, `{joint: value, ...}` at the values."""
        if isinstance(n.node, SequenceNode):
            joints = {}
            for item in get_list(n, nonempty=True):
                joint = get_str(item)
                if joint in joints:
                    raise item.error(f"joint '{joint}' is held twice")
                joints[joint] = (0.0, item.loc)
        else:
            entries = get_map(n)
            if not entries:
                raise n.error("expected at least one joint: a list [joint, ...] or a mapping {joint: value}")
            joints = {child.name(key): (get_float(child), child.loc) for key, child in entries.items()}
        outputs = []
        for joint, (value, loc) in joints.items():
            out = Name(f"{name}_{re.sub(r'[^A-Za-z0-9_]', '_', joint)}", loc)
            if out in self.held and self.held[out][0] != value:
                raise SpecError(loc, f"posture output '{out}' is held at {value:g} here and at "
                                     f"{self.held[out][0]:g} at {self.held[out][1]}; declare the posture once "
                                     "under the top-level 'outputs' and refer to it by name")
            self.held.setdefault(out, (value, loc))
            outputs.append(Output(name=out, linear={joint: 1.0}, loc=loc))
        return outputs

    def declare(self, n: _Node) -> None:
        for key, child in get_map(n).items():
            self.declared[_check_identifier(child, key)] = self.define(child, child.name(key))

    def entry(self, n: _Node) -> list:
        """A domain's output: the name of a declared one, or one written out (whose name no declaration has)."""
        if _is_scalar(n, _STR):
            name = get_str(n)
            if name not in self.declared:
                raise n.error(f"unknown output '{name}'", did_you_mean(name, self.declared) or
                              "declare it under the top-level 'outputs', or write it out: {name: ..., linear: ...}")
            self.used.update(o.name for o in self.declared[name])
            # at the reference, so that a domain's checks point into the domain
            return [dataclasses.replace(o, name=Name(o.name, n.loc), loc=n.loc) for o in self.declared[name]]
        outputs = self.define(n)
        self.used.update(o.name for o in outputs)
        for o in outputs:
            if o.name in self.declared:
                raise SpecError(o.name.loc, f"output '{o.name}' is declared under the top-level 'outputs' (line "
                                            f"{self.declared[o.name][0].loc.line}); refer to it by its name, or "
                                            "rename this one")
        return outputs

    def fix(self, bounds: Bounds) -> Bounds:
        """bounds.alpha with the values of the postures that domains use; a posture output that `alpha` bounds
        too is a conflict."""
        for out, (value, loc) in self.held.items():
            if out not in self.used:
                continue
            if out in bounds.alpha:
                raise SpecError(bounds.alpha[out].loc, f"output '{out}' is held at {value:g} by the posture at {loc}, which fixes all its "
                                "coefficients; remove this bound")
            bounds.alpha[out] = Bound(lower=value, upper=value, loc=loc)
        return bounds


def _outputs(n: _Node, scope: _OutputScope) -> Outputs:
    f = _Fields(n, "epsilon bezier_order position", "velocity")
    epsilon = get_float(f["epsilon"], positive=True)
    bezier_order = get_int(f["bezier_order"], minimum=1)
    position = [o for item in get_list(f["position"]) for o in scope.entry(item)]
    velocity = None
    if "velocity" in f:
        entry = scope.entry(f.entries["velocity"])
        if len(entry) != 1 or entry[0].name in scope.held:
            raise f.entries["velocity"].error("a velocity output is one linear map (d/dt y1^a(q) tracks v_d); "
                                              "a posture holds positions: list it under 'position'")
        velocity = entry[0]
    _unique_names(position + ([velocity] if velocity else []), "output name")
    return Outputs(epsilon=epsilon, bezier_order=bezier_order, position=position, loc=n.loc, velocity=velocity)


def _domain(name: Name, n: _Node, shared: dict, scope: _OutputScope) -> Domain:
    f = _Fields(n, "cardinal_nodes actuated phase_variable outputs", "contacts holonomic unilateral")
    domain = Domain(
        name=name,
        cardinal_nodes=get_int(f["cardinal_nodes"], minimum=2),
        actuated=get_names(f["actuated"]),
        contacts=[_contact(item) for item in f.items("contacts")],
        holonomic=[_holonomic(item) for item in f.items("holonomic")],
        unilateral=[_unilateral(item) for item in f.items("unilateral")],
        phase_variable=_phase_reference(f["phase_variable"], shared),
        outputs=_outputs(f["outputs"], scope),
        loc=n.loc,
    )
    _unique_names(domain.contacts + domain.holonomic + domain.unilateral, "constraint name")
    return domain


def _guard(n: _Node) -> Guard:
    f = _Fields(n, "direction", "point axis contact edge min_speed")
    direction = get_enum(f["direction"], GUARD_DIRECTIONS)
    if "edge" in f and "contact" not in f:
        raise f.entries["edge"].error("'edge' names an edge of a contact's sole; give the contact as well "
                                      "('contact')")
    if "contact" in f:
        for key in ("point", "axis"):
            if key in f:
                raise f.entries[key].error(f"a guard is either a contact's normal force ('contact') or a point's "
                                           f"position ('point', 'axis'), not both")
        if direction != "falling":
            raise f.entries["direction"].error("a contact-force guard is crossed when the normal force falls to 0; "
                                               "use direction 'falling'")
        if "min_speed" in f:
            raise f.entries["min_speed"].error("'min_speed' applies to position guards only")
        return Guard(point=None, axis=None, direction=direction, min_speed=0.0, loc=n.loc,
                     contact=get_str(f.entries["contact"]),
                     edge=get_enum(f.entries["edge"], SOLE_EDGES) if "edge" in f else None)
    for key in ("point", "axis"):
        if key not in f:
            raise n.error(f"missing required key '{key}'",
                          "a guard is a point's position ('point', 'axis') or a contact's normal force ('contact')")
    return Guard(
        point=get_str(f.entries["point"]),
        axis=get_enum(f.entries["axis"], AXES),
        direction=direction,
        min_speed=f.get("min_speed", get_float, 0.0, minimum=0),
        loc=n.loc,
    )


def _swap_pair(n: _Node) -> tuple:
    if not isinstance(n.node, SequenceNode) or len(n.node.value) != 2:
        raise n.error(f"expected a pair [a, b] of coordinates, got {_describe(n)}")
    return tuple(get_str(item) for item in get_list(n))


def _relabel(n: _Node) -> Relabel:
    f = _Fields(n, "", "swap negate")
    return Relabel(swap=[_swap_pair(item) for item in f.items("swap")],
                   negate=[get_str(item) for item in f.items("negate")], loc=n.loc)


def _reset(n: _Node) -> Reset:
    f = _Fields(n, "impact", "relabel free impulse")
    impact = get_enum(f["impact"], IMPACTS)
    impulse = "admissible"
    if "impulse" in f:
        if impact != "plastic":
            raise f.entries["impulse"].error("'impulse' applies to plastic impacts only (impact: plastic)")
        impulse = get_enum(f.entries["impulse"], IMPULSES)
    return Reset(
        impact=impact,
        relabel=_relabel(f.section("relabel")),
        free=[get_str(item) for item in f.items("free")],
        loc=n.loc,
        impulse=impulse,
    )


def _edge(n: _Node) -> Edge:
    f = _Fields(n, "source target guard reset", "name")
    source, target = get_str(f["source"]), get_str(f["target"])
    name = f.get("name", get_name) or n.name(f"{source}_to_{target}")
    return Edge(name=name, source=source, target=target, guard=_guard(f["guard"]), reset=_reset(f["reset"]),
                loc=n.loc)


def _cost_term(n: _Node) -> CostTerm:
    f = _Fields(n, "type weight", "distance smoothing")
    kind = get_enum(f["type"], COST_TYPES)
    if kind != "cost_of_transport":
        for key in ("distance", "smoothing"):
            if key in f:
                raise f.entries[key].error(f"'{key}' applies to cost_of_transport, not to {kind}")
    return CostTerm(type=kind, weight=get_float(f["weight"], minimum=0), loc=n.loc,
                    distance=f.get("distance", get_str, "BasePosX" if kind == "cost_of_transport" else None),
                    smoothing=f.get("smoothing", get_float, 0.01, positive=True))


def _vector_or_number(n: _Node, size: int) -> list:
    if size == 1 and not isinstance(n.node, SequenceNode):
        return [get_float(n, finite=False)]
    if not isinstance(n.node, SequenceNode) or len(n.node.value) != size:
        raise n.error(f"expected a list of {size} numbers, got {_describe(n)}")
    return [get_float(item, finite=False) for item in get_list(n)]


def _limits(n: _Node, components, unbounded: float, what: str) -> list:
    """A path constraint's min or max: a list with one number per component, or a mapping {component: number}
    in which a component left out is unbounded (`unbounded`, -inf for min and +inf for max)."""
    if not isinstance(n.node, MappingNode):
        return _vector_or_number(n, len(components))
    entries = get_map(n)
    if not entries:
        raise n.error(f"expected at least one entry {{{what}: number}}, the {what} one of {', '.join(components)}")
    for key, child in entries.items():
        if key not in components:
            raise child.error(f"unknown {what} '{key}'; expected {_one_of(components)}", did_you_mean(key, components))
    return [get_float(entries[c], finite=False) if c in entries else unbounded for c in components]


def _constraint(n: _Node):
    kind_n = _Fields(n, "type", "point axis value link output relative_to domains nodes min max").entries.get("type")
    if kind_n is None:
        raise n.error("missing required key 'type'")
    kind = get_enum(kind_n, CONSTRAINT_TYPES)
    if kind in ("average_velocity", "step_length"):
        f = _Fields(n, "type point axis value")
        cls = AverageVelocity if kind == "average_velocity" else StepLength
        return cls(point=get_str(f["point"]), axis=get_enum(f["axis"], AXES), value=get_float(f["value"]),
                   loc=n.loc)
    target_key = {"orientation": "link", "point_velocity": "point", "point_position": "point", "output": "output"}[kind]
    f = _Fields(n, f"type {target_key}", "min max domains nodes" + (" relative_to" if kind == "point_position" else ""))
    if "min" not in f and "max" not in f:
        raise n.error("missing required key 'min' or 'max'", "give the lower limits, the upper limits or both")
    components = PATH_COMPONENTS.get(kind, ("value",))
    what = {"orientation": "component", "output": "value"}.get(kind, "axis")

    def limits(key, unbounded):
        if key not in f:  # only the other side is limited
            return [unbounded] * len(components)
        if kind == "output":
            return _vector_or_number(f.entries[key], 1)
        return _limits(f.entries[key], components, unbounded, what)

    lower, upper = limits("min", -math.inf), limits("max", math.inf)
    where = f.entries["min"] if "min" in f else f.entries["max"]
    for k, (lo, hi) in enumerate(zip(lower, upper)):
        if lo > hi:
            which = f" ({components[k]})" if kind == "point_position" else f" (component {k})" if kind != "output" else ""
            raise where.error(f"min {lo:g} is greater than max {hi:g}{which}")
    if all(lo == -math.inf and hi == math.inf for lo, hi in zip(lower, upper)):
        raise where.error("min and max are all infinite: the constraint would bound nothing")
    return PathConstraint(type=kind, target=get_str(f[target_key]), domains=[get_str(d) for d in f.items("domains")],
                          nodes=f.get("nodes", get_enum, "all", choices=NODE_SELECTIONS), lower=lower, upper=upper,
                          loc=n.loc, relative_to=f.get("relative_to", get_str), limits_loc=where.loc)


def _bound_map(n: _Node) -> dict:
    return {child.name(key): get_bound(child) for key, child in get_map(n).items()}


def _bounds(n: _Node) -> Bounds:
    f = _Fields(n, "", "torque duration coordinates velocities alpha desired_velocity")
    return Bounds(
        torque=f.get("torque", _bound_map, {}),
        duration=f.get("duration", _bound_map, {}),
        coordinates=f.get("coordinates", _bound_map, {}),
        velocities=f.get("velocities", _bound_map, {}),
        loc=n.loc,
        alpha=f.get("alpha", _bound_map, {}),
        desired_velocity=f.get("desired_velocity", get_bound),
    )


def _solver_option(n: _Node):
    if _is_scalar(n, _STR):
        return str(n.node.value)
    if _is_scalar(n, _INT):
        return get_int(n)
    if _is_scalar(n, _FLOAT):
        return get_float(n, finite=False)
    hint = "IPOPT takes 'yes'/'no' as strings: quote it" if _is_scalar(n, _BOOL) else None
    raise n.error(f"expected a string or a number, got {_describe(n)}", hint)


# the steepest incline accepted: beyond it a slope is almost certainly degrees (and no biped walks up 45°)
MAX_SLOPE = math.pi / 4


def _ground(n: _Node) -> Ground:
    f = _Fields(n, "", "height slope")
    slope = f.get("slope", get_float, 0.0)
    if abs(slope) >= MAX_SLOPE:
        raise f.entries["slope"].error(f"slope {slope:g} is steeper than ±π/4 (45°)",
                                       f"the slope is an angle in radians: {slope:g} deg is {math.radians(slope):.4g}")
    return Ground(height=f.get("height", get_float, 0.0), slope=slope, loc=n.loc)


def _hessian_shift(n: _Node) -> float:
    value = get_float(n, minimum=0.0)
    if value >= 1.0:
        raise n.error(f"expected a number in [0, 1), got {n.node.value}",
                      "the shift shrinks by this factor in every iteration that needs no more; 0 turns it off")
    return value


def _solver(n: _Node) -> Solver:
    f = _Fields(n, "", "max_iter tol constr_viol_tol linear_solver hessian print_level options hessian_shift")
    options = {}
    for key, child in f.get("options", get_map, {}).items():
        if key in _SOLVER_KEY_OF_OPTION:
            raise child.error(f"'{key}' has its own solver key; set solver.{_SOLVER_KEY_OF_OPTION[key]} instead")
        options[child.name(key)] = _solver_option(child)  # the key remembers its line
    return Solver(
        max_iter=f.get("max_iter", get_int, 1000, minimum=0),
        tol=f.get("tol", get_float, 1e-8, positive=True),
        constr_viol_tol=f.get("constr_viol_tol", get_float, 1e-9, positive=True),
        linear_solver=f.get("linear_solver", get_enum, "mumps", choices=LINEAR_SOLVERS),
        hessian=f.get("hessian", get_enum, "exact", choices=HESSIANS),
        print_level=f.get("print_level", get_int, 0, minimum=0, maximum=12),
        options=options,
        hessian_shift=f.get("hessian_shift", _hessian_shift, HESSIAN_SHIFT),
        loc=n.loc,
    )


def _initial_guess(n: _Node) -> InitialGuess:
    f = _Fields(n, "", "type seed path posture noise")
    kind = f.get("type", get_enum, "nominal", choices=INITIAL_GUESS_TYPES)
    path = None
    if kind == "file":
        if "path" not in f:
            raise n.error("missing required key 'path' (initial_guess type 'file' reads the guess from it)")
        relative = get_str(f.entries["path"])
        path = n.ctx.resolve(relative)
        if os.path.isdir(path):  # a result directory of an earlier build
            path = os.path.join(path, "solution.npz")
        _check_input_file(f.entries["path"], "initial guess file", relative, path)
    elif "path" in f:
        raise f.entries["path"].error(f"'path' is only used with initial_guess type 'file', not '{kind}'")
    if "noise" in f and kind != "random":
        raise f.entries["noise"].error(f"'noise' is only used with initial_guess type 'random', not '{kind}'")
    return InitialGuess(type=kind, seed=f.get("seed", get_int, 0, minimum=0), path=path, loc=n.loc,
                        posture=f.get("posture", get_linear, {}), noise=f.get("noise", get_float, 1.0, minimum=0.0))


def _included(root: _Node, chain: tuple) -> dict:
    """The top-level entries of a document with its `include` files merged in: the document's own keys win
    over included ones, and an earlier include wins over a later one. `chain` is ((real path, shown name), ...)
    of the documents that include this one, to report an include cycle."""
    entries = get_map(root)
    if "include" not in entries:
        return entries
    merged = {}
    for item in get_list(entries.pop("include")):
        relative = get_str(item)
        path = item.ctx.resolve(relative)
        shown = os.path.normpath(os.path.join(os.path.dirname(item.ctx.file), os.path.expanduser(relative)))
        _check_input_file(item, "included file", relative, path)
        real = os.path.realpath(path)
        reals = [r for r, _ in chain]
        if real in reals:
            names = [name for _, name in chain[reals.index(real):]] + [shown]
            raise item.error(f"include cycle: {' -> '.join(names)}", "a file cannot include itself, directly or "
                                                                     "through the files it includes")
        node, ctx = _read_document(shown, item, path)
        document = _Node(ctx, node, "") if node is not None else None
        if document is None or not isinstance(node, MappingNode):
            got = "an empty file" if document is None else _describe(document)
            raise item.error(f"included file '{relative}' must be a mapping of top-level keys, got {got}")
        for key, child in _included(document, chain + ((real, shown),)).items():
            merged.setdefault(key, child)
    merged.update(entries)
    return merged


def _spec(root: _Node, overrides=()) -> Spec:
    chain = ((os.path.realpath(root.ctx.file), os.path.normpath(root.ctx.file)),)
    entries = apply_overrides(root, _included(root, chain), overrides)
    if "hybridc" not in entries:
        raise root.error("missing required key 'hybridc'", "start the spec with 'hybridc: 1' (the language version)")
    version = get_int(entries["hybridc"])
    if version != LANGUAGE_VERSION:
        raise entries["hybridc"].error(
            f"unsupported language version {version}; this hybridc reads version {LANGUAGE_VERSION}")
    # top-level keys starting with 'x-' hold anchors for the rest of the file and are otherwise ignored
    entries = {k: v for k, v in entries.items() if not k.startswith("x-")}
    f = _Fields(root, "hybridc name robot domains edges",
                "include phase_variables outputs cost constraints bounds solver initial_guess verify_tolerance "
                "domain_parameters stabilize ground",
                entries=entries)
    name = get_name(f["name"])
    robot = _robot(f["robot"])
    shared = {}
    for key, child in f.get("phase_variables", get_map, {}).items():
        pv_name = _check_identifier(child, key)
        shared[pv_name] = _phase_variable(child, name=pv_name)
    scope = _OutputScope()
    if "outputs" in f:
        scope.declare(f.entries["outputs"])
    domains = {}
    domain_entries = get_map(f["domains"])
    if not domain_entries:
        raise f["domains"].error("expected at least one domain")
    for key, child in domain_entries.items():
        domain_name = _check_identifier(child, key)
        domains[domain_name] = _domain(domain_name, child, shared, scope)
    edges = [_edge(item) for item in get_list(f["edges"], nonempty=True)]
    _unique_names(edges, "edge name")
    return Spec(
        version=version,
        name=name,
        file=os.path.abspath(root.ctx.file),
        robot=robot,
        domains=domains,
        edges=edges,
        cost=[_cost_term(item) for item in f.items("cost")],
        constraints=[_constraint(item) for item in f.items("constraints")],
        bounds=scope.fix(_bounds(f.section("bounds"))),
        solver=_solver(f.section("solver")),
        initial_guess=_initial_guess(f.section("initial_guess")),
        verify_tolerance=f.get("verify_tolerance", get_float, 1e-6, positive=True),
        loc=root.loc,
        phase_variables=shared,
        domain_parameters=f.get("domain_parameters", lambda n: get_enum(n, DOMAIN_PARAMETERS), "per_domain"),
        stabilize=f.get("stabilize", _stabilize, None, domains=domains, scope=scope),
        ground=_ground(f.section("ground")),
    )


def _stabilize(n: _Node, domains: dict, scope: _OutputScope) -> Stabilize:
    """`stabilize`: the position outputs whose Bézier coefficients the event-based law may change, which of
    their coefficients (not α_0, α_1: the post-impact state fixes them), and the LQR weights."""
    f = _Fields(n, "outputs", "coefficients weights")
    shaped = {}  # position output name -> the smallest bezier_order of the domains that have it
    velocity = set()
    for d in domains.values():
        for o in d.outputs.position:
            shaped[o.name] = min(shaped.get(o.name, d.outputs.bezier_order), d.outputs.bezier_order)
        if d.outputs.velocity is not None:
            velocity.add(d.outputs.velocity.name)
    outputs = []
    for item in get_list(f["outputs"], nonempty=True):
        name = get_str(item)
        if name in velocity and name not in shaped:
            raise item.error(f"'{name}' is a velocity output: it tracks a constant v_d and has no Bézier "
                             "coefficients for the law to change; name a position output")
        if name not in shaped:
            raise item.error(f"unknown output '{name}'", did_you_mean(name, shaped) or
                             "name a position output of a domain")
        if name in scope.held:
            raise item.error(f"output '{name}' is a posture output: its coefficients are fixed at "
                             f"{scope.held[name][0]:g}; name an output the gait shapes")
        if name in outputs:
            raise item.error(f"output '{name}' is named twice")
        outputs.append(name)
    order = min(shaped[o] for o in outputs)
    coefficients = None
    if "coefficients" in f:
        coefficients = []
        for item in get_list(f.entries["coefficients"], nonempty=True):
            k = get_int(item, minimum=0)
            if k < 2:
                raise item.error(f"coefficient {k} of the Bézier polynomial is fixed by the post-impact state "
                                 f"(y = 0 and ẏ = 0 at τ = 0, eqs. 34j-k fix α_0 and α_1); the law may change "
                                 f"coefficients 2..{order}")
            if k > order:
                raise item.error(f"coefficient {k} is beyond bezier_order {order} of the named outputs; the law "
                                 f"may change coefficients 2..{order}")
            if k in coefficients:
                raise item.error(f"coefficient {k} is listed twice")
            coefficients.append(k)
    elif order < 2:
        raise f["outputs"].error(f"with bezier_order {order} every coefficient is fixed by the post-impact state "
                                 "(α_0, α_1); the law needs bezier_order >= 2")
    w = _Fields(f.entries["weights"], "", "state parameters") if "weights" in f else None
    return Stabilize(
        outputs=outputs, loc=n.loc, coefficients=coefficients,
        state_weight=w.get("state", get_float, 1.0, positive=True) if w else 1.0,
        parameter_weight=w.get("parameters", get_float, 1.0, positive=True) if w else 1.0,
    )


# ----------------------------------------------------------------------------------------------------------------
# Entry point


def _yaml_error(file: str, text: str, exc: yaml.YAMLError) -> SpecError:
    mark = getattr(exc, "problem_mark", None)
    if mark is not None:
        problem = (getattr(exc, "problem", None) or "invalid YAML").strip()
        context, context_mark = getattr(exc, "context", None), getattr(exc, "context_mark", None)
        hint = None
        if context and context_mark is not None and context_mark.line != mark.line:
            hint = f"{context.strip()} at line {context_mark.line + 1}"
        elif context:
            hint = context.strip()
        if "'\\t'" in problem:
            hint = "indent with spaces: YAML does not allow tabs"
        elif problem == "mapping values are not allowed here" and hint is None:
            hint = "check this line's indentation, or quote a value that contains ': '"
        return SpecError(Loc(file, mark.line + 1, "YAML syntax error"), problem, hint)
    if isinstance(exc, yaml.reader.ReaderError):
        line = text.count("\n", 0, exc.position) + 1
        return SpecError(Loc(file, line, "YAML syntax error"), f"unacceptable character #x{exc.character:04x}")
    return SpecError(None, f"{file}: YAML syntax error: {' '.join(str(exc).split())}")


def _read_document(file: str, include=None, path: str | None = None) -> tuple:
    """(root node or None for an empty document, its _Context) of the YAML file `file` (as shown to the user),
    read from `path` (default: `file`). `include` is the include entry that names the file, where errors
    about the file itself are reported."""
    what = "included file" if include is not None else "spec file"

    def fail(message):
        return include.error(message) if include is not None else SpecError(None, message)

    problem = file_problem(path or file)
    if problem is not None:
        raise fail(f"{what} '{file}' {problem}")
    try:
        with open(path or file, encoding="utf-8") as stream:
            text = stream.read()
    except FileNotFoundError:
        raise fail(f"{what} '{file}' not found") from None
    except UnicodeDecodeError as exc:
        with open(path or file, "rb") as stream:
            line = stream.read()[:exc.start].count(b"\n") + 1
        raise SpecError(Loc(file, line, TOP), f"the file is not UTF-8 text (byte 0x{exc.object[exc.start]:02x}); "
                                              "save it as UTF-8") from None
    except OSError as exc:
        raise fail(f"cannot read {what} '{file}': {exc.strerror or exc}") from None
    try:
        loader = _Loader(text)
        try:
            node = loader.get_single_node()
        finally:
            loader.dispose()
    except yaml.YAMLError as exc:
        raise _yaml_error(file, text, exc) from None
    ctx = _Context(file, loader)
    if path is not None:
        ctx.dir = os.path.dirname(os.path.abspath(path))
    return node, ctx


# ----------------------------------------------------------------------------------------------------------------
# Overrides: `--set KEY=VALUE`, applied to the YAML before it is typed, so that a value set on the command line
# is checked exactly as if it were written in the file


def parse_override(text: str) -> tuple:
    """'bounds.desired_velocity=[0.3, 0.3]' -> ('bounds.desired_velocity', '[0.3, 0.3]')."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise SpecError(None, f"--set '{text}': expected KEY=VALUE, e.g. bounds.desired_velocity=[0.3,0.3]")
    return key, value


def _with_line(node, mark):
    """The value node of an override, every mark moved to the line of the key it replaces."""
    node.start_mark = node.end_mark = mark
    if isinstance(node, MappingNode):
        for k, v in node.value:
            _with_line(k, mark)
            _with_line(v, mark)
    elif isinstance(node, SequenceNode):
        for v in node.value:
            _with_line(v, mark)
    return node


def _replace(node, parts: list, value_text: str, key: str, mark, where: str):
    """A copy of `node` with the entry at `parts` replaced by the YAML `value_text` (path copying: merged or
    aliased mappings elsewhere in the document keep their values). Missing mapping keys are added, so that the
    spec's own checks report an unknown key with its near miss."""
    if not parts:
        try:
            loader = _Loader(value_text)
            try:
                value = loader.get_single_node()
            finally:
                loader.dispose()
        except yaml.YAMLError as exc:
            problem = (getattr(exc, "problem", None) or "invalid YAML").strip()
            raise SpecError(None, f"--set {key}: the value is not valid YAML: {problem}") from None
        if value is None:
            value = ScalarNode(_NULL, "")
        return _with_line(value, mark)
    head, rest = parts[0], parts[1:]
    here = f"{where}.{head}" if isinstance(head, str) and where else (head if isinstance(head, str) else
                                                                      f"{where}[{head}]")
    if isinstance(head, int):
        if not isinstance(node, SequenceNode):
            raise SpecError(None, f"--set {key}: {where} is not a list")
        if not -len(node.value) <= head < len(node.value):
            n = len(node.value)
            raise SpecError(None, f"--set {key}: {where} has {n} {'entry' if n == 1 else 'entries'}, "
                                  f"there is no [{head}]")
        items = list(node.value)
        items[head] = _replace(items[head], rest, value_text, key, items[head].start_mark, here)
        return SequenceNode(node.tag, items, node.start_mark, node.end_mark, node.flow_style)
    if node is None or (isinstance(node, ScalarNode) and node.tag == _NULL):
        node = MappingNode(_MAP, [], mark, mark)  # an empty section: `solver:` with nothing under it
    if not isinstance(node, MappingNode):
        raise SpecError(None, f"--set {key}: {where or 'the spec'} is not a mapping")
    pairs = list(node.value)
    for k, (key_node, child) in enumerate(pairs):
        if isinstance(key_node, ScalarNode) and key_node.value == head and key_node.tag != _MERGE:
            pairs[k] = (key_node, _replace(child, rest, value_text, key, key_node.start_mark, here))
            break
    else:  # a key the document does not write (or only merges in): add it, explicit keys win over merged ones
        merged = _merged_child(node, head)
        near = did_you_mean(head, [k.value for k, _ in pairs if isinstance(k, ScalarNode) and k.tag != _MERGE])
        if rest and merged is None and near:  # a misspelt section, not a new one
            raise SpecError(None, f"--set {key}: {where or 'the spec'} has no '{head}'; {near}")
        key_node = ScalarNode(_STR, head, mark, mark)
        pairs.append((key_node, _replace(merged, rest, value_text, key, mark, here)))
    return MappingNode(node.tag, pairs, node.start_mark, node.end_mark, node.flow_style)


def _merged_child(node, key: str):
    """The value a mapping takes for `key` through its merge keys (`<<: *anchor`), or None."""
    for key_node, child in node.value:
        if key_node.tag != _MERGE:
            continue
        for source in (child.value if isinstance(child, SequenceNode) else [child]):
            if isinstance(source, MappingNode):
                for k, v in source.value:
                    if isinstance(k, ScalarNode) and k.value == key and k.tag != _MERGE:
                        return v
                found = _merged_child(source, key)
                if found is not None:
                    return found
    return None


def apply_overrides(root: _Node, entries: dict, overrides) -> dict:
    """The top-level entries (includes merged in) with every (KEY, VALUE) of `overrides` applied in order; an
    entry keeps the file and line it came from."""
    entries = dict(entries)
    for key, value in overrides:
        head, *rest = key_parts(key)
        old = entries.get(head)
        node = old.node if old is not None else None
        mark = node.start_mark if old is not None else root.node.start_mark
        new = _replace(node, rest, value, key, mark, head)
        entries[head] = _Node(old.ctx, new, head, old.line) if old is not None else root.key(head, new, root.line)
    return entries


def normalise_overrides(overrides) -> list:
    """[(key, YAML text)] from 'KEY=VALUE' strings or a {key: value} mapping (values as Python objects)."""
    if not overrides:
        return []
    if isinstance(overrides, dict):
        return [(str(k), v if isinstance(v, str) else yaml.safe_dump(v, default_flow_style=True).strip()
                 .removesuffix("...").strip()) for k, v in overrides.items()]
    return [parse_override(o) if isinstance(o, str) else (str(o[0]), str(o[1])) for o in overrides]


def load_spec(path, overrides=None) -> Spec:
    """Read, validate and type a spec; every mistake is a `SpecError` at file:line: key.path. `overrides`
    ('KEY=VALUE' strings, or a {dotted key: value} mapping) replace entries of the YAML before it is checked,
    and an error in one of them names it."""
    file = os.fspath(path)
    node, ctx = _read_document(file)
    if node is None:
        raise SpecError(Loc(file, 1, TOP), "the spec is empty", "start it with 'hybridc: 1'")
    changes = normalise_overrides(overrides)
    try:
        spec = _spec(_Node(ctx, node, ""), changes)
        check_cycle(spec)
    except SpecError as exc:
        raise _named(exc, changes) from None
    spec.overrides = [f"{k}={v}" for k, v in changes]
    return spec


def _named(exc: SpecError, changes: list) -> SpecError:
    """The error, saying which --set it comes from when its key path lies under an overridden key."""
    path = getattr(exc.loc, "path", "") or ""
    for key, value in reversed(changes):
        if path == key or path.startswith(key + ".") or path.startswith(key + "["):
            hint = f"set by --set {key}={value}" + (f"; {exc.hint}" if exc.hint else "")
            return SpecError(exc.loc, exc.message, hint)
    return exc
