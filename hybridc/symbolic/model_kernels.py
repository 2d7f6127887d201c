"""Kernels of the robot model itself (not NLP constraints): inverse dynamics, mass matrix, bias forces,
named points with their Jacobians (the kernel's own Jacobian) and J̇ dq. They are compiled into the same
library, checked against pinocchio in the tests, and serve the simulator."""
from __future__ import annotations

import symengine as se

from . import mechanics as M
from .kernels import INF, Kernel, symbols


def _kernel(name, inputs, outputs, names):
    return Kernel(name, inputs, outputs, [-INF] * len(outputs), [INF] * len(outputs), names)


def model_kernels(system) -> dict:
    mb = system.model
    n = mb.n
    q, dq, ddq = symbols("q", n), symbols("dq", n), symbols("ddq", n)
    zero = [se.Integer(0)] * n
    tau = M.inverse_dynamics(mb, q, dq, ddq, system.gravity, system.springs)
    tau_static = M.inverse_dynamics(mb, q, zero, zero, system.gravity, system.springs)
    tau_inertial = M.inverse_dynamics(mb, q, zero, ddq, 0.0)
    mass = [se.diff(tau_inertial[i], ddq[j]) for i in range(n) for j in range(n)]
    bias = M.inverse_dynamics(mb, q, dq, zero, system.gravity, system.springs)
    coords = mb.coordinates
    out = {
        "model_inverse_dynamics": _kernel("model_inverse_dynamics", [("q", q), ("dq", dq), ("ddq", ddq)], tau,
                                          [f"tau[{c}]" for c in coords]),
        "model_mass_matrix": _kernel("model_mass_matrix", [("q", q)], mass,
                                     [f"D[{a}][{b}]" for a in coords for b in coords]),
        "model_bias": _kernel("model_bias", [("q", q), ("dq", dq)], bias, [f"H[{c}]" for c in coords]),
        "model_gravity": _kernel("model_gravity", [("q", q)], tau_static, [f"G[{c}]" for c in coords]),
    }
    poses = M.world_poses(mb, q)
    for name in sorted(system.points):
        pt = system.points[name]
        p = M.point_position(mb, poses, pt.link, pt.offset)
        out[f"model_point_{name}"] = _kernel(f"model_point_{name}", [("q", q)], p, ["x", "y", "z"])
        bias_acc = M.time_derivative(M.time_derivative(p, q, dq), q, dq)
        out[f"model_point_bias_{name}"] = _kernel(f"model_point_bias_{name}", [("q", q), ("dq", dq)], bias_acc,
                                                  ["x", "y", "z"])
    return out
