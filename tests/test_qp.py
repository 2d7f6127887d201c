"""The QP controller (hybridc/simulate/qp.py): eq. (19)'s torques where the QP has no freedom left (RABBIT), the
optimised torques on the orbit and admissible wrenches off it where it has (springfoot's double support), the
weighted fallback when the output dynamics cannot hold, and the choice of controller per domain."""
from __future__ import annotations

import numpy as np
import pytest

from hybridc.simulate.closed_loop import ClosedLoop


@pytest.fixture(scope="module")
def rabbit_loops(rabbit, rabbit_solution):
    """RABBIT's closed loop with the QP and with eq. (19) in its one domain (4 actuators, 4 outputs)."""
    return tuple(ClosedLoop(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x, controller=c)
                 for c in ("qp", "io"))


@pytest.fixture(scope="module")
def springfoot_loop(springfoot):
    from hybridc.compiler.library import KernelLibrary
    kernels = KernelLibrary(springfoot.library, springfoot.kernel_info)
    return ClosedLoop(springfoot.system, springfoot.problem, kernels, springfoot.solution.x)


def _states(d, rng, count, dq_scale=0.2):
    return [(d.nodes_q[i] + rng.uniform(-0.02, 0.02, len(d.nodes_q[i])),
             d.nodes_dq[i] + rng.uniform(-dq_scale, dq_scale, len(d.nodes_q[i])))
            for i in rng.integers(0, d.dom.nodes, count)]


def test_qp_gives_eq19_torques_where_it_has_no_freedom(rabbit_loops):
    """With as many actuators as outputs the output rows fix u: the QP returns eq. (19)'s (ddq, u, λ)."""
    qp_loop, io_loop = rabbit_loops
    dq, di = qp_loop.domains[0], io_loop.domains[0]
    assert dq.controller == "qp" and di.controller == "io"
    rng = np.random.default_rng(3)
    states = [(di.nodes_q[i], di.nodes_dq[i]) for i in (0, 12, 24)] + _states(di, rng, 5)
    for q, v in states:
        a, b = di.solve(q, v), dq.solve(q, v)
        scale = max(1.0, np.abs(a[1]).max())
        assert np.abs(a[1] - b[1]).max() < 1e-7 * scale
        assert np.abs(a[0] - b[0]).max() < 1e-6 and np.abs(a[2] - b[2]).max() < 1e-6 * max(1.0, np.abs(a[2]).max())
    assert dq.qp.stats == {"hard": len(states), "soft": 0, "io": 0}


def test_default_controller_is_the_qp_only_where_actuators_exceed_outputs(rabbit, rabbit_solution, springfoot_loop):
    loop = ClosedLoop(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x)
    assert [d.controller for d in loop.domains] == ["io"]
    # springfoot: double support 6 actuators and 4 outputs, single support 6 and 6
    assert [(d.dom.name, d.controller) for d in springfoot_loop.domains] == \
        [("double_support", "qp"), ("single_support", "io")]


def test_qp_keeps_the_optimised_torques_on_the_orbit(springfoot_loop, springfoot):
    """At the optimised nodes of double support the optimised torques are feasible, so the QP returns them."""
    d = springfoot_loop.domains[0]
    x, problem = springfoot.solution.x, springfoot.problem
    for i in range(d.dom.nodes):
        s = problem.node_slices[(0, i)]
        ddq, u, lam = d.solve(x[s["q"]], x[s["dq"]])
        assert np.abs(u - x[s["u"]]).max() < 1e-5
        assert np.abs(lam - x[s["lambda"]]).max() < 1e-4


def _residuals(d, q, v, z):
    k = d.dyn
    k.set("q", q)
    k.set("dq", v)
    F = k.eval() + k.jacobian()[:, d.unknown_cols] @ np.concatenate(z)
    return F


def test_qp_wrenches_are_admissible_where_eq19_violates_them(springfoot_loop):
    """Off the orbit, states where eq. (19)'s least-squares torques give an inadmissible wrench (friction, ZMP,
    normal force) but admissible ones exist: the QP's satisfy the dynamics and the output dynamics exactly, the
    spec's wrench rows and the torque bounds."""
    d = springfoot_loop.domains[0]
    qp = d.qp
    rows = qp.wrench_rows
    found = 0
    rng = np.random.default_rng(0)
    for q, v in _states(d, rng, 40, dq_scale=0.3):
        qp.reset()
        z_io = d.solve_affine(q, *_affine(d, q, v))
        io_margin = (d.admissibility(q, v, z_io[-d.n_eta:])[rows] - d.adm_lower[rows]).min()
        before = dict(qp.stats)
        ddq, u, lam = d.solve(q, v)
        if io_margin > -1e-3 or qp.stats["hard"] == before["hard"]:
            continue
        found += 1
        F = _residuals(d, q, v, (ddq, u, lam))
        assert np.abs(F).max() < 1e-6 * max(1.0, np.abs(u).max())
        assert (d.admissibility(q, v, lam)[rows] - d.adm_lower[rows]).min() > -1e-6
        assert (u >= d.u_lower - 1e-9).all() and (u <= d.u_upper + 1e-9).all()
    assert found >= 2  # measured: 3 of these 40 states


def _affine(d, q, v):
    k = d.dyn
    k.set("q", q)
    k.set("dq", v)
    return k.eval(), k.jacobian()[:, d.unknown_cols]


def test_output_dynamics_become_an_objective_when_torques_cannot_follow(rabbit, rabbit_solution):
    """RABBIT with torque bounds tighter than eq. (19) needs: the torques stay within them, the equations of motion
    still hold exactly, only the output rows are left unsatisfied."""
    loop = ClosedLoop(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x, controller="qp")
    d = loop.domains[0]
    q, v = d.nodes_q[3], d.nodes_dq[3]
    u19 = d.solve_affine(q, *_affine(d, q, v))[d.sizes["ddq"]:d.sizes["ddq"] + d.n_u]
    j = int(np.argmax(np.abs(u19)))
    d.qp.u_upper = np.full(d.n_u, np.inf)
    d.qp.u_lower = np.full(d.n_u, -np.inf)
    limit = 0.5 * abs(u19[j])
    d.qp.u_upper[j], d.qp.u_lower[j] = limit, -limit
    ddq, u, lam = d.solve(q, v)
    assert d.qp.stats["soft"] == 1
    assert abs(u[j]) <= limit * (1 + 1e-8) and abs(u[j]) > 0.99 * limit  # at its bound
    F = _residuals(d, q, v, (ddq, u, lam))
    phys = [k for k in range(len(F)) if k not in d.out_rows]
    assert np.abs(F[phys]).max() < 1e-8
    assert np.abs(F[d.out_rows]).max() > 1.0


def test_friction_cones_are_held_exactly_and_the_torques_depend_on_the_state_alone(durus):
    """DURUS's double support (cones on both feet) at states of its unsolved seeded start, where the cones bind:
    the QP holds the kernel's own cone rows μ f_n - sqrt(f_t² + ε²) + ε >= 0 as second-order cones, to the
    solver's tolerance, and returns the same torques whatever the previous control step's λ was (a
    linearisation there made the closed loop's right-hand side depend on the integrator's history)."""
    from hybridc.compiler.library import KernelLibrary

    loop = ClosedLoop(durus.system, durus.problem, KernelLibrary(durus.library, durus.kernel_info), durus.x0,
                      controller="qp")
    d = next(d for d in loop.domains if d.dom.name == "double_support")
    qp = d.qp
    assert [(qp.wrench_names[c.row], c.mu) for c in qp.cones] == \
        [("stance_foot.friction_cone", 0.5), ("swing_foot.friction_cone", 0.5)]
    cone_rows = [qp.wrench_rows[c.row] for c in qp.cones]
    rng = np.random.default_rng(1)
    binding = 0
    for q, v in _states(d, rng, 12, dq_scale=0.3):
        qp.reset()
        before = dict(qp.stats)
        z = d.solve(q, v)
        if qp.stats["io"] != before["io"]:
            continue
        lam = z[2]
        margin = d.admissibility(q, v, lam)[cone_rows] - d.adm_lower[cone_rows]
        assert margin.min() > -1e-6 * max(1.0, np.abs(lam).max())
        binding += int(margin.min() < 1e-6 * max(1.0, np.abs(lam).max()))
        qp.lam_prev = lam + rng.normal(scale=50.0, size=len(lam))  # another history
        assert np.abs(d.solve(q, v)[1] - z[1]).max() <= 1e-6 * max(1.0, np.abs(z[1]).max())
    assert binding >= 2, binding  # measured: 4 of these 12 states
