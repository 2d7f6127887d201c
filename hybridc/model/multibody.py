"""The robot as a kinematic tree of 1-DOF joints, read from the URDF by pinocchio.

pinocchio parses the URDF into the model and serves as the numerical oracle (its structure is checked first,
by hybridc/model/urdf.py, so that a broken URDF is a one-line error). The project's
own tree expands the base into 1-DOF joints (eq. 2): planar base = PX, PZ, RY; floating base = PX, PY, PZ and
Z-Y-X Euler angles RZ, RY, RX, smooth over a walking gait because the torso never pitches to ±90°. Every
generalized coordinate is then one revolute or prismatic joint, q and dq have the same size, and q is laid out
exactly as pinocchio's q for the same model (continuous joints, which pinocchio stores as cos/sin, are mapped
by `to_pinocchio_q`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import SpecError
from ..fileio import captured_output
from ..spec.types import loc_of
from .urdf import root_joint, urdf_problem, without_root_joint_xml

BASE_COORDINATES = {
    "fixed": [],
    "planar": [("BasePosX", "prismatic", (1, 0, 0)), ("BasePosZ", "prismatic", (0, 0, 1)),
               ("BaseRotY", "revolute", (0, 1, 0))],
    "floating": [("BasePosX", "prismatic", (1, 0, 0)), ("BasePosY", "prismatic", (0, 1, 0)),
                 ("BasePosZ", "prismatic", (0, 0, 1)), ("BaseRotZ", "revolute", (0, 0, 1)),
                 ("BaseRotY", "revolute", (0, 1, 0)), ("BaseRotX", "revolute", (1, 0, 0))],
}

_PIN_BASE_PARTS = {
    ("prismatic", (1, 0, 0)): pin.JointModelPX, ("prismatic", (0, 1, 0)): pin.JointModelPY,
    ("prismatic", (0, 0, 1)): pin.JointModelPZ, ("revolute", (1, 0, 0)): pin.JointModelRX,
    ("revolute", (0, 1, 0)): pin.JointModelRY, ("revolute", (0, 0, 1)): pin.JointModelRZ,
}


@dataclass
class Joint:
    """One generalized coordinate: the joint between body `parent` (-1 = world) and its own body."""

    name: str
    kind: str  # 'revolute' | 'prismatic'
    axis: np.ndarray  # unit axis in the joint frame
    parent: int
    rotation: np.ndarray  # placement of the joint frame in the parent body frame
    translation: np.ndarray
    mass: float  # inertia of the body that moves with this joint
    com: np.ndarray  # in the body frame
    inertia: np.ndarray  # 3x3 about the COM, body frame
    pin_joint: int  # pinocchio joint id this coordinate belongs to
    pin_idx_q: int  # index into pinocchio's q (continuous joints use two entries)
    continuous: bool = False
    lower: float = -np.inf
    upper: float = np.inf


@dataclass
class Link:
    """A URDF link: rigidly attached to the body of `joint` (-1 = world) at a fixed placement."""

    name: str
    joint: int
    rotation: np.ndarray
    translation: np.ndarray


@dataclass
class Multibody:
    name: str
    base: str
    joints: list  # [Joint], index = coordinate index
    links: dict  # name -> Link
    pin_model: object = field(repr=False)
    actuable: list = field(default_factory=list)  # URDF joint names (non-base coordinates)

    @property
    def coordinates(self) -> list:
        return [j.name for j in self.joints]

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def total_mass(self) -> float:
        return float(sum(j.mass for j in self.joints))

    @property
    def held(self) -> dict:
        """{link: mass of the body they make} of the links held to the world (a fixed base's root body)."""
        mass = float(self.pin_model.inertias[0].mass)  # pinocchio merges them into the universe's inertia
        return {name: mass for name, link in self.links.items() if link.joint == -1}

    def index(self, name: str) -> int:
        return self.coordinates.index(name)

    def to_pinocchio_q(self, q) -> np.ndarray:
        """Our q (one angle per joint) as pinocchio's q (cos/sin for continuous joints)."""
        out = np.zeros(self.pin_model.nq)
        for i, j in enumerate(self.joints):
            if j.continuous:
                out[j.pin_idx_q], out[j.pin_idx_q + 1] = np.cos(q[i]), np.sin(q[i])
            else:
                out[j.pin_idx_q] = q[i]
        return out


# pinocchio's names of the URDF joint types that hybridc's base replaces
_URDF_TYPES = {"JointModelFreeFlyer": "floating", "JointModelPlanar": "planar"}


def root_joint_mismatch(found, urdf: str, base: str) -> tuple:
    """(message, hint) for a URDF whose root joint `found` says another base than the spec's `base`."""
    where = f"the URDF's root joint '{found.joint}' (line {found.line} of '{urdf}')"
    if found.base is None:
        normal = ", ".join(f"{v:g}" for v in found.axis)
        return (f"{where} is planar with normal ({normal}); hybridc's planar base moves in the x-z plane (normal "
                "0 1 0)", "turn the robot so that it walks along x with z up, or use base: floating")
    return (f"expected base: {found.base}, got '{base}': {where} is {found.type}"
            + (" in the x-z plane" if found.type == "planar" else ""),
            f"base: {found.base} is the way (hybridc's own base then replaces the joint and the link "
            f"'{found.link}')")


def _base_joint(base: str):
    if base == "fixed":
        return None
    comp = pin.JointModelComposite()
    for _, kind, axis in BASE_COORDINATES[base]:
        comp.addJoint(_PIN_BASE_PARTS[(kind, axis)]())
    return comp


def _joint_axis(jm) -> tuple:
    short = jm.shortname()
    for letter, axis in (("X", (1.0, 0, 0)), ("Y", (0, 1.0, 0)), ("Z", (0, 0, 1.0))):
        if short in (f"JointModelR{letter}", f"JointModelP{letter}", f"JointModelRUB{letter}"):
            return ("prismatic" if short.startswith("JointModelP") else "revolute"), np.array(axis)
    if short in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
        return "revolute", np.array(jm.extract().axis, dtype=float)
    if short == "JointModelPrismaticUnaligned":
        return "prismatic", np.array(jm.extract().axis, dtype=float)
    return None, None


def load_multibody(urdf_path: str, base: str, loc=None) -> Multibody:
    """Build the tree from a URDF. A URDF of the wrong structure (model/urdf.py) is the user's error at the Loc of
    `urdf_path`, named as the spec wrote it, when that is a `SpecPath`; one that pinocchio cannot read, at `loc`."""
    written = getattr(urdf_path, "written", urdf_path)
    found = root_joint(urdf_path)
    if found is not None and found.base != base:
        raise SpecError(loc_of(base, loc), *root_joint_mismatch(found, written, base))
    problem = urdf_problem(urdf_path, base)
    if problem is not None:
        raise SpecError(loc_of(urdf_path, loc), f"cannot read URDF '{written}': {problem}")
    root = _base_joint(base)
    try:
        with captured_output(2) as console:  # urdfdom reports its parse errors on stderr, several lines each
            if found is not None:  # the URDF's own root joint is what `base` says: hybridc's base replaces it
                model = pin.buildModelFromXML(without_root_joint_xml(urdf_path, found), root)
            elif root is not None:
                model = pin.buildModelFromUrdf(urdf_path, root)
            else:
                model = pin.buildModelFromUrdf(urdf_path)
    except (RuntimeError, ValueError) as exc:
        lines = [ln.strip() for ln in console.text.splitlines() if ln.strip().startswith("Error:")]
        first = lines[0][len("Error:"):].strip() if lines else \
            (str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__)
        raise SpecError(loc, f"cannot read URDF '{urdf_path}': {first}") from None

    joints: list[Joint] = []
    pin_to_body: dict[int, int] = {0: -1}  # pinocchio joint id -> index of our body carrying its inertia
    actuable: list[str] = []
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        parent = pin_to_body[model.parents[jid]]
        placement = model.jointPlacements[jid]
        inertia = model.inertias[jid]
        mass, com, icom = float(inertia.mass), np.array(inertia.lever), np.array(inertia.inertia)
        if jm.shortname() == "JointModelComposite":
            parts = BASE_COORDINATES[base]
            for k, (name, kind, axis) in enumerate(parts):
                last = k == len(parts) - 1
                joints.append(Joint(
                    name=name, kind=kind, axis=np.array(axis, dtype=float), parent=parent,
                    rotation=placement.rotation.copy() if k == 0 else np.eye(3),
                    translation=placement.translation.copy() if k == 0 else np.zeros(3),
                    mass=mass if last else 0.0, com=com if last else np.zeros(3),
                    inertia=icom if last else np.zeros((3, 3)), pin_joint=jid, pin_idx_q=jm.idx_q + k))
                parent = len(joints) - 1
            pin_to_body[jid] = parent
            continue
        kind, axis = _joint_axis(jm)
        if kind is None or jm.nv != 1:
            urdf_type = _URDF_TYPES.get(jm.shortname(), jm.shortname())
            raise SpecError(loc, f"joint '{model.names[jid]}' of '{urdf_path}' is {urdf_type}, which hybridc "
                                 "supports only as the joint from a massless root link (the world) to the robot, "
                                 "where `base` stands for it", "use revolute, continuous or prismatic joints")
        joints.append(Joint(
            name=model.names[jid], kind=kind, axis=axis, parent=parent, rotation=placement.rotation.copy(),
            translation=placement.translation.copy(), mass=mass, com=com, inertia=icom, pin_joint=jid,
            pin_idx_q=jm.idx_q, continuous=jm.nq == 2,
            lower=float(model.lowerPositionLimit[jm.idx_q]) if jm.nq == 1 else -np.inf,
            upper=float(model.upperPositionLimit[jm.idx_q]) if jm.nq == 1 else np.inf))
        actuable.append(model.names[jid])
        pin_to_body[jid] = len(joints) - 1

    links = {}
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY:
            links[frame.name] = Link(frame.name, pin_to_body[frame.parentJoint],
                                     frame.placement.rotation.copy(), frame.placement.translation.copy())
    return Multibody(name=model.name, base=base, joints=joints, links=links, pin_model=model, actuable=actuable)
