"""Shared fixtures: the RABBIT spec taken through the pipeline once per test session, and specs built (and
solved) once per session."""
from __future__ import annotations

import os
import re
import types

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")


@pytest.fixture(scope="session")
def rabbit(tmp_path_factory):
    """system, derived NLP kernels, model kernels, problem, generated files, library and a KernelLibrary."""
    from hybridc.compiler.library import KernelLibrary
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
        return types.SimpleNamespace(system=system, problem=problem, library=library, spec_path=str(path),
                                     x0=initial_guess(system, problem), kernel_info=pipeline.kernel_info)
    return build


@pytest.fixture(scope="session")
def durus(build_spec):
    """specs/durus_flat.yaml with 3 cardinal nodes per domain, its exact Hessian, one held coordinate more, one
    output fewer, a step length and point positions (below)."""
    text = open(os.path.join(ROOT, "specs", "durus_flat.yaml")).read()
    text = text.replace("urdf: robots/durus.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'durus.urdf')}")
    text, n = re.subn(r"cardinal_nodes: \d+", "cardinal_nodes: 3", text)
    assert n == 2
    # a held coordinate too (the shipped spec has none), so that its rows are covered
    text, n = re.subn(r"(    contacts:\n      - \*stance_foot\n)(    unilateral:)",
                      r"\1    holonomic:\n      - {name: base_yaw, coordinate: BaseRotZ}\n\2", text)
    assert n == 1
    # with the pelvis yaw and the stance foot held, the stance hip yaw cannot move: single support then has one
    # output fewer (rank [B Jᵀ] = 21 = m + n_v - 1)
    line = "        - {name: stance_hip_yaw, linear: {RightHipYaw: 1.0}}\n"
    assert text.count(line) == 2
    head, tail = text.rsplit(line, 1)
    text = head + tail
    # a step length over the two-domain cycle (the paper's flat-footed 0.13 m), of a point on the pelvis
    text, n = re.subn(r"(  points:\n)", r"\1    pelvis: {link: BaseRotZLink, offset: [0, 0, 0]}\n", text)
    assert n == 1
    text, n = re.subn(r"(constraints:.*\n)", r"\1  - {type: step_length, point: pelvis, axis: x, value: 0.13}\n", text)
    assert n == 1
    # foot placement relative to the stance foot at the strike (a step width and a longest step), and the swing
    # toe's clearance half-way through single support, in the world
    text, n = re.subn(r"(constraints:.*\n)", r"\1  - {type: point_position, point: left_foot, relative_to: right_foot, "
                      r"domains: [single_support], nodes: last, min: {y: 0.1}, max: {x: 0.5}}\n"
                      r"  - {type: point_position, point: left_toe, domains: [single_support], nodes: middle, "
                      r"min: {z: 0.02}}\n", text)
    assert n == 1
    return build_spec("durus", text)


@pytest.fixture(scope="session")
def springfoot(build_spec):
    """tests/specs/springfoot.yaml (two domains, double and single support) built and solved from its seeded
    start (`solution`)."""
    from hybridc.solve.ipopt import solve

    built = build_spec("springfoot", path=os.path.join(ROOT, "tests", "specs", "springfoot.yaml"))
    built.solution = solve(built.problem, built.library, built.system.spec.solver, built.x0)
    return built


@pytest.fixture(scope="session")
def durus_heeltoe(build_spec):
    """specs/durus_heeltoe.yaml with 3 cardinal nodes per domain: the boom, line contacts, the edge guard and the
    two impacts of Sec. V-C."""
    text = open(os.path.join(ROOT, "specs", "durus_heeltoe.yaml")).read()
    text = text.replace("urdf: robots/durus.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'durus.urdf')}")
    text, n = re.subn(r"cardinal_nodes: \d+", "cardinal_nodes: 3", text)
    assert n == 4
    return build_spec("durus_heeltoe", text)


@pytest.fixture(scope="session")
def rabbit_per_node(build_spec):
    """specs/rabbit.yaml with the paper's tied copies of the parameter block at every node instead of one block
    per domain."""
    text = open(RABBIT).read()
    text = text.replace("urdf: robots/rabbit.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'rabbit.urdf')}")
    assert "domain_parameters" not in text
    return build_spec("rabbit_per_node", text + "\ndomain_parameters: per_node\n")


@pytest.fixture(scope="session")
def rabbit_per_node_solution(rabbit_per_node):
    """The RABBIT gait solved with the per-node copies (IPOPT's report)."""
    from hybridc.solve.ipopt import solve

    built = rabbit_per_node
    return solve(built.problem, built.library, built.system.spec.solver, built.x0)


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite the golden generated code under generated/ instead of comparing with it")
    parser.addoption("--run-slow", action="store_true", default=False,
                     help="also run the tests marked slow (each over a minute: a cold compile and a 3-D closed loop)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --run-slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
