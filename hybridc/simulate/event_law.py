"""An event-based law that makes an unstable periodic orbit stable: a step-to-step correction of Bézier
coefficients.

Within a step the controller of eq. (19) holds the outputs on y^d(τ, α). Between steps, at every crossing of the
Poincaré section (the last guard, before its reset), the law changes some of α for the next cycle, linearly in
the state's deviation from the orbit's fixed point in the section's coordinates ξ:

    α_{k+1} = α* + δα_k,   δα_k = -K (ξ_k - ξ*)

(Westervelt, Grizzle, Chevallereau, Choi, Morris, *Feedback Control of Dynamic Bipedal Robot Locomotion*, CRC
2007: the Poincaré return map and the event-based feedback that updates the virtual constraints' parameters
once per step; Grizzle, Abba, Plestan, IEEE TAC 2001, and for 3-D walkers Grizzle, Chevallereau, Sinnet, Ames,
Automatica 2014, on event-based control and hybrid invariance). The parameters it may change are the
coefficients α_k, k >= 2, of outputs the spec names (`stabilize`): α_0 and α_1 are y^d and dy^d/dτ at τ = 0,
which the orbit's post-impact conditions y = 0, ẏ = 0 fix (eqs. 34j-k). Changing α_2..α_M leaves B(0) = α_0
and B'(0) = M (α_1 - α_0) as they are, so the commanded output and its rate stay continuous at the impact and
the correction adds no output error at the start of the step: it only reshapes where the step goes, e.g. where
the swing foot lands. (Morris & Grizzle, IEEE TAC 2009, *Hybrid invariant manifolds in systems with impulse
effects*, change the start of the outputs instead, to keep the zero dynamics' surface invariant under the
impact for every parameter; leaving the start alone keeps it the gait's.)

The Poincaré map linearised in the state and the parameters, ξ_{k+1} - ξ* = A (ξ_k - ξ*) + B δα_k, is what the
simulator already computes: A the Jacobian of the return map (poincare.py, central differences in the section's
coordinates: the guard's solved component, the reset's free coordinates and the ground's symmetries left out, so
that the law neither sees nor tries to move the lateral position or the position along the walk, to which the
closed loop is indifferent), B by the same central differences in δα. K is the discrete LQR gain of (A, B) with
weights Q = w_state I and R = w_parameters I (scipy.linalg.solve_discrete_are), and the closed loop's return map
is ξ_{k+1} - ξ* = (A - B K)(ξ_k - ξ*): its eigenvalues are predicted from (A, B, K) and measured again by
differencing the simulated closed loop, law applied. Where every step carries some held values (a boom's,
`restrict_to_carried_constants`), A has eigenvalues ±1 that no parameter moves; the law is then designed, and
its eigenvalues measured, on the level set of those values: A and B in an orthonormal basis N of its tangent
space, K = K_N Nᵀ.
"""
from __future__ import annotations

import re
import time
from dataclasses import dataclass, field

import numpy as np

from .poincare import (Spectrum, Stability, by_magnitude, carried_basis, gait_flow, jacobian,
                       restricted_eigenvalues, _map)


@dataclass
class LawSpec:
    """What the law may change and how much it weighs state against parameters (the spec's `stabilize`)."""

    outputs: list  # output names
    coefficients: list | None = None  # Bézier indices k >= 2; None: 2..M
    state_weight: float = 1.0
    parameter_weight: float = 1.0

    def design(self) -> dict:
        """What the law was designed from, as summary.json keeps it (a rebuild compares it with the spec's)."""
        return {"outputs": list(self.outputs), "coefficients": self.coefficients,
                "weights": {"state": self.state_weight, "parameters": self.parameter_weight}}


def law_spec(stabilize) -> LawSpec | None:
    """The spec's `stabilize` section (spec/types.py Stabilize) as a LawSpec, or None without one."""
    if stabilize is None:
        return None
    return LawSpec([str(o) for o in stabilize.outputs],
                   None if stabilize.coefficients is None else [int(k) for k in stabilize.coefficients],
                   float(stabilize.state_weight), float(stabilize.parameter_weight))


def law_parameters(loop, spec: LawSpec) -> list:
    """[(output, k)]: the coefficients α_k the law changes, in the order of `spec.outputs`. An output that
    several domains share (eq. 39 ties their α) is one set of parameters, changed in all of them."""
    out = []
    for name in spec.outputs:
        orders = [d.dom.bezier_order for d in loop.domains if any(o == name for o, _ in d.outputs)]
        if not orders:
            raise ValueError(f"no domain has an output '{name}'")
        ks = spec.coefficients if spec.coefficients is not None else range(2, max(orders) + 1)
        out += [(name, int(k)) for k in ks if k <= max(orders)]
    return out


@dataclass
class EventLaw:
    """δα = -K (ξ - ξ*) at every crossing of the section, ξ = x[keep]."""

    parameters: list  # [(output, k)]
    K: np.ndarray  # (len(parameters), len(keep))
    keep: np.ndarray
    xi_star: np.ndarray
    _columns: dict = field(default_factory=dict)  # domain index -> [(index in P, parameter index)]

    def bind(self, loop) -> "EventLaw":
        """Where each parameter sits in each domain's P."""
        self._columns = {d.dom.index: [(d.pnames.index(f"alpha[{o}][{k}]"), j)
                                       for j, (o, k) in enumerate(self.parameters) if f"alpha[{o}][{k}]" in d.pnames]
                         for d in loop.domains}
        return self

    def columns(self, d) -> list:
        return self._columns.get(d.dom.index, [])

    def correction(self, x) -> np.ndarray:
        return -self.K @ (np.asarray(x, dtype=float)[self.keep] - self.xi_star)


def from_block(block: dict, loop) -> EventLaw:
    """The law as the summary (`stability.event_law`) or gait.yaml (`event_law`) keeps it, bound to `loop`:
    what a controller that reads the gait applies (the MuJoCo run does)."""
    from .poincare import state_names
    return read_block(block, state_names(loop.mb)).bind(loop)


def read_block(block: dict, names: list) -> EventLaw:
    """The law of a summary's or gait.yaml's block, unbound; `names` the state's component names (q[c], dq[c])."""
    params = []
    for text in block["parameters"]:
        m = re.fullmatch(r"alpha\[(\w+)\]\[(\d+)\]", text)
        params.append((m.group(1), int(m.group(2))))
    keep = np.array([names.index(c) for c in block["coordinates"]], dtype=int)
    return EventLaw(params, np.array(block["gain"], dtype=float).reshape(len(params), len(keep)), keep,
                    np.array(block["fixed_point"], dtype=float))


def stabilizable(A, B, tol: float = 1e-8) -> list:
    """The eigenvalues of A on or outside the unit circle that B cannot move (PBH test: rank [A - λI, B] < n)."""
    n = A.shape[0]
    bad = []
    for lam in np.linalg.eigvals(A):
        if abs(lam) < 1.0 - 1e-9:
            continue
        s = np.linalg.svd(np.hstack([A - lam * np.eye(n), B.astype(complex)]), compute_uv=False)
        if s[-1] <= tol * max(s[0], 1.0):
            bad.append(lam)
    return bad


def lqr_gain(A, B, Q, R) -> np.ndarray:
    """K minimising Σ_k ξ_kᵀ Q ξ_k + δα_kᵀ R δα_k for ξ_{k+1} = A ξ_k + B δα_k under δα_k = -K ξ_k (discrete LQR:
    the stabilising solution S of the Riccati equation, K = (R + Bᵀ S B)⁻¹ Bᵀ S A)."""
    from scipy.linalg import solve_discrete_are
    bad = stabilizable(A, B)
    if bad:
        modes = ", ".join(f"{v.real:.4g}{v.imag:+.4g}j" if abs(v.imag) > 1e-12 else f"{v.real:.4g}" for v in bad)
        raise ValueError(f"the law's parameters do not move the return map's eigenvalue(s) {modes} (|λ| >= 1): no "
                         "gain can make the orbit stable with them; name outputs that act on that motion")
    S = solve_discrete_are(A, B, Q, R)
    return np.linalg.solve(R + B.T @ S @ B, B.T @ S @ A)


def level_set_gain(A, B, H, state_weight: float, parameter_weight: float) -> tuple:
    """(K, eigenvalues of the closed loop by decreasing magnitude): the LQR gain of (A, B) on the level set of
    the carried constants whose gradients are the rows of H (a boom's held values, which no parameter moves and
    which A carries with eigenvalues ±1). A and B in an orthonormal basis N of the level set's tangent space,
    K = K_N Nᵀ: the law ignores a change of the constants themselves. H None: the plain LQR gain."""
    N = carried_basis(H, len(A))
    A_N, B_N = N.T @ A @ N, N.T @ B
    K_N = lqr_gain(A_N, B_N, state_weight * np.eye(N.shape[1]), parameter_weight * np.eye(B.shape[1]))
    return K_N @ N.T, by_magnitude(np.linalg.eigvals(A_N - B_N @ K_N))


@dataclass
class LawStability(Spectrum):
    """The law, and the return map's eigenvalues with it."""

    spec: LawSpec
    law: EventLaw
    B: np.ndarray
    predicted: np.ndarray  # eig(A - B K), by decreasing magnitude
    eigenvalues: np.ndarray  # of the simulated closed loop's return map, law applied
    jacobian: np.ndarray
    evaluations: int
    time_s: float

    def to_dict(self, names) -> dict:
        """The summary's `event_law` block; `names` the state's component names (gain columns)."""
        pairs = lambda ev: [[float(v.real), float(v.imag)] for v in ev]  # noqa: E731
        return {
            "law": "alpha_{k+1} = alpha* + dalpha_k, dalpha_k = -K (xi_k - xi*) at every crossing of the section "
                   "(xi: the section's coordinates of the state before the last reset)",
            "design": self.spec.design(),
            "outputs": list(self.spec.outputs),
            "parameters": [f"alpha[{o}][{k}]" for o, k in self.law.parameters],
            "coordinates": [names[i] for i in self.law.keep],
            "fixed_point": [float(v) for v in self.law.xi_star],
            "gain": self.law.K.tolist(),
            "max_eigenvalue": self.max_eigenvalue,
            "stable": self.stable,
            "eigenvalues": pairs(self.eigenvalues),
            "eigenvalue_magnitudes": [float(abs(v)) for v in self.eigenvalues],
            "predicted_eigenvalues": pairs(self.predicted),
            "predicted_max_eigenvalue": float(np.abs(self.predicted).max()) if len(self.predicted) else 0.0,
            "return_map_evaluations": int(self.evaluations),
            "time_s": float(self.time_s),
        }


def design(loop, stability: Stability, spec: LawSpec, step: float | None = None) -> LawStability:
    """The LQR event-based law for the closed loop's orbit (its fixed point and Jacobian A in `stability`), and
    the eigenvalues of the return map with it. Leaves `loop.law` set to the law."""
    t0 = time.perf_counter()
    step = stability.step if step is None else step
    chart = stability.chart
    flow = gait_flow(loop)[0]
    xi_star = chart.coords(stability.fixed_point)
    x_star = chart.state(xi_star)
    params = law_parameters(loop, spec)
    p = len(params)
    k = chart.dimension
    law = EventLaw(params, np.zeros((p, k)), chart.keep.copy(), xi_star.copy()).bind(loop)
    loop.law = law
    n = loop.n

    def stepped(delta):  # ξ after one cycle from the fixed point with δα = delta
        sim = loop.simulate(x_star[:n], x_star[n:], 1, from_guard=True, record=False, correction=delta)
        if not sim.guard_states:
            raise ValueError(f"a step with the law's parameters changed by {step:g} does not complete: {sim.status}")
        return chart.coords(sim.guard_states[0])

    eye = np.eye(p) * step
    values = _map(stepped, [eye[j] for j in range(p)] + [-eye[j] for j in range(p)])
    B = np.array([(values[j] - values[p + j]) / (2 * step) for j in range(p)]).T.reshape(k, p)
    H = stability.carried_gradients
    law.K, predicted = level_set_gain(stability.jacobian, B, H, spec.state_weight, spec.parameter_weight)

    def closed(xi):  # the return map with the law applied at the section (simulate does it, from_guard)
        return chart.coords(flow(chart.state(xi)))

    jac = jacobian(closed, xi_star, step)
    ev = restricted_eigenvalues(jac, H)[0]  # all of them without carried constants (N = I)
    return LawStability(spec, law, B, predicted, ev, jac, 2 * p + 2 * k, time.perf_counter() - t0)
