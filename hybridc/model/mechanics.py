"""Numerical mechanics of the robot and of a domain's quantities at one state, with pinocchio and numpy:
kinematics of points and links, the holonomic constraints η_v (eqs. 9–10) with their Jacobians, the phase
variable, the Bézier virtual constraints (eq. 18), and D(q)q̈ + H(q, q̇) with the springs and added masses.

The initial guess balances its dynamics with it, and the independent verification (hybridc/gait/verify.py)
re-evaluates the NLP's constraints with it, without the generated code. The domain objects (contacts, outputs,
phase variable of a hybrid system's domain) are used by their attributes only.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
import pinocchio as pin

from .numeric import PinocchioModel, skew

LOCAL = pin.ReferenceFrame.LOCAL
WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


# ---------------------------------------------------------------------------------------------------------------
# Kinematics of one state from pinocchio


class Kinematics:
    """Placements, frame velocities and accelerations (q̈ = 0 if not given) and Jacobians at one state (q, q̇, q̈),
    from one pinocchio forward pass on its own data."""

    def __init__(self, pm: PinocchioModel, q, dq=None, ddq=None):
        n = pm.mb.n
        self.pm = pm
        self.model = pm.model
        self.data = self.model.createData()
        self.q = np.asarray(q, dtype=float)
        self.dq = np.zeros(n) if dq is None else np.asarray(dq, dtype=float)
        self.ddq = np.zeros(n) if ddq is None else np.asarray(ddq, dtype=float)
        pq = pm.q(self.q)
        pin.computeJointJacobians(self.model, self.data, pq)
        pin.forwardKinematics(self.model, self.data, pq, self.dq, self.ddq)
        pin.updateFramePlacements(self.model, self.data)

    def _frame(self, link):
        return self.pm.frame(link)

    def point(self, link, offset) -> tuple:
        """World position, velocity and classical acceleration of a point given in a link frame."""
        fid = self._frame(link)
        m = self.data.oMf[fid]
        r = m.rotation @ np.asarray(offset, dtype=float)
        vel = pin.getFrameVelocity(self.model, self.data, fid, WORLD_ALIGNED)
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, fid, WORLD_ALIGNED)
        w = vel.angular
        return (m.translation + r, vel.linear + np.cross(w, r),
                acc.linear + np.cross(acc.angular, r) + np.cross(w, np.cross(w, r)))

    def point_jacobian(self, link, offset) -> np.ndarray:
        """3 x n Jacobian of a point's world position."""
        fid = self._frame(link)
        jac = pin.getFrameJacobian(self.model, self.data, fid, WORLD_ALIGNED)
        r = self.data.oMf[fid].rotation @ np.asarray(offset, dtype=float)
        return jac[:3] - skew(r) @ jac[3:]

    def rotation(self, link) -> tuple:
        """R, Ṙ = R W and R̈ = R (W² + Ẇ) of a link, W = [ω]x with ω its angular velocity in its own frame."""
        fid = self._frame(link)
        R = self.data.oMf[fid].rotation.copy()
        w = pin.getFrameVelocity(self.model, self.data, fid, LOCAL).angular
        dw = pin.getFrameAcceleration(self.model, self.data, fid, LOCAL).angular
        W = skew(w)
        return R, R @ W, R @ (W @ W + skew(dw))

    def angular_jacobian(self, link) -> np.ndarray:
        """3 x n map from q̇ to the link's angular velocity in its own frame."""
        return pin.getFrameJacobian(self.model, self.data, self._frame(link), LOCAL)[3:].copy()


def orientation_components(R, which) -> list:
    """The held orientation of a link (R21, -R20, R10), which are ≈ (roll, pitch, yaw) near a flat pose."""
    table = {0: R[2, 1], 1: -R[2, 0], 2: R[1, 0]}
    return [float(table[w]) for w in which]


def euler_zyx(R) -> list:
    """(roll, pitch, yaw) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return [float(np.arctan2(R[2, 1], R[2, 2])), float(np.arcsin(-R[2, 0])), float(np.arctan2(R[1, 0], R[0, 0]))]


def linear_motion(expr, kin: Kinematics) -> tuple:
    """Value, rate and acceleration of Σ c_i q_i + Σ c_k p_k,axis(q) at the state of `kin`."""
    v, vd, vdd = float(expr.coeffs @ kin.q), float(expr.coeffs @ kin.dq), float(expr.coeffs @ kin.ddq)
    for point, axis, coeff in expr.points:
        p, pd, pdd = kin.point(point.link, point.offset)
        v, vd, vdd = v + coeff * p[axis], vd + coeff * pd[axis], vdd + coeff * pdd[axis]
    return v, vd, vdd


# ---------------------------------------------------------------------------------------------------------------
# Holonomic constraints η_v (eqs. 9–10): contact points along held axes, held orientation components of the
# contact links, then held coordinates


@dataclass
class Holonomic:
    eta: np.ndarray
    eta_dot: np.ndarray
    eta_ddot: np.ndarray  # from the frame accelerations at the state's q̈: J q̈ + J̇ q̇
    J: np.ndarray  # n_eta x n


def contact_constraints_9(kin: Kinematics, contact) -> tuple:
    """η of one contact: point position along `axes`, then orientation components of its link (a contact's in
    ground coordinates, hybrid/ground.py); η̇, η̈ and J.
    The orientation rows of J are d/dq̇ of the components of Ṙ = R [J_ω q̇]x, one column of J_ω at a time."""
    link, offset = contact.point.link, contact.point.offset
    p, pd, pdd = kin.point(link, offset)
    p, pd, pdd = contact.frame_position(p), contact.frame_direction(pd), contact.frame_direction(pdd)
    Jp = contact.frame_direction(kin.point_jacobian(link, offset))
    axes = contact.axes
    eta, eta_dot, eta_ddot = [p[a] for a in axes], [pd[a] for a in axes], [pdd[a] for a in axes]
    jac = [Jp[a] for a in axes]
    if contact.rotations:
        R, Rd, Rdd = (np.array(contact.frame_rotation(x)) for x in kin.rotation(link))
        eta += orientation_components(R, contact.rotations)
        eta_dot += orientation_components(Rd, contact.rotations)
        eta_ddot += orientation_components(Rdd, contact.rotations)
        Jw = kin.angular_jacobian(link)
        cols = np.array([orientation_components(R @ skew(Jw[:, k]), contact.rotations)
                         for k in range(Jw.shape[1])]).reshape(Jw.shape[1], len(contact.rotations))
        jac += list(cols.T)
    return eta, eta_dot, eta_ddot, jac


def holonomic_coordinates_9(dom, kin: Kinematics) -> tuple:
    """η = q_i for every held coordinate (J = e_i)."""
    n = len(kin.q)
    idx = [i for _, i in dom.holonomic_coordinates]
    return ([kin.q[i] for i in idx], [kin.dq[i] for i in idx], [kin.ddq[i] for i in idx],
            [np.eye(n)[i] for i in idx])


def holonomic_9_10(dom, kin: Kinematics) -> Holonomic:
    eta, eta_dot, eta_ddot, jac = [], [], [], []
    for c in dom.held_frames:
        for acc, part in zip((eta, eta_dot, eta_ddot, jac), contact_constraints_9(kin, c)):
            acc += part
    for acc, part in zip((eta, eta_dot, eta_ddot, jac), holonomic_coordinates_9(dom, kin)):
        acc += part
    n = len(kin.q)
    return Holonomic(np.array(eta, dtype=float), np.array(eta_dot, dtype=float), np.array(eta_ddot, dtype=float),
                     np.array(jac, dtype=float).reshape(len(eta), n))


# ---------------------------------------------------------------------------------------------------------------
# The phase variable and the virtual constraints (eq. 18)


def _bernstein(coef: np.ndarray, tau: float) -> np.ndarray:
    """Σ_k coef[:, k] C(m, k) τ^k (1-τ)^(m-k), one Bézier polynomial per row of coef."""
    m = coef.shape[1] - 1
    if m < 0:
        return np.zeros(coef.shape[0])
    basis = np.array([comb(m, k) * tau ** k * (1.0 - tau) ** (m - k) for k in range(m + 1)])
    return coef @ basis


def bezier(alpha: np.ndarray, tau: float, derivatives: int = 2) -> tuple:
    """B(τ) and its first `derivatives` derivatives (B'(τ), B''(τ)) for every output (rows of α), from the forward
    differences of the coefficients. Each derivative costs as much as B: the closed-loop simulator needs only B'."""
    m = alpha.shape[1] - 1
    out, coef = [_bernstein(alpha, tau)], alpha
    for k in range(derivatives):
        coef = (m - k) * np.diff(coef, axis=1)
        out.append(_bernstein(coef, tau))
    return tuple(out)


def phase_variable(dom, nd, kin: Kinematics) -> tuple:
    """θ(q) (coordinates and point terms) with its rates, and τ = (θ - θ+)/(θ- - θ+) with τ̇, τ̈; θ± are the
    node's `nd.theta_plus`, `nd.theta_minus`."""
    theta = linear_motion(dom.phase, kin)
    span = nd.theta_minus - nd.theta_plus
    return theta, ((theta[0] - nd.theta_plus) / span, theta[1] / span, theta[2] / span)


def position_outputs_18(dom, nd, kin: Kinematics, tau) -> tuple:
    """y2 = y2^a(q) - B(τ), ẏ2 = ẏ2^a - B' τ̇, ÿ2 = ÿ2^a - B'' τ̇² - B' τ̈ (eq. 18), point terms included; α is
    the node's `nd.alpha`."""
    if not dom.outputs:
        z = np.zeros(0)
        return z, z, z
    actual = np.array([linear_motion(o.expr, kin) for o in dom.outputs], dtype=float)
    t, td, tdd = tau
    b, b1, b2 = bezier(nd.alpha, t)
    return actual[:, 0] - b, actual[:, 1] - b1 * td, actual[:, 2] - b2 * td ** 2 - b1 * tdd


# ---------------------------------------------------------------------------------------------------------------
# The system's dynamics


class Mechanics:
    """pinocchio kinematics and dynamics of a system (its model, gravity and springs), with the springs added to
    the inverse dynamics."""

    def __init__(self, system):
        self.system = system
        self.mb = system.model
        self.pin = PinocchioModel(system.model, system.gravity)

    def kinematics(self, q, dq=None, ddq=None) -> Kinematics:
        return Kinematics(self.pin, q, dq, ddq)

    def point(self, q, ref) -> np.ndarray:
        return self.pin.point(q, ref.link, ref.offset)

    def point_jacobian(self, q, ref) -> np.ndarray:
        return self.pin.point_jacobian(q, ref.link, ref.offset)

    def holonomic(self, dom, q, dq=None) -> tuple:
        """η_v(q), its Jacobian J_v(q) and (given dq) J̇_v dq: contact points along held axes, held orientation
        components of contact links, then coordinates."""
        h = holonomic_9_10(dom, self.kinematics(q, dq))
        return h.eta, h.J, (h.eta_ddot if dq is not None else np.zeros(len(h.eta)))

    def inverse_dynamics(self, q, dq, ddq) -> np.ndarray:
        """D(q) ddq + H(q, dq) (eq. 9), H including spring-dampers k (q - rest) + d dq, and the added masses
        m Σ_a J_aᵀ p̈_a (p̈ = J q̈ + J̇ q̇, pinocchio's classical frame acceleration), with m g on z if weighed."""
        tau = self.pin.inverse_dynamics(q, dq, ddq)
        for s in self.system.springs:
            k = self.mb.index(s.joint)
            tau[k] += s.stiffness * (q[k] - s.rest) + s.damping * dq[k]
        if self.system.added_masses:
            kin = self.kinematics(q, dq, ddq)
            for a in self.system.added_masses:
                pdd = kin.point(a.point.link, a.point.offset)[2]
                pdd[2] += self.system.gravity if a.weight else 0.0
                J = kin.point_jacobian(a.point.link, a.point.offset)
                tau += a.mass * J[a.axes].T @ pdd[a.axes]
        return tau

    def mass_matrix(self, q) -> np.ndarray:
        """D(q), with m Σ_a J_aᵀ J_a of every added mass."""
        D = self.pin.mass_matrix(q)
        for a in self.system.added_masses:
            J = self.point_jacobian(q, a.point)[a.axes]
            D = D + a.mass * J.T @ J
        return D

