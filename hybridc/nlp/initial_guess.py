"""Deterministic initial guesses that a user can replace: 'nominal', a seeded 'random' one, or a 'file'.

The nominal guess walks: every domain ramps the phase variable θ(q) forward over the step around the middle
of the coordinate bounds (moving the base at the required average velocity), so τ is well defined, the
outputs' Bézier coefficients reproduce the guess exactly, and the contacts carry the robot's weight.
"""
from __future__ import annotations

import numpy as np

from ..errors import SpecError
from ..model.numeric import PinocchioModel


def _mid(lo, hi, fallback=0.0):
    if np.isfinite(lo) and np.isfinite(hi):
        return 0.5 * (lo + hi)
    if np.isfinite(lo):
        return max(lo, fallback)
    if np.isfinite(hi):
        return min(hi, fallback)
    return fallback


def nominal_guess(system, problem) -> np.ndarray:
    mb = system.model
    spec = system.spec
    num = PinocchioModel(mb, system.gravity)
    x = np.zeros(problem.n_x)
    # the first node's bounds pin free coordinates; use a later node's bounds for the middle
    s1 = problem.node_slices[(0, 1)]
    q_lo, q_hi = problem.x_lb[s1["q"]], problem.x_ub[s1["q"]]
    q_mid = np.array([_mid(a, b) for a, b in zip(q_lo, q_hi)])
    durations = []
    for dom in system.domains:
        s = problem.node_slices[(dom.index, 0)]
        durations.append(_mid(problem.x_lb[s["P"].start], problem.x_ub[s["P"].start], 0.5))
    period = sum(durations)
    drift = np.zeros(mb.n)
    for c in spec.constraints:
        name = "BasePos" + c.axis.upper()
        if name in mb.coordinates:
            drift[mb.index(name)] = c.value
    t_start = 0.0
    weight = mb.total_mass * system.gravity
    for dom, T in zip(system.domains, durations):
        c = dom.phase
        delta = dom.phase_direction * 0.4 * c / float(c @ c)
        N = dom.intervals

        def q_at(sv):
            return q_mid + (sv - 0.5) * delta + drift * (t_start + sv * T)

        dq = delta / T + drift
        for i in range(dom.nodes):
            sv = i / N
            sl = problem.node_slices[(dom.index, i)]
            x[sl["q"]] = q_at(sv)
            x[sl["dq"]] = dq
            lam = np.zeros(dom.n_eta)
            off = 0
            for contact in dom.contacts:
                lam[off + contact.normal] = weight / max(len(dom.contacts), 1)
                off += len(contact.axes)
            x[sl["lambda"]] = lam
            order = dom.bezier_order
            alpha = []
            for _, coeff in dom.outputs:
                alpha += [float(coeff @ q_at(k / order)) for k in range(order + 1)]
            x[sl["P"]] = [T] + alpha + [float(c @ q_at(0.0)), float(c @ q_at(1.0))]
        q0 = q_at(0.0)
        eta = []
        for contact in dom.contacts:
            p = num.point(q0, contact.point.link, contact.point.offset)
            eta += [p[a] for a in contact.axes]
        eta += [q0[i] for _, i in dom.holonomic_coordinates]
        x[problem.domain_slices[dom.index]["eta_bar"]] = eta
        t_start += T
    return x


def random_guess(system, problem, seed: int) -> np.ndarray:
    """The nominal guess with seeded uniform noise on q, dq, ddq, u (a random start as in Table II)."""
    rng = np.random.default_rng(seed)
    x = nominal_guess(system, problem)
    for (d, i), sl in sorted(problem.node_slices.items()):
        for block, amp in (("q", 0.05), ("dq", 0.2), ("ddq", 0.5), ("u", 1.0)):
            s = sl[block]
            lo, hi = problem.x_lb[s], problem.x_ub[s]
            width = np.where(np.isfinite(hi - lo), hi - lo, 1.0) if block == "q" else 1.0
            x[s] += amp * width * rng.uniform(-1.0, 1.0, s.stop - s.start)
    return x


def file_guess(system, problem, path: str, loc=None) -> np.ndarray:
    """Start from a previous solution (`solution.npz` of a result directory), matched by variable name."""
    import os
    if os.path.isdir(path):
        path = os.path.join(path, "solution.npz")
    try:
        data = np.load(path, allow_pickle=False)
        names, values = [str(n) for n in data["x_names"]], data["x"]
    except (OSError, KeyError, ValueError) as exc:
        raise SpecError(loc, f"cannot read initial guess '{path}': {exc}")
    x = nominal_guess(system, problem)
    table = dict(zip(names, values))
    hits = 0
    for k, name in enumerate(problem.x_names):
        if name in table:
            x[k] = table[name]
            hits += 1
    if hits == 0:
        raise SpecError(loc, f"initial guess '{path}' shares no variable with this problem")
    return x


def initial_guess(system, problem) -> np.ndarray:
    ig = system.spec.initial_guess
    if ig.type == "random":
        return random_guess(system, problem, ig.seed)
    if ig.type == "file":
        return file_guess(system, problem, ig.path, ig.loc)
    return nominal_guess(system, problem)
