"""Symbolic kinematics and inverse dynamics of a Multibody, as SymEngine expressions.

Inverse dynamics D(q)ddq + H(q, dq) (eq. 9) comes from a recursive Newton–Euler pass in body coordinates
(Featherstone's RNEA): O(n) expressions instead of the expanded Lagrangian, with Coriolis and gravity kept.
Spatial vectors are pairs of 3-vectors (angular, linear) about the body origin.
"""
from __future__ import annotations

import numpy as np
import symengine as se

Vec = list  # 3 SymEngine expressions


def _num(x):
    """A float constant as an exact-as-possible SymEngine number (0 and ±1 stay integers, which prunes terms)."""
    x = float(x)
    if abs(x) < 1e-15:
        return se.Integer(0)
    if x == round(x) and abs(x) < 1e6:
        return se.Integer(int(round(x)))
    return se.RealDouble(x)


def const_vec(v) -> Vec:
    return [_num(x) for x in v]


def const_mat(m) -> list:
    return [[_num(m[i][k]) for k in range(3)] for i in range(3)]


def mat_vec(m, v) -> Vec:
    return [m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] for i in range(3)]


def mat_t_vec(m, v) -> Vec:
    return [m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2] for i in range(3)]


def mat_mul(a, b) -> list:
    return [[a[i][0] * b[0][k] + a[i][1] * b[1][k] + a[i][2] * b[2][k] for k in range(3)] for i in range(3)]


def cross(a, b) -> Vec:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def add(a, b) -> Vec:
    return [a[i] + b[i] for i in range(3)]


def sub(a, b) -> Vec:
    return [a[i] - b[i] for i in range(3)]


def scale(s, a) -> Vec:
    return [s * a[i] for i in range(3)]


def axis_rotation(axis, angle) -> list:
    """Rotation by `angle` about a unit axis (Rodrigues), exact for the coordinate axes."""
    c, s = se.cos(angle), se.sin(angle)
    x, y, z = (float(a) for a in axis)
    if (x, y, z) == (1.0, 0.0, 0.0):
        return [[1, 0, 0], [0, c, -s], [0, s, c]]
    if (x, y, z) == (0.0, 1.0, 0.0):
        return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    if (x, y, z) == (0.0, 0.0, 1.0):
        return [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    x, y, z = _num(x), _num(y), _num(z)
    t = 1 - c
    return [[c + x * x * t, x * y * t - z * s, x * z * t + y * s],
            [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
            [z * x * t - y * s, z * y * t + x * s, c + z * z * t]]


def joint_transform(joint, qi):
    """(R, p) of a body frame in its parent body frame: the fixed placement, then the joint motion."""
    rp = const_mat(joint.rotation)
    pp = const_vec(joint.translation)
    if joint.kind == "revolute":
        rot = axis_rotation(joint.axis, qi)
        return mat_mul(rp, rot), pp
    return rp, add(pp, mat_vec(rp, scale(qi, const_vec(joint.axis))))


def _keep(tape, vec):
    return tape.lets(vec) if tape is not None else vec


def _keep_mat(tape, m):
    return [_keep(tape, row) for row in m] if tape is not None else m


def world_poses(mb, q, tape=None, transforms=None):
    """World rotation and origin of every body (forward kinematics); with a tape, each body's pose is recorded
    on it so that the expressions of its descendants stay small. `transforms`: the joint transforms, if
    already formed."""
    poses = []
    for i, joint in enumerate(mb.joints):
        r_local, p_local = transforms[i] if transforms is not None else joint_transform(joint, q[i])
        if joint.parent < 0:
            rw, pw = r_local, p_local
        else:
            rp, pp = poses[joint.parent]
            rw, pw = mat_mul(rp, r_local), add(pp, mat_vec(rp, p_local))
        poses.append((_keep_mat(tape, rw), _keep(tape, pw)))
    return poses


def link_point(link, offset) -> Vec:
    """A point given in a link frame, in the frame of the body that carries the link."""
    return add(const_vec(link.translation), mat_vec(const_mat(link.rotation), const_vec(offset)))


def point_position(mb, poses, link_name, offset) -> Vec:
    """World position of a point given in a link frame."""
    link = mb.links[link_name]
    local = link_point(link, offset)
    if link.joint < 0:
        return local
    rw, pw = poses[link.joint]
    return add(pw, mat_vec(rw, local))


def inverse_dynamics(mb, q, dq, ddq, gravity: float, springs=(), tape=None, added_masses=()) -> list:
    """tau = D(q) ddq + H(q, dq) by recursive Newton–Euler; `springs` add k (q - rest) + d dq to H, and
    `added_masses` their inertia (see added_mass_wrenches)."""
    return inverse_dynamics_ext(mb, q, dq, ddq, gravity, springs, tape, added_masses=added_masses)[0]


def _inertia_force(joint, w, v, dw, dv):
    m = joint.mass
    if m == 0.0 and not np.any(joint.inertia):
        zero = [se.Integer(0)] * 3
        return zero, zero
    c = const_vec(joint.com)
    io = joint.inertia + m * (np.dot(joint.com, joint.com) * np.eye(3) - np.outer(joint.com, joint.com))
    io = const_mat(io)
    mm = _num(m)

    def apply(wv, vv):
        n_ = add(mat_vec(io, wv), scale(mm, cross(c, vv)))
        f_ = scale(mm, sub(vv, cross(c, wv)))
        return n_, f_

    n_a, f_a = apply(dw, dv)
    n_v, f_v = apply(w, v)
    # (w, v) x* (n, f) = (w x n + v x f, w x f)
    return add(n_a, add(cross(w, n_v), cross(v, f_v))), add(f_a, cross(w, f_v))


# ---------------------------------------------------------------------------------------------------------------
# Motion of every body from one forward recursion: velocities and accelerations of points and link
# orientations without differentiating positions (so no second derivatives of the kinematic chain appear).


class Motion:
    """World pose (R, p) and body-frame twist (w, v) and spatial acceleration (dw, dv) of every body."""

    def __init__(self, mb, q, dq, ddq=None, tape=None):
        self.mb = mb
        self.tape = tape
        self.transforms = [joint_transform(joint, q[i]) for i, joint in enumerate(mb.joints)]
        self.poses = world_poses(mb, q, tape, self.transforms)
        zero = [se.Integer(0)] * 3
        self.vel, self.acc = [], []
        for i, joint in enumerate(mb.joints):
            r, p = self.transforms[i]
            if joint.parent < 0:
                w_p, v_p, dw_p, dv_p = zero, zero, zero, zero
            else:
                (w_p, v_p), (dw_p, dv_p) = self.vel[joint.parent], self.acc[joint.parent]
            ax = const_vec(joint.axis)
            s_ang, s_lin = (ax, zero) if joint.kind == "revolute" else (zero, ax)
            w = mat_t_vec(r, w_p)
            v = mat_t_vec(r, sub(v_p, cross(p, w_p)))
            sw, sv = scale(dq[i], s_ang), scale(dq[i], s_lin)
            if ddq is not None:
                dw = mat_t_vec(r, dw_p)
                dv = mat_t_vec(r, sub(dv_p, cross(p, dw_p)))
                dw = add(add(dw, scale(ddq[i], s_ang)), cross(w, sw))
                dv = add(add(dv, scale(ddq[i], s_lin)), add(cross(w, sv), cross(v, sw)))
                self.acc.append((_keep(tape, dw), _keep(tape, dv)))
            else:
                self.acc.append((zero, zero))
            self.vel.append((_keep(tape, add(w, sw)), _keep(tape, add(v, sv))))

    def point(self, link_name, offset) -> tuple:
        """World position, velocity and (classical) acceleration of a point given in a link frame."""
        link = self.mb.links[link_name]
        r = link_point(link, offset)
        if link.joint < 0:
            zero = [se.Integer(0)] * 3
            return r, zero, zero
        R, p = self.poses[link.joint]
        w, v = self.vel[link.joint]
        dw, dv = self.acc[link.joint]
        vel_b = add(v, cross(w, r))
        acc_b = add(add(dv, cross(dw, r)), cross(w, vel_b))
        return add(p, mat_vec(R, r)), mat_vec(R, vel_b), mat_vec(R, acc_b)

    def rotation(self, link_name) -> tuple:
        """World rotation of a link and its first and second time derivatives: Ṙ = R W, R̈ = R (W² + Ẇ)."""
        link = self.mb.links[link_name]
        rl = const_mat(link.rotation)
        if link.joint < 0:
            zero = [[se.Integer(0)] * 3 for _ in range(3)]
            return rl, zero, zero
        R = mat_mul(self.poses[link.joint][0], rl)
        w = mat_t_vec(rl, self.vel[link.joint][0])  # angular velocity and acceleration in the link frame
        dw = mat_t_vec(rl, self.acc[link.joint][0])
        W, dW = skew(w), skew(dw)
        return R, mat_mul(R, W), mat_mul(R, [[a + b for a, b in zip(r1, r2)] for r1, r2 in zip(mat_mul(W, W), dW)])


def skew(w) -> list:
    z = se.Integer(0)
    return [[z, -w[2], w[1]], [w[2], z, -w[0]], [-w[1], w[0], z]]


def orientation_rate_map(R) -> list:
    """A(R) with d/dt (R21, -R20, R10) = A(R) ω, ω the angular velocity in the link frame."""
    z = se.Integer(0)
    return [[R[2][2], z, -R[2][0]], [z, R[2][2], -R[2][1]], [z, -R[1][2], R[1][1]]]


def added_mass_wrenches(motion, gravity: float, added_masses) -> list:
    """A mass m moving with a point along axes a only (kinetic energy ½ m Σ_a ṗ_a²) adds m Σ_a J_aᵀ J_a to D
    and m Σ_a J_aᵀ J̇_a q̇ to H: in the recursion, the external force -m p̈_a along each axis at the point, and
    -m g along z if it has weight."""
    out = []
    zero = se.Integer(0)
    for a in added_masses:
        pdd = motion.point(a.point.link, a.point.offset)[2]
        f = [zero] * 3
        for k in a.axes:
            acc = pdd[k] + _num(gravity) if a.weight and k == 2 else pdd[k]  # gravity as an upward acceleration
            f[k] = -_num(a.mass) * acc
        out.append((a.point.link, a.point.offset, f, [zero] * 3))
    return out


def inverse_dynamics_ext(mb, q, dq, ddq, gravity: float, springs=(), tape=None, wrenches=(), motion=None,
                         added_masses=()):
    """D(q) ddq + H(q, dq) - Σ J_cᵀ λ_c by recursive Newton–Euler, the contact wrenches applied as external
    forces in the backward pass (no contact Jacobian is formed). `wrenches`: (link, offset, force (world
    frame, 3), moment (link frame, 3)); entries may be 0. `added_masses` (hybrid.system.AddedMassModel): inertia
    outside the tree, applied the same way."""
    n = mb.n
    motion = motion or Motion(mb, q, dq, ddq, tape)
    wrenches = list(wrenches) + added_mass_wrenches(motion, gravity, added_masses)
    force = []
    for i, joint in enumerate(mb.joints):
        w, v = motion.vel[i]
        dw, dv = motion.acc[i]
        R = motion.poses[i][0]
        g_body = mat_t_vec(R, [se.Integer(0), se.Integer(0), _num(gravity)])  # gravity as an upward acceleration
        nf, ff = _inertia_force(joint, w, v, dw, add(dv, g_body))
        force.append((_keep(tape, nf), _keep(tape, ff)))
    for link_name, offset, f_world, m_link in wrenches:
        link = mb.links[link_name]
        if link.joint < 0:
            continue
        i = link.joint
        R = motion.poses[i][0]
        r = link_point(link, offset)
        f_b = mat_t_vec(R, f_world)
        n_b = add(cross(r, f_b), mat_vec(const_mat(link.rotation), m_link))
        nf, ff = force[i]
        force[i] = (_keep(tape, sub(nf, n_b)), _keep(tape, sub(ff, f_b)))
    tau = [None] * n
    for i in reversed(range(n)):
        joint = mb.joints[i]
        nf, ff = force[i]
        ax = const_vec(joint.axis)
        tau[i] = sum((ax[k] * (nf[k] if joint.kind == "revolute" else ff[k]) for k in range(3)), se.Integer(0))
        if joint.parent >= 0:
            r, p = motion.transforms[i]
            f_par = mat_vec(r, ff)
            n_par = add(mat_vec(r, nf), cross(p, f_par))
            pn, pf = force[joint.parent]
            force[joint.parent] = (_keep(tape, add(pn, n_par)), _keep(tape, add(pf, f_par)))
    for spring in springs:
        k = mb.index(spring.joint)
        tau[k] = tau[k] + _num(spring.stiffness) * (q[k] - _num(spring.rest)) + _num(spring.damping) * dq[k]
    return tau, motion
