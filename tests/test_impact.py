"""The reset kernel of RABBIT (`reset_left_strike`, eqs. 37-38) against pinocchio's impulse dynamics.

For a random pre-impact state (q-, dq-), the post-impact state is computed independently: q+ = R q-, and dq+ and
the impulse δF from the plastic-impact KKT system at q+ with the new stance foot (the target domain's contact
point, held along x and z)

    [M(q+)  J(q+)ᵀ] [ dq+ ]   [M(q+) R dq-]
    [J(q+)    0   ] [-δF  ] = [     0     ],

and also with pinocchio.impulseDynamics (restitution 0). The kernel's impact rows D(q+)(dq+ - R dq-) - Jᵀ δF must
then vanish at (q-, dq-, q+, dq+, δF), and its position-reset rows too.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pinocchio as pin
import pytest

N_STATES = 100
TOL = 1e-9
KERNEL = "reset_left_strike"


class Impact:
    """pinocchio model with gravity and one OP_FRAME per named point of the system."""

    def __init__(self, system):
        self.system = system
        self.mb = system.model
        self.model = self.mb.pin_model.copy()
        self.model.gravity.linear = np.array([0.0, 0.0, -system.gravity])
        self.frames = {}
        for name, pt in system.points.items():
            link = self.model.getFrameId(pt.link, pin.FrameType.BODY)
            f = self.model.frames[link]
            placement = f.placement * pin.SE3(np.eye(3), np.asarray(pt.offset, float))
            self.frames[name] = self.model.addFrame(
                pin.Frame(f"point__{name}", f.parentJoint, link, placement, pin.FrameType.OP_FRAME))
        self.data = self.model.createData()

    def mass(self, q):
        m = pin.crba(self.model, self.data, self.mb.to_pinocchio_q(q))
        return np.triu(m) + np.triu(m, 1).T

    def contact_jacobian(self, q, contact):
        j = pin.computeFrameJacobian(self.model, self.data, self.mb.to_pinocchio_q(q), self.frames[contact.point.name],
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return j[contact.axes].copy()

    def kkt(self, q, v_before, jac):
        """Plastic impact: (v_after, δF) with M (v_after - v_before) = Jᵀ δF and J v_after = 0."""
        n, m = self.mb.n, len(jac)
        mass = self.mass(q)
        a = np.block([[mass, jac.T], [jac, np.zeros((m, m))]])
        sol = np.linalg.solve(a, np.r_[mass @ v_before, np.zeros(m)])
        return sol[:n], -sol[n:]

    def pinocchio(self, q, v_before, jac):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            v = pin.impulseDynamics(self.model, self.data, self.mb.to_pinocchio_q(q), v_before, jac, 0.0, 0.0)
        return np.array(v).copy(), np.array(self.data.impulse_c).copy()


@pytest.fixture(scope="module")
def case(rabbit):
    s = rabbit.system
    edge = next(e for e in s.edges if f"reset_{e.name}" == KERNEL)
    target = s.domains[edge.target]
    assert edge.impact and len(target.contacts) == 1
    k = rabbit.derived[KERNEL].kernel
    assert [b for b, _ in k.inputs] == ["q_minus", "dq_minus", "q_plus", "dq_plus", "impulse"]
    rng = np.random.default_rng(11)
    lim = np.array([1.0 if j.kind == "prismatic" else 1.5 for j in s.model.joints])
    states = [(rng.uniform(-lim, lim), rng.uniform(-3, 3, s.model.n)) for _ in range(N_STATES)]
    return dict(system=s, edge=edge, contact=target.contacts[0], kernel=k, impact=Impact(s), states=states)


def _rows(kernel, prefix):
    idx = [i for i, name in enumerate(kernel.output_names) if name.startswith(prefix)]
    assert idx, prefix
    return idx


def test_kkt_matches_pinocchio_impulse_dynamics(case):
    imp, R, c = case["impact"], case["edge"].relabel, case["contact"]
    err_v = err_f = err_j = 0.0
    for qm, dqm in case["states"]:
        qp = R @ qm
        jac = imp.contact_jacobian(qp, c)
        dqp, df = imp.kkt(qp, R @ dqm, jac)
        v, impulse = imp.pinocchio(qp, R @ dqm, jac)
        err_v = max(err_v, np.max(np.abs(v - dqp)) / max(1.0, np.max(np.abs(dqp))))
        err_f = max(err_f, np.max(np.abs(impulse - df)) / max(1.0, np.max(np.abs(df))))
        err_j = max(err_j, np.max(np.abs(jac @ dqp)))
    print(f"\nKKT vs pin.impulseDynamics: dq+ {err_v:.2e}, impulse {err_f:.2e}; |J dq+| {err_j:.2e}")
    assert err_v <= 1e-10 and err_f <= 1e-10 and err_j <= 1e-10


def test_relabelled_impact_is_physical_impact(case):
    """RABBIT is symmetric: the impact of the swing (guard) foot at q-, then relabelled, is the impact at
    q+ = R q- on the new stance foot."""
    imp, edge, c = case["impact"], case["edge"], case["contact"]
    R = edge.relabel
    swing = dataclasses.replace(c, point=edge.guard_point)
    err = 0.0
    for qm, dqm in case["states"]:
        v_phys, _ = imp.pinocchio(qm, dqm, imp.contact_jacobian(qm, swing))
        qp = R @ qm
        dqp, _ = imp.kkt(qp, R @ dqm, imp.contact_jacobian(qp, c))
        err = max(err, np.max(np.abs(R @ v_phys - dqp)) / max(1.0, np.max(np.abs(dqp))))
    print(f"\nR · impulseDynamics(q-, swing foot) vs KKT at q+: {err:.2e}")
    assert err <= 1e-10


def test_reset_kernel_vanishes_at_impact(rabbit, case):
    imp, R, c, k = case["impact"], case["edge"].relabel, case["contact"], case["kernel"]
    impact_rows, position_rows = _rows(k, "impact["), _rows(k, "position_reset[")
    assert len(impact_rows) == case["system"].model.n
    worst = worst_pos = 0.0
    for qm, dqm in case["states"]:
        qp = R @ qm
        dqp, df = imp.kkt(qp, R @ dqm, imp.contact_jacobian(qp, c))
        out = rabbit.kernels.eval(KERNEL, np.r_[qm, dqm, qp, dqp, df])
        worst = max(worst, np.max(np.abs(out[impact_rows])))
        worst_pos = max(worst_pos, np.max(np.abs(out[position_rows])))
        # not vacuous: the rows see a wrong post-impact velocity and a wrong impulse
        bad = rabbit.kernels.eval(KERNEL, np.r_[qm, dqm, qp, dqp + 1e-3, df])
        assert np.max(np.abs(bad[impact_rows])) > 1e-4
        if np.max(np.abs(df)) > 1e-3:
            bad = rabbit.kernels.eval(KERNEL, np.r_[qm, dqm, qp, dqp, -df])
            assert np.max(np.abs(bad[impact_rows])) > 1e-4
    print(f"\nreset kernel at the impact solution: max |impact rows| {worst:.2e}, "
          f"max |position_reset rows| {worst_pos:.2e}")
    assert worst <= TOL and worst_pos <= TOL


def test_free_impulse_is_eq_38_alone(rabbit, tmp_path):
    """`impulse: free` leaves out the impulse's normal and friction rows (the paper's eq. 38 alone), in the
    reset kernel and in the verifier. RABBIT's strike has a compressive impulse well inside its pyramid, so
    both forms give the same gait; `gait.impacts` reports the impulse either way, with the friction it needs."""
    import hybridc

    admissible = [n.split(":")[-1] for n in rabbit.problem.g_names if ":impulse." in n]
    assert admissible == ["impulse.stance_foot.normal_force", "impulse.stance_foot.friction[0]+",
                          "impulse.stance_foot.friction[0]-"]
    spec = rabbit.system.spec.file
    free = hybridc.compile(spec, {"edges[0].reset.impulse": "free"}, build_dir=str(tmp_path))
    assert not [n for n in free.problem.g_names if ":impulse." in n]
    base = hybridc.compile(spec, build_dir=str(tmp_path))
    assert len(base.problem.g_names) - len(free.problem.g_names) == len(admissible)
    results = [p.solve() for p in (base, free)]
    for r in results:
        assert r.success  # IPOPT converged and the independent verification passed
        impact, = r.gait["impacts"]
        foot = impact["contacts"]["stance_foot"]
        assert foot["normal_Ns"] > 0 and 0 <= foot["friction_needed"] < foot["friction"]
    assert results[0].gait["impacts"][0]["impulse_rows"] == "admissible"
    assert results[1].gait["impacts"][0]["impulse_rows"] == "free"
    assert results[1].solution.objective == pytest.approx(results[0].solution.objective, rel=1e-5)
