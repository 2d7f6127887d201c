"""The ground (spec key `ground`): contacts hold their normal coordinate on it instead of at a free constant η̄,
heights of guards and unilateral constraints are measured above it, and the point that strikes it must land
as a contact of the target domain (the landing check; its errors are in tests/bad_specs/)."""
from __future__ import annotations

import os

import numpy as np
import pytest

from hybridc.gait.verify import verify
from hybridc.hybrid.checks import landed_rows, landing
from hybridc.hybrid.ground import GroundModel
from hybridc.model.mechanics import Mechanics
from hybridc.solve.ipopt import solve

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT_URDF = os.path.join(ROOT, "specs", "robots", "rabbit.urdf")


def _walker(ground: str, free: str = "[BasePosX]") -> str:
    text = open(os.path.join(ROOT, "tests", "specs", "walker.yaml")).read()
    text = text.replace("urdf: robots/rabbit.urdf", f"urdf: {RABBIT_URDF}").replace("free: [BasePosX]", f"free: {free}")
    return text + f"\nground: {ground}\n"


def test_ground_coordinates_are_a_rotation_about_y():
    g = GroundModel(height=0.1, slope=0.2)
    G = np.array(g.frame)
    np.testing.assert_allclose(G.T @ G, np.eye(3), atol=1e-15)
    up_the_slope = np.array([np.cos(0.2), 0.0, 0.1 + np.sin(0.2)])  # on the plane, 1 m from (0, 0, height)
    np.testing.assert_allclose(g.position(up_the_slope), [1.0, 0.0, 0.0], atol=1e-15)
    assert g.height_of([0.0, 0.3, 0.6]) == pytest.approx(0.5 * np.cos(0.2))
    f = np.array([0.3, -0.2, 5.0])  # along (t, y, n), back to the world and forth
    np.testing.assert_allclose(g.direction(g.world_force(f)), f, atol=1e-15)
    R = np.array(g.rotation(G))  # a link lying in the plane has the ground's own orientation
    np.testing.assert_allclose(R, np.eye(3), atol=1e-15)


@pytest.fixture(scope="module")
def raised(build_spec):
    """RABBIT on a ground 5 cm up, and its hip's height bounds with it (they are world coordinates), solved
    (about 30 IPOPT iterations, a second)."""
    text = open(os.path.join(ROOT, "specs", "rabbit.yaml")).read().replace(
        "urdf: robots/rabbit.urdf", f"urdf: {RABBIT_URDF}").replace("BasePosZ: [0.4, 1.0]", "BasePosZ: [0.45, 1.05]")
    built = build_spec("rabbit_raised", text + "\nground: {height: 0.05}\n")
    result = solve(built.problem, built.library, built.system.spec.solver, built.x0)
    return built, result


def test_contacts_have_no_free_height(raised):
    built, _ = raised
    names = built.problem.x_names
    assert [n for n in names if ".eta_bar[" in n] == ["right_stance.eta_bar[stance_foot.x]"]
    dom = built.system.domains[0]  # the guard of the edge into the domain puts its new stance foot down
    assert landed_rows(built.system, dom) == {dom.ground_rows[0]}


def test_the_solved_gait_stands_on_the_raised_ground(raised):
    built, result = raised
    system, problem, x = built.system, built.problem, result.x
    assert result.success, result.status
    report = verify(system, problem, x)
    assert report.passed(system.spec.verify_tolerance), report.worst[:3]
    mech = Mechanics(system)
    for dom in system.domains:
        stance = dom.contacts[0].point
        swing = system.edges[dom.index].guard_point
        heights = [mech.point(x[problem.node_slices[(dom.index, i)]["q"]], stance)[2] for i in range(dom.nodes)]
        assert heights[0] == pytest.approx(0.05, abs=1e-8)  # held on the ground at the first node ...
        assert np.abs(np.array(heights) - 0.05).max() < 1e-4  # ... and up to the collocation error after
        last = x[problem.node_slices[(dom.index, dom.intervals)]["q"]]
        assert mech.point(last, swing)[2] == pytest.approx(0.05, abs=1e-8)  # the guard: it strikes the ground


def test_a_point_on_a_flat_foot_lands_on_its_sole():
    """The DURUS heel-toe cycle: the swing toe strikes and lands on the stance foot's sole (a planar contact
    at another point of the link), so its ground row stays; the heel strikes as the swing heel's own point."""
    from hybridc.pipeline import Pipeline

    pipeline = Pipeline(os.path.join(ROOT, "specs", "durus_heeltoe.yaml"), quiet=True)
    spec, mb = pipeline.front()
    system = pipeline.system(spec, mb)
    found = {e.name: landing(system, e) for e in system.edges}
    toe, heel = found["toe_strike"], found["heel_strike"]
    target = system.domains[system.edges[[e.name for e in system.edges].index("toe_strike")].target]
    assert target.contacts[toe.contact].name == "stance_foot" and not toe.own_point
    assert heel.own_point
    # the heel is down already and the toe strikes: the flat foot's height is given, but not by the guard alone;
    # and the toe that stood on the ground stands on it still (through the relabelling)
    assert landed_rows(system, target) == set(target.ground_rows) and not landed_rows(system, target, exact=True)
    assert [target.eta_names[r] for r in target.ground_rows] == ["stance_foot.z", "swing_toe.z"]
    # that toe, carried through the flat-footed domains, is on the ground when the heel lifts and the foot pivots
    heel_lift = next(d for d in system.domains if d.name == "heel_lift")
    assert landed_rows(system, heel_lift) == set(heel_lift.ground_rows)
    heel_target = system.domains[system.edges[[e.name for e in system.edges].index("heel_strike")].target]
    heel_row = heel_target.ground_rows[heel.contact]
    assert heel_row in landed_rows(system, heel_target, exact=True)
    assert found["toe_lift_off"] is None and found["heel_lift_off"] is None  # force guards strike nothing


@pytest.fixture(scope="module")
def sloped(build_spec):
    """The walker up a 0.1 rad slope: the base restarts further on and higher (BasePosX and BasePosZ free)."""
    return build_spec("walker_sloped", _walker("{height: 0.02, slope: 0.1}", "[BasePosX, BasePosZ]"))


@pytest.mark.parametrize("scale", [0.0, 3e-2])
def test_sloped_rows_agree_with_the_generated_constraints(sloped, scale):
    """On a slope the generated kernels (ground coordinates, forces along the slope's axes) and the independent
    verification give the same rows, at the initial guess and perturbed; the guard no longer gives the landed
    contact's height (BasePosX moves it), so that row is imposed."""
    import casadi as ca

    p = sloped.problem
    x = sloped.x0 + scale * np.random.default_rng(3).standard_normal(p.n_x)
    g = np.array(ca.external("nlp_g", sloped.library)(x, p.params)).ravel()
    rep = verify(sloped.system, p, x)
    assert rep.unverified_rows == 0 and rep.unmatched == []
    np.testing.assert_allclose(rep.row_value, g, rtol=1e-8, atol=1e-8)
    assert all(not landed_rows(sloped.system, d) for d in sloped.system.domains)
    assert "left_stance[0]:holonomic[stance_foot.z]" in " ".join(p.g_names)
