"""Shared fixtures: the RABBIT spec taken through the pipeline once per test session."""
from __future__ import annotations

import os
import types

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")


@pytest.fixture(scope="session")
def rabbit(tmp_path_factory):
    """system, derived NLP kernels, model kernels, problem, generated files, library and a KernelLibrary."""
    from hybridc.compile.library import KernelLibrary
    from hybridc.pipeline import Pipeline

    p = Pipeline(RABBIT, build_root=str(tmp_path_factory.mktemp("build")), quiet=True)
    system, derived, model, problem = p.problem()
    files = p.generate(system, derived, model, problem)
    lib, _, _ = p.compile(system, files)
    return types.SimpleNamespace(system=system, derived=derived, model=model, problem=problem, files=files,
                                 library=lib, kernels=KernelLibrary(lib, {**derived, **model}))


@pytest.fixture(scope="session")
def rabbit_solution(rabbit):
    """The solved RABBIT gait (x and IPOPT's report)."""
    from hybridc.nlp.initial_guess import initial_guess
    from hybridc.solve.ipopt import solve

    x0 = initial_guess(rabbit.system, rabbit.problem)
    return solve(rabbit.problem, rabbit.library, rabbit.system.spec.solver, x0)


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite the golden generated code under generated/ instead of comparing with it")
