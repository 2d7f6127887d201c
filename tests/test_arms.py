"""The 31-coordinate benchmark humanoid, DURUS with arms (bench/robots/durus_arms.urdf, bench/specs/durus_arms.yaml):
its model and spec pass every check, the relabelling is the mirror the model has (the arms included), the NLP has
the size that bench/README.md states, and the arms' posture output fixes all of the arms' Bézier coefficients at
the posture. The gait itself is solved by bench/arms.py, not here (minutes of IPOPT)."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from hybridc.errors import SpecError
from hybridc.model.mirror import mirror_problem, propose_relabel
from hybridc.pipeline import Pipeline

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPEC = os.path.join(ROOT, "bench", "specs", "durus_arms.yaml")
POSTURE_SPEC = os.path.join(ROOT, "bench", "specs", "durus_arms_posture.yaml")
URDF = os.path.join(ROOT, "bench", "robots", "durus_arms.urdf")
ARM_JOINTS = [f"{side}{j}" for side in ("Left", "Right")
              for j in ("ShoulderPitch", "ShoulderRoll", "ShoulderYaw", "ElbowPitch")]
# `hybridc check SPEC`: variables, constraints, Jacobian non-zeros
NLP_SIZE = {SPEC: (7422, 8237, 154901), POSTURE_SPEC: (7422, 8229, 154821)}


def _checked(spec):
    """The spec through every check, up to the NLP's layout (no Hessians: the check does not need them)."""
    system, _, _, problem = Pipeline(spec, quiet=True).problem(hessian=False)
    return system, problem


@pytest.fixture(scope="module")
def checked():
    return _checked(SPEC)


@pytest.fixture(scope="module")
def posture_checked():
    return _checked(POSTURE_SPEC)


def test_the_urdf_is_the_generators_output():
    """bench/robots/durus_arms.urdf is what bench/robots/make_durus_arms.py writes from specs/robots/durus.urdf."""
    text = open(URDF).read()
    out = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "robots", "make_durus_arms.py"), "--print"],
                         capture_output=True, text=True, check=True).stdout
    assert out == text


def test_the_model_is_durus_with_two_four_joint_arms(checked):
    system, _ = checked
    mb = system.model
    assert mb.n == 31 and abs(mb.total_mass - 89.9) < 0.01
    for name in ARM_JOINTS:
        assert name in mb.coordinates
        assert all(mb.index(name) in dom.actuated for dom in system.domains)
    # the arms hang from the torso link, the child of the waist pitch joint
    pm = mb.pin_model
    for side in ("Left", "Right"):
        assert pm.names[pm.parents[pm.getJointId(f"{side}ShoulderPitch")]] == "WaistPitch"


def test_the_relabelling_is_the_models_mirror(checked):
    system, _ = checked
    relabel = system.spec.edges[1].reset.relabel
    swap, negate = propose_relabel(system.model)
    assert {frozenset(p) for p in swap} == {frozenset(p) for p in relabel.swap}
    assert sorted(negate) == sorted(relabel.negate)
    assert mirror_problem(system.model, relabel.swap, relabel.negate) is None
    # an arm's roll left out of the negate list breaks it, at that joint
    problem = mirror_problem(system.model, relabel.swap, [n for n in relabel.negate if n != "LeftShoulderRoll"])
    assert problem == ("the mirror changes the sign of joint 'RightShoulderRoll' onto 'LeftShoulderRoll', so "
                       "'LeftShoulderRoll' must be in the negate list")


def test_the_check_rejects_a_relabelling_without_the_arms():
    negate = ("[BasePosY, BaseRotZ, BaseRotX, WaistYaw, WaistRoll, LeftHipYaw, RightHipYaw, LeftHipRoll, "
              "RightHipRoll, LeftAnkleRoll, RightAnkleRoll]")
    with pytest.raises(SpecError, match="mirror"):
        Pipeline(SPEC, quiet=True, overrides=[f"edges[1].reset.relabel.negate={negate}"]).problem(hessian=False)


def test_the_nlps_have_the_stated_sizes(checked, posture_checked):
    for spec, (_, problem) in ((SPEC, checked), (POSTURE_SPEC, posture_checked)):
        assert (problem.n_x, problem.n_g, problem.jacobian_nnz) == NLP_SIZE[spec], spec


def test_the_arm_outputs_have_bounded_free_coefficients(checked):
    """The shipped variant: one output per arm joint, the right arm on the stance side, every coefficient between
    its bounds.alpha, which are mirror images of the other side's."""
    system, problem = checked
    with open(SPEC) as fh:
        alpha = yaml.safe_load(fh)["bounds"]["alpha"]
    index = {n: k for k, n in enumerate(problem.x_names)}
    for dom in system.domains:
        names = {o.name for o in dom.outputs}
        for part in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow"):
            for side in ("stance", "swing"):
                name = f"{side}_{part}"
                assert name in names
                lo, hi = alpha[name]
                i = index[f"{dom.name}[0].alpha[{name}][2]"]
                assert (problem.x_lb[i], problem.x_ub[i]) == (lo, hi) and lo < hi
            a, b = alpha[f"stance_{part}"], alpha[f"swing_{part}"]
            assert a == b if part in ("shoulder_pitch", "elbow") else a == [-b[1], -b[0]]


def test_the_posture_output_fixes_every_arm_coefficient(posture_checked):
    system, problem = posture_checked
    with open(POSTURE_SPEC) as fh:
        posture = yaml.safe_load(fh)["outputs"]["arms"]["posture"]
    assert sorted(posture) == sorted(ARM_JOINTS)
    index = {n: k for k, n in enumerate(problem.x_names)}
    order = system.domains[0].bezier_order
    for dom in system.domains:
        # eight outputs y = q_joint in each domain, beside DURUS's 9 and 14
        names = [o.name for o in dom.outputs if o.name.startswith("arms_")]
        assert sorted(names) == sorted(f"arms_{j}" for j in ARM_JOINTS)
    # the first domain's coefficients are fixed (lower = upper = the posture's value); eq. (39) carries them on
    for joint, value in posture.items():
        for k in range(order + 1):
            i = index[f"double_support[0].alpha[arms_{joint}][{k}]"]
            assert problem.x_lb[i] == problem.x_ub[i] == pytest.approx(value)
    # the posture is the mirror's: the relabelled values are the values
    relabel = system.spec.edges[1].reset.relabel
    pairs = {a: b for a, b in relabel.swap} | {b: a for a, b in relabel.swap}
    for joint, value in posture.items():
        sign = -1.0 if joint in relabel.negate else 1.0
        assert np.isclose(posture[pairs[joint]], sign * value)
