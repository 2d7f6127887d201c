"""The generated model kernels (hybridc/symbolic/model_kernels.py, compiled C) against pinocchio.

Two robots: RABBIT (planar, 7 coordinates, from the `rabbit` session fixture) and DURUS (23 coordinates with a
Z-Y-X floating base, model kernels built and compiled here). On N_STATES random states per robot, every kernel
value must agree with pinocchio to RTOL relative: |a - b| <= RTOL * max(1, |b|_inf).

pinocchio is used directly (not through hybridc.model.numeric): a copy of the model with gravity (0, 0, -g) and
one OP_FRAME per named point (the point's link frame shifted by its offset), so that pinocchio's own frame
Jacobian and classical frame acceleration are those of the point.

DURUS: generating C for the *Jacobians* of the three dynamics kernels (inverse dynamics, mass matrix, bias)
takes about 20 minutes (SymEngine's CSE on the derivatives of the RNEA expressions), and none of the checks
below needs them, so those three are generated value-only. Set HYBRIDC_DURUS_FULL=1 to generate every kernel
with functions=('eval', 'jac') instead.
"""
from __future__ import annotations

import dataclasses
import os
import time
import types

import numpy as np
import pinocchio as pin
import pytest

N_STATES = 100
RTOL = 1e-10
DURUS_URDF = "/work/shared/reference/durus_model.urdf"
DURUS_POINT = ("RightFootContact", "RightFootSpringLink", (0.07149, 0.0, 0.0))
DURUS_VALUE_ONLY = ("model_inverse_dynamics", "model_mass_matrix", "model_bias")

MAX_ERR: dict = {}  # (robot, check) -> largest relative error seen, printed at the end of the module


def rel_err(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _record(case, check, errs):
    worst = int(np.argmax(errs))
    MAX_ERR[(case.name, check)] = max(errs)
    assert errs[worst] <= RTOL, f"{case.name} {check}: relative error {errs[worst]:.3e} at state {worst}"


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    if MAX_ERR:
        print("\nmax relative error vs pinocchio:")
        for (robot, check), e in sorted(MAX_ERR.items()):
            print(f"  {robot:7s} {check:40s} {e:.2e}")


# ----------------------------------------------------------------------------------------------------------
# pinocchio oracle


class Oracle:
    def __init__(self, mb, gravity: float, springs, points: dict):
        self.mb = mb
        self.model = mb.pin_model.copy()
        self.model.gravity.linear = np.array([0.0, 0.0, -gravity])
        self.springs = [(mb.index(s.joint), s.stiffness, s.damping, s.rest) for s in springs]
        self.frames = {}
        for name, pt in points.items():
            link = self.model.getFrameId(pt.link, pin.FrameType.BODY)
            assert link < self.model.nframes, pt.link
            f = self.model.frames[link]
            placement = f.placement * pin.SE3(np.eye(3), np.asarray(pt.offset, float))
            self.frames[name] = self.model.addFrame(
                pin.Frame(f"point__{name}", f.parentJoint, link, placement, pin.FrameType.OP_FRAME))
        self.data = self.model.createData()
        assert self.model.nv == mb.n

    def pq(self, q):
        return self.mb.to_pinocchio_q(q)

    def _springs(self, q, dq):
        out = np.zeros(self.mb.n)
        for k, stiff, damp, rest in self.springs:
            out[k] = stiff * (q[k] - rest) + damp * dq[k]
        return out

    def mass(self, q):
        m = pin.crba(self.model, self.data, self.pq(q))
        return np.triu(m) + np.triu(m, 1).T

    def nle(self, q, dq):
        return pin.nonLinearEffects(self.model, self.data, self.pq(q), dq) + self._springs(q, dq)

    def gravity(self, q):
        return pin.computeGeneralizedGravity(self.model, self.data, self.pq(q)) + self._springs(q, 0 * q)

    def rnea(self, q, dq, ddq):
        return pin.rnea(self.model, self.data, self.pq(q), dq, ddq) + self._springs(q, dq)

    def point(self, q, name):
        pin.framesForwardKinematics(self.model, self.data, self.pq(q))
        return self.data.oMf[self.frames[name]].translation.copy()

    def point_jacobian(self, q, name):
        j = pin.computeFrameJacobian(self.model, self.data, self.pq(q), self.frames[name],
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return j[:3].copy()

    def point_bias(self, q, dq, name):
        pin.forwardKinematics(self.model, self.data, self.pq(q), dq, np.zeros(self.mb.n))
        pin.updateFramePlacements(self.model, self.data)
        a = pin.getFrameClassicalAcceleration(self.model, self.data, self.frames[name],
                                              pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return a.linear.copy()


def random_states(mb, count: int, seed: int):
    rng = np.random.default_rng(seed)
    lim = np.array([1.0 if j.kind == "prismatic" else 1.5 for j in mb.joints])
    return [(rng.uniform(-lim, lim), rng.uniform(-3, 3, mb.n), rng.uniform(-3, 3, mb.n)) for _ in range(count)]


# ----------------------------------------------------------------------------------------------------------
# the two robots


def _header(names) -> str:
    lines = ["#ifndef HYBRIDC_DURUS_TEST_H", "#define HYBRIDC_DURUS_TEST_H", "typedef long long int hc_int;"]
    for k in names:
        lines.append(f"void hc_{k}_eval(const double *x, const hc_int *ix, const double *p, double *out, double *w);")
        lines.append(f"void hc_{k}_jac(const double *x, const hc_int *ix, const double *p, double *out, "
                     "const hc_int *m, double *w);")
    lines += ["hc_int hc_work_size(void);", "#endif", ""]
    return "\n".join(lines)


def build_durus(build_dir: str):
    from hybridc.codegen.emit import kernel_source
    from hybridc.compiler.build import build_library
    from hybridc.compiler.library import KernelLibrary
    from hybridc.hybrid.system import PointRef
    from hybridc.model.multibody import load_multibody
    from hybridc.symbolic.build import derive_kernels
    from hybridc.symbolic.model_kernels import model_kernels

    times = {}
    t0 = time.perf_counter()
    mb = load_multibody(DURUS_URDF, "floating")
    name, link, offset = DURUS_POINT
    ns = types.SimpleNamespace(model=mb, gravity=9.81, springs=[], points={name: PointRef(name, link, offset)},
                               added_masses=[])
    derived = derive_kernels(model_kernels(ns), hessian=False)
    times["symbolic"] = time.perf_counter() - t0
    full = os.environ.get("HYBRIDC_DURUS_FULL") == "1"
    t0 = time.perf_counter()
    files, n_w = {}, 0
    for kname, dk in sorted(derived.items()):
        if kname in DURUS_VALUE_ONLY and not full:
            srcs, w = kernel_source(dataclasses.replace(dk, jac=[]), functions=("eval",))
        else:
            srcs, w = kernel_source(dk, functions=("eval", "jac"))
        n_w = max(n_w, w)
        for suffix, src in srcs.items():
            files[f"model/{kname}_{suffix}.c"] = src
    files["hybridc.h"] = _header(sorted(derived))
    files["work_size.c"] = f'#include "hybridc.h"\nhc_int hc_work_size(void) {{ return {n_w}; }}\n'
    times["generate"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    lib, _, _ = build_library(files, build_dir)
    times["compile"] = time.perf_counter() - t0
    return mb, ns, KernelLibrary(lib, derived), times


@pytest.fixture(scope="module")
def durus(tmp_path_factory):
    mb, ns, kernels, times = build_durus(str(tmp_path_factory.mktemp("durus")))
    print("\nDURUS model kernels: " + ", ".join(f"{k} {v:.1f} s" for k, v in times.items()))
    return types.SimpleNamespace(name="durus", mb=mb, points=ns.points, kernels=kernels,
                                 oracle=Oracle(mb, ns.gravity, ns.springs, ns.points),
                                 states=random_states(mb, N_STATES, 2))


@pytest.fixture(scope="module", params=["rabbit", "durus"])
def robot(request):
    if request.param == "durus":
        return request.getfixturevalue("durus")
    r = request.getfixturevalue("rabbit")
    s = r.system
    return types.SimpleNamespace(name="rabbit", mb=s.model, points=s.points, kernels=r.kernels,
                                 oracle=Oracle(s.model, s.gravity, s.springs, s.points),
                                 states=random_states(s.model, N_STATES, 1))


# ----------------------------------------------------------------------------------------------------------
# checks


def test_mass_matrix(robot):
    n = robot.mb.n
    errs = [rel_err(robot.kernels.eval("model_mass_matrix", q).reshape(n, n), robot.oracle.mass(q))
            for q, _, _ in robot.states]
    _record(robot, "model_mass_matrix vs crba", errs)


def test_bias(robot):
    errs = [rel_err(robot.kernels.eval("model_bias", np.r_[q, dq]), robot.oracle.nle(q, dq))
            for q, dq, _ in robot.states]
    _record(robot, "model_bias vs nonLinearEffects", errs)


def test_gravity(robot):
    errs = [rel_err(robot.kernels.eval("model_gravity", q), robot.oracle.gravity(q)) for q, _, _ in robot.states]
    _record(robot, "model_gravity vs computeGeneralizedGravity", errs)


def test_inverse_dynamics(robot):
    errs = [rel_err(robot.kernels.eval("model_inverse_dynamics", np.r_[q, dq, ddq]), robot.oracle.rnea(q, dq, ddq))
            for q, dq, ddq in robot.states]
    _record(robot, "model_inverse_dynamics vs rnea", errs)


def test_point_position(robot):
    for name in robot.points:
        errs = [rel_err(robot.kernels.eval(f"model_point_{name}", q), robot.oracle.point(q, name))
                for q, _, _ in robot.states]
        _record(robot, f"model_point_{name}", errs)


def test_point_jacobian(robot):
    for name in robot.points:
        errs = [rel_err(robot.kernels.jacobian(f"model_point_{name}", q), robot.oracle.point_jacobian(q, name))
                for q, _, _ in robot.states]
        _record(robot, f"jacobian of model_point_{name}", errs)


def test_point_bias(robot):
    for name in robot.points:
        errs = [rel_err(robot.kernels.eval(f"model_point_bias_{name}", np.r_[q, dq]),
                        robot.oracle.point_bias(q, dq, name)) for q, dq, _ in robot.states]
        _record(robot, f"model_point_bias_{name}", errs)


def test_oracle_shift_matches_hybridc_numeric(rabbit):
    """The OP_FRAME used here and hybridc.model.numeric's explicit shift of the link frame agree."""
    from hybridc.model.numeric import PinocchioModel
    s = rabbit.system
    ours, theirs = Oracle(s.model, s.gravity, s.springs, s.points), PinocchioModel(s.model, s.gravity)
    for q, dq, _ in random_states(s.model, 10, 3):
        for name, pt in s.points.items():
            assert rel_err(ours.point_jacobian(q, name), theirs.point_jacobian(q, pt.link, pt.offset)) <= RTOL
            assert rel_err(ours.point_bias(q, dq, name),
                           theirs.point_acceleration_bias(q, dq, pt.link, pt.offset)) <= RTOL


def test_dynamics_kernel_is_rnea(rabbit):
    """dynamics_right_stance at u = 0, λ = 0: its first n outputs are pin.rnea(q, dq, ddq)."""
    s = rabbit.system
    n = s.model.n
    k = rabbit.derived["dynamics_right_stance"].kernel
    sizes = k.block_sizes()
    assert [b for b, _ in k.inputs][:3] == ["q", "dq", "ddq"]
    oracle = Oracle(s.model, s.gravity, s.springs, s.points)
    rng = np.random.default_rng(4)
    errs = []
    for q, dq, ddq in random_states(s.model, N_STATES, 5):
        rest = {"u": np.zeros(sizes["u"]), "lambda": np.zeros(sizes["lambda"]),
                "P": rng.uniform(-1, 1, sizes["P"])}
        z = np.concatenate([q, dq, ddq] + [rest[b] for b, _ in k.inputs[3:]])
        errs.append(rel_err(rabbit.kernels.eval(k.name, z)[:n], oracle.rnea(q, dq, ddq)))
    _record(types.SimpleNamespace(name="rabbit"), "dynamics_right_stance[:n] vs rnea", errs)
