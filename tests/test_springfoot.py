"""End to end on a small flat-footed walker with the constraint families of DURUS's formulation:
tests/specs/springfoot.yaml (planar, 11 coordinates, passive foot springs; double support -> single support ->
plastic impact with relabelling). Built with the exact Hessian, solved from its seeded random start, checked by
the independent verification (pinocchio + numpy) and simulated in closed loop.

Measured on this spec with 988 variables and 1120 constraints (985 and 1118 since the ground holds the feet's
heights), seeds 1-10: all ten reach Solve_Succeeded in 302-448 iterations (7-16 s beside other work), with violations 5e-11 ... 7e-9; six of them at one optimum (objective
0.08647), the others at three neighbouring ones (0.0819, 0.0823, 0.0926).
"""
from __future__ import annotations

import re

import numpy as np

from hybridc.compiler.library import KernelLibrary
from hybridc.gait.results import gait_description
from hybridc.gait.verify import verify
from hybridc.model.mechanics import Mechanics
from hybridc.simulate.closed_loop import ClosedLoop

# (kernel, node label, row) patterns of g that a flat-footed two-domain cycle must have, one per constraint family
ROWS = [
    ("dynamics_double_support", r"double_support\[\d\]", r"inverse_dynamics\[left_spring\]"),      # springs
    ("dynamics_single_support", r"single_support\[\d\]", r"velocity_output_dynamics\[hip_velocity\]"),  # y1
    ("dynamics_single_support", r"single_support\[\d\]", r"output_dynamics\[swing_foot_pitch\]"),   # point terms
    ("admissibility_double_support", r"double_support\[\d\]", r"swing_foot\.friction\[0\]\+"),      # pyramid
    ("admissibility_single_support", r"single_support\[\d\]", r"stance_foot\.friction\[0\]-"),      # cone
    ("admissibility_single_support", r"single_support\[\d\]", r"stance_foot\.zmp_x\+"),
    ("admissibility_single_support", r"single_support\[\d\]", r"unilateral\[swing_heel_height\]"),
    ("terminal_double_support", r"double_support\[\d\]", r"guard\[swing_foot\.normal_force\]"),   # eq. (46)
    ("terminal_single_support", r"single_support\[\d\]", r"guard_rate"),                          # eq. (47)
    ("reset_lift_off", r"lift_off", r"velocity_reset\[right_spring\]"),                           # identity
    ("reset_strike", r"strike", r"impact\[left_spring\]"),                                        # plastic
    ("reset_strike", r"strike", r"impulse\.swing_foot\.normal_force"),
    (r"tie\d+", r"double_support->single_support", r"tie\[\d+\]"),                                # eqs. 39-40
    ("orientation_torso", r"single_support\[\d\]", r"pitch"),                                     # eq. (50)
    ("point_velocity_left_foot", r"single_support\[8\]", r"vz"),                                   # eq. (51)
    ("output_single_support_swing_slope", r"single_support\[\d\]", r"swing_slope"),               # eq. (52)
    ("distance", r"cycle", r"distance"),                                                          # eq. (49)
]


def test_every_constraint_family_has_rows(springfoot):
    names = springfoot.problem.g_names
    for kernel, label, row in ROWS:
        pattern = re.compile(f"{kernel}:{label}:{row}$")
        assert any(pattern.match(n) for n in names), (kernel, label, row)


def test_solves_from_its_random_start_and_verifies(springfoot):
    sol = springfoot.solution
    assert sol.success, sol.status
    assert sol.iterations < 1000
    rep = verify(springfoot.system, springfoot.problem, sol.x)
    assert rep.max_violation <= springfoot.system.spec.verify_tolerance, rep.worst
    assert {"admissibility", "collocation", "cross_domain_ties", "distance", "dynamics.inverse_dynamics",
            "dynamics.holonomic_acceleration", "reset_plastic_impact.impact", "initial_conditions",
            "dynamics.output_dynamics", "orientation", "point_velocity", "output_value",
            "reset_plastic_impact.position_reset", "reset_no_impact", "force_guard",
            "position_guard"} <= set(rep.families)


def test_gait_is_a_walk_on_loaded_springs(springfoot):
    """Physical sense of the optimum, from pinocchio: the stance spring carries the robot's weight, the rear foot
    unloads to lift off, the swing foot lands flat, and the cycle moves forward."""
    system, problem, x = springfoot.system, springfoot.problem, springfoot.solution.x
    gait = gait_description(system, problem, x)
    assert gait["step_length_m"] > 0.05 and gait["speed_mps"] > 0.05
    assert 0.24 <= gait["period_s"] <= 0.9
    assert gait["mechanical_cot"] > 0
    mb = system.model
    spring = mb.coordinates.index("right_spring")
    ss = system.domains[1]
    deflection = [x[problem.node_slices[(1, k)]["q"]][spring] for k in range(ss.intervals + 1)]
    weight = 22.0 * 9.81
    # 20 kN/m under 216 N: 1.1 cm static; the gait's vertical accelerations move it around that
    assert 0.3 * weight / 20000.0 < np.mean(deflection) < 3.0 * weight / 20000.0
    # at lift-off the rear foot's whole wrench is 0; at the strike the front foot is on the ground and flat
    ds = system.domains[0]
    lam = x[problem.node_slices[(0, ds.intervals)]["lambda"]]
    assert np.abs(lam[ds.wrench_slice(1)]).max() < 1e-6
    mech = Mechanics(system)
    q_end = x[problem.node_slices[(1, ss.intervals)]["q"]]
    toe, heel, foot = (mech.point(q_end, system.spec.robot.points[p]) for p in ("left_toe", "left_heel", "left_foot"))
    assert abs(foot[2]) < 1e-6 and abs(toe[2] - heel[2]) < 1e-6


def test_closed_loop_follows_the_gait(springfoot):
    """The controller of eq. (26) on the optimised Bézier outputs walks one step within the collocation error:
    across the force guard, the identity edge and the impact with relabelling. At lift-off f_z and the rear
    foot's tangential force and moment reach 0 together in the NLP; the closed loop's own force distribution
    does not make them vanish at exactly the same instant, so the friction and centre-of-pressure rows of the
    leaving foot may dip below 0 by millinewtons in the last millisecond, and nowhere else."""
    lib = KernelLibrary(springfoot.library, springfoot.kernel_info)
    loop = ClosedLoop(springfoot.system, springfoot.problem, lib, springfoot.solution.x)
    q, dq = loop.gait_start()
    sim = loop.simulate(q, dq, 1)
    assert sim.completed and sim.steps_completed == 1, sim.status
    err = loop.compare_first_step(sim)
    assert err["max_q_error"] < 3e-3
    assert abs(err["period_error_s"]) < 1e-2
    lift_off = sim.segments[0].t[-1]
    for v in sim.violations:
        assert v.domain == "double_support" and v.row.startswith("swing_foot."), v
        assert not v.row.endswith("normal_force"), v  # the guard is f_z = 0 itself (eq. 46)
        assert v.t > lift_off - 1e-3 and abs(v.worst) < 0.05, v


def test_cost_smoothing_is_a_runtime_value(springfoot, request, tmp_path):
    """The smoothing s of |u q̇| in the cost of transport reaches the compiled objective as a parameter: the
    objective at the solution for two values of s, with the same library, is the Simpson sum of
    T Σ_j (√((u_j q̇_j)² + s²) − s) / (m g d) computed here in numpy."""
    import casadi as ca

    import hybridc
    from hybridc.nlp.problem import simpson_weight

    cache = getattr(request.config, "cache", None)  # the fixture's library, or a compile of its own without it
    root = cache.mkdir("hybridc-springfoot") if cache is not None else tmp_path
    compiled = hybridc.compile(springfoot.spec_path, build_dir=str(root))
    system, x = springfoot.system, springfoot.solution.x
    f = ca.external("nlp_f", compiled.library)
    seen = set()
    for s in (0.01, 0.3):
        _, problem = compiled.variant({"cost[0].smoothing": s})
        total = 0.0
        for dom in system.domains:
            for i in range(dom.nodes):
                sl = problem.node_slices[(dom.index, i)]
                u, dq = x[sl["u"]], x[sl["dq"]][dom.actuated]
                T, d = x[sl["P"].start + dom.param_index("T")], x[sl["P"].start + dom.param_index("distance")]
                power = np.sqrt((u * dq) ** 2 + s * s) - s
                total += simpson_weight(i, dom.intervals) * T * power.sum() / (
                    system.model.total_mass * system.gravity * d)
        value = float(f(x, problem.params))
        assert abs(value - total) <= 1e-10 * abs(total), (s, value, total)
        seen.add(round(value, 12))
    assert len(seen) == 2
