"""Poincaré return map of a periodic orbit, its fixed point and the eigenvalues of its Jacobian.

The Poincaré section is the guard S of the last domain's edge, just before its reset: P maps a state on S to
the state where the flow next reaches S, one period of the directed cycle later. Coordinates on S: the full
state x = (q, dq) has 2n components; the guard g(x) = 0 removes one (the component g depends on most, solved
for by Newton's method), and the free coordinates of the reset (the horizontal position, to which the dynamics
are invariant) are left out, as is a floating base's lateral position when the controller does not measure it
(`ground_symmetries`), because P does not depend on them and they only drift from step to step. That
leaves 2n - 1 - n_free coordinates (12 for a planar five-link biped). The Jacobian of P is taken by central
differences in those coordinates; the orbit is locally exponentially stable when every eigenvalue lies inside
the unit circle.

Not every state on S is reachable: after a domain with contacts, the stance contacts are on the ground and at
rest, so P maps into a submanifold of S and its Jacobian has as many eigenvalues at zero (up to the
differencing error) as those constraints remove (3 for a point-foot biped: stance foot height and velocity).

The code here only needs the flow (state on S -> next state on S), the guard function and the free indices; the
closed-loop simulator provides them for a gait (`gait_return_map`), and the tests feed systems whose answer is
known through the same functions.
"""
from __future__ import annotations

import multiprocessing
import os
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import null_space

from ..errors import BuildError
from ..hybrid.numeric import central_jacobian
from .closed_loop import expr_coeffs, expr_points, output_expr


@dataclass
class GuardChart:
    """Coordinates ξ = x[keep] on the guard {g(x) = 0}; x[solved] follows from g = 0, x[free] stays at x_ref."""

    guard: object  # g(x) -> float
    x_ref: np.ndarray
    keep: np.ndarray
    solved: int
    gradient: np.ndarray  # ∂g/∂x at x_ref (finite differences)

    @property
    def dimension(self) -> int:
        return len(self.keep)

    def coords(self, x) -> np.ndarray:
        return np.asarray(x, dtype=float)[self.keep].copy()

    def state(self, xi, tol: float = 1e-13, max_iter: int = 30) -> np.ndarray:
        """The state on the guard with coordinates ξ (Newton's method on the solved component)."""
        x = self.x_ref.copy()
        x[self.keep] = xi
        d = self.gradient[self.solved]
        for _ in range(max_iter):
            g = self.guard(x)
            if abs(g) < tol:
                break
            x[self.solved] -= g / d
        return x


def guard_chart(guard, x_ref, free=(), h: float = 1e-7) -> GuardChart:
    """A chart of the guard around x_ref: solve for the component with the largest |∂g/∂x_i|, not a free one."""
    x_ref = np.asarray(x_ref, dtype=float)
    n = len(x_ref)
    grad = np.zeros(n)
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        grad[i] = (guard(x_ref + e) - guard(x_ref - e)) / (2 * h)
    candidates = [i for i in range(n) if i not in set(free)]
    solved = max(candidates, key=lambda i: abs(grad[i]))
    if abs(grad[solved]) == 0.0:
        raise ValueError("the guard does not depend on the state near the orbit")
    keep = np.array([i for i in candidates if i != solved], dtype=int)
    chart = GuardChart(guard, x_ref.copy(), keep, solved, grad)
    chart.x_ref = chart.state(chart.coords(x_ref))  # exactly on the guard
    return chart


_MAPPED = None  # the function `_map` evaluates in a forked worker process


def _call(point):
    return _MAPPED(point)


def _map(fun, points) -> list:
    """[fun(p) for p in points], spread over the processors this process may use (forked workers inherit
    fun and everything it refers to, compiled kernels included). Each return-map evaluation simulates a whole
    step, so the fork costs little; one processor, no fork on this platform, or a daemon process (a Dask worker
    of a sweep, which is itself one of a processor's worth of workers) evaluates them in turn."""
    global _MAPPED
    workers = min(len(points), len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)
    if workers < 2 or "fork" not in multiprocessing.get_all_start_methods() or \
            multiprocessing.current_process().daemon:
        return [fun(p) for p in points]
    _MAPPED = fun
    try:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            return pool.map(_call, points, chunksize=1)
    finally:
        _MAPPED = None


def jacobian(fun, xi, step: float = 1e-5, f0=None) -> np.ndarray:
    """Differences of a map R^k -> R^k: central, or forward from f0 = fun(xi) when it is given (half the
    evaluations, for a Newton step; the eigenvalues are taken from central differences)."""
    xi = np.asarray(xi, dtype=float)
    k = len(xi)
    eye = np.eye(k) * step
    if f0 is not None:
        values = _map(fun, [xi + eye[i] for i in range(k)])
        return np.array([(v - f0) / step for v in values]).T
    values = _map(fun, [xi + eye[i] for i in range(k)] + [xi - eye[i] for i in range(k)])
    return np.array([(values[i] - values[k + i]) / (2 * step) for i in range(k)]).T


def by_magnitude(ev) -> np.ndarray:
    """Eigenvalues by decreasing magnitude."""
    return ev[np.argsort(-np.abs(ev), kind="stable")]


class Spectrum:
    """The stability verdict of a return map from its `eigenvalues`."""

    @property
    def max_eigenvalue(self) -> float:
        return float(np.abs(self.eigenvalues).max()) if len(self.eigenvalues) else 0.0

    @property
    def stable(self) -> bool:
        return self.max_eigenvalue < 1.0


@dataclass
class Stability(Spectrum):
    """The return map's fixed point and the eigenvalues of its Jacobian there."""

    dimension: int
    coordinates: list  # names of the chart's coordinates
    solved: str  # the state component solved from the guard
    free: list
    fixed_point: np.ndarray  # full state on the guard
    residual: float  # |P(ξ*) - ξ*| at the fixed point found
    start_residual: float  # |P(ξ0) - ξ0| at the optimised gait's own state on the guard
    distance_from_gait: float  # |ξ* - ξ0|: how far the simulated orbit is from the optimised one
    jacobian: np.ndarray
    eigenvalues: np.ndarray  # by decreasing magnitude
    newton_iterations: int
    evaluations: int
    step: float
    notes: list = field(default_factory=list)
    chart: GuardChart | None = None  # the section's coordinates ξ (what an event-based law measures)
    carried: list = field(default_factory=list)  # held values every step carries (`carried_constants`)
    carried_gradients: np.ndarray | None = None  # their gradients in ξ (rows); eigenvalues are on {H dξ = 0}

    def to_dict(self) -> dict:
        ev = self.eigenvalues
        return {
            "max_eigenvalue": self.max_eigenvalue,
            "stable": self.stable,
            "eigenvalues": [[float(v.real), float(v.imag)] for v in ev],
            "eigenvalue_magnitudes": [float(abs(v)) for v in ev],
            "dimension": self.dimension,
            "section": "guard of the last edge, before its reset",
            "coordinates": list(self.coordinates),
            "solved_from_guard": self.solved,
            "free": list(self.free),
            "fixed_point_residual": float(self.residual),
            "optimised_state_residual": float(self.start_residual),
            "distance_from_optimised_orbit": float(self.distance_from_gait),
            "newton_iterations": int(self.newton_iterations),
            "return_map_evaluations": int(self.evaluations),
            "difference_step": float(self.step),
            "carried_constants": list(self.carried),
            "notes": list(self.notes),
        }


def analyse(flow, guard, x0, free=(), names=None, *, step: float = 1e-5, tol: float = 1e-9,
            max_newton: int = 8) -> Stability:
    """Fixed point of the return map near x0 (a state on, or near, the guard) and the eigenvalues there.

    `flow(x)` maps a state on the guard to the next state on the guard (one period); `guard(x)` is the guard
    function; `free` are the state indices left out of the section. Newton's method on P(ξ) - ξ (with the
    forward-difference Jacobian of the starting point), then the central-difference Jacobian at the fixed
    point, whose eigenvalues are reported."""
    x0 = np.asarray(x0, dtype=float)
    names = names or [f"x[{i}]" for i in range(len(x0))]
    chart = guard_chart(guard, x0, free)
    k = chart.dimension
    count = [0]  # return-map evaluations; the Jacobians' are counted here, as they may run in other processes

    def P(xi):
        return chart.coords(flow(chart.state(xi)))

    xi0 = chart.coords(chart.x_ref)
    p0 = P(xi0)
    f0 = p0 - xi0
    start_residual = float(np.abs(f0).max())
    newton = np.abs(f0).max() > tol
    jac = jacobian(P, xi0, step, f0=p0 if newton else None)
    count[0] += 1 + (k if newton else 2 * k)
    xi, f, it = xi0.copy(), f0, 0
    eye = np.eye(k)
    notes = []
    while np.abs(f).max() > tol and it < max_newton:
        try:
            xi = xi - np.linalg.solve(jac - eye, f)
        except np.linalg.LinAlgError:
            notes.append("P - I is singular at the starting point: no Newton step")
            break
        f = P(xi) - xi
        count[0] += 1
        it += 1
    if np.abs(f).max() > tol:
        notes.append(f"the fixed point was not found to {tol:g} (residual {np.abs(f).max():.2e})")
    if newton:
        jac = jacobian(P, xi, step)
        count[0] += 2 * k
    ev = by_magnitude(np.linalg.eigvals(jac))
    return Stability(dimension=chart.dimension, coordinates=[names[i] for i in chart.keep],
                     solved=names[chart.solved], free=[names[i] for i in free], fixed_point=chart.state(xi),
                     residual=float(np.abs(f).max()), start_residual=start_residual,
                     distance_from_gait=float(np.abs(xi - xi0).max()), jacobian=jac, eigenvalues=ev,
                     newton_iterations=it, evaluations=count[0], step=step, notes=notes, chart=chart)


# ---------------------------------------------------------------------------------------------------------------
# The closed loop of a gait as a return map


def state_names(mb) -> list:
    return coordinate_state_names(mb.coordinates)


def coordinate_state_names(coordinates) -> list:
    """The names of the state x = (q, dq)'s components: q[c] then dq[c] for every coordinate c."""
    return [f"q[{c}]" for c in coordinates] + [f"dq[{c}]" for c in coordinates]


def gait_flow(loop):
    """(flow, guard, x0, free, names) of a gait's closed loop, for `analyse`."""
    n = loop.n
    last = loop.edges[-1]

    def flow(x):
        sim = loop.simulate(x[:n], x[n:], 1, from_guard=True, record=False)
        if not sim.guard_states:
            raise BuildError(f"the closed-loop return map is not defined near the gait's fixed point: {sim.status}")
        return sim.guard_states[0]

    def guard(x):
        return last.value(x[:n], x[n:])

    q, dq = loop.gait_guard_state()
    free = sorted(set(loop.free) | set(ground_symmetries(loop)))
    return flow, guard, np.concatenate([q, dq]), free, state_names(loop.mb)


def ground_symmetries(loop) -> list:
    """Base positions besides the reset's free ones to which the closed loop is invariant on flat ground: a
    floating base's lateral position when nothing the controller or a guard measures depends on it (no output,
    phase variable or held coordinate has a BasePosY term, point terms only as differences of y). A reset that
    mirrors y -> -y would otherwise show it as an eigenvalue -1 that says nothing about the gait's stability."""
    mb = loop.mb
    if mb.base != "floating" or "BasePosY" not in mb.coordinates:
        return []
    iy = mb.index("BasePosY")
    for d in loop.domains:
        if any(i == iy for _, i in d.dom.holonomic_coordinates):
            return []
        exprs = [e for _, e in d.outputs] + [d.dom.phase]
        if d.velocity_output is not None:
            exprs.append(output_expr(d.velocity_output))
        for e in exprs:
            if expr_coeffs(e)[iy] != 0.0 or abs(sum(c for _, axis, c in expr_points(e) if axis == 1)) > 1e-12:
                return []
    for e in loop.system.edges:
        if getattr(e, "guard_point", None) is not None and e.guard_axis == 1:
            return []
    if _persistent_lateral_hold(loop):
        return []
    return [iy]


def _persistent_lateral_hold(loop) -> bool:
    """Whether one point's lateral position is held in every domain (a boom) and every reset maps that point onto
    itself (its mirror under the relabelling): then the held value is carried from step to step, and y is part of
    what the section needs to see it (`restrict_to_carried_constants` takes it out again). A stance foot's hold
    does not qualify: the reset hands it to the other foot."""
    held = None
    for d in loop.domains:
        points = {c.point.name: c.point for c in d.dom.held_frames if 1 in c.axes}
        held = points if held is None else {k: v for k, v in held.items() if k in points}
    if not held:
        return False
    q0 = loop.gait_guard_state()[0]
    trial = [q0 + 0.05 * np.random.default_rng(k).uniform(-1.0, 1.0, len(q0)) for k in range(2)]

    def mirrored(pt, R) -> bool:  # |p_y(R q)| = |p_y(q)| away from the gait's configuration too
        def y(q):
            return loop.pin.point(q, pt.link, pt.offset)[1]
        return all(abs(abs(y(R @ q)) - abs(y(q))) <= 1e-9 for q in trial)

    return any(all(mirrored(pt, e.R) for e in loop.edges) for pt in held.values())


def gait_stability(loop, step: float = 1e-5) -> Stability:
    flow, guard, x0, free, names = gait_flow(loop)
    st = analyse(flow, guard, x0, free, names, step=step)
    nc = loop.domains[-1].n_eta
    if nc:
        st.notes.append(f"the last domain holds {nc} contact constraint(s): the states P reaches satisfy them, "
                        "so some eigenvalues are zero up to the differencing error")
        restrict_to_carried_constants(loop, st)
    return st


def carried_rows(H, jacobian, tol: float = 1e-4) -> list:
    """Rows r of H (gradients of functions on the section) with H_r DP = ±H_r: functions that the return map
    carries unchanged up to sign. Rows of (nearly) zero gradient are not counted."""
    HP = H @ jacobian
    return [r for r in range(len(H)) if np.linalg.norm(H[r]) > 1e-9 and
            min(np.linalg.norm(HP[r] - H[r]), np.linalg.norm(HP[r] + H[r])) <= tol * np.linalg.norm(H[r])]


def carried_basis(H, k: int) -> np.ndarray:
    """An orthonormal basis N (k x (k - rank H)) of the tangent space {H dξ = 0} of the carried constants' level
    set; the identity without carried constants."""
    return np.eye(k) if H is None or not len(H) else null_space(np.atleast_2d(H))


def restricted_eigenvalues(jacobian, H) -> tuple:
    """(eigenvalues, invariance defect) of the return map on the tangent space {H dξ = 0}, which it leaves
    invariant when the rows of H are carried (`carried_rows`): A = Nᵀ DP N for the orthonormal basis N."""
    N = carried_basis(H, len(jacobian))
    A = N.T @ jacobian @ N
    leak = np.abs(jacobian @ N - N @ A).max() / max(np.abs(jacobian).max(), 1e-12)
    return by_magnitude(np.linalg.eigvals(A)), float(leak)


def restrict_to_carried_constants(loop, st, h: float = 1e-7) -> None:
    """Rows of the last domain's holonomic values η(q) that every step carries unchanged up to the reset's sign:
    a constraint held in every domain and never re-established by an impact, such as a boom's hold of the
    torso. Their values are constants of the mechanism, not states; on the section they show as eigenvalues ±1
    that say nothing of the gait's stability, so the eigenvalues reported are those of P where they keep their
    values at the fixed point. Rows that an impact re-establishes (a landing foot's height or orientation) are
    not carried."""
    dom, chart, n = loop.domains[-1].dom, st.chart, loop.n
    H = central_jacobian(lambda xi: holonomic_values(loop, dom, chart.state(xi)[:n]), chart.coords(st.fixed_point), h)
    rows = carried_rows(H, st.jacobian)
    if not rows:
        return
    st.eigenvalues, leak = restricted_eigenvalues(st.jacobian, H[rows])
    st.carried = [dom.eta_names[r] for r in rows]
    st.carried_gradients = H[rows]
    st.notes.append(f"{', '.join(st.carried)}: held in every domain and carried by each step up to the reset's "
                    f"sign (eigenvalues ±1), constants of the mechanism rather than states; the eigenvalues are "
                    f"those of P where they keep their values ({len(rows)} dimensions fewer, invariance "
                    f"defect {leak:.1e})")


def holonomic_values(loop, dom, q) -> np.ndarray:
    """η_v(q) numerically (pinocchio): held position axes and orientation components per contact, then held
    coordinates; used to keep a perturbed state on the contact manifold."""
    import pinocchio as pin
    pm = loop.pin
    out = []
    for c in dom.held_frames:
        p = pm.point(q, c.point.link, c.point.offset)
        out += [p[a] for a in c.axes]
        rot = list(getattr(c, "rotations", []) or [])
        if rot:
            pin.framesForwardKinematics(pm.model, pm.data, pm.q(q))
            R = pm.data.oMf[pm.frame(c.point.link)].rotation
            table = {0: R[2, 1], 1: -R[2, 0], 2: R[1, 0]}
            out += [table[r] for r in rot]
    out += [q[i] for _, i in dom.holonomic_coordinates]
    return np.array(out, dtype=float)


def perturbed_guard_state(loop, x_star, perturb: float, seed: int = 0, h: float = 1e-7) -> np.ndarray:
    """A state near x_star on the last guard, consistent with the last domain's contacts.

    Each component (but the free ones) moves by perturb x (its largest magnitude over the optimised gait) x a
    uniform random number in [-1, 1]; the result is then projected back, with the least change, onto the guard
    g = 0, the contact positions of x_star (η(q) = η(q*)) and contacts at rest (J dq = 0)."""
    n = loop.n
    x_star = np.asarray(x_star, dtype=float)
    rng = np.random.default_rng(seed)
    nodes = np.concatenate([np.hstack([d.nodes_q, d.nodes_dq]) for d in loop.domains])
    scale = np.maximum(np.abs(nodes).max(axis=0), 1e-3)
    delta = perturb * scale * rng.uniform(-1.0, 1.0, 2 * n)
    delta[list(loop.free)] = 0.0
    last = loop.domains[-1]
    edge = loop.edges[-1]
    eta_star = holonomic_values(loop, last.dom, x_star[:n])

    def C(x):
        q, dq = x[:n], x[n:]
        parts = [holonomic_values(loop, last.dom, q) - eta_star]
        if last.n_eta:
            parts.append(last.holonomic_jacobian(q) @ dq)
        parts.append([edge.value(q, dq)])
        return np.concatenate(parts)

    x = x_star + delta
    move = np.array([i for i in range(2 * n) if i not in set(loop.free)])
    for _ in range(20):
        c = C(x)
        if np.abs(c).max() < 1e-12:
            break
        jac = np.zeros((len(c), len(move)))
        for j, i in enumerate(move):
            e = np.zeros(2 * n)
            e[i] = h
            jac[:, j] = (C(x + e) - C(x - e)) / (2 * h)
        x[move] -= np.linalg.lstsq(jac, c, rcond=None)[0]
    return x
