"""Typed form of a hybridc spec (language version 1).

Every node keeps the `Loc` (file, line, key path) it came from, so that any later check can point the user at
the exact place in their YAML. The names follow the paper (Hereid et al. 2018): domains, edges, guards,
resets, holonomic constraints, admissibility, outputs, phase variable, cardinal nodes.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

# Fields marked RUNTIME are values the compiled problem takes at solve time (bounds, targets, weights, solver
# options, the initial guess): changing one does not change the generated code, so `solve(overrides=...)` and
# `--set` on a cached build skip the symbolic, generate and compile stages. FINITENESS marks limits whose
# values are runtime but whose finiteness decides whether a constraint row exists. Everything else is structure.
RUNTIME = {"runtime": "value"}
FINITENESS = {"runtime": "finiteness"}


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


class SpecPath(Name):
    """A file named in the spec: the path resolved against the directory of the file that names it, as a plain
    `str`, that also remembers the path as written (`written`) and where (`loc`), so that the stage that reads
    the file (e.g. the model's URDF) can report a problem with it in the spec's own words."""

    def __new__(cls, value: str, loc: Optional[Loc] = None, written: Optional[str] = None):
        self = super().__new__(cls, value, loc)
        self.written = value if written is None else written
        return self

    def __reduce__(self):
        return (SpecPath, (str(self), self.loc, self.written))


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
class AddedMass:
    """Inertia outside the URDF tree: a point mass that moves with a named point along some world axes only,
    kinetic energy ½ m Σ_a ṗ_a², as the boom that holds DURUS in the sagittal plane (Sec. V-C). Its weight acts
    along -z only if `weight` is set (z then among the axes); by default whatever guides it carries it."""

    name: str
    point: str
    mass: float  # kg
    axes: list  # ['x', 'z', ...], distinct
    weight: bool
    loc: Loc


@dataclass
class Robot:
    urdf: SpecPath  # absolute path, resolved against the spec's directory
    base: str  # 'fixed' | 'planar' | 'floating'
    gravity: float  # m/s^2, along -z
    points: dict  # name -> Point
    springs: list  # [Spring]
    loc: Loc
    added_masses: list = field(default_factory=list)  # [AddedMass]


@dataclass
class Contact:
    """A contact with the ground that holds a point, and for line/planar contacts the link's orientation (eq. 3).

    type 'point' holds the point's position: 2 constraints (x, z) for a planar base, 3 otherwise;
    'line' also holds roll and yaw of the point's link (it may pitch about the line, e.g. a toe edge);
    'planar' holds the whole orientation (a flat foot, Example 2). λ has one component per held quantity:
    forces at the point, then moments. Admissibility (eqs. 6–8): normal force >= 0, friction (pyramid or cone),
    torsional friction |m_z| <= γ f_z, ZMP (centre of pressure inside the sole).
    """

    name: str
    point: str
    type: str  # 'point' | 'line' | 'planar'
    friction: float  # mu
    friction_model: str  # 'pyramid' | 'cone'
    loc: Loc
    torsional_friction: Optional[float] = None  # γ of eq. (7); None: no torsional limit
    zmp: Optional[dict] = None  # {'x': Bound, 'y': Bound}: sole extent about the point in the link frame (eq. 8)
    # or a convex support polygon instead of the box: its corners [(x, y)], counter-clockwise, about the point in
    # the link frame, or the names of points of the link whose convex hull it is (resolved with the model)
    zmp_polygon: Optional[list] = None
    zmp_points: Optional[list] = None
    friction_margin: float = 0.0  # the gait is designed with μ - margin, so that it does not ride the limit
@dataclass
class Holonomic:
    """An extra (bilateral) holonomic constraint: one generalized coordinate held at a constant value, or some
    components of a point: world position axes x/y/z and the link's orientation components roll/pitch/yaw, as a
    contact holds them, but with no admissibility (a boom or a rail, Sec. V-C)."""

    name: str
    coordinate: Optional[str]
    loc: Loc
    point: Optional[str] = None
    hold: list = field(default_factory=list)  # ['y', 'roll', 'yaw'] for a point


@dataclass
class Unilateral:
    """h_v(q) >= min: a coordinate (x/y/z) of a point's position, e.g. swing-foot height (eq. 5)."""

    name: str
    point: str
    axis: str  # 'x' | 'y' | 'z'
    min: float = field(metadata=RUNTIME)
    loc: Loc = None


@dataclass
class PhaseVariable:
    """State-based phase θ(q) = c·q, normalised to τ = (θ - θ+)/(θ- - θ+).

    A phase variable defined inline in a domain spans that domain: τ = 0 at its first node, 1 at its last.
    One defined under `phase_variables` and named by several consecutive domains spans all of them, so that
    outputs shared by those domains (eq. 39) follow one Bézier polynomial across the domain switches."""

    linear: Linear
    direction: str  # 'increasing' | 'decreasing'
    loc: Loc
    name: Optional[str] = None  # the `phase_variables` key, or None for an inline one


@dataclass
class Output:
    """An actual output y^a(q): a linear combination of generalized coordinates and of point coordinates
    (keys `coordinate` or `point.x|y|z`), e.g. the nonstance-foot outputs of Sec. V-B."""

    name: str
    linear: Linear
    loc: Loc


@dataclass
class Outputs:
    epsilon: float  # output-dynamics gain ε of eqs. (20)–(21), 1/s
    bezier_order: int
    position: list  # [Output], relative degree 2, desired values Bézier polynomials in τ
    loc: Loc
    velocity: Optional[Output] = None  # y1 of eq. (17): d/dt y1^a(q) tracks a constant desired velocity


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
    """H_e = 0 crossed in the given direction (eq. 12): a coordinate of a point's position (eq. 47), or the
    normal force of a contact of the source domain (eq. 46)."""

    point: Optional[str]
    axis: Optional[str]
    direction: str  # 'falling' | 'rising'
    # |dH/dt| >= min_speed in that direction at the last node (eq. 34f, made non-strict)
    min_speed: float = field(metadata=RUNTIME)
    loc: Loc = None
    contact: Optional[str] = None  # a contact name of the source domain: H = its normal force
    # with `contact` (a sole): H = the normal force on that edge of the sole, heel/toe/left/right (eq. 46)
    edge: Optional[str] = None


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
    impulse: str = "admissible"  # whose impulse is compressive and in its pyramid: 'admissible' (every contact's),
    # 'landing' (the contact that the guard's point lands on), 'free' (none: eq. 38 alone)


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
    """'torque_squared': ∫ ||u||² dt. 'cost_of_transport': ∫ Σ|u_j dq_j| dt / (m g d) (eq. 49), |·| smoothed as
    sqrt(x² + s²) - s with s = `smoothing` (W); d is the displacement of coordinate `distance` over the cycle."""

    type: str
    weight: float = field(metadata=RUNTIME)
    loc: Loc = None
    distance: Optional[str] = None  # cost_of_transport: the coordinate whose displacement is d
    smoothing: float = field(default=0.01, metadata=RUNTIME)


@dataclass
class AverageVelocity:
    """(p(q at end of cycle) - p(q at start)) / period = value, for one axis of a point."""

    point: str
    axis: str
    value: float = field(metadata=RUNTIME)
    loc: Loc = None


@dataclass
class StepLength:
    """p(q at end of cycle) - p(q at start) = value, for one axis of a point: the step length of a one-step cycle
    when the point is one that relabelling maps to itself (the hip, the pelvis)."""

    point: str
    axis: str
    value: float = field(metadata=RUNTIME)
    loc: Loc = None


@dataclass
class PathConstraint:
    """A physical constraint evaluated at chosen nodes of chosen domains (eqs. 50–52):
    'orientation' of a link (Z-Y-X Euler angles roll, pitch, yaw), 'point_velocity' of a point (x, y, z),
    'point_position' of a point (x, y, z in the world, or of p - p_ref for `relative_to` a point ref),
    'output' value of a named output of the domain."""

    type: str  # 'orientation' | 'point_velocity' | 'point_position' | 'output'
    target: str  # link, point or output name
    domains: list  # domain names; empty = every domain (that has the output, for 'output')
    nodes: str  # 'all' | 'first' | 'middle' | 'last'
    lower: list = field(metadata=FINITENESS)
    upper: list = field(metadata=FINITENESS)
    loc: Loc = None
    relative_to: Optional[str] = None  # point_position: the reference point
    limits_loc: Loc = field(default=None, metadata=RUNTIME)  # where `min` is written (a position, not code)

    @property
    def bounded(self) -> list:
        """Indices of the components with a finite limit: the others (e.g. the roll and yaw of a planar robot,
        `min: -.inf, max: .inf`) give no rows."""
        return [k for k, (lo, hi) in enumerate(zip(self.lower, self.upper))
                if lo > float("-inf") or hi < float("inf")]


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
    alpha: dict = field(default_factory=dict)  # output name -> Bound on all its Bézier coefficients
    desired_velocity: Optional["Bound"] = None  # bound on the constant desired velocity of y1 outputs


@dataclass
class Ground:
    """The ground every contact stands on: a plane through (0, 0, height) that climbs along +x at the angle
    `slope` (rad; positive uphill, a rotation of -slope about y). Contacts hold their normal coordinate on it, and
    a height (a guard's or a unilateral constraint's axis z) is measured above it, along its normal."""

    height: float = 0.0
    slope: float = 0.0
    loc: Loc = None


# the runner's Hessian shift is off unless a spec asks for it: it saves DURUS flat three quarters of its
# iterations, but took RABBIT's seed 2 to an infeasible point and DURUS heel-toe to 344 iterations from 210
# (bench/README.md, "The Hessian shift")
HESSIAN_SHIFT = 0.0


@dataclass
class Solver:
    max_iter: int = field(metadata=RUNTIME)
    tol: float = field(metadata=RUNTIME)
    constr_viol_tol: float = field(metadata=RUNTIME)
    linear_solver: str = field(metadata=RUNTIME)  # 'mumps' | 'spral'
    hessian: str = "exact"  # 'exact' | 'limited-memory': generated Hessians or none
    print_level: int = field(default=0, metadata=RUNTIME)
    options: dict = field(default_factory=dict, metadata=RUNTIME)  # extra IPOPT options, passed verbatim
    # the runner's Hessian shift (templates/ipopt_runner.c): the factor by which it shrinks in an iteration that
    # needed no more regularisation; 0 turns it off
    hessian_shift: float = field(default=HESSIAN_SHIFT, metadata=RUNTIME)
    loc: Loc = None


@dataclass
class InitialGuess:
    type: str  # 'nominal' | 'random' | 'file'
    seed: int
    path: Optional[str]
    loc: Loc
    posture: dict = field(default_factory=dict)  # coordinate -> value of the nominal configuration
    noise: float = 1.0  # factor on the amplitudes of the 'random' guess


@dataclass
class Stabilize:
    """The event-based law of the closed loop (simulate/event_law.py): which Bézier coefficients it may change at
    every impact, and the LQR weights of the section's state and of those parameters."""

    outputs: list  # position output names
    loc: Loc
    coefficients: Optional[list] = None  # Bézier indices k >= 2 of each named output; None: 2..M
    state_weight: float = 1.0
    parameter_weight: float = 1.0


@dataclass
class Spec:
    version: int
    name: str = field(metadata=RUNTIME)  # a label (results/<name>/, reports): the generated code does not name it
    file: str = field(metadata=RUNTIME)  # absolute path of the spec
    robot: Robot
    domains: dict  # name -> Domain, in the order of the file
    edges: list  # [Edge]
    cost: list  # [CostTerm]
    constraints: list  # [AverageVelocity | StepLength | PathConstraint]
    bounds: Bounds = field(metadata=RUNTIME)  # on variables: the layout reads them, the kernels do not
    solver: Solver = None
    initial_guess: InitialGuess = field(default=None, metadata=RUNTIME)
    verify_tolerance: float = field(default=1e-6, metadata=RUNTIME)
    loc: Loc = field(default=None)
    phase_variables: dict = field(default_factory=dict)  # name -> PhaseVariable shared by several domains
    # P = (T, α, ...) in one block per domain, or at every node, tied node to node (eqs. 44-45)
    domain_parameters: str = "per_domain"
    overrides: list = field(default_factory=list, metadata=RUNTIME)  # 'KEY=VALUE' entries applied to the file
    # the closed loop's event-based law; the NLP does not depend on it
    stabilize: Optional[Stabilize] = field(default=None, metadata=RUNTIME)
    ground: Ground = field(default_factory=Ground)

    @property
    def parameter_copies(self) -> bool:
        """P is copied at every node and the copies are tied (eqs. 44-45)."""
        return self.domain_parameters == "per_node"
