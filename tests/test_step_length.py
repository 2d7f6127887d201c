"""The step_length constraint: p(q at the end of the cycle) - p(q at its start) = L along one axis. Its length is
a runtime value (two lengths generate the same C); RABBIT (one domain) solved with a step length instead of an
average velocity walks exactly that step, again with another length from the same compiled library; and so does
the two-domain flat-footed walker of tests/specs/springfoot.yaml."""
from __future__ import annotations

import os

import numpy as np

from hybridc.codegen.emit import generate
from hybridc.gait.verify import verify
from hybridc.pipeline import Pipeline, generation_key
from hybridc.solve.ipopt import solve

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")
STEP = "constraints[0]={type: step_length, point: hip, axis: x, value: %s}"


def _code(overrides):
    """(generation key, generated files, NLP layout) of RABBIT with `overrides`."""
    system, derived, model, problem = Pipeline(RABBIT, quiet=True, overrides=overrides).problem()
    return generation_key(system, True), generate(problem, derived, model), problem


def _step(result) -> float:
    """The hip's travel over the cycle as the independent verification (pinocchio) measures it."""
    row = result.problem.g_names.index("step_length_hip_x:cycle:step_length")
    return float(result.verify().row_value[row])


def test_two_lengths_generate_the_same_code():
    key_a, files_a, nlp_a = _code([STEP % 0.3])
    key_b, files_b, nlp_b = _code([STEP % 0.45])
    assert key_a == key_b
    assert files_a == files_b
    header = " ".join(files_a["kernels/step_length_hip_x_eval.c"].split("*/", 1)[0].replace("*", " ").split())
    assert "step length over the cycle" in header and "no equation in the paper" in header
    row = nlp_a.g_names.index("step_length_hip_x:cycle:step_length")
    assert (nlp_a.g_lb[row], nlp_a.g_ub[row]) == (0.3, 0.3)
    assert (nlp_b.g_lb[row], nlp_b.g_ub[row]) == (0.45, 0.45)
    # an average velocity of the same point and axis has the same fields but is another constraint
    key_v, _, _ = _code(["constraints[0].value=0.3"])
    assert key_v != key_a


def test_rabbit_walks_the_step_length_it_is_given(tmp_path, monkeypatch):
    """One domain with relabelling: the hip moves by L over the step (and so does the base, the gait's step
    length); a second length is solved by the same library without any code-generating stage."""
    import hybridc
    import hybridc.pipeline as pipeline

    problem = hybridc.compile(RABBIT, [STEP % 0.4], build_dir=str(tmp_path))
    first = problem.solve()
    assert first.success, first.failure()
    assert abs(_step(first) - 0.4) < 1e-6
    assert abs(first.gait["step_length_m"] - 0.4) < 1e-6

    def forbidden(*args, **kwargs):
        raise AssertionError("a runtime override ran a code-generating stage")

    for name in ("derive_kernels", "build_kernels", "generate", "build_library"):
        monkeypatch.setattr(pipeline, name, forbidden)
    second = problem.solve({"constraints[0].value": 0.3}, guess=first)
    assert second.success, second.failure()
    assert abs(_step(second) - 0.3) < 1e-6
    assert abs(second.gait["step_length_m"] - 0.3) < 1e-6
    assert second.problem.params.size == first.problem.params.size
    assert not np.array_equal(second.x, first.x)


def test_a_two_domain_cycle_walks_the_step_length_it_is_given(build_spec):
    """Double support -> single support -> impact with relabelling: the pelvis moves by L from the first node of
    double support to the last of single support."""
    text = open(os.path.join(ROOT, "tests", "specs", "springfoot.yaml")).read()
    text = text.replace("urdf: robots/", f"urdf: {os.path.join(ROOT, 'tests', 'specs', 'robots')}/")
    text = text.replace("  points:\n", "  points:\n    pelvis: {link: torso, offset: [0, 0, 0]}\n", 1)
    text = text.replace("constraints:\n", "constraints:\n  - {type: step_length, point: pelvis, axis: x, value: 0.25}\n", 1)
    built = build_spec("springfoot_step", text)
    sol = solve(built.problem, built.library, built.system.spec.solver, built.x0)
    assert sol.success, sol.status
    rep = verify(built.system, built.problem, sol.x)
    assert rep.max_violation <= built.system.spec.verify_tolerance, rep.worst
    row = built.problem.g_names.index("step_length_pelvis_x:cycle:step_length")
    assert abs(rep.row_value[row] - 0.25) < 1e-6
    assert rep.families["step_length"] < 1e-6
