"""The nominal initial guess stands the contact links level on the ground, whatever the middle of a joint's
bounds would give: DURUS's ankle-roll range is asymmetric, so its middle rolls the feet by 15 degrees."""
from __future__ import annotations

import os

import numpy as np
import pytest

from hybridc.model.mechanics import Mechanics, contact_constraints_9
from hybridc.nlp.initial_guess import nominal_guess
from hybridc.pipeline import Pipeline

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def durus_flat(tmp_path_factory):
    p = Pipeline(os.path.join(ROOT, "specs", "durus_flat.yaml"), build_root=str(tmp_path_factory.mktemp("b")),
                 quiet=True)
    system, _, _, problem = p.problem(hessian=False)
    return system, problem


def test_the_middle_of_the_bounds_would_roll_the_feet(durus_flat):
    system, problem = durus_flat
    s = problem.node_slices[(0, 1)]["q"]
    mid = 0.5 * (problem.x_lb[s] + problem.x_ub[s])
    assert abs(mid[system.model.index("RightAnkleRoll")]) > 0.2
    assert "RightAnkleRoll" not in system.spec.initial_guess.posture


def test_contact_links_start_level_with_the_rolls_inside_their_bounds(durus_flat):
    system, problem = durus_flat
    x = nominal_guess(system, problem)
    mech = Mechanics(system)
    checked = 0
    for (d, i), sl in problem.node_slices.items():
        q = x[sl["q"]]
        for name in ("RightAnkleRoll", "LeftAnkleRoll", "RightHipRoll", "LeftHipRoll"):
            k = system.model.index(name)
            assert problem.x_lb[sl["q"]][k] <= q[k] <= problem.x_ub[sl["q"]][k], (d, i, name)
        kin = mech.kinematics(q)
        for c in system.domains[d].contacts:
            eta = contact_constraints_9(kin, c)[0]
            rotations = dict(zip(c.rotations, eta[len(c.axes):]))
            # the phase ramp keeps the contact links level to first order: what is left is second order in it
            assert max(abs(v) for v in rotations.values()) < 1e-2, (d, i, c.name, rotations)
            checked += 1
    assert checked > 0
    # the user's posture is kept: the ramp runs about it
    qs = np.array([x[sl["q"]] for sl in problem.node_slices.values()])
    for name, value in system.spec.initial_guess.posture.items():
        if not name.startswith("Base"):
            assert abs(qs[:, system.model.index(name)].mean() - value) < 0.02, name
