"""Kernels of the robot model itself (not NLP constraints): inverse dynamics, mass matrix, bias forces,
named points with their Jacobians (the kernel's own Jacobian) and J̇ dq. They are compiled into the same
library, checked against pinocchio in the tests, and serve the simulator."""
from __future__ import annotations

import symengine as se

from . import mechanics as M
from .kernels import INF, Kernel, new_tape, symbols


def _kernel(name, inputs, outputs, names, tape, coordinates, description, equations=""):
    labels = {b: coordinates for b in ("q", "dq", "ddq")}
    return Kernel(name, inputs, outputs, [-INF] * len(outputs), [INF] * len(outputs), names, tape=tape,
                  labels=labels, description=f"robot model: {description}", equations=equations)


def model_kernels(system) -> dict:
    mb = system.model
    n = mb.n
    q, dq, ddq = symbols("q", n), symbols("dq", n), symbols("ddq", n)
    zero = [se.Integer(0)] * n
    tape = new_tape(system, "m_")
    added = system.added_masses
    tau = M.inverse_dynamics(mb, q, dq, ddq, system.gravity, system.springs, tape, added)
    tau_static = M.inverse_dynamics(mb, q, zero, zero, system.gravity, system.springs, tape, added)
    tau_inertial = M.inverse_dynamics(mb, q, zero, ddq, 0.0, (), tape, added)
    mass = []
    for i in range(n):
        g = tape.gradient(tau_inertial[i]) if tape is not None else \
            {ddq[j]: se.diff(tau_inertial[i], ddq[j]) for j in range(n)}
        mass += [g.get(ddq[j], se.Integer(0)) for j in range(n)]
    bias = M.inverse_dynamics(mb, q, dq, zero, system.gravity, system.springs, tape, added)
    coords = mb.coordinates
    out = {
        "model_inverse_dynamics": _kernel("model_inverse_dynamics", [("q", q), ("dq", dq), ("ddq", ddq)], tau,
                                          [f"tau[{c}]" for c in coords], tape, coords,
                                          "inverse dynamics D(q) ddq + H(q, dq)", "9"),
        "model_mass_matrix": _kernel("model_mass_matrix", [("q", q)], mass,
                                     [f"D[{a}][{b}]" for a in coords for b in coords], tape, coords,
                                     "mass matrix D(q)", "9"),
        "model_bias": _kernel("model_bias", [("q", q), ("dq", dq)], bias, [f"H[{c}]" for c in coords], tape,
                              coords, "bias forces H(q, dq)", "9"),
        "model_gravity": _kernel("model_gravity", [("q", q)], tau_static, [f"G[{c}]" for c in coords], tape,
                                 coords, "gravity and spring torques G(q)"),
    }
    motion = M.Motion(mb, q, dq, zero, tape)  # zero joint acceleration: the point acceleration is J̇ dq
    for name in sorted(system.points):
        pt = system.points[name]
        p, _, pdd = motion.point(pt.link, pt.offset)
        out[f"model_point_{name}"] = _kernel(f"model_point_{name}", [("q", q)], p, ["x", "y", "z"], tape, coords,
                                             f"world position of point {name}")
        out[f"model_point_bias_{name}"] = _kernel(f"model_point_bias_{name}", [("q", q), ("dq", dq)], pdd,
                                                  ["x", "y", "z"], tape, coords, f"dJ/dt dq of point {name}")
    return out
