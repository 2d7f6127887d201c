"""DURUS heel-toe walking (specs/durus_heeltoe.yaml, Sec. V-C) with 3 cardinal nodes per domain, against
pinocchio:

* the holonomic sets of the four domains are η_ts, η_tl, η_hl, η_hs of the paper (14, 9, 8, 13 rows): the flat
  foot, the toe and heel lines and the boom's hold of the torso point (p^y, φ^x, φ^z);
* their Jacobians, as the compiled dynamics kernels apply them (the columns of Jᵀ λ and the rows J q̈ of the
  holonomic acceleration), against pinocchio's frame Jacobians: linear rows for the held axes, and for the held
  orientation components (R21, -R20, R10) the rows of d/dq R = [ω_k]× R with pinocchio's angular Jacobian;
* the plastic impacts at heel strike and at toe strike (with the relabelling) against the KKT system of the
  impact with pinocchio's mass matrix plus the boom's added mass;
* the edge guard at heel lift: the stance heel's normal force (x_toe f_z + m_y)/(x_toe - x_heel).
"""
from __future__ import annotations

import os

import numpy as np
import pinocchio as pin
import pytest

from test_added_mass import AddedOracle
from test_model_vs_pinocchio import random_states, rel_err

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RTOL = 1e-10
PAPER_ROWS = {"toe_strike": 14, "toe_lift": 9, "heel_lift": 8, "heel_strike": 13}


@pytest.fixture(scope="module")
def heeltoe(durus_heeltoe):
    return durus_heeltoe


@pytest.fixture(scope="module")
def kernels(heeltoe):
    from hybridc.compiler.library import KernelLibrary
    return KernelLibrary(heeltoe.library, heeltoe.kernel_info)


@pytest.fixture(scope="module")
def oracle(heeltoe):
    return AddedOracle(heeltoe.system)


@pytest.fixture(scope="module")
def states(heeltoe):
    return random_states(heeltoe.system.model, 30, 7)


def oracle_jacobian(oracle, dom, q) -> np.ndarray:
    """J_v(q) from pinocchio: per held frame its held position axes and orientation components, then the held
    coordinates."""
    rows = []
    for c in dom.held_frames:
        J = pin.computeFrameJacobian(oracle.model, oracle.data, oracle.pq(q), oracle.frames[c.point.name],
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        rows += [J[a] for a in c.axes]
        if c.rotations:
            R = oracle.data.oMf[oracle.frames[c.point.name]].rotation
            dR = [pin.skew(J[3:, k]) @ R for k in range(J.shape[1])]
            pick = {0: (2, 1, 1.0), 1: (2, 0, -1.0), 2: (1, 0, 1.0)}  # R21, -R20, R10
            for r in c.rotations:
                i, j, s = pick[r]
                rows.append(np.array([s * d[i, j] for d in dR]))
    n = len(q)
    rows += [np.eye(n)[i] for _, i in dom.holonomic_coordinates]
    return np.array(rows)


def test_holonomic_sets_are_the_papers(heeltoe):
    doms = {d.name: d for d in heeltoe.system.domains}
    assert [d.name for d in heeltoe.system.domains] == list(PAPER_ROWS)
    assert {name: d.n_eta for name, d in doms.items()} == PAPER_ROWS
    assert doms["toe_strike"].eta_names == [
        "stance_foot.x", "stance_foot.y", "stance_foot.z", "stance_foot.roll", "stance_foot.pitch", "stance_foot.yaw",
        "swing_toe.x", "swing_toe.y", "swing_toe.z", "swing_toe.roll", "swing_toe.yaw", "boom.y", "boom.roll",
        "boom.yaw"]
    assert doms["heel_lift"].eta_names == ["stance_toe.x", "stance_toe.y", "stance_toe.z", "stance_toe.roll",
                                           "stance_toe.yaw", "boom.y", "boom.roll", "boom.yaw"]
    # the boom holds its point in every domain and has no admissibility rows of its own
    for d in doms.values():
        assert [h.name for h in d.holds] == ["boom"] and not any(c.name == "boom" for c in d.contacts)
        assert not any(n.startswith("boom.") for n in heeltoe.kernel_info[f"admissibility_{d.name}"].output_names)


def test_constraint_jacobians_against_pinocchio(heeltoe, kernels, oracle, states):
    """dynamics_<d> rows 0..n-1 are D q̈ + H - Jᵀ λ - B u: at q̇ = q̈ = 0, u = 0 the difference between λ = 0 and
    λ = e_k is column k of Jᵀ; rows n.. are J q̈ + J̇ q̇, J q̈ at q̇ = 0."""
    n = heeltoe.system.model.n
    worst = {}
    for dom in heeltoe.system.domains:
        name = f"dynamics_{dom.name}"
        info = heeltoe.kernel_info[name]
        errs = []
        lam = info.block("lambda")
        for q, _, ddq in states:
            z = np.zeros(info.n_in)
            z[info.block("q")] = q
            base = kernels.eval(name, z)[:n]
            J = np.empty((dom.n_eta, n))
            for k in range(dom.n_eta):
                zk = z.copy()
                zk[lam.start + k] = 1.0
                J[k] = base - kernels.eval(name, zk)[:n]
            za = z.copy()
            za[info.block("ddq")] = ddq
            accel = kernels.eval(name, za)[n:n + dom.n_eta]
            ref = oracle_jacobian(oracle, dom, q)
            errs += [rel_err(J, ref), rel_err(accel, ref @ ddq)]
        worst[dom.name] = max(errs)
    print("\nheel-toe constraint Jacobians vs pinocchio:", {k: f"{v:.1e}" for k, v in worst.items()})
    assert max(worst.values()) <= RTOL, worst


@pytest.mark.parametrize("edge_name", ["heel_strike", "toe_strike"])
def test_impacts_against_pinocchio(heeltoe, kernels, oracle, states, edge_name):
    """reset_<edge> impact rows D(q+)(q̇+ - R q̇-) - J+ᵀ δF vanish at the KKT solution of the plastic impact with
    pinocchio's mass matrix (and the boom's added mass) and the target's pinocchio Jacobian; a wrong impulse
    does not."""
    system = heeltoe.system
    n = system.model.n
    edge = next(e for e in system.edges if e.name == edge_name)
    assert edge.impact
    target = system.domains[edge.target]
    info = heeltoe.kernel_info[f"reset_{edge_name}"]
    rows = [i for i, nm in enumerate(info.output_names) if nm.startswith("impact[")]
    assert len(rows) == n
    R = edge.relabel
    errs, wrong = [], []
    for qm, dqm, _ in states:
        qp = R @ qm
        J = oracle_jacobian(oracle, target, qp)
        D = oracle.mass(qp)
        m = len(J)
        sol = np.linalg.solve(np.block([[D, J.T], [J, np.zeros((m, m))]]), np.r_[D @ R @ dqm, np.zeros(m)])
        dqp, impulse = sol[:n], -sol[n:]
        out = kernels.eval(f"reset_{edge_name}", np.r_[qm, dqm, qp, dqp, impulse])
        scale = max(1.0, np.max(np.abs(D @ (dqp - R @ dqm))))
        errs.append(np.max(np.abs(out[rows])) / scale)
        bad = kernels.eval(f"reset_{edge_name}", np.r_[qm, dqm, qp, dqp, 1.1 * impulse])
        wrong.append(np.max(np.abs(bad[rows])) / scale)
        assert np.max(np.abs(J @ dqp)) < 1e-9
    print(f"\n{edge_name}: impact rows at the pinocchio KKT solution {max(errs):.1e}; with 1.1 δF {min(wrong):.1e}")
    assert max(errs) <= 1e-9 and min(wrong) > 1e-4


def test_heel_lift_guard_is_the_heels_force(heeltoe, kernels):
    """terminal_toe_lift: f_heel = (x_t f_z + m_y) / (x_t - x_h) of the flat stance foot, x_h = -0.1, x_t = 0.2."""
    system = heeltoe.system
    dom = next(d for d in system.domains if d.name == "toe_lift")
    info = heeltoe.kernel_info["terminal_toe_lift"]
    row = info.output_names.index("guard[stance_foot.heel_force]")
    rng = np.random.default_rng(3)
    for _ in range(10):
        z = rng.uniform(-1, 1, info.n_in)
        lam = z[info.block("lambda")]
        fz, my = lam[dom.eta_names.index("stance_foot.z")], lam[dom.eta_names.index("stance_foot.pitch")]
        assert kernels.eval("terminal_toe_lift", z)[row] == pytest.approx((0.2 * fz + my) / 0.3, abs=1e-12)


def _pinned_system():
    """The spec's hybrid system with the waist's roll and yaw coefficients fixed at 0 as the paper pins them (no
    kernels: continued_from and the warnings need the model only)."""
    from hybridc.pipeline import Pipeline
    pipe = Pipeline(os.path.join(ROOT, "specs", "durus_heeltoe.yaml"), quiet=True,
                    overrides=["bounds.alpha.waist_roll=[0,0]", "bounds.alpha.waist_yaw=[0,0]"])
    spec, mb = pipe.front()
    return pipe.system(spec, mb)


def test_fixed_outputs_carry_through_the_resets():
    """With the waist's roll and yaw fixed at 0 in every domain, they end heel_lift and heel_strike at 0, and the
    position reset (identity at the heel strike, the mirror at the toe strike) gives them 0 again: their position
    rows at the start of heel_strike and toe_strike would repeat that (dependent rows). The velocities jump at
    the impacts and stay imposed. The verifier, with its own Jacobians, leaves out the same rows."""
    from hybridc.gait.verify import continued_from as verifier_continued
    from hybridc.model.mechanics import Mechanics
    from hybridc.symbolic.kernels import continued_from

    system = _pinned_system()
    mech = Mechanics(system)
    for dom in system.domains:
        c = continued_from(system, dom)
        names = {dom.outputs[i].name for i in c.outputs}
        if dom.name in ("toe_strike", "heel_strike"):
            assert {"waist_roll", "waist_yaw"} <= names
            assert not {dom.outputs[i].name for i in c.output_velocity} & {"waist_roll", "waist_yaw"}
        assert tuple(map(set, verifier_continued(mech, dom))) == (set(c.eta), set(c.eta_velocity), set(c.outputs),
                                                                 set(c.output_velocity))


def test_pinned_waist_is_nearly_dependent_after_the_impacts(heeltoe):
    """DURUS's legs are not symmetric about their own planes, so the mass matrix couples each leg's roll and yaw to
    its pitch: a strike moves the waist's roll and yaw a little even in a planar gait. With their coefficients
    fixed, dy/dt = 0 after each impact is then nearly implied by the other rows (relative residual 5e-3 and 6e-4
    of the span test) and the constraint Jacobian nearly singular: a warning names both outputs, at their
    bounds.alpha lines, and both strikes. The shipped spec bounds them instead and is not warned about."""
    from hybridc.pipeline import conditioning_warnings

    lines = conditioning_warnings(_pinned_system())
    assert len(lines) == 2
    for line, name in zip(lines, ("waist_roll", "waist_yaw")):
        assert f"bounds.alpha.{name}:" in line and f"output '{name}' has fixed coefficients" in line
        assert "'heel_strike', 'toe_strike'" in line
    assert conditioning_warnings(heeltoe.system) == []


def test_no_tie_between_fixed_variables(heeltoe):
    """A tie (eqs. 39-40, 44-45) between two variables that bounds fix is a row of zeros once IPOPT takes fixed
    variables out; the layout leaves the receiving side unbounded instead, and the tie carries the value."""
    prob = heeltoe.problem
    fixed = prob.x_lb == prob.x_ub
    ties = [use for use in prob.kernels if use.info.name.startswith("tie")]
    assert ties
    carried = 0
    for use in ties:
        for inst in use.instances:
            a, b = np.split(np.asarray(inst.inputs), 2)
            assert not (fixed[a] & fixed[b]).any(), inst.label
            carried += int((fixed[a] & ~fixed[b] & np.isfinite(prob.x_lb[a])).sum())
    assert carried > 0  # the fixed roll and yaw coefficients do reach the next domains through ties



def test_only_the_landing_contacts_impulses_are_constrained(heeltoe):
    """`impulse: landing` at heel strike: the swing heel's impulse is compressive and in its pyramid, the stance
    toe, which stays down, takes what the impact gives (eq. 38), so that a strike that unloads it does not put a
    pyramid's five rows on its apex. `impulse: free` at toe strike: no impulse rows at all."""
    rows = {}
    for name in heeltoe.problem.g_names:
        kernel, label, row = name.split(":")
        if row.startswith("impulse."):
            rows.setdefault(label, set()).add(row.split(".")[1])
    assert rows == {"heel_strike": {"swing_heel"}}
    assert [e.impulse for e in heeltoe.system.edges if e.impact] == ["landing", "free"]


def test_touchdown_velocity_limit_implied_by_the_guard_is_dropped(heeltoe):
    """Eq. (51)'s v_z <= 0 for the landing point at the strike is the falling guard's rate >= min_speed >= 0 again:
    at a soft touchdown both rows would be active and dependent. The guard keeps it; v_z's lower limit and the
    other axes stay, and the point's rows elsewhere are untouched."""
    prob = heeltoe.problem
    seen = 0
    for k, name in enumerate(prob.g_names):
        kernel, label, row = name.split(":")
        if kernel in ("point_velocity_left_toe", "point_velocity_left_heel"):
            assert np.isfinite(prob.g_lb[k])  # -0.25 <= v (eq. 51)
            assert (prob.g_ub[k] == np.inf) == (row == "vz"), name
            seen += 1
    assert seen == 6


def test_the_booms_lateral_hold_stays_in_the_poincare_section(heeltoe, kernels):
    """The boom holds the torso point's y in every domain and the mirror maps that point onto itself, so its
    held value is carried from step to step: the section keeps BasePosY (the flat-footed DURUS leaves it out,
    tests/test_verify.py), for `restrict_to_carried_constants` to find and take out."""
    from hybridc.simulate.closed_loop import ClosedLoop
    from hybridc.simulate.poincare import _persistent_lateral_hold, ground_symmetries

    loop = ClosedLoop(heeltoe.system, heeltoe.problem, kernels, heeltoe.x0)
    assert _persistent_lateral_hold(loop)
    assert ground_symmetries(loop) == []
