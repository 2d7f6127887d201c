"""The independent check of a solved gait (pinocchio + numpy) against the solution and the generated code.

RABBIT (one domain, planar, point foot) is checked at its solved gait. Two multi-domain systems are checked row by
row against the generated constraints at their initial guess and at random perturbations of it: tests/specs/
walker.yaml (two stance domains with impacts) and DURUS flat-footed walking cut down to 3 cardinal nodes per
domain (planar feet with cone and torsional friction and ZMP rows, a held coordinate, a velocity output, outputs
with point terms, one phase variable over two domains, a force guard, an identity edge, path constraints and the
cost of transport's distance).
"""
from __future__ import annotations

import json
import os
import re
import types

import casadi as ca
import numpy as np
import pytest

from hybridc.gait import verify as verify_module
from hybridc.gait.verify import shared_values, verify
from hybridc.hybrid.checks import landed_rows
from hybridc.model.mechanics import Mechanics, bezier, holonomic_9_10, orientation_components
from hybridc.symbolic.families import FAMILIES, reference

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

RABBIT_FAMILIES = {"collocation", "dynamics.inverse_dynamics", "dynamics.holonomic_acceleration",
                   "dynamics.output_dynamics", "admissibility", "initial_conditions", "position_guard",
                   "reset_plastic_impact.position_reset", "reset_plastic_impact.impact", "average_velocity",
                   "variable_bounds"}


def _g_violation(rabbit, x) -> np.ndarray:
    """Per-row violation of the NLP's constraints as IPOPT sees them: the generated nlp_g and g_lb/g_ub."""
    g = ca.external("nlp_g", rabbit.library)
    p = rabbit.problem
    gv = np.array(g(x, p.params)).ravel()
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


def test_families_follow_the_kernels_table():
    """A family the verifier checks whole has a function named by its key (hybridc/symbolic/families.py), whose
    docstring opens with the family's equations as the table writes them; costs and the resets (checked in parts)
    have none."""
    named = {k for k in FAMILIES if callable(getattr(verify_module, k, None))}
    assert named == set(FAMILIES) - {"torque_squared", "cost_of_transport", "reset_plastic_impact", "reset_no_impact"}
    for key in named:
        doc = getattr(verify_module, key).__doc__
        equations = FAMILIES[key].equations
        assert doc.lower().startswith(f"{reference(equations)}:" if equations else "no equation in the paper:"), key
    with pytest.raises(ValueError, match="no family"):
        verify_module._equal("terminal", "terminal_x", "x[0]", ["guard"], [0.0])


def test_solved_rabbit_gait_verifies(rabbit, rabbit_solution):
    assert rabbit_solution.success
    rep = verify(rabbit.system, rabbit.problem, rabbit_solution.x)
    assert set(rep.families) == RABBIT_FAMILIES
    assert rep.max_violation < 1e-6, rep.worst
    assert rep.max_violation == max(rep.families.values())
    assert rep.passed(rabbit.system.spec.verify_tolerance)
    # every NLP constraint row was re-evaluated, and nothing was evaluated that the NLP does not have
    assert rep.unverified_rows == 0
    assert rep.unmatched == []
    assert len(rep.worst) == 10
    assert all(a[0] >= b[0] for a, b in zip(rep.worst, rep.worst[1:]))
    d = json.loads(json.dumps(rep.to_dict()))
    assert set(d["families"]) == RABBIT_FAMILIES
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
    eta_bar = rabbit.problem.domain_slices[0]["eta_bar"]
    assert eta_bar.start + k < eta_bar.stop  # RABBIT's one η̄: the stance foot's x (its z is the ground's)
    return eta_bar.start + k


NODE_FAMILIES = {"collocation", "dynamics.inverse_dynamics", "dynamics.holonomic_acceleration",
                 "dynamics.output_dynamics", "admissibility"}


@pytest.mark.parametrize("what, index, delta, expected, depends", [
    # a q at an interior node breaks the collocation defects around it and the dynamics at the node
    ("q", lambda r: _slot(r, 5, "q", 2), 1e-2, {"collocation", "dynamics.inverse_dynamics"}, NODE_FAMILIES),
    ("u", lambda r: _slot(r, 4, "u", 1), 1.0, {"dynamics.inverse_dynamics"}, {"dynamics.inverse_dynamics"}),
    # one block P per domain (the default): α enters the output dynamics of every node, T every collocation
    # defect and the average velocity; the copies of `per_node` are tied (test_per_node_copies_...)
    ("alpha", lambda r: _slot(r, 4, "P", 3), 1e-2, {"dynamics.output_dynamics"}, {"dynamics.output_dynamics"}),
    ("T", lambda r: _slot(r, 7, "P", 0), 1e-2, {"collocation", "average_velocity"},
     {"collocation", "average_velocity"}),
    ("impulse", lambda r: _impulse(r, 1), 1e-1, {"reset_plastic_impact.impact"}, {"reset_plastic_impact.impact"}),
    ("eta_bar", lambda r: _eta_bar(r, 0), 1e-2, {"initial_conditions"}, {"initial_conditions"}),
    ("u beyond its limit", lambda r: _slot(r, 4, "u", 0), 250.0, {"variable_bounds", "dynamics.inverse_dynamics"},
     {"variable_bounds", "dynamics.inverse_dynamics"}),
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
    assert description == f"dynamics.inverse_dynamics right_stance[4] inverse_dynamics[{coord}]"
    assert violation == pytest.approx(1.0, rel=1e-9)


def test_drift_from_the_continuous_invariants_is_small(rabbit, rabbit_solution):
    """Not constraints of the NLP, but a solved gait stays close to η = η̄ and y2 = 0 at every node."""
    rep = verify(rabbit.system, rabbit.problem, rabbit_solution.x)
    assert set(rep.drift) == {"holonomic", "outputs"}
    assert rep.drift["holonomic"] < 1e-3  # m
    assert rep.drift["outputs"] < 1e-2  # rad


# ---------------------------------------------------------------------------------------------------------------
# Multi-domain systems: row-by-row agreement with the generated constraints


def _walker_text() -> str:
    text = open(os.path.join(ROOT, "tests", "specs", "walker.yaml")).read()
    return text.replace("urdf: robots/rabbit.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'rabbit.urdf')}")


@pytest.fixture(scope="module")
def walker(build_spec):
    """tests/specs/walker.yaml: right and left stance, plastic impacts without relabelling, average velocity."""
    return build_spec("walker", _walker_text())


@pytest.fixture(scope="module")
def walker_per_node(build_spec):
    """The walker with the parameter block copied at every node and tied (`domain_parameters: per_node`)."""
    return build_spec("walker_per_node", _walker_text() + "\ndomain_parameters: per_node\n")


def _g(built, x) -> np.ndarray:
    return np.array(ca.external("nlp_g", built.library)(x, built.problem.params)).ravel()


def _agreement(built, x) -> tuple:
    """Largest |violation here - violation of g| and |value here - g| over the rows, both relative to
    max(1, |g|); the report; the violations of g."""
    p = built.problem
    g = _g(built, x)
    from_g = np.maximum(np.maximum(p.g_lb - g, g - p.g_ub), 0.0)
    rep = verify(built.system, p, x)
    scale = np.maximum(1.0, np.abs(g))
    violation = np.abs(rep.row_violation - from_g) / scale
    value = np.abs(rep.row_value - g) / scale
    assert not np.isnan(violation).any() and not np.isnan(value).any()
    return float(violation.max()), float(value.max()), rep, from_g


@pytest.mark.parametrize("system_name", ["walker", "walker_per_node", "durus"])
@pytest.mark.parametrize("scale", [0.0, 1e-3, 3e-2])
def test_rows_agree_with_the_generated_constraints(request, system_name, scale):
    """Every row of g(x), violation and value, at the initial guess and at random perturbations of it."""
    built = request.getfixturevalue(system_name)
    p = built.problem
    x = built.x0 + scale * np.random.default_rng(11).standard_normal(p.n_x)
    violation, value, rep, from_g = _agreement(built, x)
    assert rep.unverified_rows == 0
    assert rep.unmatched == []
    # and the heights of the contacts that the guards land, which the NLP leaves to the guards
    landed = sum(len(landed_rows(built.system, dom, exact=True)) for dom in built.system.domains)
    assert rep.n_rows == p.n_g + int((np.isfinite(p.x_lb) | np.isfinite(p.x_ub)).sum()) + landed
    assert violation < 1e-8, violation
    assert value < 1e-8, value
    # the bounds re-derived here are the NLP's
    np.testing.assert_array_equal(rep.row_lower, p.g_lb)
    np.testing.assert_array_equal(rep.row_upper, p.g_ub)
    assert from_g.max() > 1e-3  # far from a solution: the rows are exercised, not all zero
    assert abs(rep.constraint_violation - from_g.max()) <= 1e-8 * max(1.0, from_g.max())


DURUS_ROWS = [  # (kernel, label, output) patterns that the DURUS fixture must have, so the agreement covers them
    ("admissibility_double_support", r"double_support\[\d\]", r"swing_foot\.friction_cone"),
    ("admissibility_single_support", r"single_support\[\d\]", r"stance_foot\.torsional_friction[+-]"),
    ("admissibility_single_support", r"single_support\[\d\]", r"stance_foot\.zmp_[xy][+-]"),
    ("admissibility_single_support", r"single_support\[\d\]", r"unilateral\[swing_toe_height\]"),
    ("dynamics_double_support", r"double_support\[\d\]", r"holonomic_acceleration\[swing_foot\.(roll|pitch|yaw)\]"),
    ("dynamics_single_support", r"single_support\[\d\]", r"holonomic_acceleration\[base_yaw\]"),
    ("dynamics_single_support", r"single_support\[\d\]", r"velocity_output_dynamics\[hip_velocity\]"),
    ("dynamics_single_support", r"single_support\[\d\]", r"output_dynamics\[swing_foot_pitch\]"),
    ("initial_double_support", r"double_support\[0\]", r"holonomic_velocity\[stance_foot\.yaw\]"),
    ("initial_double_support", r"double_support\[0\]", r"phase_start"),
    ("initial_single_support", r"single_support\[0\]", r"output_velocity\[swing_slope\]"),
    ("terminal_double_support", r"double_support\[4\]", r"guard\[swing_foot\.normal_force\]"),
    ("terminal_double_support", r"double_support\[4\]", r"guard\[swing_foot\.yaw\]"),
    ("terminal_single_support", r"single_support\[4\]", r"guard_rate"),
    ("terminal_single_support", r"single_support\[4\]", r"phase_end"),
    ("reset_lift_off", r"lift_off", r"velocity_reset\[BaseRotZ\]"),
    ("reset_strike", r"strike", r"impact\[BaseRotZ\]"),
    ("reset_strike", r"strike", r"impulse\.swing_foot\.friction\[1\]-"),
    (r"tie\d+", r"double_support->single_support", r"tie\[4\d\]"),
    ("orientation_WaistPitchLink", r"single_support\[\d\]", r"pitch"),
    ("point_velocity_left_foot", r"single_support\[4\]", r"vz"),
    ("output_single_support_swing_leg_roll", r"single_support\[\d\]", r"swing_leg_roll"),
    ("distance", r"cycle", r"distance"),
    ("step_length_pelvis_x", r"cycle", r"step_length"),
    ("point_position_left_foot_from_right_foot_xy", r"single_support\[4\]", r"[xy]"),
    ("point_position_left_toe_z", r"single_support\[2\]", r"z"),
]


def test_durus_fixture_has_every_kind_of_row(durus):
    names = durus.problem.g_names
    for kernel, label, output in DURUS_ROWS:
        pattern = re.compile(f"{kernel}:{label}:{output}$")
        assert any(pattern.match(n) for n in names), (kernel, label, output)
    # initial conditions carried across the identity edge are not imposed again: single support keeps only
    # outputs and the holonomic constraint of its own (no stance-foot rows, no phase start), and not the outputs
    # that the double-support contacts fixed at lift-off (the swing foot's orientation)
    single = [n.split(":")[2] for n in names if n.startswith("initial_single_support:")]
    assert single and all(o.startswith(("output[", "output_velocity[")) or "[base_yaw]" in o for o in single), \
        single
    assert not any("swing_foot_" in o for o in single), single
    assert not any(n.startswith("terminal_double_support:") and n.endswith(":phase_end") for n in names)


def _index(built, dom, node, block, name=None):
    s = built.problem.node_slices[(dom.index, node)][block]
    if name is None:
        return s.start
    names = {"lambda": dom.lambda_names, "q": built.system.model.coordinates, "P": dom.param_names}[block]
    return s.start + names.index(name)


def test_torsional_and_zmp_rows_are_named_and_measured(durus):
    """A yaw moment beyond γ f_z and a pitch moment that puts the centre of pressure past the toe, at one node."""
    system = durus.system
    dom = system.domains[1]
    c = dom.contacts[0]
    x = durus.x0.copy()
    fz = 500.0
    x[_index(durus, dom, 2, "lambda", f"lambda.{c.name}.z")] = fz
    x[_index(durus, dom, 2, "lambda", f"lambda.{c.name}.yaw")] = c.torsional_friction * fz + 1e5
    x[_index(durus, dom, 2, "lambda", f"lambda.{c.name}.pitch")] = -c.zmp["x"][1] * fz - 2e5
    rep = verify(system, durus.problem, x)
    row = {n: k for k, n in enumerate(durus.problem.g_names)}
    label = f"admissibility_{dom.name}:{dom.name}[2]:{c.name}"
    assert rep.row_violation[row[f"{label}.zmp_x+"]] == pytest.approx(2e5, rel=1e-12)
    assert rep.row_violation[row[f"{label}.zmp_x-"]] == 0.0
    assert rep.row_violation[row[f"{label}.torsional_friction+"]] == pytest.approx(1e5, rel=1e-12)
    assert rep.row_violation[row[f"{label}.torsional_friction-"]] == 0.0
    assert rep.families["admissibility"] == pytest.approx(2e5, rel=1e-12)


@pytest.mark.parametrize("what, row, family", [
    # θ- of the last double-support node against the first single-support node (shared phase variable)
    ("theta_minus", "tie{n}:double_support->single_support:tie[{k}]", "cross_domain_ties"),
    ("distance", "distance:cycle:distance", "distance"),  # d - (x_end - x_start) (eq. 49)
    ("LeftHipRoll", "output_single_support_swing_leg_roll:single_support[2]:swing_leg_roll", "output_value"),
    ("BasePosX", "step_length_pelvis_x:cycle:step_length", "step_length"),  # the pelvis at the cycle's end
], ids=["cross_domain_ties", "distance", "output_bound", "step_length"])
def test_new_families_measure_their_rows(durus, what, row, family):
    """A variable moved by 10 moves its row by exactly 10, here and in the generated constraints alike."""
    system, problem = durus.system, durus.problem
    ds, ss = system.domains
    if what == "theta_minus":
        index = _index(durus, ds, ds.intervals, "P", "theta_minus")
        (_, _, pairs, etas), = shared_values(system)
        row = row.format(n=len(pairs) + len(etas), k=[i for i, _ in pairs].index(ds.param_index("theta_minus")))
    elif what == "distance":
        index = _index(durus, ds, 0, "P", "distance")
    elif what == "BasePosX":
        index = _index(durus, ss, ss.intervals, "q", "BasePosX")
    else:  # swing_leg_roll = RightHipRoll - LeftHipRoll, bounded above by 0 (eq. 52)
        index = _index(durus, ss, 2, "q", "LeftHipRoll")
    x = durus.x0.copy()
    base = verify(system, problem, x)
    x[index] += -10.0 if what == "LeftHipRoll" else 10.0
    rep = verify(system, problem, x)
    k = problem.g_names.index(row)
    assert rep.row_value[k] - base.row_value[k] == pytest.approx(10.0, abs=1e-9)
    assert _g(durus, x)[k] - _g(durus, durus.x0)[k] == pytest.approx(10.0, abs=1e-9)
    assert rep.row_violation[k] >= 10.0 - abs(base.row_value[k]) - 1e-9  # bounds near 0: the row is violated
    assert rep.families[family] >= rep.row_violation[k]


def test_holonomic_kinematics_match_finite_differences(durus):
    """η, J, η̇ and η̈ of planar contacts (orientation components) and a held coordinate from pinocchio's
    frame velocities and accelerations, against central differences of η along q(t) = q + t q̇ + t² q̈ / 2."""
    system = durus.system
    dom = system.domains[0]
    mech = Mechanics(system)
    rng = np.random.default_rng(5)
    n = system.model.n
    q = durus.x0[durus.problem.node_slices[(dom.index, 2)]["q"]] + 0.1 * rng.standard_normal(n)
    dq, ddq = rng.standard_normal(n), rng.standard_normal(n)
    h = holonomic_9_10(dom, mech.kinematics(q, dq, ddq))

    def eta(t):
        return mech.holonomic(dom, q + t * dq + 0.5 * t * t * ddq)[0]

    e = 1e-4
    np.testing.assert_allclose(h.eta, eta(0.0), atol=1e-14)
    np.testing.assert_allclose(h.eta_dot, (eta(e) - eta(-e)) / (2 * e), atol=1e-6)
    np.testing.assert_allclose(h.J @ dq, h.eta_dot, atol=1e-12)
    np.testing.assert_allclose(h.eta_ddot, (eta(e) - 2 * eta(0.0) + eta(-e)) / e ** 2, atol=1e-4)
    # the orientation rows are (R21, -R20, R10) of the contact link
    R = mech.pin.link_rotation(q, dom.contacts[0].point.link)
    np.testing.assert_allclose(h.eta[3:6], orientation_components(R, [0, 1, 2]), atol=1e-15)
    # and J̇ q̇ is what remains of η̈ without q̈
    _, J, bias = mech.holonomic(dom, q, dq)
    np.testing.assert_allclose(J @ ddq + bias, h.eta_ddot, atol=1e-10)


# ---------------------------------------------------------------------------------------------------------------
# Properties of the NLP's definition that the paper asks for, checked on the same fixtures


def _eta_owner(dom, i):
    """The contact point (or held coordinate) that η component i of a domain belongs to."""
    off = 0
    for c in dom.contacts:
        if i < off + c.size:
            return c.point.name
        off += c.size
    return dom.holonomic_coordinates[i - off][0]


def test_cross_domain_ties_pair_the_same_contact(walker):
    for dom, nxt, _, etas in shared_values(walker.system):
        for i, j in etas:
            assert _eta_owner(dom, i) == _eta_owner(nxt, j), (dom.name, nxt.name, dom.eta_names[i])


def test_outputs_with_free_coefficients_start_on_the_zero_dynamics(durus):
    """An output whose Bézier coefficients are neither fixed by bounds nor tied to the previous domain's keeps
    its initial conditions (eq. 28)."""
    system, problem = durus.system, durus.problem
    names = set(problem.g_names)
    tied = {}
    for dom, nxt, pairs, _ in shared_values(system):
        tied.setdefault(nxt.index, set()).update(j for _, j in pairs)
    for dom in system.domains:
        s = problem.node_slices[(dom.index, 0)]["P"]
        for o in dom.outputs:
            a0 = dom.alpha_indices(o.name)[0]
            if a0 in tied.get(dom.index, set()) or problem.x_lb[s.start + a0] == problem.x_ub[s.start + a0]:
                continue
            for row in ("output", "output_velocity"):
                assert f"initial_{dom.name}:{dom.name}[0]:{row}[{o.name}]" in names, (dom.name, o.name)


def test_mechanical_cost_of_transport_bounds_the_smoothed_cost(durus):
    """The reported CoT (exact |u q̇|) is at least the NLP's smoothed cost, and at most s per actuator more."""
    from hybridc.gait.results import _mechanical_cot
    system, problem = durus.system, durus.problem
    rng = np.random.default_rng(5)
    x = durus.x0 + 0.1 * rng.standard_normal(problem.n_x) * (np.isfinite(problem.x_lb) & np.isfinite(problem.x_ub))
    x = np.clip(x, problem.x_lb, problem.x_ub)
    ds = system.domains[0]
    d = float(x[_index(durus, ds, 0, "P", "distance")])
    f = float(ca.external("nlp_f", durus.library)(x, problem.params))
    exact = _mechanical_cot(system, problem, x, d)
    s = system.cot.smoothing
    from hybridc.nlp.problem import simpson_weight
    slack = s * sum(simpson_weight(i, dom.intervals) * float(x[_index(durus, dom, i, "P")]) * len(dom.actuated)
                    for dom in system.domains for i in range(dom.nodes))
    slack /= system.model.total_mass * system.gravity * d
    assert f <= exact + 1e-12
    assert exact - f <= slack + 1e-12
    assert exact - f > 0  # the smoothing shows


def test_lateral_position_is_a_ground_symmetry_of_durus_only(durus, walker):
    """DURUS's outputs measure the swing foot by differences of y, so its closed loop is invariant to a lateral
    shift, which the mirroring reset flips: the Poincaré chart leaves it out with the reset's free BasePosX. The
    planar walker has no lateral coordinate."""
    from hybridc.compiler.library import KernelLibrary
    from hybridc.simulate.closed_loop import ClosedLoop
    from hybridc.simulate.poincare import gait_flow, ground_symmetries

    def loop(built):
        return ClosedLoop(built.system, built.problem, KernelLibrary(built.library, built.kernel_info), built.x0)

    from hybridc.simulate.poincare import _persistent_lateral_hold

    d = loop(durus)
    mb = durus.system.model
    assert not _persistent_lateral_hold(d)  # the stance foot's hold passes to the other foot at the strike
    assert ground_symmetries(d) == [mb.index("BasePosY")]
    assert gait_flow(d)[3] == sorted([mb.index("BasePosX"), mb.index("BasePosY")])
    assert ground_symmetries(loop(walker)) == []


@pytest.mark.parametrize("what, index, expected", [
    ("alpha", lambda r: _slot(r, 4, "P", 3), {"parameter_ties", "dynamics.output_dynamics"}),
    ("T", lambda r: _slot(r, 7, "P", 0), {"parameter_ties", "collocation"}),
])
def test_per_node_copies_of_the_parameters_are_reported_by_their_ties(rabbit_per_node, rabbit_per_node_solution,
                                                                      what, index, expected):
    """With `domain_parameters: per_node`, one node's copy of α or T breaks its ties (eqs. 44-45) and that node's
    own rows only."""
    built, sol = rabbit_per_node, rabbit_per_node_solution
    assert sol.success and "parameter_ties" in verify(built.system, built.problem, sol.x).families
    rep = _perturbed(built, sol, index(built), 1e-2)
    moved = {fam for fam, v in rep.families.items() if v > 1e-6}
    assert moved == expected, (what, rep.families)
