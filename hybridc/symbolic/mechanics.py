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


def world_poses(mb, q):
    """World rotation and origin of every body (forward kinematics)."""
    poses = []
    for i, joint in enumerate(mb.joints):
        r_local, p_local = joint_transform(joint, q[i])
        if joint.parent < 0:
            poses.append((r_local, p_local))
        else:
            rw, pw = poses[joint.parent]
            poses.append((mat_mul(rw, r_local), add(pw, mat_vec(rw, p_local))))
    return poses


def point_position(mb, poses, link_name, offset) -> Vec:
    """World position of a point given in a link frame."""
    link = mb.links[link_name]
    local = add(const_vec(link.translation), mat_vec(const_mat(link.rotation), const_vec(offset)))
    if link.joint < 0:
        return local
    rw, pw = poses[link.joint]
    return add(pw, mat_vec(rw, local))


def link_rotation(mb, poses, link_name) -> list:
    link = mb.links[link_name]
    if link.joint < 0:
        return const_mat(link.rotation)
    return mat_mul(poses[link.joint][0], const_mat(link.rotation))


def inverse_dynamics(mb, q, dq, ddq, gravity: float, springs=()) -> list:
    """tau = D(q) ddq + H(q, dq) by recursive Newton–Euler; `springs` add k (q - rest) + d dq to H."""
    n = mb.n
    vel, acc, force = [None] * n, [None] * n, [None] * n
    zero = [se.Integer(0)] * 3
    a_world = (zero, [se.Integer(0), se.Integer(0), _num(gravity)])  # gravity as a base acceleration
    xforms = []
    for i, joint in enumerate(mb.joints):
        r, p = joint_transform(joint, q[i])  # child frame in parent frame
        xforms.append((r, p))
        if joint.parent < 0:
            w_p, v_p = zero, zero
            dw_p, dv_p = a_world
        else:
            w_p, v_p = vel[joint.parent]
            dw_p, dv_p = acc[joint.parent]
        # motion vectors to child coordinates: w_c = R^T w_p, v_c = R^T (v_p - p x w_p)
        w = mat_t_vec(r, w_p)
        v = mat_t_vec(r, sub(v_p, cross(p, w_p)))
        dw = mat_t_vec(r, dw_p)
        dv = mat_t_vec(r, sub(dv_p, cross(p, dw_p)))
        ax = const_vec(joint.axis)
        s_ang, s_lin = (ax, zero) if joint.kind == "revolute" else (zero, ax)
        sw, sv = scale(dq[i], s_ang), scale(dq[i], s_lin)
        # a = X a_parent + S ddq + v x (S dq)
        dw2 = add(add(dw, scale(ddq[i], s_ang)), cross(w, sw))
        dv2 = add(add(dv, scale(ddq[i], s_lin)), add(cross(w, sv), cross(v, sw)))
        w, v = add(w, sw), add(v, sv)
        vel[i], acc[i] = (w, v), (dw2, dv2)
        # f = I a + v x* I v, with the spatial inertia about the body origin
        force[i] = _inertia_force(joint, w, v, dw2, dv2)
    tau = [None] * n
    for i in reversed(range(n)):
        joint = mb.joints[i]
        nf, ff = force[i]
        ax = const_vec(joint.axis)
        tau[i] = sum((ax[k] * (nf[k] if joint.kind == "revolute" else ff[k]) for k in range(3)), se.Integer(0))
        if joint.parent >= 0:
            r, p = xforms[i]
            f_par = mat_vec(r, ff)
            n_par = add(mat_vec(r, nf), cross(p, f_par))
            pn, pf = force[joint.parent]
            force[joint.parent] = (add(pn, n_par), add(pf, f_par))
    for spring in springs:
        k = mb.index(spring.joint)
        tau[k] = tau[k] + _num(spring.stiffness) * (q[k] - _num(spring.rest)) + _num(spring.damping) * dq[k]
    return tau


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


def jacobian(exprs, syms) -> list:
    return [[se.diff(e, s) for s in syms] for e in exprs]


def time_derivative(exprs, q, dq, ddq=None) -> list:
    """d/dt of expressions in q (and dq if ddq given) by the chain rule."""
    out = []
    for e in exprs:
        d = sum((se.diff(e, q[k]) * dq[k] for k in range(len(q))), se.Integer(0))
        if ddq is not None:
            d = d + sum((se.diff(e, dq[k]) * ddq[k] for k in range(len(dq))), se.Integer(0))
        out.append(d)
    return out
