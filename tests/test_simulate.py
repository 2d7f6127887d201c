"""The closed-loop simulator and the Poincaré analysis: the kernel-based dynamics against pinocchio, the
simulated first step against the optimised trajectory, the reset map against the NLP's reset kernel, the
Poincaré code on a hybrid system whose answer is known, and RABBIT walking from a perturbed start."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from hybridc.model.mechanics import Mechanics
from hybridc.simulate import poincare
from hybridc.simulate.closed_loop import ClosedLoop


@pytest.fixture(scope="module")
def loop(rabbit, rabbit_solution):
    return ClosedLoop(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x)


@pytest.fixture(scope="module")
def first_step(loop):
    q, dq = loop.gait_start()
    return loop.simulate(q, dq, 1)


def test_kernel_dynamics_match_pinocchio(loop):
    """(ddq, u, λ) from the affine dynamics kernel satisfy rnea(q, dq, ddq) = B u + Jᵀλ, J ddq + J̇ dq = 0
    (pinocchio), at the optimised nodes and at states off the orbit."""
    d = loop.domains[0]
    mech = Mechanics(loop.system)
    rng = np.random.default_rng(1)
    states = [(d.nodes_q[i], d.nodes_dq[i]) for i in (0, 7, 15, 24)]
    states += [(d.nodes_q[i] + rng.uniform(-0.05, 0.05, loop.n), d.nodes_dq[i] + rng.uniform(-0.5, 0.5, loop.n))
               for i in (3, 12)]
    for q, dq in states:
        ddq, u, lam = d.solve(q, dq)
        _, J, bias = mech.holonomic(d.dom, q, dq)
        Bu = np.zeros(loop.n)
        Bu[d.dom.actuated] = u
        tau = pin.rnea(mech.pin.model, mech.pin.data, mech.pin.q(q), dq, ddq)
        assert np.abs(tau - Bu - J.T @ lam).max() < 1e-9
        assert np.abs(J @ ddq + bias).max() < 1e-9
    # at the nodes the closed loop gives back the NLP's own ddq, u and λ (eq. 26 holds there)
    x, s = loop.x, loop.problem.node_slices[(0, 10)]
    ddq, u, lam = d.solve(x[s["q"]], x[s["dq"]])
    assert np.abs(ddq - x[s["ddq"]]).max() < 1e-8
    assert np.abs(u - x[s["u"]]).max() < 1e-8
    assert np.abs(lam - x[s["lambda"]]).max() < 1e-8


def test_first_step_reproduces_the_optimised_trajectory(loop, first_step):
    """Simulated from the orbit's start, the first step stays within the collocation error of the optimised
    trajectory (measured for RABBIT, 25 nodes: |Δq| 2.7e-4, |Δdq| 5.5e-3, period -0.02 ms)."""
    assert first_step.completed and first_step.steps_completed == 1
    err = loop.compare_first_step(first_step)
    assert err["max_q_error"] < 1e-3
    assert err["max_dq_error"] < 2e-2
    assert abs(err["period_error_s"]) < 1e-4
    assert err["guard_state_error"] < 2e-2
    assert first_step.admissible, first_step.violations


def test_impact_friction_is_judged_against_mu_not_the_design_friction(loop):
    """RABBIT's stance foot has μ = 0.6 and friction_margin 0.1: the NLP keeps the impact impulse's friction rows
    with 0.5, the closed loop judges slipping at the impact against 0.6, as it does the forces in a domain. A
    tangential impulse of 0.55 δF_n is admissible there, 0.65 δF_n is not."""
    import copy

    e = loop.edges[0]
    names = [(e.impulse_names[j], e.impulse_names[k], m) for j, k, m in e.friction_slack]
    assert names == [("impulse.stance_foot.friction[0]+", "impulse.stance_foot.normal_force", 0.1),
                     ("impulse.stance_foot.friction[0]-", "impulse.stance_foot.normal_force", 0.1)]
    step = loop.simulate(*loop.gait_guard_state(), 1, from_guard=True)  # the impact first
    tr = step.transitions[0]
    normal = e.impulse_names.index("impulse.stance_foot.normal_force")
    plus = e.impulse_names.index("impulse.stance_foot.friction[0]+")
    assert tr.impulse_rows[normal] > 0.0
    for ratio, admissible in ((0.55, True), (0.65, False)):
        sim = copy.deepcopy(step)
        rows = sim.transitions[0].impulse_rows
        rows[plus] = (0.5 - ratio) * rows[normal]  # (μ - margin) δF_n - δF_t with δF_t = ratio δF_n
        loop._check(sim)
        kinds = [v.kind for v in sim.violations]
        assert ("impact impulse not admissible" not in kinds) is admissible, (ratio, sim.violations)


def test_reset_map_matches_the_nlp(loop, rabbit):
    """The simulator's reset of the optimised pre-impact state is the NLP's post-impact state and impulse,
    and the reset kernel's rows vanish there; checked against pinocchio's mass matrix too."""
    problem, x = loop.problem, loop.x
    e = loop.edges[0]
    q_minus, dq_minus = loop.gait_guard_state()
    q_plus, dq_plus, impulse, rows = e.reset(q_minus, dq_minus)
    s0 = problem.node_slices[(0, 0)]
    keep = [i for i in range(loop.n) if i not in loop.free]
    assert np.abs(q_plus[keep] - x[s0["q"]][keep]).max() < 1e-8
    assert np.abs(dq_plus - x[s0["dq"]]).max() < 1e-7
    assert np.abs(impulse - x[problem.domain_slices[0]["impulse"]]).max() < 1e-6
    k = e.reset_kernel
    k.set("q_plus", x[s0["q"]])
    out = k.eval()
    assert np.abs(out[e.impact_rows]).max() < 1e-7
    assert (rows >= -1e-9).all()  # an admissible impulse
    mech = Mechanics(loop.system)
    _, J, _ = mech.holonomic(loop.system.domains[0], q_plus)
    assert np.abs(mech.mass_matrix(q_plus) @ (dq_plus - e.R @ dq_minus) - J.T @ impulse).max() < 1e-9
    assert np.abs(J @ dq_plus).max() < 1e-12


# ---------------------------------------------------------------------------------------------------------------
# The Poincaré code on a system with a known answer


G = 9.81


def _ball(e: float, c: float, k: float, b: float):
    """A ball bouncing on the ground, state (px, z, vx, vz), guard z = 0 falling, reset vx+ = c vx + k vz,
    vz+ = -e vz + b. In flight vx is constant and vz comes back with its sign flipped, so the return map on
    the section is vx' = c vx + k vz, vz' = e vz - b: Jacobian [[c, k], [0, e]], eigenvalues c and e, fixed
    point vz* = -b / (1 - e), vx* = k vz* / (1 - c); px is free (the map does not depend on it)."""

    def flow(x):
        px, z, vx, vz = x
        vx, vz = c * vx + k * vz, -e * vz + b

        def hit(t, y):
            return y[1]
        hit.terminal, hit.direction = True, -1.0
        sol = solve_ivp(lambda t, y: [y[2], y[3], 0.0, -G], (0.0, 60.0), [px, z, vx, vz], method="DOP853",
                        rtol=1e-12, atol=1e-12, events=hit)
        return sol.y_events[0][0]

    def guard(x):
        return x[1]

    return flow, guard


def test_poincare_of_a_bouncing_ball():
    e, c, k, b = 0.8, 0.3, 0.2, 4.0
    flow, guard = _ball(e, c, k, b)
    vz_star = -b / (1 - e)
    vx_star = k * vz_star / (1 - c)
    x0 = np.array([0.0, 0.0, vx_star + 0.3, vz_star + 0.5])  # off the fixed point: Newton has to find it
    st = poincare.analyse(flow, guard, x0, free=[0], names=["px", "z", "vx", "vz"], step=1e-6)
    assert st.dimension == 2 and st.solved == "z" and st.coordinates == ["vx", "vz"]
    assert np.allclose(st.fixed_point[2:], [vx_star, vz_star], atol=1e-8)
    assert np.allclose(st.jacobian, [[c, k], [0.0, e]], atol=1e-6)
    assert np.allclose(sorted(np.abs(st.eigenvalues)), sorted([c, e]), atol=1e-6)
    assert abs(st.max_eigenvalue - e) < 1e-6 and st.stable
    assert st.residual < 1e-9 and st.newton_iterations >= 1


def test_poincare_jacobian_and_chart_of_a_linear_map():
    """A linear map through the chart: the guard x0 + 2 x1 = 0, coordinate 3 free; P(ξ) = M ξ."""
    M = np.array([[0.5, 0.2, 0.0], [-0.1, 0.3, 0.4], [0.0, 0.0, -1.2]])

    def guard(x):
        return x[0] + 2.0 * x[1]

    chart = poincare.guard_chart(guard, np.array([0.0, 0.0, 0.0, 0.0, 5.0]), free=[4])
    assert chart.solved == 1 and list(chart.keep) == [0, 2, 3]

    def flow(x):
        xi = M @ chart.coords(x)
        return chart.state(xi)

    st = poincare.analyse(flow, guard, chart.x_ref, free=[4])
    assert np.allclose(st.jacobian, M, atol=1e-8)
    assert abs(st.max_eigenvalue - 1.2) < 1e-8 and not st.stable


# ---------------------------------------------------------------------------------------------------------------
# RABBIT walks


def test_rabbit_is_stable_and_returns_to_the_orbit(loop):
    """Poincaré analysis on the guard (12 = 2·7 - 1 - 1 coordinates), then 20 steps from a 1 % perturbation of
    the fixed point: they all complete and come back to the orbit. Measured: max |eigenvalue| 0.687; the
    distance falls from 1.2e-1 to 1e-4. The stance foot's friction use goes just past μ = 0.6 in the last
    fraction of a millisecond before each touchdown (the optimised gait has |λx|/λz = μ at its last node):
    that is the only departure from admissibility."""
    st = poincare.gait_stability(loop)
    assert st.dimension == 2 * loop.n - 1 - len(loop.free) == 12
    assert st.solved == "q[BasePosZ]" and st.free == ["q[BasePosX]"]
    assert st.residual < 1e-8
    assert 0.5 < st.max_eigenvalue < 0.8 and st.stable
    start = poincare.perturbed_guard_state(loop, st.fixed_point, 0.01, seed=0)
    n = loop.n
    assert abs(loop.edges[-1].value(start[:n], start[n:])) < 1e-12  # on the guard
    sim = loop.simulate(start[:n], start[n:], 20, from_guard=True, samples=40)
    assert sim.completed and sim.steps_completed == 20
    names = poincare.state_names(loop.mb)
    keep = [names.index(c) for c in st.coordinates]
    d0 = np.abs(start[keep] - st.fixed_point[keep]).max()
    d = [np.abs(g[keep] - st.fixed_point[keep]).max() for g in sim.guard_states]
    assert d[-1] < 0.01 * d0
    kinds = {v.kind for v in sim.violations}
    assert kinds <= {"slipping"}, sim.violations
    for v in sim.violations:
        assert v.duration < 2e-3 and v.worst > -5.0  # N, against a normal force of about 125 N


def test_gait_yaml_holds_what_a_controller_needs(rabbit, rabbit_solution):
    from hybridc.gait.results import gait_description
    g = gait_description(rabbit.system, rabbit.problem, rabbit_solution.x)
    assert g["cycle"] == ["right_stance"]
    (edge,) = g["edges"]
    assert edge["guard"]["point"] == "left_foot" and edge["guard"]["direction"] == "falling"
    assert edge["reset"]["relabel"]["right_hip"] == "left_hip" and edge["reset"]["free"] == ["BasePosX"]
    dom = g["domains"]["right_stance"]
    assert dom["actuated"] == ["right_hip", "right_knee", "left_hip", "left_knee"]
    assert dom["outputs"]["epsilon"] == 10.0
    assert dom["outputs"]["position"][0]["linear"] == {"right_hip": 1.0}
    assert np.allclose(dom["phase_variable"]["tau_range"], [0.0, 1.0], atol=1e-9)
    assert g["controller"]["coordinates"] == list(rabbit.system.model.coordinates)


def test_a_carried_constant_leaves_the_spectrum():
    """A return map that carries one function of the section up to sign, as a mirror reset carries a boom's held
    lateral position (y -> -y): `carried_rows` finds that row and not a contracting one, and the eigenvalues on
    its level set are the map's others, without the -1."""
    from hybridc.simulate.poincare import carried_rows, restricted_eigenvalues

    J = np.array([[0.5, 0.1, 0.3], [0.0, -0.2, 0.7], [0.0, 0.0, -1.0]])  # (a, b, c): c -> -c
    T = np.random.default_rng(3).normal(size=(3, 3)) + 3 * np.eye(3)  # the section's coordinates ξ = T (a, b, c)
    Ti = np.linalg.inv(T)
    DP = T @ J @ Ti
    H = np.array([Ti[0], Ti[2]])  # the gradients of a and of c in ξ
    assert carried_rows(H, DP) == [1]
    ev, leak = restricted_eigenvalues(DP, H[[1]])
    assert np.allclose(sorted(abs(ev)), [0.2, 0.5]) and leak < 1e-12
    assert np.isclose(max(abs(np.linalg.eigvals(DP))), 1.0)
