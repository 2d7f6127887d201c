"""The MuJoCo model (MJCF) of a hybrid system, built from the same URDF tree and spec as hybridc's own model.

* Bodies and joints: the tree of model/multibody.py, one body per 1-DOF joint with the inertia pinocchio merged
  into it (fixed URDF joints folded in). The base joints are the spec's: a planar base is three joints (slide x,
  slide z, hinge y), a floating base six (slides x, y, z, hinges z, y, x) in one body, which MuJoCo composes in
  order exactly as pinocchio's composite joint does. So MuJoCo's qpos and qvel are hybridc's q and dq, and its
  mass matrix and bias forces are pinocchio's (tests/test_mujoco.py, 1e-10 on random states).
* URDF joint limits are MuJoCo joint limits; springs are joint stiffness, springref and damping; every actuated
  coordinate has a motor whose control range is the spec's torque bound (a motor saturates).
* Contact: a sphere of radius `CONTACT_RADIUS` at every contact point of the spec (the domains' contacts and
  the touchdown guards' points); a flat contact with a `zmp` sole gets one at each corner of its sole instead.
  The floor is the spec's ground, lowered by the radius along its normal, so a sphere touches it exactly when its
  point reaches the ground. Only these
  spheres collide, and only with the floor. Friction μ is the spec's (the physical one, without the design
  margin); MuJoCo's elliptic cone where the spec uses a cone, its pyramid otherwise.
* Soft contact (MuJoCo's solver): `SOLREF` = (time constant 5 ms, damping ratio 1), `SOLIMP` = (0.95, 0.99,
  1 mm); time step `TIMESTEP` = 0.5 ms (MuJoCo asks for a time constant of at least twice the step), the
  `implicitfast` integrator (the springs' and joints' damping implicit).
* Variations for robustness figures (robustness.py), the controller keeping the nominal model: a terrace (the
  ground beyond a line across world x raised or lowered), a body's mass and inertia scaled, another μ.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import numpy as np

from ..errors import BuildError
from ..model.multibody import BASE_COORDINATES

TIMESTEP = 0.0005  # s
SOLREF = (0.005, 1.0)  # contact time constant (s) and damping ratio
SOLIMP = (0.95, 0.99, 0.001)  # impedance at zero and at full penetration, and that width (m)
CONTACT_RADIUS = 0.001  # m
TERRACE_EXTENT = 100.0  # m: half-length and half-width of a terrace's box


@dataclass
class ContactSet:
    """The contact spheres of one body (a foot): their positions in the body frame, μ and the sole's name."""

    body: int  # coordinate index of the body's joint
    points: list = field(default_factory=list)  # body-frame positions
    friction: float = 1.0
    names: list = field(default_factory=list)  # spec point names on this body


@dataclass(frozen=True)
class Terrace:
    """The ground beyond the line x = `edge` (on the side `forward` = +1 or -1 of it) at `height` (m) instead of 0:
    a step up (height > 0) or down (< 0) across world x."""

    edge: float
    height: float
    forward: int = 1


@dataclass
class MujocoModel:
    xml: str
    model: object  # mujoco.MjModel
    body_of_joint: list  # MuJoCo body id of each coordinate's body
    actuated: list  # coordinate index of each motor
    contact_sets: dict  # body coordinate -> ContactSet
    geom_body: dict  # MuJoCo geom id -> body coordinate, for the contact spheres
    floor: int  # geom id of the floor
    ground: frozenset = frozenset()  # geom ids of the ground: the floor and a terrace's box
    ground_low: float = 0.0  # height of the lowest ground (a terrace below the floor lowers it)


def import_mujoco():
    """The mujoco module, or the user's error of a missing optional dependency."""
    try:
        import mujoco
    except ImportError:
        raise BuildError("the MuJoCo engine needs the mujoco package: pip install 'hybridc[mujoco]'") from None
    return mujoco


def _quat(R) -> str:
    """A rotation matrix as MuJoCo's (w, x, y, z)."""
    mujoco = import_mujoco()
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, dtype=float).reshape(9))
    return _vec(q)


def _vec(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def _point_in_body(mb, link: str, offset) -> tuple:
    """(coordinate index of the body a link is fixed to, position of link ∘ offset in that body's frame)."""
    ln = mb.links[link]
    return ln.joint, np.asarray(ln.translation) + np.asarray(ln.rotation) @ np.asarray(offset, dtype=float)


def contact_sets(system) -> dict:
    """The spheres of every body that touches the ground in the spec: the corners of the soles of flat contacts,
    then the contact and guard points of bodies without a sole."""
    mb = system.model
    sets: dict = {}
    contacts = [c for dom in system.domains for c in dom.contacts]
    mu = min((float(c.friction) for c in contacts), default=1.0)

    def add(point, corners, friction):
        body, p = _point_in_body(mb, point.link, point.offset)
        s = sets.setdefault(body, ContactSet(body, friction=friction))
        s.friction = min(s.friction, friction)
        if point.name not in s.names:
            s.names.append(point.name)
        R = np.asarray(mb.links[point.link].rotation)
        for x, y in corners:
            c = p + R @ np.array([x, y, 0.0])
            if not any(np.allclose(c, o) for o in s.points):
                s.points.append(c)

    for c in contacts:
        if c.type == "planar" and c.zmp and "x" in c.zmp:
            add(c.point, [(x, y) for x in c.zmp["x"] for y in c.zmp.get("y", (0.0, 0.0))], float(c.friction))
    soles = set(sets)
    points = [(c.point, float(c.friction)) for c in contacts]
    points += [(e.guard_point, mu) for e in system.edges if e.guard_point is not None]
    for point, friction in points:
        if _point_in_body(mb, point.link, point.offset)[0] not in soles:
            add(point, [(0.0, 0.0)], friction)
    return sets


def torque_bounds(system, problem) -> dict:
    """coordinate -> (lower, upper) torque bound: the first domain's that actuates it."""
    out = {}
    for dom in system.domains:
        s0 = problem.node_slices[(dom.index, 0)]["u"]
        for k, j in enumerate(dom.actuated):
            out.setdefault(j, (float(problem.x_lb[s0][k]), float(problem.x_ub[s0][k])))
    return out


def _terrace_xml(t: Terrace, friction: float) -> str:
    """A box whose top is the higher of the two levels, on its side of the edge (the floor plane is the lower)."""
    side = t.forward if t.height > 0 else -t.forward
    top = max(t.height, 0.0) - CONTACT_RADIUS
    depth = abs(t.height) + 1.0
    centre = (t.edge + side * TERRACE_EXTENT, 0.0, top - depth / 2)
    return (f'    <geom name="terrace" type="box" size="{TERRACE_EXTENT!r} {TERRACE_EXTENT!r} {depth / 2!r}" '
            f'pos="{_vec(centre)}" contype="0" conaffinity="1" condim="3" friction="{friction!r} 0 0"/>\n')


def build_model(system, problem=None, *, terrace: Terrace | None = None, mass_scale: dict | None = None,
                friction: float | None = None) -> MujocoModel:
    """The MJCF of the system, compiled by MuJoCo; with the NLP's layout `problem`, the motors' torque bounds.
    Variations of the plant (none by default): a `terrace`, the mass and inertia of the body of coordinate i
    times `mass_scale[i]`,
    every contact's μ `friction` instead of the spec's."""
    mujoco = import_mujoco()

    mb = system.model
    if system.added_masses:
        raise BuildError("the MuJoCo model does not represent the spec's added masses (point masses acting along "
                         "chosen axes only); simulate this spec with hybridc's own engine")
    springs = {mb.index(s.joint): s for s in system.springs}
    scale = mass_scale or {}
    sets = contact_sets(system)
    if not sets:
        raise BuildError("the spec has no contact points: nothing would touch the ground in MuJoCo")
    if friction is not None:
        for s in sets.values():
            s.friction = float(friction)
    cone = "elliptic" if any(c.friction_model == "cone" for d in system.domains for c in d.contacts) else "pyramidal"
    base = [name for name, _, _ in BASE_COORDINATES[mb.base]]
    n_base = len(base)
    children: dict = {}
    for i, j in enumerate(mb.joints):
        if i >= n_base:
            parent = j.parent if j.parent >= n_base else (n_base - 1 if n_base else -1)
            children.setdefault(parent, []).append(i)

    def joint_xml(i) -> str:
        j = mb.joints[i]
        kind = "slide" if j.kind == "prismatic" else "hinge"
        attrs = f'name={quoteattr(j.name)} type="{kind}" axis="{_vec(j.axis)}"'
        if np.isfinite(j.lower) and np.isfinite(j.upper) and i >= n_base:
            attrs += f' limited="true" range="{j.lower!r} {j.upper!r}"'
        if i in springs:
            s = springs[i]
            attrs += f' stiffness="{s.stiffness!r}" damping="{s.damping!r}" springref="{s.rest!r}"'
        return f"<joint {attrs}/>"

    def inertial_xml(j, scale=1.0) -> str:
        inertia = scale * np.asarray(j.inertia)
        full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
        return f'<inertial pos="{_vec(j.com)}" mass="{scale * j.mass!r}" fullinertia="{_vec(full)}"/>'

    def geoms_xml(i) -> str:
        s = sets.get(i)
        if s is None:
            return ""
        return "".join(f'<geom name="contact_{mb.joints[i].name}_{k}" type="sphere" size="{CONTACT_RADIUS!r}" '
                       f'pos="{_vec(p)}" contype="1" conaffinity="0" condim="3" friction="{s.friction!r} 0 0"/>'
                       for k, p in enumerate(s.points))

    def body_xml(i, indent) -> str:
        j = mb.joints[i]
        pad = "  " * indent
        inner = joint_xml(i) + inertial_xml(j, scale.get(i, 1.0)) + geoms_xml(i)
        kids = "".join(body_xml(c, indent + 1) for c in children.get(i, []))
        return (f'{pad}<body name={quoteattr(j.name + "_body")} pos="{_vec(j.translation)}" '
                f'quat="{_quat(j.rotation)}">{inner}\n{kids}{pad}</body>\n')

    if n_base:
        first, last = mb.joints[0], mb.joints[n_base - 1]
        inner = "".join(joint_xml(i) for i in range(n_base)) + inertial_xml(last, scale.get(n_base - 1, 1.0)) \
            + geoms_xml(n_base - 1)
        kids = "".join(body_xml(c, 3) for c in children.get(n_base - 1, []))
        tree = (f'    <body name="base" pos="{_vec(first.translation)}" quat="{_quat(first.rotation)}">{inner}\n'
                f'{kids}    </body>\n')
    else:
        tree = "".join(body_xml(c, 2) for c in children.get(-1, []))
    bounds = torque_bounds(system, problem) if problem is not None else \
        {j: (-np.inf, np.inf) for j in sorted({j for d in system.domains for j in d.actuated})}
    motors = "".join(
        f'    <motor name={quoteattr("motor_" + mb.joints[j].name)} joint={quoteattr(mb.joints[j].name)} gear="1"'
        + (f' ctrllimited="true" ctrlrange="{lo!r} {hi!r}"' if np.isfinite(lo) and np.isfinite(hi) else "")
        + "/>\n" for j, (lo, hi) in sorted(bounds.items()))
    mu_floor = min(s.friction for s in sets.values())
    low = min(terrace.height, 0.0) if terrace is not None else 0.0
    extra = _terrace_xml(terrace, mu_floor) if terrace is not None else ""
    ground = np.array(system.ground.frame)
    floor_pos = np.array([0.0, 0.0, system.ground.height + low]) - CONTACT_RADIUS * ground[:, 2]
    xml = f"""<mujoco model={quoteattr(system.name)}>
  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>
  <option timestep="{TIMESTEP!r}" gravity="0 0 {-system.gravity!r}" integrator="implicitfast" cone="{cone}"/>
  <default><geom solref="{_vec(SOLREF)}" solimp="{_vec(SOLIMP)}"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" pos="{_vec(floor_pos)}" quat="{_quat(ground)}" contype="0"
          conaffinity="1" condim="3" friction="{mu_floor!r} 0 0"/>
{extra}{tree}  </worldbody>
  <actuator>
{motors}  </actuator>
</mujoco>
"""
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        raise BuildError(f"MuJoCo does not accept the model of {system.name}: {str(exc).splitlines()[0]}") from None
    body_of_joint = [model.jnt_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name)]
                     for j in mb.joints]
    for i, j in enumerate(mb.joints):  # the controller reads qpos as hybridc's q
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        if model.jnt_qposadr[jid] != i or model.jnt_dofadr[jid] != i:
            raise BuildError(f"MuJoCo ordered the joints of {system.name} differently from hybridc ({j.name} is "
                             f"coordinate {i}, MuJoCo's {model.jnt_qposadr[jid]})")
    geom_body = {}
    for i, s in sets.items():
        for k in range(len(s.points)):
            geom_body[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"contact_{mb.joints[i].name}_{k}")] = i
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    ground = {floor} | ({mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "terrace")} if terrace else set())
    return MujocoModel(xml, model, body_of_joint, [j for j, _ in sorted(bounds.items())], sets, geom_body, floor,
                       frozenset(ground), low)


def mass_matrix_and_bias(mm: MujocoModel, q, dq) -> tuple:
    """MuJoCo's M(q), bias forces c(q, dq) (Coriolis, centrifugal, gravity) and passive forces (springs,
    damping)."""
    mujoco = import_mujoco()
    m = mm.model
    d = mujoco.MjData(m)
    d.qpos[:] = q
    d.qvel[:] = dq
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M, d.qfrc_bias.copy(), (d.qfrc_spring + d.qfrc_damper).copy()
