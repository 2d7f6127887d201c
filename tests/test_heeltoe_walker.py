"""End to end on a small heel-toe walker: tests/specs/heeltoe.yaml (planar, 9 coordinates, rigid feet), the
four-domain cycle of Sec. V-C: toe strike -> toe lift -> (the stance heel's force reaches 0) heel lift -> (heel
strike, plastic impact) heel strike -> (toe strike, plastic impact, relabelling). Built with the exact Hessian,
solved from its seeded random start, checked by the independent verification (pinocchio + numpy) and by the
physics of the solution: the foot rolls off its toe and lands on its heel.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

from hybridc.gait.verify import verify
from hybridc.model.numeric import PinocchioModel

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def walker(build_spec):
    from hybridc.solve.ipopt import solve

    built = build_spec("heeltoe", path=os.path.join(ROOT, "tests", "specs", "heeltoe.yaml"))
    built.solution = solve(built.problem, built.library, built.system.spec.solver, built.x0)
    return built


def _q(walker, dom, i):
    return walker.solution.x[walker.problem.node_slices[(dom.index, i)]["q"]]


def _lam(walker, dom, i):
    return walker.solution.x[walker.problem.node_slices[(dom.index, i)]["lambda"]]


def test_domains_hold_the_heel_and_toe_contacts(walker):
    doms = {d.name: d for d in walker.system.domains}
    assert [d.name for d in walker.system.domains] == ["toe_strike", "toe_lift", "heel_lift", "heel_strike"]
    assert {n: d.eta_names for n, d in doms.items()} == {
        "toe_strike": ["stance_foot.x", "stance_foot.z", "stance_foot.pitch", "swing_toe.x", "swing_toe.z"],
        "toe_lift": ["stance_foot.x", "stance_foot.z", "stance_foot.pitch"],
        "heel_lift": ["stance_toe.x", "stance_toe.z"],
        "heel_strike": ["stance_toe.x", "stance_toe.z", "swing_heel.x", "swing_heel.z"]}
    names = walker.problem.g_names
    # the edge guard replaces the ZMP row of the heel at the last node of toe_lift
    assert any(n.startswith("terminal_toe_lift:") and n.endswith(":guard[stance_foot.heel_force]") for n in names)
    last = f"toe_lift[{doms['toe_lift'].intervals}]"
    assert f"admissibility_toe_lift:{last}:stance_foot.zmp_x+" in names  # its row stays, unbounded at that node


def test_solves_from_its_random_start_and_verifies(walker):
    sol = walker.solution
    assert sol.success, sol.status
    rep = verify(walker.system, walker.problem, sol.x)
    assert rep.max_violation <= walker.system.spec.verify_tolerance, rep.worst
    assert {"edge_guard", "force_guard", "position_guard", "reset_plastic_impact.impact", "reset_no_impact",
            "initial_conditions", "cross_domain_ties"} <= set(rep.families)


def test_the_foot_rolls_from_heel_to_toe(walker):
    """From pinocchio at the solution's nodes: the stance heel carries no force when the stance foot starts to
    pivot (the centre of pressure at the toe, 0.12 m ahead of the contact point), then rises; the swing heel
    meets the ground at the heel strike with the swing toe above it, and the toe follows at the toe strike."""
    system = walker.system
    doms = {d.name: d for d in system.domains}
    num = PinocchioModel(system.model, system.gravity)
    pts = system.points

    def height(q, name):
        return num.point(q, pts[name].link, pts[name].offset)[2]

    tl = doms["toe_lift"]
    lam = _lam(walker, tl, tl.intervals)
    fz, my = lam[tl.eta_names.index("stance_foot.z")], lam[tl.eta_names.index("stance_foot.pitch")]
    assert fz > 50.0 and -my / fz == pytest.approx(0.12, abs=1e-6)
    hl = doms["heel_lift"]
    assert height(_q(walker, hl, hl.intervals), "right_heel") > 1e-3
    q_hs = _q(walker, hl, hl.intervals)
    assert abs(height(q_hs, "left_heel")) < 1e-8 and height(q_hs, "left_toe") > 1e-3  # the guard: exact
    hs = doms["heel_strike"]
    q_ts = _q(walker, hs, hs.intervals)
    # the toe by the guard; the heel, held by its contact, within the collocation error of its η̈ = 0
    assert abs(height(q_ts, "left_toe")) < 1e-8 and abs(height(q_ts, "left_heel")) < 1e-5
    assert height(q_ts, "right_heel") > 1e-3  # the trailing foot is still on its toe
    # the stance toe's normal force stays positive while the foot pivots on it
    k = hl.eta_names.index("stance_toe.z")
    assert min(_lam(walker, hl, i)[k] for i in range(hl.nodes)) > 0.0


def test_closed_loop_walks_the_four_domains(walker):
    """The controller of eq. (26) on the optimised outputs walks one step through both force guards and both
    impacts, within the collocation error of the optimised one, and the Poincaré map of the cycle is stable."""
    from hybridc.compiler.library import KernelLibrary
    from hybridc.simulate.closed_loop import ClosedLoop
    from hybridc.simulate.poincare import gait_stability

    lib = KernelLibrary(walker.library, walker.kernel_info)
    # eq. (19) in every domain, as the test says: the default QP of the overactuated toe and heel strikes relaxes
    # the output dynamics in about half of heel_strike's control steps, and its Poincaré map takes 6 x as long
    loop = ClosedLoop(walker.system, walker.problem, lib, walker.solution.x, controller="io")
    q, dq = loop.gait_start()
    sim = loop.simulate(q, dq, 1)
    assert sim.completed and sim.steps_completed == 1, sim.status
    assert [s.name for s in sim.segments] == ["toe_strike", "toe_lift", "heel_lift", "heel_strike"]
    err = loop.compare_first_step(sim)
    assert err["max_q_error"] < 1e-2 and abs(err["period_error_s"]) < 1e-2, err
    st = gait_stability(loop)
    assert st.stable, st.eigenvalues
