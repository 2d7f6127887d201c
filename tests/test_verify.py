"""The independent check of a solved gait (pinocchio + numpy) against the solution and the generated code."""
from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

from hybridc.gait.verify import bezier, verify

FAMILIES = {"collocation", "dynamics", "holonomic_acceleration", "output_dynamics", "admissibility", "initial",
            "terminal", "reset", "impact", "tie", "average_velocity", "variable_bounds"}


def _g_violation(rabbit, x) -> np.ndarray:
    """Per-row violation of the NLP's constraints as IPOPT sees them: the generated nlp_g and g_lb/g_ub."""
    g = ca.external("nlp_g", rabbit.library)
    gv = np.array(g(x, [])).ravel()
    p = rabbit.problem
    return np.maximum(np.maximum(p.g_lb - gv, gv - p.g_ub), 0.0)


def _slot(rabbit, node, block, k=0, domain=0) -> int:
    return rabbit.problem.node_slices[(domain, node)][block].start + k


# ---------------------------------------------------------------------------------------------------------------


def test_bezier_derivatives_match_finite_differences():
    rng = np.random.default_rng(1)
    alpha = rng.standard_normal((3, 6))
    h = 1e-6
    for tau in (0.0, 0.3, 1.0):
        b, b1, b2 = bezier(alpha, tau)
        bp, b1p, _ = bezier(alpha, tau + h)
        bm, b1m, _ = bezier(alpha, tau - h)
        np.testing.assert_allclose(b1, (bp - bm) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(b2, (b1p - b1m) / (2 * h), atol=1e-5)
    # the end points of a Bézier polynomial are its first and last coefficients
    np.testing.assert_allclose(bezier(alpha, 0.0)[0], alpha[:, 0])
    np.testing.assert_allclose(bezier(alpha, 1.0)[0], alpha[:, -1])


def test_solved_rabbit_gait_verifies(rabbit, rabbit_solution):
    assert rabbit_solution.success
    rep = verify(rabbit.system, rabbit.problem, rabbit_solution.x)
    assert set(rep.families) == FAMILIES
    assert rep.max_violation < 1e-6, rep.worst
    assert rep.max_violation == max(rep.families.values())
    assert rep.passed(rabbit.system.spec.verify_tolerance)
    # every NLP constraint row was re-evaluated, and nothing was evaluated that the NLP does not have
    assert rep.unverified_rows == 0
    assert rep.unmatched == []
    assert len(rep.worst) == 10
    assert all(a[0] >= b[0] for a, b in zip(rep.worst, rep.worst[1:]))
    d = json.loads(json.dumps(rep.to_dict()))
    assert set(d["families"]) == FAMILIES
    assert d["max_violation"] == pytest.approx(rep.max_violation)


@pytest.mark.parametrize("scale", [0.0, 1e-3, 3e-2])
def test_verification_agrees_with_the_generated_constraints(rabbit, rabbit_solution, scale):
    """Two independent paths to g(x): the generated C (what IPOPT solved) and pinocchio + numpy."""
    rng = np.random.default_rng(7)
    x = rabbit_solution.x + scale * rng.standard_normal(rabbit.problem.n_x)
    from_g = _g_violation(rabbit, x)
    rep = verify(rabbit.system, rabbit.problem, x)
    assert rep.unverified_rows == 0
    assert abs(rep.constraint_violation - from_g.max()) < 1e-8
    # ... and row by row, not only the maximum
    assert np.max(np.abs(rep.row_violation - from_g)) < 1e-8
    if scale > 0:
        assert from_g.max() > 1e-3  # the perturbation was felt


def _perturbed(rabbit, rabbit_solution, index, delta):
    x = rabbit_solution.x.copy()
    x[index] += delta
    return verify(rabbit.system, rabbit.problem, x)


def _impulse(rabbit, k=0):
    return rabbit.problem.domain_slices[0]["impulse"].start + k


def _eta_bar(rabbit, k=0):
    return rabbit.problem.domain_slices[0]["eta_bar"].start + k


NODE_FAMILIES = {"collocation", "dynamics", "holonomic_acceleration", "output_dynamics", "admissibility"}


@pytest.mark.parametrize("what, index, delta, expected, depends", [
    # a q at an interior node breaks the collocation defects around it and the dynamics at the node
    ("q", lambda r: _slot(r, 5, "q", 2), 1e-2, {"collocation", "dynamics"}, NODE_FAMILIES),
    ("u", lambda r: _slot(r, 4, "u", 1), 1.0, {"dynamics"}, {"dynamics"}),
    ("alpha", lambda r: _slot(r, 4, "P", 3), 1e-2, {"tie", "output_dynamics"}, {"tie", "output_dynamics"}),
    ("T", lambda r: _slot(r, 7, "P", 0), 1e-2, {"tie", "collocation"}, {"tie", "collocation"}),
    ("impulse", lambda r: _impulse(r, 1), 1e-1, {"impact"}, {"impact"}),
    ("eta_bar", lambda r: _eta_bar(r, 1), 1e-2, {"initial"}, {"initial"}),
    ("u beyond its limit", lambda r: _slot(r, 4, "u", 0), 250.0, {"variable_bounds", "dynamics"},
     {"variable_bounds", "dynamics"}),
])
def test_perturbation_is_reported_by_its_family(rabbit, rabbit_solution, what, index, delta, expected, depends):
    rep = _perturbed(rabbit, rabbit_solution, index(rabbit), delta)
    for fam in expected:
        assert rep.families[fam] > 1e-4, (what, fam, rep.families)
    for fam, v in rep.families.items():  # and no family that does not depend on the variable moves
        if fam not in depends:
            assert v < 1e-6, (what, fam, rep.families)
    assert rep.max_violation > 1e-4
    assert rep.worst[0][1].split()[0] in depends


def test_worst_entry_names_the_node(rabbit, rabbit_solution):
    rep = _perturbed(rabbit, rabbit_solution, _slot(rabbit, 4, "u", 1), 1.0)
    violation, description = rep.worst[0]
    act = rabbit.system.domains[0].actuated[1]
    coord = rabbit.system.model.coordinates[act]
    assert description == f"dynamics right_stance[4] inverse_dynamics[{coord}]"
    assert violation == pytest.approx(1.0, rel=1e-9)


def test_drift_from_the_continuous_invariants_is_small(rabbit, rabbit_solution):
    """Not constraints of the NLP, but a solved gait stays close to η = η̄ and y2 = 0 at every node."""
    rep = verify(rabbit.system, rabbit.problem, rabbit_solution.x)
    assert set(rep.drift) == {"holonomic", "outputs"}
    assert rep.drift["holonomic"] < 1e-3  # m
    assert rep.drift["outputs"] < 1e-2  # rad
