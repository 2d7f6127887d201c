"""Added masses (robot.added_masses): a point mass moving with a named point along some world axes only, as the
boom of the paper's DURUS experiment (Sec. V-C). RABBIT with a 5 kg boom moving with the hip along x and a 1 kg
weighed sled moving with the swing foot in x and z:

* the compiled model kernels, the dynamics and reset kernels, and `Mechanics` (the verifier's pinocchio path)
  against pinocchio's own terms plus the analytic added mass, m Σ_a J_aᵀ J_a in D and m Σ_a J_aᵀ J̇_a q̇ (and
  m g J_zᵀ for the weighed one) in H, with pinocchio's frame Jacobian J and J̇ q̇ (checked against the
  difference of J along q̇);
* the changed kernels' Jacobians and Hessians against central differences;
* end-to-end solves that verify, with other optima than RABBIT's without the masses, and a closed-loop step.
"""
from __future__ import annotations

import os

import numpy as np
import pinocchio as pin
import pytest

from test_derivatives import fd_columns, params_of, random_input
from test_model_vs_pinocchio import Oracle, random_states, rel_err

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RTOL = 1e-10
JAC_TOL, HESS_TOL = 1e-6, 1e-5
MASSES = """\
  added_masses:
    - {name: boom, point: hip, mass: 5.0, axes: [x]}
    - {name: sled, point: left_foot, mass: 1.0, axes: [x, z], weight: true}
"""
MAX_ERR: dict = {}


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    if MAX_ERR:
        print("\nadded masses, max relative error vs pinocchio:")
        for check, e in sorted(MAX_ERR.items()):
            print(f"  {check:44s} {e:.2e}")


def _record(check, errs):
    MAX_ERR[check] = max(errs)
    assert max(errs) <= RTOL, f"{check}: relative error {max(errs):.3e}"


@pytest.fixture(scope="module")
def boom(build_spec):
    text = open(os.path.join(ROOT, "specs", "rabbit.yaml")).read()
    text = text.replace("urdf: robots/rabbit.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'rabbit.urdf')}")
    anchor = "    hip: {link: torso, offset: [0, 0, 0]}                   # the torso origin is the hip\n"
    assert text.count(anchor) == 1
    return build_spec("rabbit_boom", text.replace(anchor, anchor + MASSES))


@pytest.fixture(scope="module")
def kernels(boom):
    from hybridc.compiler.library import KernelLibrary
    return KernelLibrary(boom.library, boom.kernel_info)


class AddedOracle(Oracle):
    """pinocchio's rigid-body terms plus the added masses, m Σ_a J_aᵀ J_a and m Σ_a J_aᵀ (J̇_a q̇ + g_a)."""

    def __init__(self, system):
        super().__init__(system.model, system.gravity, system.springs, system.points)
        self.added = system.added_masses
        self.g = system.gravity

    def _jacobians(self, q, dq, name):
        """The point's J (frame Jacobian) and J̇ q̇ (classical frame acceleration at q̈ = 0). Not from
        getFrameJacobianTimeVariation: with the planar base as one composite joint, pinocchio's time variation of
        its columns carries the joint's own rotation (off by ω × v at the hip)."""
        return self.point_jacobian(q, name), self.point_bias(q, dq, name)

    def mass(self, q):
        D = super().mass(q)
        for a in self.added:
            J = self._jacobians(q, 0 * q, a.point.name)[0][a.axes]
            D += a.mass * J.T @ J
        return D

    def nle(self, q, dq):
        h = super().nle(q, dq)
        for a in self.added:
            J, bias = self._jacobians(q, dq, a.point.name)
            weight = np.array([0.0, 0.0, self.g if a.weight else 0.0])
            h += a.mass * J[a.axes].T @ (bias + weight)[a.axes]
        return h

    def gravity(self, q):
        return self.nle(q, 0 * q)

    def rnea(self, q, dq, ddq):
        return self.mass(q) @ ddq + self.nle(q, dq)


@pytest.fixture(scope="module")
def oracle(boom):
    return AddedOracle(boom.system)


@pytest.fixture(scope="module")
def states(boom):
    return random_states(boom.system.model, 100, 5)


def test_oracle_bias_is_the_time_derivative_of_the_velocity(oracle, states):
    for q, dq, _ in states[:5]:
        for name in ("hip", "left_foot"):
            fd = (oracle._jacobians(q + 1e-6 * dq, dq, name)[0] - oracle._jacobians(q - 1e-6 * dq, dq, name)[0]) / 2e-6
            assert rel_err(oracle._jacobians(q, dq, name)[1], fd @ dq) < 1e-7


def test_the_spec_reaches_the_system(boom):
    masses = boom.system.added_masses
    assert [(a.name, a.point.name, a.mass, a.axes, a.weight) for a in masses] == [
        ("boom", "hip", 5.0, [0], False), ("sled", "left_foot", 1.0, [0, 2], True)]


def test_model_kernels_against_pinocchio(boom, kernels, oracle, states):
    n = boom.system.model.n
    checks = {
        "model_mass_matrix": lambda q, dq, ddq: (kernels.eval("model_mass_matrix", q).reshape(n, n),
                                                 oracle.mass(q)),
        "model_bias": lambda q, dq, ddq: (kernels.eval("model_bias", np.r_[q, dq]), oracle.nle(q, dq)),
        "model_gravity": lambda q, dq, ddq: (kernels.eval("model_gravity", q), oracle.gravity(q)),
        "model_inverse_dynamics": lambda q, dq, ddq: (kernels.eval("model_inverse_dynamics", np.r_[q, dq, ddq]),
                                                      oracle.rnea(q, dq, ddq)),
    }
    for name, pair in checks.items():
        _record(name, [rel_err(*pair(*s)) for s in states])
    # the masses matter: without them the mass matrix differs
    q = states[0][0]
    assert rel_err(kernels.eval("model_mass_matrix", q).reshape(n, n), Oracle.mass(oracle, q)) > 1e-3


def test_dynamics_and_impact_kernels_against_pinocchio(boom, kernels, oracle, states):
    """dynamics_right_stance at u = 0, λ = 0 is the inverse dynamics; the impact rows of the reset at a zero
    impulse are D(q+) (dq+ - R dq-)."""
    system = boom.system
    n = system.model.n
    dyn = boom.kernel_info["dynamics_right_stance"]
    reset = boom.kernel_info["reset_left_strike"]
    rows = [i for i, name in enumerate(reset.output_names) if name.startswith("impact[")]
    R = system.edges[0].relabel
    dyn_errs, impact_errs = [], []
    for q, dq, ddq in states:
        z = np.zeros(dyn.n_in)
        z[:3 * n] = np.r_[q, dq, ddq]
        dyn_errs.append(rel_err(kernels.eval("dynamics_right_stance", z)[:n], oracle.rnea(q, dq, ddq)))
        zr = np.zeros(reset.n_in)
        zr[:4 * n] = np.r_[0 * q, ddq, q, dq]  # q-, dq-, q+, dq+; impulse 0
        impact_errs.append(rel_err(kernels.eval("reset_left_strike", zr)[rows], oracle.mass(q) @ (dq - R @ ddq)))
    _record("dynamics_right_stance[:n] vs D ddq + H", dyn_errs)
    _record("reset_left_strike impact vs D(q+) jump", impact_errs)


def test_mechanics_against_pinocchio(boom, oracle, states):
    """The verifier's path: Mechanics adds the masses from pinocchio's classical frame acceleration."""
    from hybridc.model.mechanics import Mechanics

    mech = Mechanics(boom.system)
    _record("Mechanics.mass_matrix", [rel_err(mech.mass_matrix(q), oracle.mass(q)) for q, _, _ in states])
    _record("Mechanics.inverse_dynamics",
            [rel_err(mech.inverse_dynamics(q, dq, ddq), oracle.rnea(q, dq, ddq)) for q, dq, ddq in states])


def test_changed_kernels_against_finite_differences(boom, kernels):
    from hybridc.pipeline import Pipeline

    _, derived, model, _ = Pipeline(boom.spec_path, quiet=True).problem()
    changed = ("dynamics_", "reset_", "model_inverse_dynamics", "model_mass_matrix", "model_bias", "model_gravity")
    rng = np.random.default_rng(31)
    worst = {}
    for name, dk in sorted({**derived, **model}.items()):
        if not name.startswith(changed):
            continue
        k, p = dk.kernel, params_of(dk.kernel)
        for _ in range(5):
            z = random_input(k, rng)
            e = rel_err(kernels.jacobian(name, z, p), fd_columns(lambda v: kernels.eval(name, v, p), z))
            assert e <= JAC_TOL, f"{name}: Jacobian relative error {e:.2e}"
            if name in derived:
                lam = rng.uniform(-1.0, 1.0, len(k.outputs))
                hess = kernels.hessian(name, z, lam, p)
                e_h = rel_err(hess, fd_columns(lambda v: lam @ kernels.jacobian(name, v, p), z))
                assert e_h <= HESS_TOL, f"{name}: Hessian relative error {e_h:.2e}"
                e = max(e, e_h)
            worst[name] = max(worst.get(name, 0.0), e)
    assert len(worst) == 6
    print("\nadded masses, Jacobian and Hessian vs central differences:",
          ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))


def test_solves_and_verifies(boom, rabbit_solution):
    from hybridc.gait.verify import verify
    from hybridc.solve.ipopt import solve

    sol = solve(boom.problem, boom.library, boom.system.spec.solver, boom.x0)
    assert sol.success, sol.status
    report = verify(boom.system, boom.problem, sol.x)
    print(f"\nRABBIT with a boom: objective {sol.objective:.6g} (without: {rabbit_solution.objective:.6g}), "
          f"{sol.iterations} iterations, verified to {report.max_violation:.1e}")
    assert report.max_violation <= 1e-6 and report.unverified_rows == 0
    assert abs(sol.objective - rabbit_solution.objective) > 1e-3 * abs(rabbit_solution.objective)


def test_the_boom_alone_through_the_api(tmp_path, rabbit_solution):
    """specs/rabbit.yaml with a 5 kg boom on the hip along x, given as an override: solves, verifies, walks at
    another cost, and the closed loop (the simulator on the compiled kernels) follows the optimised step."""
    import hybridc

    boom = [{"name": "boom", "point": "hip", "mass": 5.0, "axes": ["x"]}]
    problem = hybridc.compile(os.path.join(ROOT, "specs", "rabbit.yaml"), {"robot.added_masses": boom},
                              build_dir=str(tmp_path))
    result = problem.solve()
    report = result.verify()
    print(f"\nRABBIT with a 5 kg boom along x: objective {result.solution.objective:.6g} "
          f"(without: {rabbit_solution.objective:.6g}), verified to {report.max_violation:.1e}")
    assert result.solution.success and report.max_violation <= 1e-6
    assert abs(result.solution.objective - rabbit_solution.objective) > 1e-3 * abs(rabbit_solution.objective)
    analysis = result.simulate(steps=1)
    print(f"closed-loop first step: max q error {analysis.first_error['max_q_error']:.1e}")
    assert analysis.first.completed and analysis.first_error["max_q_error"] < 1e-3
