#!/usr/bin/env python3
"""RABBIT written by hand in CasADi: the reference for what one can do without hybridc.

A free (not HZD) trajectory optimisation of one walking step of the planar five-link point-foot biped:

* model: read from specs/robots/rabbit.urdf (masses, link lengths, centres of mass, pitch inertias); planar,
  x forward, z up, every joint a pitch joint about +y; coordinates q = (x, z, torso pitch, right hip,
  right knee, left hip, left knee), the right leg in stance; dynamics from the Lagrangian in CasADi SX;
* transcription: 25 Hermite–Simpson segments (knots and midpoints, separated form) with q, dq, ddq, u and the
  stance-foot force λ = (λx, λz) at every point; the dynamics M ddq + h = B u + Jᵀ λ and the stance-foot
  acceleration constraint J ddq + J̇ dq = 0 are imposed at every point, the stance-foot position at the first
  knot;
* one step with a periodic relabelled impact: plastic impact of the swing foot at the last knot (impulse δF a
  variable), legs swapped, the first knot equal to the relabelled post-impact state (x and z free: the new
  stance foot is put at the origin);
* constraints: |u| <= 100 N m, λz >= 0, |λx| <= 0.6 λz (and the same cone for δF), swing foot above the ground,
  swing-foot height 0 at the end with a non-positive vertical velocity, the old stance foot leaving the ground
  after impact, average hip speed 0.75 m/s; the coordinate and velocity bounds of specs/rabbit.yaml;
* cost ∫ ||u||² dt by Simpson's rule; IPOPT with the exact Hessian that CasADi derives, MUMPS.

Timed: (i) building the NLP (symbolic construction of the model and the transcription + nlpsol creation,
which derives the Jacobian and the Hessian of the Lagrangian), (ii) the solve, both with CasADi's SX virtual
machine (interpreted). With --jit, the same NLP is also built with CasADi's JIT (gcc -O1), in a child
process with a time limit.

    python bench/casadi_rabbit.py [--json] [--jit] [--jit-timeout 300] [--check-model]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

T_IMPORT0 = time.perf_counter()
import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

T_IMPORT = time.perf_counter() - T_IMPORT0

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
URDF = os.path.join(ROOT, "specs", "robots", "rabbit.urdf")

N_SEGMENTS = 25
GRAVITY = 9.81
FRICTION = 0.6
SPEED = 0.75  # m/s
U_MAX = 100.0  # N m
V_MAX = 20.0  # m/s or rad/s
T_BOUNDS = (0.2, 1.5)  # s
COORDS = ["BasePosX", "BasePosZ", "BaseRotY", "right_hip", "right_knee", "left_hip", "left_knee"]
ACTUATED = ["right_hip", "right_knee", "left_hip", "left_knee"]
Q_BOUNDS = {"BasePosZ": (0.4, 1.0), "BaseRotY": (-0.6, 0.6), "right_hip": (-2.0, 2.0),
            "left_hip": (-2.0, 2.0), "right_knee": (0.0, 1.5), "left_knee": (0.0, 1.5)}
# relabelling at impact: the legs swap
RELABEL = [0, 1, 2, 5, 6, 3, 4]
SOLVER_OPTIONS = {"ipopt.tol": 1e-8, "ipopt.constr_viol_tol": 1e-9, "ipopt.max_iter": 1000,
                  "ipopt.linear_solver": "mumps", "ipopt.print_level": 0, "ipopt.sb": "yes",
                  "print_time": False}
# the MUMPS settings hybridc uses (METIS ordering, no MUMPS scaling); --tuned-mumps applies them here too
TUNED_MUMPS = {"ipopt.mumps_pivot_order": 5, "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0}


# ---------------------------------------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------------------------------------
def read_urdf(path: str):
    """Links {name: (mass, (com_x, com_z), Iyy) or None} and joints {name: (type, parent, child, (x, z))} of
    a planar URDF whose joints all turn about +y."""
    root = ET.parse(path).getroot()
    links, joints = {}, {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            links[link.get("name")] = None
            continue
        origin = inertial.find("origin")
        xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
        assert abs(xyz[1]) < 1e-12 and not any(rpy), "COM must lie in the x-z plane, inertia frame unrotated"
        links[link.get("name")] = (float(inertial.find("mass").get("value")), (xyz[0], xyz[2]),
                                   float(inertial.find("inertia").get("iyy")))
    for joint in root.findall("joint"):
        origin = joint.find("origin")
        xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
        assert abs(xyz[1]) < 1e-12 and not any(rpy), "joint origins must lie in the x-z plane, unrotated"
        kind = joint.get("type")
        if kind == "revolute":
            axis = [float(v) for v in joint.find("axis").get("xyz").split()]
            assert axis == [0.0, 1.0, 0.0], "planar model: every joint turns about +y"
        joints[joint.get("name")] = (kind, joint.find("parent").get("link"), joint.find("child").get("link"),
                                     (xyz[0], xyz[2]))
    return links, joints


def rot(phi, v):
    """A vector (x, z) of a frame pitched by phi about +y, in the world: R_y(phi) restricted to x-z."""
    c, s = ca.cos(phi), ca.sin(phi)
    return ca.vertcat(c * v[0] + s * v[1], -s * v[0] + c * v[1])


class Rabbit:
    """Planar floating-base RABBIT in SX: forward kinematics, Lagrangian dynamics, contact Jacobians."""

    def __init__(self, urdf: str = URDF):
        self.links, self.joints = read_urdf(urdf)
        children = {j[2] for j in self.joints.values()}
        (base,) = [name for name in self.links if name not in children]
        self.base = base
        q = ca.SX.sym("q", len(COORDS))
        dq = ca.SX.sym("dq", len(COORDS))
        self.q, self.dq = q, dq
        # absolute pitch and origin of every link, from the base down the tree
        frames = {base: (q[2], ca.vertcat(q[0], q[1]))}
        pending = dict(self.joints)
        while pending:
            for name, (kind, parent, child, offset) in list(pending.items()):
                if parent not in frames:
                    continue
                phi, p = frames[parent]
                p_child = p + rot(phi, offset)
                phi_child = phi + q[COORDS.index(name)] if kind == "revolute" else phi
                frames[child] = (phi_child, p_child)
                del pending[name]
        self.frames = frames
        # kinetic and potential energy
        kinetic, potential = 0, 0
        self.total_mass = 0.0
        for name, inertial in self.links.items():
            if inertial is None:
                continue
            m, com, iyy = inertial
            phi, p = frames[name]
            c = p + rot(phi, com)
            v = ca.jtimes(c, q, dq)
            w = ca.jtimes(phi, q, dq)
            kinetic += 0.5 * m * ca.dot(v, v) + 0.5 * iyy * w * w
            potential += m * GRAVITY * c[1]
            self.total_mass += m
        self.M = ca.hessian(kinetic, dq)[0]
        # Euler–Lagrange: M ddq + h = τ with h = d/dq(M dq) dq - ∂T/∂q + ∂V/∂q
        self.h = ca.jtimes(self.M @ dq, q, dq) - ca.gradient(kinetic, q) + ca.gradient(potential, q)
        self.B = np.zeros((len(COORDS), len(ACTUATED)))
        for j, name in enumerate(ACTUATED):
            self.B[COORDS.index(name), j] = 1.0
        self.kinetic = kinetic

    def point(self, link: str):
        return self.frames[link][1]

    def functions(self):
        """SX functions of one point (q, dq, ddq, u, λ) that the transcription calls on its variables."""
        q, dq = self.q, self.dq
        ddq = ca.SX.sym("ddq", len(COORDS))
        u = ca.SX.sym("u", len(ACTUATED))
        lam = ca.SX.sym("lam", 2)
        p_st, p_sw = self.point("right_foot"), self.point("left_foot")
        J_st, J_sw = ca.jacobian(p_st, q), ca.jacobian(p_sw, q)
        dJdq_st = ca.jtimes(J_st @ dq, q, dq)
        f = {
            "dynamics": ca.Function("dynamics", [q, dq, ddq, u, lam],
                                    [self.M @ ddq + self.h - self.B @ u - J_st.T @ lam]),
            "stance_acc": ca.Function("stance_acc", [q, dq, ddq], [J_st @ ddq + dJdq_st]),
            "stance_pos": ca.Function("stance_pos", [q], [p_st]),
            "stance_vel": ca.Function("stance_vel", [q, dq], [J_st @ dq]),
            "swing_pos": ca.Function("swing_pos", [q], [p_sw]),
            "swing_vel": ca.Function("swing_vel", [q, dq], [J_sw @ dq]),
            "mass_matrix": ca.Function("mass_matrix", [q], [self.M]),
            "bias": ca.Function("bias", [q, dq], [self.h]),
            "swing_jac": ca.Function("swing_jac", [q], [J_sw]),
        }
        return f


# ---------------------------------------------------------------------------------------------------------
# the transcription
# ---------------------------------------------------------------------------------------------------------
def leg_ik(hip, foot, link=0.4):
    """Hip and knee angles (absolute thigh pitch, knee) of a two-link leg with the knee bent forward."""
    d = np.asarray(foot) - np.asarray(hip)
    r = min(np.hypot(*d), 2 * link - 1e-6)
    knee = np.arccos(np.clip((r * r - 2 * link * link) / (2 * link * link), -1.0, 1.0))
    psi = np.arctan2(-d[0], -d[1])
    return psi - knee / 2, knee


def initial_guess(n_points: int, step: float = 0.3, height: float = 0.75, clearance: float = 0.05):
    """A walking guess: the hip moves from -step/2 to +step/2 over the stance foot at the origin, the swing
    foot from -step to +step on a sine arch, upright torso, legs from inverse kinematics; weight on the
    stance foot, zero torque."""
    T = step / SPEED
    s = np.linspace(0.0, 1.0, n_points)
    q = np.zeros((n_points, len(COORDS)))
    for i, si in enumerate(s):
        hip = np.array([-step / 2 + step * si, height])
        st_thigh, st_knee = leg_ik(hip, [0.0, 0.0])
        sw_thigh, sw_knee = leg_ik(hip, [-step + 2 * step * si, clearance * np.sin(np.pi * si)])
        q[i] = [hip[0], hip[1], 0.0, st_thigh, st_knee, sw_thigh, sw_knee]
    dt = T / (n_points - 1)
    dq = np.gradient(q, dt, axis=0)
    ddq = np.gradient(dq, dt, axis=0)
    return T, q, dq, ddq


def build_nlp(model: Rabbit, n_seg: int = N_SEGMENTS):
    fn = model.functions()
    nq, nu = len(COORDS), len(ACTUATED)
    n_pts = 2 * n_seg + 1  # knots at even indices, midpoints at odd ones
    w, lbw, ubw, w0 = [], [], [], []
    g, lbg, ubg = [], [], []

    def var(name, n, lo, hi, guess):
        v = ca.SX.sym(name, n)
        w.append(v)
        lbw.extend(np.broadcast_to(lo, (n,)).tolist())
        ubw.extend(np.broadcast_to(hi, (n,)).tolist())
        w0.extend(np.broadcast_to(guess, (n,)).tolist())
        return v

    def con(expr, lo, hi):
        n = expr.shape[0]
        g.append(expr)
        lbg.extend(np.broadcast_to(lo, (n,)).tolist())
        ubg.extend(np.broadcast_to(hi, (n,)).tolist())

    T0, q_g, dq_g, ddq_g = initial_guess(n_pts)
    q_lo = np.array([Q_BOUNDS.get(c, (-np.inf, np.inf))[0] for c in COORDS])
    q_hi = np.array([Q_BOUNDS.get(c, (-np.inf, np.inf))[1] for c in COORDS])
    weight = model.total_mass * GRAVITY

    T = var("T", 1, T_BOUNDS[0], T_BOUNDS[1], T0)
    Q, DQ, DDQ, U, LAM = [], [], [], [], []
    for i in range(n_pts):
        Q.append(var(f"q{i}", nq, q_lo, q_hi, q_g[i]))
        DQ.append(var(f"dq{i}", nq, -V_MAX, V_MAX, np.clip(dq_g[i], -V_MAX, V_MAX)))
        DDQ.append(var(f"ddq{i}", nq, -np.inf, np.inf, ddq_g[i]))
        U.append(var(f"u{i}", nu, -U_MAX, U_MAX, 0.0))
        LAM.append(var(f"lam{i}", 2, [-np.inf, 0.0], np.inf, [0.0, weight]))
    dq_plus = var("dq_plus", nq, -V_MAX, V_MAX, np.clip(dq_g[0][RELABEL], -V_MAX, V_MAX))
    impulse = var("impulse", 2, [-np.inf, 0.0], np.inf, [0.0, 0.0])

    # dynamics, stance-foot acceleration, contact cone, swing foot above the ground, at every point
    for i in range(n_pts):
        con(fn["dynamics"](Q[i], DQ[i], DDQ[i], U[i], LAM[i]), 0.0, 0.0)
        con(fn["stance_acc"](Q[i], DQ[i], DDQ[i]), 0.0, 0.0)
        con(ca.vertcat(LAM[i][0] - FRICTION * LAM[i][1], -LAM[i][0] - FRICTION * LAM[i][1]), -np.inf, 0.0)
        if 0 < i < n_pts - 1:
            con(fn["swing_pos"](Q[i])[1], 0.0, np.inf)
    # Hermite–Simpson collocation (separated form)
    h = T / n_seg
    cost = 0
    for k in range(n_seg):
        a, m, b = 2 * k, 2 * k + 1, 2 * k + 2
        xa, xm, xb = (ca.vertcat(Q[i], DQ[i]) for i in (a, m, b))
        fa, fm, fb = (ca.vertcat(DQ[i], DDQ[i]) for i in (a, m, b))
        con(xm - 0.5 * (xa + xb) - h / 8 * (fa - fb), 0.0, 0.0)
        con(xb - xa - h / 6 * (fa + 4 * fm + fb), 0.0, 0.0)
        cost += h / 6 * (ca.sumsqr(U[a]) + 4 * ca.sumsqr(U[m]) + ca.sumsqr(U[b]))
    # the stance foot on the ground at the origin at the start (the acceleration constraint keeps it there)
    con(fn["stance_pos"](Q[0]), 0.0, 0.0)
    # the end of the step: swing foot on the ground, coming down
    qN, dqN = Q[-1], DQ[-1]
    con(fn["swing_pos"](qN)[1], 0.0, 0.0)
    con(fn["swing_vel"](qN, dqN)[1], -np.inf, 0.0)
    # plastic impact of the swing foot: M (dq+ - dq-) = J_swᵀ δF, J_sw dq+ = 0; δF in the friction cone;
    # the old stance foot lifts off
    con(fn["mass_matrix"](qN) @ (dq_plus - dqN) - fn["swing_jac"](qN).T @ impulse, 0.0, 0.0)
    con(fn["swing_vel"](qN, dq_plus), 0.0, 0.0)
    con(ca.vertcat(impulse[0] - FRICTION * impulse[1], -impulse[0] - FRICTION * impulse[1]), -np.inf, 0.0)
    con(fn["stance_vel"](qN, dq_plus)[1], 0.0, np.inf)
    # periodicity through the relabelling; x and z of the base are free (fixed by the stance foot position)
    con(Q[0][2:] - qN[RELABEL][2:], 0.0, 0.0)
    con(DQ[0] - dq_plus[RELABEL], 0.0, 0.0)
    # average forward speed of the hip
    con(qN[0] - Q[0][0] - SPEED * T, 0.0, 0.0)

    nlp = {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*g)}
    data = {"lbx": np.array(lbw), "ubx": np.array(ubw), "x0": np.array(w0), "lbg": np.array(lbg),
            "ubg": np.array(ubg)}
    layout = {"n_points": n_pts, "stride": 3 * nq + nu + 2}
    return nlp, data, layout


def solver_options(jit: bool, tuned_mumps: bool) -> dict:
    opts = dict(SOLVER_OPTIONS)
    if tuned_mumps:
        opts.update(TUNED_MUMPS)
    if jit:
        opts.update({"jit": True, "compiler": "shell",
                     "jit_options": {"compiler": "gcc", "flags": ["-O1"], "verbose": False}})
    return opts


def run(jit: bool = False, tuned_mumps: bool = False) -> dict:
    t0 = time.perf_counter()
    model = Rabbit()
    nlp, data, layout = build_nlp(model)
    t_symbolic = time.perf_counter() - t0
    solver = ca.nlpsol("rabbit", "ipopt", nlp, solver_options(jit, tuned_mumps))
    t_build = time.perf_counter() - t0
    t1 = time.perf_counter()
    res = solver(x0=data["x0"], lbx=data["lbx"], ubx=data["ubx"], lbg=data["lbg"], ubg=data["ubg"])
    t_solve = time.perf_counter() - t1
    st = solver.stats()
    x = np.array(res["x"]).ravel()
    gval = np.array(res["g"]).ravel()
    viol = max(float(np.max(np.maximum(data["lbg"] - gval, 0.0), initial=0.0)),
               float(np.max(np.maximum(gval - data["ubg"], 0.0), initial=0.0)),
               float(np.max(np.maximum(data["lbx"] - x, 0.0), initial=0.0)),
               float(np.max(np.maximum(x - data["ubx"], 0.0), initial=0.0)))
    period = float(x[0])
    stride, nq = layout["stride"], len(COORDS)
    q_first = x[1:1 + nq]
    q_last = x[1 + (layout["n_points"] - 1) * stride:][:nq]
    swing = ca.Function("p", [model.q], [model.point("left_foot")])
    step_length = float(swing(q_last)[0] - ca.Function("p", [model.q], [model.point("right_foot")])(q_last)[0])
    ftime = sum(v for k, v in st.items() if k.startswith("t_wall_nlp_"))
    return {
        "variant": "jit" if jit else "interpreted",
        "mumps": "tuned" if tuned_mumps else "default",
        "status": st["return_status"], "success": bool(st["success"]), "iterations": int(st["iter_count"]),
        "objective": float(res["f"]),
        "max_constraint_violation": viol,
        "nlp": {"variables": int(nlp["x"].shape[0]), "constraints": int(nlp["g"].shape[0]),
                "jacobian_nnz": int(solver.get_function("nlp_jac_g").sparsity_out(1).nnz()),
                "hessian_nnz": int(solver.get_function("nlp_hess_l").sparsity_out(0).nnz())},
        "times_s": {"import": T_IMPORT, "symbolic": t_symbolic, "nlpsol": t_build - t_symbolic,
                    "build": t_build, "solve": t_solve, "build_plus_solve": t_build + t_solve,
                    "ipopt_function_time": ftime},
        "gait": {"period_s": period, "step_length_m": step_length,
                 "speed_mps": float((q_last[0] - q_first[0]) / period)},
    }


def check_model() -> float:
    """Largest difference of M(q) and h(q, dq) from pinocchio's CRBA and RNEA at random states (pinocchio
    reads the URDF with a planar x-z base)."""
    import pinocchio as pin

    base = pin.JointModelComposite()
    for jm in (pin.JointModelPX(), pin.JointModelPZ(), pin.JointModelRY()):
        base.addJoint(jm)
    pm = pin.buildModelFromUrdf(URDF, base)
    pm.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
    pd = pm.createData()
    order = [pm.idx_qs[pm.getJointId(n)] for n in COORDS[3:]]
    perm = [0, 1, 2] + order
    model = Rabbit()
    fM = ca.Function("M", [model.q], [model.M])
    fh = ca.Function("h", [model.q, model.dq], [model.h])
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(-1, 1, 7)
        dq = rng.uniform(-3, 3, 7)
        qp, dqp = np.zeros(7), np.zeros(7)
        qp[perm], dqp[perm] = q, dq
        Mp = pin.crba(pm, pd, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        hp = pin.rnea(pm, pd, qp, dqp, np.zeros(7))
        worst = max(worst, np.abs(Mp[np.ix_(perm, perm)] - np.array(fM(q))).max(),
                    np.abs(hp[perm] - np.array(fh(q, dq)).ravel()).max())
    return float(worst)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the text report")
    ap.add_argument("--jit", action="store_true", help="also build and solve with CasADi's JIT (gcc -O1)")
    ap.add_argument("--jit-timeout", type=float, default=300.0, help="time limit of the JIT variant (s)")
    ap.add_argument("--tuned-mumps", action="store_true", help="hybridc's MUMPS settings instead of IPOPT's")
    ap.add_argument("--check-model", action="store_true", help="compare the dynamics with pinocchio")
    ap.add_argument("--variant", choices=["interpreted", "jit"], default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()

    if args.variant:  # a child process: one variant, JSON on stdout
        print(json.dumps(run(jit=args.variant == "jit", tuned_mumps=args.tuned_mumps)))
        return 0
    out = {"interpreted": run(jit=False, tuned_mumps=args.tuned_mumps)}
    if args.check_model:
        out["model_check_max_abs_error"] = check_model()
    if args.jit:
        cmd = [sys.executable, os.path.abspath(__file__), "--variant", "jit"]
        if args.tuned_mumps:
            cmd.append("--tuned-mumps")
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=args.jit_timeout)
            if proc.returncode == 0:
                out["jit"] = json.loads(proc.stdout.strip().splitlines()[-1])
            else:
                out["jit"] = {"error": (proc.stderr.strip().splitlines() or ["failed"])[-1]}
        except subprocess.TimeoutExpired:
            out["jit"] = {"error": f"did not finish within {args.jit_timeout:.0f} s"}
        out.setdefault("jit", {})["process_wall_s"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(out))
        return 0
    for name in ("interpreted", "jit"):
        r = out.get(name)
        if r is None:
            continue
        if "error" in r:
            print(f"{name:>11}: {r['error']}")
            continue
        t = r["times_s"]
        print(f"{name:>11}: {r['status']} after {r['iterations']} iterations, objective {r['objective']:.6g}, "
              f"max violation {r['max_constraint_violation']:.1e}")
        print(f"{'':>11}  NLP {r['nlp']['variables']} variables, {r['nlp']['constraints']} constraints, "
              f"{r['nlp']['jacobian_nnz']} Jacobian / {r['nlp']['hessian_nnz']} Hessian non-zeros")
        print(f"{'':>11}  build {t['build']:.3f} s (symbolic {t['symbolic']:.3f} s + nlpsol {t['nlpsol']:.3f} s), "
              f"solve {t['solve']:.3f} s (functions {t['ipopt_function_time']:.3f} s), "
              f"build+solve {t['build_plus_solve']:.3f} s; import casadi {t['import']:.3f} s")
        g = r["gait"]
        print(f"{'':>11}  gait: period {g['period_s']:.3f} s, step {g['step_length_m']:.3f} m, "
              f"speed {g['speed_mps']:.3f} m/s")
    if "model_check_max_abs_error" in out:
        print(f"model check against pinocchio: largest |difference| of M and h {out['model_check_max_abs_error']:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
