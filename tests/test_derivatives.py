"""Generated derivatives against central finite differences of the generated values (RABBIT, and DURUS, whose
kernels are differentiated along a tape: forward mode for Jacobians, forward over reverse for Hessians).

Per kernel (every NLP kernel and every model kernel of the system), at N_POINTS random inputs:
the analytic Jacobian against central differences of `eval`, and for NLP kernels the Hessian of Σ lam_k out_k
against central differences of lamᵀ·Jacobian, plus its symmetry and upper-triangle structure. Then the same for
the whole compiled NLP through CasADi's external-function interface: nlp_jac_g against differences of nlp_g,
and nlp_hess_l against differences of ∇L = lam_f ∇f + Jᵀ lam_g (nlp_grad_f and nlp_jac_g).

Errors are relative: max |a - fd| / max(1, max |a|), per kernel and point (per Jacobian/Hessian for the NLP).
"""
from __future__ import annotations

import re

import casadi
import numpy as np
import pytest

STEP = 1e-6
JAC_TOL = 1e-6
HESS_TOL = 1e-5
N_POINTS = 5
PARAMS = {"h": 0.1, "w": 0.05, "v": 0.7, "s": 0.02}  # collocation step, quadrature weight, an average-velocity
# target, the cost of transport's smoothing


def rel_err(a, fd) -> float:
    a, fd = np.asarray(a, float), np.asarray(fd, float)
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - fd)) / max(1.0, float(np.max(np.abs(a)))))


def _is_duration(name: str) -> bool:
    return name == "T" or re.fullmatch(r"T_\d+", name) is not None


def random_input(kernel, rng) -> np.ndarray:
    """Uniform in [-1, 1], durations in [0.3, 1.5], |θ- - θ+| in [0.3, 1]."""
    names = [str(s) for s in kernel.input_symbols]
    z = rng.uniform(-1.0, 1.0, len(names))
    for i, name in enumerate(names):
        if _is_duration(name):
            z[i] = rng.uniform(0.3, 1.5)
    if "theta_plus" in names:
        tp, tm = names.index("theta_plus"), names.index("theta_minus")
        z[tm] = z[tp] + rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 1.0)
    return z


def params_of(kernel) -> list:
    return [PARAMS[str(s)] for s in kernel.params]


def fd_columns(fun, z, cols=None) -> np.ndarray:
    cols = range(len(z)) if cols is None else cols
    out = []
    for j in cols:
        zp, zm = z.copy(), z.copy()
        zp[j] += STEP
        zm[j] -= STEP
        out.append((np.asarray(fun(zp)) - np.asarray(fun(zm))) / (2 * STEP))
    return np.array(out).T


@pytest.fixture(scope="module", params=["rabbit", "durus", "durus_heeltoe"])
def system(request):
    """(compiled kernels, derived NLP kernels, derived model kernels) of RABBIT (plain expressions) or of the
    DURUS test specs, flat-footed and heel-toe (on a tape; the kernels do not depend on the number of nodes)."""
    if request.param == "rabbit":
        rabbit = request.getfixturevalue("rabbit")
        return rabbit.kernels, rabbit.derived, rabbit.model
    from hybridc.compiler.library import KernelLibrary
    from hybridc.pipeline import Pipeline

    durus = request.getfixturevalue(request.param)
    _, derived, model, _ = Pipeline(durus.spec_path, quiet=True).problem()
    assert all(dk.kernel.tape is not None for name, dk in derived.items() if name.startswith("dynamics_"))
    assert "step_length_pelvis_x" in derived  # the fixture's step length: every constraint type is differentiated
    if request.param == "durus":  # point positions, relative to another point and in the world
        assert {"point_position_left_foot_from_right_foot_xy", "point_position_left_toe_z"} <= set(derived)
    if request.param == "durus_heeltoe":  # the boom's hold, line contacts and the edge guard are differentiated
        assert {"terminal_toe_lift", "dynamics_heel_lift", "reset_heel_strike"} <= set(derived)
    return KernelLibrary(durus.library, durus.kernel_info), derived, model


def _all_kernels(derived, model) -> dict:
    assert not set(derived) & set(model)
    return {**{k: ("nlp", v) for k, v in derived.items()}, **{k: ("model", v) for k, v in model.items()}}


def test_kernel_jacobians(system):
    kernels, derived, model = system
    rng = np.random.default_rng(21)
    worst, failures = {}, []
    for name, (_, dk) in sorted(_all_kernels(derived, model).items()):
        k = dk.kernel
        p = params_of(k)
        for _ in range(N_POINTS):
            z = random_input(k, rng)
            assert np.all(np.isfinite(kernels.eval(name, z, p))), name
            jac = kernels.jacobian(name, z, p)
            fd = fd_columns(lambda v: kernels.eval(name, v, p), z)
            e = rel_err(jac, fd)
            worst[name] = max(worst.get(name, 0.0), e)
            if e > JAC_TOL:
                failures.append(f"{name}: relative error {e:.2e} at z = {z.tolist()}")
    print("\nkernel Jacobian vs central differences (max relative error):")
    for name, e in sorted(worst.items()):
        print(f"  {name:36s} {e:.2e}")
    assert not failures, "\n".join(failures)


def test_kernel_hessians(system):
    kernels, derived, _ = system
    rng = np.random.default_rng(22)
    worst, failures = {}, []
    for name, dk in sorted(derived.items()):
        k = dk.kernel
        p = params_of(k)
        pairs = [(i, j) for i, j, _ in dk.hess]
        assert all(i <= j for i, j in pairs) and len(set(pairs)) == len(pairs), f"{name}: not a unique upper triangle"
        for _ in range(N_POINTS):
            z = random_input(k, rng)
            lam = rng.uniform(-1.0, 1.0, len(k.outputs))
            hess = kernels.hessian(name, z, lam, p)
            assert np.array_equal(hess, hess.T), name
            fd = fd_columns(lambda v: lam @ kernels.jacobian(name, v, p), z)
            e = rel_err(hess, fd)
            sym = rel_err(fd, fd.T)  # the differences themselves are symmetric to their own accuracy
            worst[name] = max(worst.get(name, 0.0), e)
            if e > HESS_TOL or sym > HESS_TOL:
                failures.append(f"{name}: relative error {e:.2e} (fd asymmetry {sym:.2e}) at z = {z.tolist()}, "
                                f"lam = {lam.tolist()}")
    print("\nkernel Hessian vs central differences of lam·J (max relative error):")
    for name, e in sorted(worst.items()):
        print(f"  {name:36s} {e:.2e}")
    assert not failures, "\n".join(failures)


# ----------------------------------------------------------------------------------------------------------
# the compiled NLP through CasADi


def random_x(problem, rng) -> np.ndarray:
    x = rng.uniform(-1.0, 1.0, problem.n_x)
    tp = 0.0
    for i, name in enumerate(problem.x_names):
        if name.endswith(".T"):
            x[i] = rng.uniform(0.3, 1.5)
        elif name.endswith(".theta_plus"):
            tp = x[i]
        elif name.endswith(".theta_minus"):
            x[i] = tp + rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 1.0)
    assert sum(n.endswith(".theta_plus") for n in problem.x_names) == sum(
        n.endswith(".theta_minus") for n in problem.x_names)
    return x


@pytest.fixture(scope="module")
def nlp(rabbit):
    fns = {n: casadi.external(n, rabbit.library) for n in ("nlp_g", "nlp_jac_g", "nlp_grad_f", "nlp_hess_l")}
    jsp = fns["nlp_jac_g"].sparsity_out(1)
    jrows, jcols = (np.array(v) for v in jsp.get_triplet())
    return fns, jrows, jcols


def test_global_jacobian(rabbit, nlp):
    fns, jrows, jcols = nlp
    prob = rabbit.problem
    assert (fns["nlp_jac_g"].size1_out(1), fns["nlp_jac_g"].size2_out(1)) == (prob.n_g, prob.n_x)
    rng = np.random.default_rng(23)
    worst = 0.0
    for _ in range(2):
        x = random_x(prob, rng)
        g, jac = fns["nlp_jac_g"](x, prob.params)
        g0 = np.array(fns["nlp_g"](x, prob.params)).ravel()
        assert np.array_equal(np.array(g).ravel(), g0)
        jac = np.array(jac.full())
        fd = fd_columns(lambda v: np.array(fns["nlp_g"](v, prob.params)).ravel(), x)  # every column (~0.5 s)
        e = rel_err(jac, fd)
        worst = max(worst, e)
        assert e <= JAC_TOL, f"nlp_jac_g: relative error {e:.2e}, worst column {prob.x_names[np.argmax(np.max(np.abs(jac - fd), axis=0))]}"
    print(f"\nnlp_jac_g vs central differences of nlp_g (all {prob.n_x} columns): {worst:.2e}")


def test_global_hessian(rabbit, nlp):
    fns, jrows, jcols = nlp
    prob = rabbit.problem
    hsp = fns["nlp_hess_l"].sparsity_out(0)
    hrows, hcols = (np.array(v) for v in hsp.get_triplet())
    assert np.all(hrows <= hcols), "nlp_hess_l is not an upper triangle"
    rng = np.random.default_rng(24)

    def grad_l(x, lam_f, lam_g):
        _, grad_f = fns["nlp_grad_f"](x, prob.params)
        jac = fns["nlp_jac_g"](x, prob.params)[1]
        vals = np.array(jac.nonzeros())
        return lam_f * np.array(grad_f).ravel() + np.bincount(jcols, vals * lam_g[jrows], minlength=prob.n_x)

    worst = 0.0
    for _ in range(2):
        x = random_x(prob, rng)
        lam_f, lam_g = rng.uniform(0.5, 2.0), rng.uniform(-1.0, 1.0, prob.n_g)
        upper = np.array(fns["nlp_hess_l"](x, prob.params, lam_f, lam_g).full())
        assert np.all(np.tril(upper, -1) == 0)
        hess = upper + np.triu(upper, 1).T
        fd = fd_columns(lambda v: grad_l(v, lam_f, lam_g), x)  # every column (~2 s)
        e = rel_err(hess, fd)
        worst = max(worst, e)
        assert e <= HESS_TOL, f"nlp_hess_l: relative error {e:.2e}, worst column {prob.x_names[np.argmax(np.max(np.abs(hess - fd), axis=0))]}"
    print(f"\nnlp_hess_l vs central differences of lam_f grad f + J^T lam_g (all {prob.n_x} columns): {worst:.2e}")
