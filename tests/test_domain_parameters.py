"""`domain_parameters`: one block P = (T, α, θ±, ...) per domain, which every node of the domain refers to (the
default), or the paper's copies at every node tied by eqs. (44)-(45). The same gait problem, with fewer variables
and constraints in the first: RABBIT solved both ways reaches the same optimum."""
from __future__ import annotations

import numpy as np

from hybridc.gait.verify import verify
from hybridc.hybrid.checks import landed_rows


def test_layout_drops_the_copies_and_their_ties(rabbit, rabbit_per_node):
    per_node, per_domain = rabbit_per_node.problem, rabbit.problem
    dropped = sum((dom.nodes - 1) * len(dom.param_names) for dom in rabbit.system.domains)
    assert dropped > 0
    assert per_node.n_x - per_domain.n_x == dropped
    assert per_node.n_g - per_domain.n_g == dropped  # one tie row per copied value
    for dom in rabbit.system.domains:
        first = per_domain.node_slices[(dom.index, 0)]["P"]
        assert all(per_domain.node_slices[(dom.index, i)]["P"] == first for i in range(dom.nodes))
    # ties left would be those between domains (eqs. 39-40; RABBIT has one domain), none from node to node
    ties = [n for n in per_domain.g_names if n.startswith("tie")]
    assert all("->" in n.split(":")[1] for n in ties), ties[:5]
    assert any(n.startswith("tie") and "->" not in n.split(":")[1] for n in per_node.g_names)


def test_same_optimum_as_the_tied_copies(rabbit, rabbit_solution, rabbit_per_node, rabbit_per_node_solution):
    built, sol = rabbit_per_node, rabbit_per_node_solution
    assert sol.success, sol.status
    rep = verify(built.system, built.problem, sol.x)
    assert rep.constraint_violation < 1e-6, rep.constraint_violation
    p = built.problem
    landed = sum(len(landed_rows(built.system, dom, exact=True)) for dom in built.system.domains)  # checked apart
    assert rep.n_rows == p.n_g + int((np.isfinite(p.x_lb) | np.isfinite(p.x_ub)).sum()) + landed
    assert abs(sol.objective - rabbit_solution.objective) <= 1e-6 * abs(rabbit_solution.objective)
    for dom in rabbit.system.domains:  # T, α and θ± of the two solutions
        a = rabbit_solution.x[rabbit.problem.node_slices[(dom.index, 0)]["P"]]
        b = sol.x[built.problem.node_slices[(dom.index, 0)]["P"]]
        np.testing.assert_allclose(b, a, rtol=1e-4, atol=1e-5)
    # the states at every node too
    for key, s in rabbit.problem.node_slices.items():
        np.testing.assert_allclose(sol.x[built.problem.node_slices[key]["q"]], rabbit_solution.x[s["q"]],
                                   atol=1e-4)
