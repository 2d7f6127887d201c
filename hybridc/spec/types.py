"""Typed form of a hybridc spec (language version 1).

Every node keeps the `Loc` (file, line, key path) it came from, so that any later check can point the user at
the exact place in their YAML. The names follow the paper (Hereid et al. 2018): domains, edges, guards,
resets, holonomic constraints, admissibility, outputs, phase variable, cardinal nodes.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional


@dataclass(frozen=True)
class Loc:
    """Where a value came from: file, 1-based line, and the key path inside the document."""

    file: str
    line: int
    path: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.path}"


class Name(str):
    """A name read from the spec (joint, coordinate, point, domain ...): a plain `str` that also remembers the
    `Loc` it was written at, so that a later check (e.g. against the URDF) can point at the exact entry.
    Compares and hashes like the string; `loc` is None for names not read from a file."""

    def __new__(cls, value: str, loc: Optional[Loc] = None):
        self = super().__new__(cls, value)
        self.loc = loc
        return self

    def __reduce__(self):
        return (Name, (str(self), self.loc))


def loc_of(value, default: Optional[Loc] = None) -> Optional[Loc]:
    """The Loc of a `Name` (or of any object with a `loc`), else `default`."""
    return getattr(value, "loc", None) or default


# A linear combination of generalized coordinates, {coordinate name: coefficient}.
Linear = dict


@dataclass
class Point:
    """A named point rigidly attached to a link (contact points, swing-foot points, hip ...)."""

    name: str
    link: str
    offset: tuple  # (x, y, z) in the link frame, metres
    loc: Loc


@dataclass
class Spring:
    """A passive joint with a linear spring-damper: tau = -stiffness (q - rest) - damping dq."""

    joint: str
    stiffness: float  # N/m or N m/rad
    damping: float  # N s/m or N m s/rad
    rest: float
    loc: Loc


@dataclass
class Robot:
    urdf: str  # absolute path, resolved against the spec's directory
    base: str  # 'fixed' | 'planar' | 'floating'
    gravity: float  # m/s^2, along -z
    points: dict  # name -> Point
    springs: list  # [Spring]
    loc: Loc


@dataclass
class Contact:
    """A contact with the ground that holds a point (eq. 3–8).

    type 'point' holds the point's position: 2 constraints for a planar base (x, z), 3 otherwise.
    The wrench λ has one component per held coordinate; admissibility: normal force >= 0 and friction.
    """

    name: str
    point: str
    type: str  # 'point' (v1); 'line' and 'planar' are reserved
    friction: float  # mu
    friction_model: str  # 'pyramid' | 'cone'
    loc: Loc


@dataclass
class Holonomic:
    """An extra holonomic constraint that holds one generalized coordinate at a constant value."""

    name: str
    coordinate: str
    loc: Loc


@dataclass
class Unilateral:
    """h_v(q) >= min: a coordinate (x/y/z) of a point's position, e.g. swing-foot height (eq. 5)."""

    name: str
    point: str
    axis: str  # 'x' | 'y' | 'z'
    min: float
    loc: Loc


@dataclass
class PhaseVariable:
    """State-based phase θ(q) = c·q, normalised to τ = (θ - θ+)/(θ- - θ+) over the domain."""

    linear: Linear
    direction: str  # 'increasing' | 'decreasing'
    loc: Loc


@dataclass
class Output:
    """A position-modulating output y2^a(q) (relative degree 2), here a linear combination of coordinates."""

    name: str
    linear: Linear
    loc: Loc


@dataclass
class Outputs:
    epsilon: float  # output-dynamics gain ε of eqs. (20)–(21), 1/s
    bezier_order: int
    position: list  # [Output]
    loc: Loc


@dataclass
class Domain:
    name: str
    cardinal_nodes: int
    actuated: list  # joint names
    contacts: list  # [Contact]
    holonomic: list  # [Holonomic]
    unilateral: list  # [Unilateral]
    phase_variable: PhaseVariable
    outputs: Outputs
    loc: Loc


@dataclass
class Guard:
    """H_e = 0 crossed in the given direction (eq. 12): a coordinate of a point's position."""

    point: str
    axis: str
    direction: str  # 'falling' | 'rising'
    min_speed: float  # |dH/dt| >= min_speed in that direction at the last node (eq. 34f, made non-strict)
    loc: Loc


@dataclass
class Relabel:
    """The linear relabelling map R (eq. 15): swapped coordinate pairs and sign flips."""

    swap: list  # [(a, b)]
    negate: list  # [name]
    loc: Loc


@dataclass
class Reset:
    impact: str  # 'plastic' | 'none'
    relabel: Relabel
    free: list  # coordinates the position reset leaves free (translation invariance, e.g. BasePosX)
    loc: Loc


@dataclass
class Edge:
    name: str
    source: str
    target: str
    guard: Guard
    reset: Reset
    loc: Loc


@dataclass
class CostTerm:
    type: str  # 'torque_squared'
    weight: float
    loc: Loc


@dataclass
class AverageVelocity:
    """(p(q at end of cycle) - p(q at start)) / period = value, for one axis of a point."""

    point: str
    axis: str
    value: float
    loc: Loc


@dataclass
class Bound:
    lower: float
    upper: float
    loc: Loc


@dataclass
class Bounds:
    torque: dict  # joint name (or 'all') -> Bound
    duration: dict  # domain name (or 'all') -> Bound
    coordinates: dict  # coordinate name (or 'all') -> Bound
    velocities: dict  # coordinate name (or 'all') -> Bound
    loc: Loc


@dataclass
class Solver:
    max_iter: int
    tol: float
    constr_viol_tol: float
    linear_solver: str  # 'mumps' | 'spral'
    hessian: str  # 'exact' | 'limited-memory'
    print_level: int
    options: dict  # extra IPOPT options, passed verbatim
    loc: Loc


@dataclass
class InitialGuess:
    type: str  # 'nominal' | 'random' | 'file'
    seed: int
    path: Optional[str]
    loc: Loc


@dataclass
class Spec:
    version: int
    name: str
    file: str  # absolute path of the spec
    robot: Robot
    domains: dict  # name -> Domain, in the order of the file
    edges: list  # [Edge]
    cost: list  # [CostTerm]
    constraints: list  # [AverageVelocity]
    bounds: Bounds
    solver: Solver
    initial_guess: InitialGuess
    verify_tolerance: float
    loc: Loc = field(default=None)
