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


@pytest.fixture(scope="session")
def build_spec(request, tmp_path_factory):
    """build_spec(name, text=None, path=None): a spec (given as text, or the file at path) through
    Pipeline.build(), with its initial guess. Libraries are kept in pytest's cache (keyed by spec, URDF and
    hybridc's code), so a rerun skips the compiler; without the cache plugin, in a fresh temporary directory."""
    from hybridc.nlp.initial_guess import initial_guess
    from hybridc.pipeline import Pipeline

    def build(name: str, text: str | None = None, path: str | None = None):
        if path is None:
            path = tmp_path_factory.mktemp(f"spec-{name}") / f"{name}.yaml"
            path.write_text(text)
        cache = getattr(request.config, "cache", None)
        root = cache.mkdir(f"hybridc-{name}") if cache is not None else tmp_path_factory.mktemp(f"build-{name}")
        pipeline = Pipeline(str(path), build_root=str(root), quiet=True)
        system, problem, library = pipeline.build()
        return types.SimpleNamespace(system=system, problem=problem, library=library,
                                     x0=initial_guess(system, problem), kernel_info=pipeline.kernel_info)
    return build


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite the golden generated code under generated/ instead of comparing with it")
