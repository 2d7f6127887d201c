"""The point_position constraint: a point's position in the world, or relative to another point, within bounds
at chosen nodes. Its limits are runtime values and which axes are limited is structure; RABBIT solved with a
foot placement (the swing foot's lead over the stance foot at the impact) and a swing-foot clearance (its height
half-way through the step) lands both on their bounds, and the independent check confirms them. The kernel's
derivatives are checked against finite differences with the DURUS fixture (tests/conftest.py,
tests/test_derivatives.py), its rows against pinocchio in tests/test_verify.py; the mistakes in the spec are in
tests/bad_specs/point_position_*.yaml."""
from __future__ import annotations

import os

import numpy as np

from hybridc.model.numeric import PinocchioModel
from hybridc.pipeline import Pipeline, generation_key

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")
# RABBIT's own gait at 0.75 m/s steps 0.321 m and lifts its swing foot 0.133 m half-way: ask for more of both
LEAD, CLEARANCE = 0.36, 0.16
SPEED = "{type: average_velocity, point: hip, axis: x, value: 0.75}"  # RABBIT's own constraint
PLACEMENT = "{type: point_position, point: left_foot, relative_to: right_foot, nodes: last, min: {x: %s}}"
CLEAR = "{type: point_position, point: left_foot, nodes: middle, min: {z: %s}}"


def _constraints(*entries) -> list:
    return [f"constraints=[{', '.join((SPEED,) + entries)}]"]


def _key(*entries) -> str:
    p = Pipeline(RABBIT, quiet=True, overrides=_constraints(*entries))
    spec, mb = p.front()
    return generation_key(p.system(spec, mb), True)


def test_limits_are_runtime_values_and_the_limited_axes_structure():
    assert _key(PLACEMENT % 0.3) == _key(PLACEMENT % 0.35)
    assert _key(PLACEMENT % 0.3) != _key(PLACEMENT.replace("{x: %s}", "{x: %s, z: -0.1}") % 0.3)
    assert _key(PLACEMENT % 0.3) != _key(PLACEMENT.replace("relative_to: right_foot, ", "") % 0.3)


def test_rabbit_places_its_swing_foot_where_it_is_told(tmp_path):
    """Both bounds are active at the solution (value on the bound, a non-zero multiplier), and the verification
    re-evaluates them with pinocchio; the step the feet make is the lead asked for. With IPOPT's L-BFGS Hessian
    the library compiles in 11 s instead of 26 (the exact Hessians of the kernel are checked against finite
    differences in tests/test_derivatives.py); about 17 s in all."""
    import hybridc

    overrides = _constraints(PLACEMENT % LEAD, CLEAR % CLEARANCE) + ["solver.hessian=limited-memory"]
    problem = hybridc.compile(RABBIT, overrides, build_dir=str(tmp_path))
    result = problem.solve()
    assert result.success, result.failure()
    rep = result.verify()
    assert rep.families["point_position"] <= result.system.spec.verify_tolerance
    names = result.problem.g_names
    N = result.system.domains[0].intervals
    rows = {"lead": names.index(f"point_position_left_foot_from_right_foot_x:right_stance[{N}]:x"),
            "clearance": names.index(f"point_position_left_foot_z:right_stance[{N // 2}]:z")}
    assert [n for n in names if n.startswith("point_position_")] == [names[rows["clearance"]], names[rows["lead"]]]
    for what, bound in (("lead", LEAD), ("clearance", CLEARANCE)):
        row = rows[what]
        assert result.problem.g_lb[row] == bound and result.problem.g_ub[row] == np.inf
        assert abs(rep.row_value[row] - bound) < 1e-7, (what, rep.row_value[row])  # on its bound
        assert abs(result.solution.lam_g[row]) > 1.0, what  # and holding the gait there (|λ| 2.9 and 184)

    # the same figures, measured here from the configurations with pinocchio
    system, x = result.system, result.x
    num = PinocchioModel(system.model, system.gravity)
    dom = system.domains[0]
    foot = {n: system.points[n] for n in ("left_foot", "right_foot")}
    q_end = x[result.problem.node_slices[(0, N)]["q"]]
    q_mid = x[result.problem.node_slices[(0, N // 2)]["q"]]
    lead = num.point(q_end, foot["left_foot"].link, foot["left_foot"].offset) - \
        num.point(q_end, foot["right_foot"].link, foot["right_foot"].offset)
    assert abs(lead[0] - LEAD) < 1e-7
    assert abs(num.point(q_mid, foot["left_foot"].link, foot["left_foot"].offset)[2] - CLEARANCE) < 1e-7
    assert dom.contacts[0].point.name == "right_foot"
    # the step from where the feet land: the lead, but for the stance foot's drift over the step (1e-5 m)
    assert abs(result.gait["step_length_m"] - LEAD) < 1e-4
