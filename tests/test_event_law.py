"""The event-based law (hybridc/simulate/event_law.py): the discrete LQR step on linear maps whose gains are known,
the test of modes the parameters cannot move, the spec's `stabilize` section, RABBIT made unstable by a low
output gain and stabilised again, and (slow) the shipped 3-D biped PACER, whose continuous closed loop is
unstable."""
from __future__ import annotations

import os

import numpy as np
import pytest

from hybridc.simulate.event_law import LawSpec, design, law_parameters, lqr_gain, stabilizable

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_lqr_gain_of_a_scalar_map_is_the_closed_form():
    """x' = a x + b u, cost Σ q x² + r u²: the Riccati equation b² S² + (r (1 - a²) - q b²) S - q r = 0 has the
    positive root S, and K = a b S / (r + b² S)."""
    for a, b, q, r in ((2.0, 1.0, 1.0, 1.0), (-3.5, 0.4, 2.0, 0.1), (0.5, 2.0, 1.0, 10.0)):
        p = r * (1 - a * a) - q * b * b
        S = (-p + np.sqrt(p * p + 4 * b * b * q * r)) / (2 * b * b)
        K = lqr_gain(np.array([[a]]), np.array([[b]]), np.array([[q]]), np.array([[r]]))
        assert K.shape == (1, 1)
        assert abs(K[0, 0] - a * b * S / (r + b * b * S)) < 1e-10
        assert abs(a - b * K[0, 0]) < 1.0


def test_lqr_gain_of_a_two_dimensional_map_is_the_limit_of_the_riccati_recursion():
    """The gain against value iteration S <- Q + Aᵀ S A - Aᵀ S B (R + Bᵀ S B)⁻¹ Bᵀ S A from S = Q, on an unstable
    map with one input, and the closed loop A - B K inside the unit circle."""
    A = np.array([[1.8, 0.3], [-0.4, 0.9]])
    B = np.array([[0.0], [1.0]])
    Q, R = np.diag([1.0, 0.5]), np.array([[2.0]])
    S = Q.copy()
    for _ in range(2000):
        S = Q + A.T @ S @ A - A.T @ S @ B @ np.linalg.solve(R + B.T @ S @ B, B.T @ S @ A)
    K_iter = np.linalg.solve(R + B.T @ S @ B, B.T @ S @ A)
    K = lqr_gain(A, B, Q, R)
    assert np.allclose(K, K_iter, rtol=1e-9, atol=1e-12)
    assert np.abs(np.linalg.eigvals(A - B @ K)).max() < 1.0
    assert np.abs(np.linalg.eigvals(A)).max() > 1.0


def test_a_mode_the_parameters_cannot_move_is_named():
    """diag(2, 0.5) with an input on the stable mode only: no gain helps, and the error says which eigenvalue."""
    A, B = np.diag([2.0, 0.5]), np.array([[0.0], [1.0]])
    assert [complex(v) for v in stabilizable(A, B)] == [2.0]
    with pytest.raises(ValueError, match=r"eigenvalue\(s\) 2 \(\|λ\| >= 1\)"):
        lqr_gain(A, B, np.eye(2), np.eye(1))
    assert stabilizable(np.diag([2.0, 0.5]), np.array([[1.0], [0.0]])) == []


def test_the_gain_is_designed_on_the_level_set_of_the_carried_constants():
    """A map that carries one function h·ξ up to sign (eigenvalue -1, as a mirror reset carries a boom's held
    roll) beside an unstable mode: no gain on the whole section exists (the parameters cannot move -1), but on
    h·dξ = 0 the LQR gain makes every remaining eigenvalue stable, ignores a change of h·ξ itself, and equals
    the plain gain of the map in coordinates along the level set."""
    from hybridc.simulate.event_law import level_set_gain

    rng = np.random.default_rng(3)
    T = np.linalg.qr(rng.normal(size=(3, 3)))[0]  # the carried function is h = T[:, 0]ᵀ in ξ
    J = np.array([[-1.0, 0.0, 0.0], [0.3, 1.6, 0.2], [-0.2, 0.1, 0.4]])  # rows: h carried (h DP = -h)
    A = T @ J @ T.T  # DP in ξ: h DP = -h
    h = T[:, 0]
    assert np.allclose(h @ A, -h)
    B = T @ np.array([[0.0], [1.0], [0.5]])  # the parameter cannot change h·ξ
    with pytest.raises(ValueError, match=r"-1 \(\|λ\| >= 1\)"):
        lqr_gain(A, B, np.eye(3), np.eye(1))
    K, predicted = level_set_gain(A, B, h[None, :], 1.0, 1.0)
    assert K.shape == (1, 3) and np.abs(K @ h).max() < 1e-12
    assert len(predicted) == 2 and np.abs(predicted).max() < 1.0
    N = T[:, 1:]  # another orthonormal basis of the level set: the same law
    K_N = lqr_gain(N.T @ A @ N, N.T @ B, np.eye(2), np.eye(1))
    assert np.allclose(K, K_N @ N.T, atol=1e-10)
    A2, B2 = np.array([[1.8, 0.3], [-0.4, 0.9]]), np.array([[0.0], [1.0]])  # no constants: the plain gain
    assert np.allclose(level_set_gain(A2, B2, None, 1.0, 2.0)[0], lqr_gain(A2, B2, np.eye(2), 2.0 * np.eye(1)))
    # on the whole section the closed loop keeps the constant's -1 and nothing else outside the circle
    ev = np.linalg.eigvals(A - B @ K)
    assert np.sort(np.abs(ev))[-1] == pytest.approx(1.0) and np.sort(np.abs(ev))[-2] < 1.0


def test_the_spec_section_is_read_and_is_a_runtime_value():
    """specs/pacer.yaml's stabilize: the named outputs, default coefficients 2..M, weights; and the NLP's
    structure (what the build's cache key hashes) does not depend on it."""
    from hybridc.pipeline import _canonical
    from hybridc.spec.loader import load_spec

    path = os.path.join(ROOT, "specs", "pacer.yaml")
    spec = load_spec(path)
    assert spec.stabilize.outputs == ["swing_hip_pitch", "swing_lateral"]
    assert spec.stabilize.coefficients is None
    assert (spec.stabilize.state_weight, spec.stabilize.parameter_weight) == (1.0, 1.0)
    other = load_spec(path, overrides=["stabilize.coefficients=[4, 5]", "stabilize.weights.parameters=10"])
    assert other.stabilize.coefficients == [4, 5] and other.stabilize.parameter_weight == 10.0
    assert _canonical(spec) == _canonical(other)


# ---------------------------------------------------------------------------------------------------------------
# A closed loop


def test_rabbit_under_a_low_gain_is_unstable_and_the_law_stabilises_it(rabbit, rabbit_solution):
    """RABBIT's gait with ε = 3 instead of 10: the return map's max |eigenvalue| is about 2.2. The law on α_4, α_5
    of the swing hip makes it about 0.77, measured on the simulated closed loop, as A - B K predicts; a 1 %
    perturbation then comes back to the orbit in 16 steps, the law's corrections shrinking with the distance."""
    from hybridc.simulate.closed_loop import ClosedLoop
    from hybridc.simulate.poincare import gait_stability, perturbed_guard_state

    loop = ClosedLoop(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x, epsilon=3.0)
    st = gait_stability(loop)
    assert st.max_eigenvalue > 1.5 and not st.stable
    spec = LawSpec(["swing_hip"], [4, 5])
    assert law_parameters(loop, spec) == [("swing_hip", 4), ("swing_hip", 5)]
    ls = design(loop, st, spec)
    assert ls.law.K.shape == (2, st.dimension)
    assert ls.stable and ls.max_eigenvalue < 0.9
    assert abs(ls.max_eigenvalue - np.abs(ls.predicted).max()) < 1e-4
    # the law reaches only α_4, α_5 of the swing hip: the other coefficients and outputs are the gait's
    d = loop.domains[0]
    x = st.fixed_point.copy()
    x[st.chart.keep[0]] += 1e-3
    loop.set_correction(ls.law.correction(x))
    changed = np.flatnonzero(d.P != d.P_gait)
    assert [d.pnames[i] for i in changed] == ["alpha[swing_hip][4]", "alpha[swing_hip][5]"]
    loop.set_correction(None)
    start = perturbed_guard_state(loop, st.fixed_point, 0.01, seed=0)
    n = loop.n
    sim = loop.simulate(start[:n], start[n:], 16, from_guard=True, record=False)
    assert sim.completed and len(sim.corrections) == 16
    xi_star = st.chart.coords(st.fixed_point)
    d = [np.abs(st.chart.coords(g) - xi_star).max() for g in sim.guard_states]
    assert d[-1] < 0.1 * np.abs(st.chart.coords(start) - xi_star).max()  # measured: 0.12 -> 0.0066
    assert np.abs(sim.corrections[-1]).max() < 0.1 * np.abs(sim.corrections[0]).max()
    assert np.array_equal(loop.domains[0].P, loop.domains[0].P_gait)  # the loop is the gait's again


@pytest.mark.slow
def test_pacer_is_unstable_under_eq19_and_stable_with_its_law(build_spec):
    """The shipped 3-D point-foot biped: the continuous closed loop's max |eigenvalue| is about 4.5, the law of
    its spec (α_2..α_5 of the swing hip's pitch and of the swing foot's lateral offset) makes it about 0.69, and
    20 steps from a 1 % perturbation are admissible and return to the orbit. About 35 s of compiling (cold),
    3 s of solve and 30 s of analysis on 2 cores."""
    from hybridc.simulate.event_law import law_spec
    from hybridc.simulate.closed_loop import ClosedLoop
    from hybridc.simulate.poincare import gait_stability, perturbed_guard_state
    from hybridc.solve.ipopt import solve

    built = build_spec("pacer", path=os.path.join(ROOT, "specs", "pacer.yaml"))
    sol = solve(built.problem, built.library, built.system.spec.solver, built.x0)
    assert sol.success
    from hybridc.compiler.library import KernelLibrary
    loop = ClosedLoop(built.system, built.problem, KernelLibrary(built.library, built.kernel_info), sol.x)
    st = gait_stability(loop)
    assert st.free == ["q[BasePosX]", "q[BasePosY]"]  # the lateral position: the outputs measure y by differences
    assert st.max_eigenvalue > 1.0
    ls = design(loop, st, law_spec(built.system.spec.stabilize))
    assert len(ls.law.parameters) == 8 and ls.stable
    assert abs(ls.max_eigenvalue - np.abs(ls.predicted).max()) < 1e-3
    start = perturbed_guard_state(loop, st.fixed_point, 0.01, seed=0)
    n = loop.n
    sim = loop.simulate(start[:n], start[n:], 20, from_guard=True, samples=20)
    assert sim.completed and sim.admissible, (sim.status, sim.violations[:3])
    xi_star = st.chart.coords(st.fixed_point)
    assert np.abs(st.chart.coords(sim.guard_states[-1]) - xi_star).max() < \
        0.05 * np.abs(st.chart.coords(start) - xi_star).max()
